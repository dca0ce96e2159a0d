//! Scale stress: the same scenes scaled by 1e-4 .. 1e5 (every coordinate, radius, camera and
//! light position; no attenuation) keep their shadows right. A convex object never shadows its
//! own lit side (compared with the same render with shadows off), a sphere resting on a plane
//! keeps its contact shadow (compared with the analytic shadow region in f64, at unit scale,
//! since the region is scale-invariant), and grazing light on a huge plane causes no acne.

mod common;

use common::*;
use glam::{DVec3, Vec3, Vec4};
use whitted_scene::*;

const SCALES: [f32; 5] = [1e-4, 1e-2, 1.0, 1e3, 1e5];

fn lit_material() -> Material {
    Material {
        ambient: Vec3::splat(0.5),
        diffuse: Vec3::splat(0.6),
        specular: Vec3::splat(0.3),
        shininess: 20.0,
        ..Material::default()
    }
}

/// A `segments` x `rings` UV sphere with the exact sphere normals as vertex normals.
fn uv_sphere(center: Vec3, radius: f32, segments: u32, rings: u32) -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for r in 0..=rings {
        let theta = std::f64::consts::PI * f64::from(r) / f64::from(rings);
        for s in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * f64::from(s) / f64::from(segments);
            let n = DVec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            normals.push(n.as_vec3().normalize());
            positions.push(center + (n * f64::from(radius)).as_vec3());
        }
    }
    let mut indices = Vec::new();
    let at = |r: u32, s: u32| r * segments + s % segments;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b, c, d) = (at(r, s), at(r + 1, s), at(r + 1, s + 1), at(r, s + 1));
            if r != 0 {
                indices.push([a, b, d]);
            }
            if r + 1 != rings {
                indices.push([d, b, c]);
            }
        }
    }
    Mesh {
        positions,
        normals,
        indices,
        colors: Vec::new(),
        uvs: Vec::new(),
    }
}

/// One convex object alone under a directional light, the camera at `s` times unit distance.
fn convex_scene(s: f32, shape: Shape, shading: ShadingMode, shadows: bool) -> Scene {
    let mut scene = empty_scene(Vec3::new(0.3, 0.8, 4.0) * s, Vec3::ZERO, 40.0, 160, 120);
    scene.lighting.ambient = Vec3::splat(0.2);
    scene.lighting.shading = shading;
    scene.lighting.shadows = shadows;
    // Light from the side: the terminator runs through the middle of the image.
    scene.lights.push(Light {
        position: Vec4::new(1.0, 0.35, 0.2, 0.0),
        ..Light::default()
    });
    add(&mut scene, shape, lit_material());
    scene
}

/// Pixels whose colour differs between the shadowed and unshadowed renders (any bit).
fn self_shadowed(s: f32, shape: impl Fn(f32) -> Shape, shading: ShadingMode) -> (usize, usize) {
    let on = render(&convex_scene(s, shape(s), shading, true));
    let off = render(&convex_scene(s, shape(s), shading, false));
    let object = off.depth.iter().filter(|&&d| d > 0.0).count();
    let differ = on
        .color
        .iter()
        .zip(&off.color)
        .zip(&off.depth)
        .filter(|((a, b), &d)| d > 0.0 && a != b)
        .count();
    (differ, object)
}

#[test]
fn an_analytic_sphere_never_shadows_its_own_lit_side_at_any_scale() {
    for s in SCALES {
        let (differ, object) = self_shadowed(
            s,
            |s| {
                Shape::Sphere(Sphere {
                    center: Vec3::ZERO,
                    radius: s,
                    inside: false,
                })
            },
            ShadingMode::Phong,
        );
        eprintln!("sphere scale {s:e}: {differ} self-shadowed of {object} object pixels");
        assert!(object > 3_000, "scale {s}: sphere covers {object} pixels");
        assert_eq!(differ, 0, "scale {s}: {differ} self-shadowed sphere pixels");
    }
}

/// Measured on this code: 0 pixels at every scale with the Hanika fix (and in Gouraud mode,
/// where shadow rays leave from exact vertices). The bound leaves room for a one-pixel band.
const MESH_TERMINATOR_BOUND: usize = 40;

#[test]
fn a_smooth_low_poly_sphere_has_at_most_a_thin_terminator_band_at_any_scale() {
    for shading in [ShadingMode::Phong, ShadingMode::Gouraud] {
        for s in SCALES {
            let (differ, object) =
                self_shadowed(s, |s| Shape::Mesh(uv_sphere(Vec3::ZERO, s, 16, 8)), shading);
            eprintln!(
                "16x8 mesh {shading:?} scale {s:e}: {differ} self-shadowed of {object} pixels"
            );
            assert!(object > 3_000, "scale {s}: mesh covers {object} pixels");
            assert!(
                differ <= MESH_TERMINATOR_BOUND,
                "{shading:?} scale {s}: {differ} self-shadowed mesh pixels"
            );
        }
    }
}

/// Without the shadow-terminator fix the same mesh shows the blocky terminator: the fix is
/// what the bound above measures.
#[test]
fn without_the_terminator_fix_the_low_poly_sphere_self_shadows() {
    let render_with = |fix: bool, shadows: bool| {
        let mut scene = convex_scene(
            1.0,
            Shape::Mesh(uv_sphere(Vec3::ZERO, 1.0, 16, 8)),
            ShadingMode::Phong,
            shadows,
        );
        scene.lighting.shadow_terminator = fix;
        render(&scene)
    };
    let off = render_with(false, false);
    let raw = render_with(false, true);
    let differ = raw
        .color
        .iter()
        .zip(&off.color)
        .filter(|(a, b)| a != b)
        .count();
    eprintln!("16x8 mesh without the Hanika fix: {differ} self-shadowed pixels");
    assert!(
        differ > MESH_TERMINATOR_BOUND,
        "only {differ} without the fix"
    );
}

/// A unit sphere resting on the plane y = 0 at the origin, a point light above and behind,
/// everything times `s`.
fn contact_scene(s: f32) -> Scene {
    let mut scene = empty_scene(
        Vec3::new(0.0, 0.45, 4.0) * s,
        Vec3::new(0.0, 0.25, 0.0) * s,
        30.0,
        200,
        150,
    );
    scene.lighting.ambient = Vec3::splat(0.1);
    scene.lights.push(Light {
        position: (Vec3::new(0.3, 5.0, -0.6) * s).extend(1.0),
        ..Light::default()
    });
    let floor = Material {
        ambient: Vec3::ONE,
        diffuse: Vec3::splat(0.5),
        ..Material::default()
    };
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-6.0, 0.0, 6.0) * s,
            Vec3::new(12.0, 0.0, 0.0) * s,
            Vec3::new(0.0, 0.0, -12.0) * s,
        )),
        floor.clone(),
    );
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(0.0, 1.0, 0.0) * s,
            radius: s,
            inside: false,
        }),
        floor,
    );
    scene
}

#[test]
fn contact_shadows_survive_at_every_scale() {
    let w = 200;
    let h = 150;
    // The reference, in f64 at unit scale (the shadow region is scale-invariant).
    let unit = contact_scene(1.0);
    let cam = Glu {
        eye: d(unit.camera.eye),
        at: d(unit.camera.look_at),
        up: DVec3::Y,
        fov_y: f64::from(unit.camera.fov_y),
        w,
        h,
    };
    let light = DVec3::new(0.3, 5.0, -0.6);
    let center = DVec3::Y;
    // (pixel, blocked, expected colour, near the contact)
    let mut reference = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let dir = glu_ray(&cam, f64::from(i) + 0.5, f64::from(j) + 0.5);
            let o = cam.eye;
            if ray_sphere(o, dir, center, 1.0).is_some() {
                continue;
            }
            // Rays that only just miss the sphere's silhouette: either answer is fine.
            let closest = (center - o) - dir * (center - o).dot(dir);
            if closest.length() < 1.0 + 2e-3 || dir.y >= 0.0 {
                continue;
            }
            let t = -o.y / dir.y;
            let p = o + t * dir;
            if p.x.abs() > 6.0 || p.z.abs() > 6.0 {
                continue;
            }
            let to_light = light - p;
            let dist = to_light.length();
            let l = to_light / dist;
            let oc = p - center;
            let b = oc.dot(l);
            let disc = b * b - (oc.dot(oc) - 1.0);
            if disc.abs() < 2e-3 {
                continue; // the shadow's edge
            }
            let blocked = disc > 0.0 && -b - disc.sqrt() > 0.0 && -b - disc.sqrt() < dist;
            let want = if blocked { 0.1 } else { 0.1 + 0.5 * l.y };
            let near = (p.x * p.x + p.z * p.z).sqrt() < 0.5;
            reference.push(((j * w + i) as usize, blocked, want, near));
        }
    }
    let near_blocked = reference.iter().filter(|r| r.3 && r.1).count();
    let blocked = reference.iter().filter(|r| r.1).count();
    assert!(reference.len() > 10_000, "floor pixels {}", reference.len());
    assert!(
        near_blocked > 100,
        "near-contact shadow pixels {near_blocked}"
    );
    for s in SCALES {
        let fb = render(&contact_scene(s));
        let wrong = reference
            .iter()
            .filter(|&&(k, _, want, _)| (f64::from(fb.color[k].x) - want).abs() > 1.0 / 255.0)
            .count();
        let near_lost = reference
            .iter()
            .filter(|&&(k, b, _, near)| near && b && f64::from(fb.color[k].x) > 0.1 + 1.0 / 255.0)
            .count();
        eprintln!(
            "contact scale {s:e}: {wrong} of {} floor pixels disagree with the analytic \
             shadow ({blocked} shadowed, {near_blocked} within 0.5 r of the contact, \
             {near_lost} of those lit)",
            reference.len()
        );
        assert_eq!(near_lost, 0, "scale {s}: contact shadow lost");
        assert_eq!(wrong, 0, "scale {s}: {wrong} floor pixels wrong");
    }
}

/// A 1e3-wide axis-aligned plane (two triangles, and a 64 x 64 grid of them) under a
/// directional light 1 to 5 degrees above the horizon: nothing else is there, so every lit
/// pixel must equal the unshadowed render.
#[test]
fn grazing_light_on_a_huge_plane_causes_no_acne() {
    let grid = |n: u32| {
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let x = -500.0 + 1000.0 * i as f32 / n as f32;
                let z = -500.0 + 1000.0 * j as f32 / n as f32;
                positions.push(Vec3::new(x, 3.5, z));
            }
        }
        let mut indices = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i;
                indices.push([a, a + n + 1, a + 1]);
                indices.push([a + 1, a + n + 1, a + n + 2]);
            }
        }
        Mesh {
            normals: vec![Vec3::Y; positions.len()],
            positions,
            indices,
            colors: Vec::new(),
            uvs: Vec::new(),
        }
    };
    let mut total = 0;
    for plane in [1, 64] {
        for degrees in [1.0f32, 2.0, 3.0, 4.0, 5.0] {
            for azimuth in [0.0f32, 37.0, 90.0, 200.0] {
                let (e, a) = (degrees.to_radians(), azimuth.to_radians());
                let to_light = Vec3::new(e.cos() * a.cos(), e.sin(), e.cos() * a.sin());
                let frame = |shadows: bool| {
                    let mut scene = empty_scene(
                        Vec3::new(30.0, 60.0, 250.0),
                        Vec3::new(0.0, 3.5, -100.0),
                        60.0,
                        96,
                        72,
                    );
                    scene.lighting.shadows = shadows;
                    scene.lights.push(Light {
                        position: to_light.extend(0.0),
                        ..Light::default()
                    });
                    add(&mut scene, Shape::Mesh(grid(plane)), lit_material());
                    render(&scene)
                };
                let (on, off) = (frame(true), frame(false));
                let plane_pixels = off.depth.iter().filter(|&&d| d > 0.0).count();
                assert!(plane_pixels > 3_000);
                let acne = on
                    .color
                    .iter()
                    .zip(&off.color)
                    .filter(|(a, b)| a != b)
                    .count();
                total += acne;
                assert_eq!(
                    acne, 0,
                    "plane {plane}x{plane}, light {degrees} deg up, azimuth {azimuth}: {acne} acne pixels"
                );
            }
        }
    }
    eprintln!("grazing light: {total} acne pixels over 40 renders");
}

/// Shadow rays leaving a floor in the plane y = 0 (through the origin): the hit point's error
/// bound is 0 along y, so the spawned origin sits one float (1.4e-45) above the plane. Before
/// spawned rays had a conservative lower bound on t (pbrt-v4's `deltaT`), the triangle test
/// reported the floor itself at a tiny positive t when the ray's dominant axis was x or z
/// (1,335 of 1,600 rays).
#[test]
fn rays_leaving_a_floor_through_the_origin_do_not_hit_it() {
    use whitted_accel::{AccelBuilder, BuildOptions, Ray};
    let positions = [
        Vec3::new(-4.0, 0.0, 4.0),
        Vec3::new(4.0, 0.0, 4.0),
        Vec3::new(4.0, 0.0, -4.0),
        Vec3::new(-4.0, 0.0, -4.0),
    ];
    let mut builder = AccelBuilder::new();
    builder
        .add_triangles(&positions, &[[0, 1, 2], [0, 2, 3]])
        .unwrap();
    let accel = builder.build(&BuildOptions::default());
    let (mut rays, mut self_hits, mut unit_hits) = (0, 0, 0);
    for i in 0..40 {
        for j in 0..40 {
            let x = -3.9 + 7.8 * i as f32 / 39.0;
            let z = -3.9 + 7.8 * j as f32 / 39.0;
            // Exactly what shade's offset produces for a point of this floor.
            let origin = Vec3::new(x, 0.0f32.next_up(), z);
            let light = Vec3::new(2.5, 5.0, 3.0);
            let ray = Ray::spawned(origin, light - origin, 0.0, 1.0);
            let unit = (light - origin).normalize();
            let ray2 = Ray::spawned(origin, unit, 0.0, (light - origin).length() * 0.9999);
            rays += 1;
            if accel.occluded(&ray) {
                self_hits += 1;
            }
            if accel.occluded(&ray2) {
                unit_hits += 1;
            }
        }
    }
    eprintln!("{self_hits} of {rays} rays (unit direction: {unit_hits}) hit the floor they leave");
    assert_eq!(
        self_hits, 0,
        "{self_hits} of {rays} rays hit the floor they leave"
    );
}

/// Found by tests/stress_translation.rs: a floor at y = 0 with a sphere and a shared-vertex cube
/// standing on it (bottom face coplanar with the floor), rendered as given and recentred on the
/// eye, differed in 254 of 12,288 pixels: shadow rays leaving the floor one float above y = 0
/// found the cube's coplanar bottom face at a t that was only rounding noise. The triangle
/// test's conservative t bound removed it: the raw and recentred renders now agree.
#[test]
fn a_floor_through_the_origin_has_no_shadow_acne() {
    let mut scene = empty_scene(
        Vec3::new(1.0, 2.5, 6.0),
        Vec3::new(0.0, 0.5, 0.0),
        45.0,
        128,
        96,
    );
    scene.lighting.ambient = Vec3::splat(0.15);
    scene.lights.push(Light {
        position: Vec4::new(2.5, 5.0, 3.0, 1.0),
        ..Light::default()
    });
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-4.0, 0.0, 4.0),
            Vec3::new(8.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -8.0),
        )),
        Material::default(),
    );
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(0.5, 1.0, -0.5),
            radius: 1.0,
            inside: false,
        }),
        Material::default(),
    );
    // A unit cube standing on the floor (its bottom face coplanar with it), shared vertices.
    add(
        &mut scene,
        Shape::Mesh(box_mesh(
            Vec3::new(-2.5, 0.0, 0.5),
            Vec3::new(-1.5, 1.0, 1.5),
        )),
        Material::default(),
    );
    let raw = render(&scene);
    scene.recenter_on_eye();
    let recentred = render(&scene);
    let acne = raw
        .color
        .iter()
        .zip(&recentred.color)
        .filter(|(a, b)| (**a - **b).abs().max_element() > 2.0 / 255.0)
        .count();
    assert_eq!(acne, 0, "{acne} acne pixels on the y = 0 floor");
}
