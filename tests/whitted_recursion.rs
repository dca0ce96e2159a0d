//! Whitted's recursion end to end: mirrors, refraction through glass, total internal
//! reflection, Fresnel weights, transparent shadows and adaptive depth, each against a path
//! traced independently in f64 or a closed-form count.

mod common;

use common::*;
use glam::{DVec3, Vec3, Vec4};
use whitted_scene::*;

fn glu(scene: &Scene) -> Glu {
    let c = &scene.camera;
    Glu {
        eye: d(c.eye),
        at: d(c.look_at),
        up: d(c.up),
        fov_y: c.fov_y as f64,
        w: scene.image.width,
        h: scene.image.height,
    }
}

fn refract64(dir: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    let cos_i = -dir.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    (k >= 0.0).then(|| (eta * dir + (eta * cos_i - k.sqrt()) * n).normalize())
}

/// Red on the left (x < 0), green on the right: an emissive backdrop at z = -6.
fn backdrop(scene: &mut Scene) {
    add(
        scene,
        Shape::Mesh(quad(
            Vec3::new(-20.0, -20.0, -6.0),
            Vec3::new(20.0, 0.0, 0.0),
            Vec3::new(0.0, 40.0, 0.0),
        )),
        emitter(Vec3::X),
    );
    add(
        scene,
        Shape::Mesh(quad(
            Vec3::new(0.0, -20.0, -6.0),
            Vec3::new(20.0, 0.0, 0.0),
            Vec3::new(0.0, 40.0, 0.0),
        )),
        emitter(Vec3::Y),
    );
}

/// Which half of the backdrop a ray from `o` along `dir` reaches, or None if it misses it or
/// comes within `slack` of the dividing line.
fn backdrop_side(o: DVec3, dir: DVec3, slack: f64) -> Option<Vec3> {
    if dir.z >= 0.0 {
        return None;
    }
    let t = (-6.0 - o.z) / dir.z;
    let p = o + t * dir;
    if p.x.abs() < slack || p.x.abs() > 19.0 || p.y.abs() > 19.0 {
        return None;
    }
    Some(if p.x < 0.0 { Vec3::X } else { Vec3::Y })
}

#[test]
fn a_glass_sphere_bends_rays_by_snells_law() {
    let mut scene = empty_scene(
        Vec3::new(0.6, 0.0, 5.0),
        Vec3::new(0.0, 0.0, 0.0),
        30.0,
        160,
        120,
    );
    backdrop(&mut scene);
    let glass = Material {
        transparency: Vec3::ONE,
        ior: 1.5,
        ..dark()
    };
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: false,
        }),
        glass,
    );
    let fb = render(&scene);
    let cam = glu(&scene);
    let (mut through, mut wrong) = (0, 0);
    for j in 0..scene.image.height {
        for i in 0..scene.image.width {
            let dir = glu_ray(&cam, i as f64 + 0.5, j as f64 + 0.5);
            let Some((t, disc)) = ray_sphere(cam.eye, dir, DVec3::ZERO, 1.0) else {
                continue;
            };
            if disc < 1e-3 {
                continue;
            }
            // In through the front, out through the back, both by Snell's law in f64.
            let p = cam.eye + t * dir;
            let d1 = refract64(dir, p.normalize(), 1.0 / 1.5).unwrap();
            let (t2, _) = ray_sphere(p + d1 * 1e-9, d1, DVec3::ZERO, 1.0).unwrap();
            let q = p + t2 * d1;
            let Some(d2) = refract64(d1, -q.normalize(), 1.5) else {
                continue;
            };
            let Some(want) = backdrop_side(q, d2, 0.05) else {
                continue;
            };
            through += 1;
            let got = fb.color[(j * scene.image.width + i) as usize];
            if (got - want).abs().max_element() > 1.0 / 255.0 {
                wrong += 1;
            }
        }
    }
    assert!(
        through > 2_000,
        "only {through} pixels see through the sphere"
    );
    assert_eq!(
        wrong, 0,
        "{wrong} of {through} refracted pixels disagree with Snell's law"
    );
}

#[test]
fn seen_from_inside_a_glass_sphere_radial_rays_pass_unbent() {
    // From the centre every ray meets the sphere at normal incidence: the image is the
    // backdrop itself, times kt.
    let mut scene = empty_scene(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), 60.0, 80, 60);
    backdrop(&mut scene);
    let kt = 0.75;
    let glass = Material {
        transparency: Vec3::splat(kt),
        ior: 1.5,
        ..dark()
    };
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: false,
        }),
        glass,
    );
    let fb = render(&scene);
    let cam = glu(&scene);
    let mut checked = 0;
    for j in 0..60 {
        for i in 0..80 {
            let dir = glu_ray(&cam, i as f64 + 0.5, j as f64 + 0.5);
            let Some(side) = backdrop_side(DVec3::ZERO, dir, 0.05) else {
                continue;
            };
            let got = fb.color[j * 80 + i];
            assert!(
                (got - side * kt).abs().max_element() < 1.0 / 255.0,
                "pixel ({i},{j}) {got}"
            );
            checked += 1;
        }
    }
    assert!(checked > 4_000);
}

#[test]
fn total_internal_reflection_replaces_refraction_beyond_the_critical_angle() {
    // The eye inside glass near its surface: rays meeting the wall beyond asin(1/1.5) cannot
    // leave. Depth 2, adaptive cutoff off: every hit casts a reflection ray, and a refraction
    // ray exactly where Snell allows one.
    // From a point at distance 0.9 from the centre, sin(i) = 0.9 sin(angle to the radius):
    // looking outward with a wide view, the centre refracts and the rim reflects totally.
    let eye = Vec3::new(0.0, 0.0, 0.9);
    let mut scene = empty_scene(eye, Vec3::new(0.0, 0.0, 2.0), 120.0, 90, 90);
    scene.lighting.max_depth = 2;
    scene.lighting.adaptive_threshold = 0.0;
    let glass = Material {
        transparency: Vec3::ONE,
        ior: 1.5,
        ..dark()
    };
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: false,
        }),
        glass,
    );
    let (_, stats) = render_with_stats(&scene);
    let cam = glu(&scene);
    let (mut refracting, mut slack) = (0u64, 0u64);
    let critical = 1.0f64 / 1.5;
    for j in 0..90 {
        for i in 0..90 {
            let dir = glu_ray(&cam, i as f64 + 0.5, j as f64 + 0.5);
            let (t, _) = ray_sphere(cam.eye, dir, DVec3::ZERO, 1.0).unwrap();
            let n = (cam.eye + t * dir).normalize();
            let sin_i = dir.cross(n).length();
            if (sin_i - critical).abs() < 1e-4 {
                slack += 1;
            }
            refracting += (sin_i < critical) as u64;
        }
    }
    assert_eq!(stats.eye_hits, 8_100);
    assert_eq!(stats.reflection, 8_100);
    let tir = 8_100 - refracting;
    assert!(
        tir > 500 && refracting > 500,
        "tir {tir} refracting {refracting}"
    );
    assert!(
        stats.refraction.abs_diff(refracting) <= slack,
        "refraction rays {} expected {refracting}",
        stats.refraction
    );
}

#[test]
fn a_fresnel_mirror_reflects_four_percent_at_normal_incidence() {
    // The camera looks straight at a Fresnel glass-like mirror; behind the camera a white
    // emitter fills the reflected view. Pixels show F(theta) of the white, F from f64.
    let mut scene = empty_scene(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, 90.0, 64, 64);
    let mirror = Material {
        reflectivity: Vec3::ONE,
        ior: 1.5,
        fresnel: true,
        ..dark()
    };
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-50.0, -50.0, 0.0),
            Vec3::new(100.0, 0.0, 0.0),
            Vec3::new(0.0, 100.0, 0.0),
        )),
        mirror,
    );
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-500.0, -500.0, 10.0),
            Vec3::new(0.0, 1000.0, 0.0),
            Vec3::new(1000.0, 0.0, 0.0),
        )),
        emitter(Vec3::ONE),
    );
    let fb = render(&scene);
    let cam = glu(&scene);
    let fresnel = |cos_i: f64| {
        let (n1, n2) = (1.0, 1.5);
        let ct = (1.0 - (n1 / n2 * (1.0 - cos_i * cos_i).sqrt()).powi(2)).sqrt();
        let rs = (n1 * cos_i - n2 * ct) / (n1 * cos_i + n2 * ct);
        let rp = (n2 * cos_i - n1 * ct) / (n2 * cos_i + n1 * ct);
        (rs * rs + rp * rp) / 2.0
    };
    for j in 0..64 {
        for i in 0..64 {
            let dir = glu_ray(&cam, i as f64 + 0.5, j as f64 + 0.5);
            let want = fresnel(-dir.z);
            let got = fb.color[j * 64 + i].x as f64;
            assert!((got - want).abs() < 1e-4, "pixel ({i},{j}) {got} vs {want}");
        }
    }
    // The centre is 0.04: ((1 - 1.5) / (1 + 1.5))^2.
    assert!((fb.color[32 * 64 + 32].x - 0.04).abs() < 1e-3);
}

fn mirror_box(kr: f32, max_depth: u32, threshold: f32) -> Scene {
    let mut scene = empty_scene(
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(1.0, 0.3, -0.7),
        70.0,
        40,
        30,
    );
    scene.lighting.max_depth = max_depth;
    scene.lighting.adaptive_threshold = threshold;
    let m = Material {
        reflectivity: Vec3::splat(kr),
        emission: Vec3::splat(0.01),
        ..dark()
    };
    let s = 2.0;
    let x = Vec3::X * 2.0 * s;
    let y = Vec3::Y * 2.0 * s;
    let z = Vec3::Z * 2.0 * s;
    let lo = Vec3::splat(-s);
    let hi = Vec3::splat(s);
    // Six inward-facing walls: a closed box, so every ray hits a mirror at every depth.
    for mesh in [
        quad(lo, y, x),
        quad(lo, x, z),
        quad(lo, z, y),
        quad(hi, -x, -y),
        quad(hi, -z, -x),
        quad(hi, -y, -z),
    ] {
        add(&mut scene, Shape::Mesh(mesh), m.clone());
    }
    scene
}

#[test]
fn a_closed_hall_of_mirrors_at_depth_50_stays_finite_and_casts_depth_minus_one_rays() {
    let (fb, stats) = render_with_stats(&mirror_box(1.0, 50, 0.0));
    let pixels = 40 * 30;
    assert_eq!(stats.eye_hits, pixels);
    // Every path bounces to the depth limit, except that a ray spawned within rounding
    // distance of an edge where two walls meet can pass the second wall (spawned rays need t
    // above its rounding error): measured 24 of the 58,800 reflections on 2026-12-14.
    assert!(stats.reflection <= pixels * 49);
    assert!(stats.reflection * 1000 >= pixels * 49 * 999, "{stats:?}");
    // Each bounce adds 0.01 of emission: 50 levels = 0.5 exactly, clamped to [0, 1].
    let full = fb.color.iter().filter(|c| (c.x - 0.5).abs() < 1e-4).count();
    assert!(fb.color.iter().all(|c| c.is_finite() && c.x <= 0.5 + 1e-4));
    assert!(
        full * 100 >= fb.color.len() * 98,
        "{full} of {} pixels reach depth 50",
        fb.color.len()
    );
}

#[test]
fn adaptive_depth_stops_branches_whose_weight_falls_below_the_threshold() {
    // kr = 1/2: the ray cast from depth k carries weight 2^-k; with threshold 1/512 the rays of
    // weight 2^-1 .. 2^-9 are cast and the tenth is saved, whatever max_depth allows.
    let (fb, stats) = render_with_stats(&mirror_box(0.5, 50, 1.0 / 512.0));
    let pixels = 40 * 30;
    assert_eq!(stats.reflection, pixels * 9);
    assert_eq!(stats.adaptive_saved, pixels);
    // The colour is the geometric series 0.01 * sum_{k=0}^{9} 2^-k = 0.01 * (2 - 2^-9); the
    // full tree would add at most 0.01 * 2^-9 more.
    let want = 0.01 * (2.0 - 2f32.powi(-9));
    for c in &fb.color {
        assert!((c.x - want).abs() < 1e-5, "{c} vs {want}");
    }
}

#[test]
fn shadows_through_glass_are_filtered_and_through_opaque_objects_blocked() {
    // The eye sees the two floor points under the spheres without looking through them.
    let mut scene = empty_scene(Vec3::new(0.0, 6.0, 6.0), Vec3::ZERO, 40.0, 64, 64);
    scene.lights.push(Light {
        position: Vec4::new(0.0, 1.0, 0.0, 0.0),
        ..Light::default()
    });
    let floor = Material {
        diffuse: Vec3::ONE,
        ..dark()
    };
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-5.0, 0.0, -5.0),
            Vec3::new(0.0, 0.0, 10.0),
            Vec3::new(10.0, 0.0, 0.0),
        )),
        floor,
    );
    let glass = Material {
        transparency: Vec3::new(0.5, 0.8, 1.0),
        ior: 1.0,
        ..dark()
    };
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(-1.0, 2.0, 0.0),
            radius: 0.5,
            inside: false,
        }),
        glass,
    );
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(1.0, 2.0, 0.0),
            radius: 0.5,
            inside: false,
        }),
        dark(),
    );
    // Pixels of the floor straight under each sphere's centre (the light is overhead): sample
    // the floor point x = -1 and x = +1 through their pixel, from the f64 camera.
    let cam = glu(&scene);
    let pixel_of = |x: f64| -> usize {
        let mut best = (f64::INFINITY, 0);
        for j in 0..64 {
            for i in 0..64 {
                let dir = glu_ray(&cam, i as f64 + 0.5, j as f64 + 0.5);
                let p = cam.eye + (-cam.eye.y / dir.y) * dir;
                let dist = (p - DVec3::new(x, 0.0, 0.0)).length();
                if dist < best.0 {
                    best = (dist, j * 64 + i);
                }
            }
        }
        best.1
    };
    let (under_glass, under_opaque) = (pixel_of(-1.0), pixel_of(1.0));
    for transparent_shadows in [true, false] {
        scene.lighting.transparent_shadows = transparent_shadows;
        let fb = render(&scene);
        // Two crossings of kt with ior 1 (no bending): kt^2; N.L = 1.
        let want = if transparent_shadows {
            Vec3::new(0.25, 0.64, 1.0)
        } else {
            Vec3::ZERO
        };
        let glass_px = fb.color[under_glass];
        assert!(
            (glass_px - want).abs().max_element() < 1e-4,
            "transparent_shadows {transparent_shadows}: {glass_px}"
        );
        assert_eq!(fb.color[under_opaque], Vec3::ZERO);
    }
}

#[test]
fn a_shadow_ray_along_the_seam_of_a_glass_mesh_crosses_each_face_once() {
    // Two glass sheets, each two quads meeting along x = 0, above a floor (the top of a
    // large sphere, whose points keep x = 0 exactly). The eye and the light lie in the
    // plane x = 0, so the middle column's shadow rays run exactly along both seams, where
    // the triangles on either side both report the point: each sheet must still filter
    // once, kt^2 in all, as everywhere else.
    const W: u32 = 33;
    let mut scene = empty_scene(Vec3::new(0.0, 6.0, -6.0), Vec3::ZERO, 30.0, W, W);
    scene.lights.push(Light {
        position: Vec4::new(0.0, 1.0, 1.0, 0.0),
        ..Light::default()
    });
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(0.0, -1000.0, 0.0),
            radius: 1000.0,
            inside: false,
        }),
        Material {
            diffuse: Vec3::ONE,
            ..dark()
        },
    );
    let kt = Vec3::new(0.5, 0.8, 0.9);
    for y in [1.9f32, 2.1] {
        for x0 in [-3.0f32, 0.0] {
            // Facing down, where the shadow rays come from (one-sided or not, they filter).
            let sheet = quad(
                Vec3::new(x0, y, 0.5),
                Vec3::new(0.0, 0.0, 6.0),
                Vec3::new(3.0, 0.0, 0.0),
            );
            add(
                &mut scene,
                Shape::Mesh(sheet),
                Material {
                    transparency: kt,
                    ior: 1.0,
                    ..dark()
                },
            );
        }
    }
    let fb = render(&scene);
    let cam = glu(&scene);
    // N.L with L = (0, 1, 1) / sqrt 2; the floor's normal is y within 1e-6 here.
    let want = kt * kt * std::f32::consts::FRAC_1_SQRT_2;
    let (mut seam, mut beside) = (0, 0);
    for j in 0..W {
        for i in 0..W {
            // The floor point, in f64. From z = -1 to 3 its shadow ray crosses both sheets
            // (at z + 1.9 and z + 2.1) and its eye ray passes below them (z < 0.5 there).
            let dir = glu_ray(&cam, i as f64 + 0.5, j as f64 + 0.5);
            let p = cam.eye + (-cam.eye.y / dir.y) * dir;
            if p.x.abs() > 2.5 || !(-1.0..3.0).contains(&p.z) {
                continue;
            }
            let c = fb.color[(j * W + i) as usize];
            assert!(
                (c - want).abs().max_element() < 2e-3,
                "pixel ({i}, {j}), floor {p}: {c} vs {want}"
            );
            if i == W / 2 {
                seam += 1;
            } else {
                beside += 1;
            }
        }
    }
    assert!(
        seam >= 5 && beside >= 50,
        "{seam} seam pixels, {beside} beside"
    );
}

#[test]
fn a_negative_radius_sphere_shows_only_its_inside() {
    // NFF's convention: only the inward-facing side shows, so from outside the near wall is
    // passed and a ball inside the shell is seen through it, framed by the far inner wall.
    let mut scene = empty_scene(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 40.0, 32, 32);
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: true,
        }),
        emitter(Vec3::X),
    );
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 0.5,
            inside: false,
        }),
        emitter(Vec3::Y),
    );
    let fb = render(&scene);
    let cam = glu(&scene);
    let (mut ball, mut shell) = (0, 0);
    for j in 0..32 {
        for i in 0..32 {
            let dir = glu_ray(&cam, i as f64 + 0.5, j as f64 + 0.5);
            let got = fb.color[j * 32 + i];
            let want = match (
                ray_sphere(cam.eye, dir, DVec3::ZERO, 0.5),
                ray_sphere(cam.eye, dir, DVec3::ZERO, 1.0),
            ) {
                (Some((_, disc)), _) if disc > 1e-3 => Vec3::Y,
                (None, Some((_, disc))) if disc > 1e-3 => Vec3::X,
                (None, None) => Vec3::ZERO,
                _ => continue,
            };
            assert_eq!(got, want, "pixel ({i},{j})");
            ball += (want == Vec3::Y) as u32;
            shell += (want == Vec3::X) as u32;
        }
    }
    assert!(ball > 50 && shell > 50, "ball {ball} shell {shell}");
}
