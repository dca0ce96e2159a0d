//! Instances through the whole renderer: copies of one shared mesh, moved, rotated, scaled
//! and mirrored, render like the same copies baked into scene coordinates in f64 (shadows,
//! mirrors, glass, every shading mode); a grazing light on instanced planes causes no acne;
//! and the image does not depend on the thread count.

mod common;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use common::*;
use glam::{Affine3A, DAffine3, DMat3, DQuat, DVec3, Vec3, Vec4};
use whitted_scene::*;

/// A unit icosphere with its exact normals (`levels` subdivisions).
fn ball(levels: u32) -> Mesh {
    let (positions, indices) = icosphere(levels);
    Mesh {
        normals: positions.iter().map(|p| p.normalize()).collect(),
        positions,
        indices,
        colors: Vec::new(),
        uvs: Vec::new(),
    }
}

/// The instance's mesh placed in scene coordinates in f64 from its f32 transform: positions
/// by the matrix, normals by its inverse transpose, the winding reversed under a mirror (as
/// the loaders bake a transformed mesh) by swapping the first two corners, so the third
/// stays GL's provoking vertex.
fn bake(instance: &Instance) -> Mesh {
    let m = DAffine3::from_cols_array(&instance.to_scene.to_cols_array().map(f64::from));
    let normal = m.matrix3.inverse().transpose();
    let mesh = &instance.mesh;
    let mirrored = m.matrix3.determinant() < 0.0;
    Mesh {
        positions: mesh
            .positions
            .iter()
            .map(|p| m.transform_point3(p.as_dvec3()).as_vec3())
            .collect(),
        normals: mesh
            .normals
            .iter()
            .map(|n| (normal * n.as_dvec3()).normalize().as_vec3())
            .collect(),
        indices: mesh
            .indices
            .iter()
            .map(|&[a, b, c]| if mirrored { [b, a, c] } else { [a, b, c] })
            .collect(),
        colors: mesh.colors.clone(),
        uvs: mesh.uvs.clone(),
    }
}

/// The scene with every instance baked.
fn baked(scene: &Scene) -> Scene {
    let mut out = scene.clone();
    for object in &mut out.objects {
        if let Shape::Instance(instance) = &object.shape {
            object.shape = Shape::Mesh(bake(instance));
        }
    }
    out
}

fn placement(rotation: DQuat, scale: DVec3, translation: DVec3) -> Affine3A {
    let m = DAffine3::from_mat3_translation(
        DMat3::from_quat(rotation) * DMat3::from_diagonal(scale),
        translation,
    );
    Affine3A::from_cols_array(&m.to_cols_array().map(|x| x as f32))
}

/// A floor, and twelve copies of one icosphere (some stretched, some mirrored) in plain,
/// shiny, mirror and glass materials under two lights.
fn ball_scene(shading: ShadingMode, levels: u32) -> Scene {
    let mut scene = empty_scene(
        Vec3::new(0.0, 6.0, 14.0),
        Vec3::new(0.0, 1.0, 0.0),
        45.0,
        160,
        120,
    );
    scene.lighting.ambient = Vec3::splat(0.1);
    scene.lighting.shading = shading;
    scene.lights.push(Light {
        position: Vec4::new(4.0, 9.0, 6.0, 1.0),
        ..Light::default()
    });
    scene.lights.push(Light {
        position: Vec4::new(-0.5, 1.0, 0.3, 0.0).normalize(),
        diffuse: Vec3::splat(0.4),
        specular: Vec3::splat(0.4),
        ..Light::default()
    });
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-10.0, 0.0, 10.0),
            Vec3::new(20.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -20.0),
        )),
        Material::default(),
    );
    let materials = [
        Material {
            diffuse: Vec3::new(0.8, 0.3, 0.2),
            specular: Vec3::splat(0.6),
            shininess: 30.0,
            ..Material::default()
        },
        Material {
            diffuse: Vec3::new(0.2, 0.2, 0.3),
            reflectivity: Vec3::splat(0.6),
            ..Material::default()
        },
        Material {
            diffuse: Vec3::splat(0.05),
            transparency: Vec3::splat(0.85),
            ior: 1.5,
            fresnel: true,
            ..Material::default()
        },
    ];
    let ids: Vec<MaterialId> = materials
        .into_iter()
        .map(|m| {
            scene.materials.push(m);
            MaterialId(scene.materials.len() as u32 - 1)
        })
        .collect();
    let mesh = Arc::new(ball(levels));
    let mut rng = Rng::new(2019);
    for i in 0..12 {
        let s = 0.5 + 0.7 * rng.f64();
        let mut scale = if i % 3 == 0 {
            DVec3::new(s, s * 0.6, s * 1.3)
        } else {
            DVec3::splat(s)
        };
        if i % 4 == 1 {
            scale.z = -scale.z;
        }
        let x = -6.0 + 12.0 * (i % 4) as f64 / 3.0;
        let z = -4.0 + 4.0 * (i / 4) as f64;
        let rotation = DQuat::from_axis_angle(rng.unit().as_dvec3(), rng.f64() * 6.0);
        scene.objects.push(Object {
            shape: Shape::Instance(Instance {
                mesh: Arc::clone(&mesh),
                to_scene: placement(rotation, scale, DVec3::new(x, s + 0.05, z)),
            }),
            material: ids[i % 3],
        });
    }
    scene
}

#[test]
fn instanced_copies_render_like_their_baked_copies() {
    // 1,280 triangles: instances through a bottom level; 320: copies placed into the top
    // level (below `INSTANCE_MIN_TRIANGLES`).
    assert!(ball(2).indices.len() < whitted_shade::INSTANCE_MIN_TRIANGLES);
    assert!(ball(3).indices.len() >= whitted_shade::INSTANCE_MIN_TRIANGLES);
    let cases = [ShadingMode::Phong, ShadingMode::Gouraud, ShadingMode::Flat]
        .into_iter()
        .flat_map(|m| [(m, 2), (m, 3)]);
    for (shading, levels) in cases {
        let scene = ball_scene(shading, levels);
        let (ours, ours_stats) = render_with_stats(&scene);
        let (theirs, their_stats) = render_with_stats(&baked(&scene));
        let n = ours.color.len();
        // The same rays are cast but for those a rounding decides (an edge, a shadow's rim).
        let spread = |a: u64, b: u64| a.abs_diff(b) as f64 / b.max(1) as f64;
        assert_eq!(ours_stats.eye_hits.abs_diff(their_stats.eye_hits), 0);
        assert!(spread(ours_stats.shadow, their_stats.shadow) < 1e-3);
        assert!(spread(ours_stats.refraction, their_stats.refraction) < 1e-3);
        let off = differing_by(&ours.color, &theirs.color, 1.0);
        let far_off = differing_by(&ours.color, &theirs.color, 8.0);
        eprintln!("{shading} {levels}: {off} pixels off by more than 1/255, {far_off} by 8/255");
        assert!(off * 500 < n, "{shading}: {off} of {n} pixels differ");
        assert!(
            far_off * 2000 < n,
            "{shading}: {far_off} of {n} pixels differ by 8/255"
        );
        for (a, b) in ours.depth.iter().zip(&theirs.depth) {
            assert!((a - b).abs() <= 1e-4 * b.max(1.0), "depth {a} vs {b}");
        }
    }
}

/// A grid in an instance's own plane, `n` x `n` cells over [-0.5, 0.5]^2 at y = 0.
fn grid(n: u32) -> Mesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let x = -0.5 + i as f32 / n as f32;
            let z = -0.5 + j as f32 / n as f32;
            positions.push(Vec3::new(x, 0.0, z));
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
}

/// Two 1000-wide instanced planes, tilted about arbitrary axes (so no coordinate of a hit is
/// exact), one of them mirrored, under a light 1 to 5 degrees above each: nothing else is
/// there, so the render with shadows must equal the one without, bit for bit.
#[test]
fn instanced_planes_under_grazing_light_cause_no_acne() {
    let mut total = 0;
    // 512 triangles, placed into the top level; 1,152, through a bottom level.
    for (k, (tilt, cells)) in [(0.1f64, 16), (0.35, 24), (-0.6, 16), (-0.6, 24)]
        .into_iter()
        .enumerate()
    {
        let mesh = Arc::new(grid(cells));
        let axis = DVec3::new(1.0, 0.2 * k as f64, 0.7).normalize();
        let rotation = DQuat::from_axis_angle(axis, tilt);
        let up = (rotation * DVec3::Y).as_vec3();
        for degrees in [1.0f32, 3.0, 5.0] {
            let frame = |shadows: bool| {
                let mut scene = empty_scene(
                    Vec3::new(30.0, 260.0, 500.0),
                    Vec3::new(0.0, 0.0, -100.0),
                    60.0,
                    96,
                    72,
                );
                scene.lighting.shadows = shadows;
                // The light's elevation above the tilted plane's own horizon.
                let along = up.any_orthonormal_vector();
                let e = degrees.to_radians();
                let to_light = (along * e.cos() + up * e.sin()).normalize();
                scene.lights.push(Light {
                    position: to_light.extend(0.0),
                    ..Light::default()
                });
                for (mirror, x) in [(1.0, -260.0), (-1.0, 260.0)] {
                    let scale = DVec3::new(1000.0 * mirror, 1.0, 1000.0);
                    add(
                        &mut scene,
                        Shape::Instance(Instance {
                            mesh: Arc::clone(&mesh),
                            to_scene: placement(rotation, scale, DVec3::new(x, 3.5, -100.0)),
                        }),
                        Material {
                            diffuse: Vec3::splat(0.8),
                            ..Material::default()
                        },
                    );
                }
                render(&scene)
            };
            let (on, off) = (frame(true), frame(false));
            let plane_pixels = off.depth.iter().filter(|&&d| d > 0.0).count();
            assert!(plane_pixels > 2_000, "{plane_pixels}");
            let lit = off.color.iter().filter(|c| c.max_element() > 0.0).count();
            assert!(lit > 2_000, "{lit} lit pixels");
            let acne = on
                .color
                .iter()
                .zip(&off.color)
                .filter(|(a, b)| a != b)
                .count();
            total += acne;
            assert_eq!(
                acne, 0,
                "tilt {tilt}, light {degrees} deg: {acne} acne pixels"
            );
        }
    }
    eprintln!("instanced planes: {total} acne pixels over 12 renders");
}

#[test]
fn instanced_renders_do_not_depend_on_the_thread_count() {
    let scene = ball_scene(ShadingMode::Phong, 3);
    let valid = scene.clone().validate().expect("valid");
    let tracer = whitted_shade::Tracer::new(&valid, &whitted_accel::BuildOptions::default())
        .expect("traces");
    assert_eq!(tracer.accel().instance_count(), 12);
    assert_eq!(tracer.accel().bottom_levels().len(), 1);
    let camera = whitted_render::camera::CameraRays::new(
        &scene.camera,
        scene.image.width,
        scene.image.height,
    );
    let frame = |threads: usize| {
        let options = whitted_render::RenderOptions {
            threads: Some(threads),
            ..Default::default()
        };
        let (fb, stats) = whitted_render::render(
            &tracer,
            &camera,
            scene.image.width,
            scene.image.height,
            &options,
            &AtomicBool::new(false),
            |_, _| {},
        )
        .expect("renders");
        let bits: Vec<u32> = fb
            .color
            .iter()
            .flat_map(|c| c.to_array())
            .chain(fb.depth.iter().copied())
            .map(f32::to_bits)
            .collect();
        (bits, stats)
    };
    let one = frame(1);
    for threads in [2, 3] {
        assert!(frame(threads) == one, "{threads} threads differ from one");
    }
}
