//! A sphere over a plane, lit from above: the pixels the renderer darkens are those whose floor
//! point sees the light blocked by the sphere, decided analytically in f64.

mod common;

use common::*;
use glam::{DVec3, Vec3, Vec4};
use whitted_scene::*;

fn scene() -> Scene {
    let floor = Mesh {
        positions: vec![
            Vec3::new(-4.0, 0.0, -4.0),
            Vec3::new(-4.0, 0.0, 4.0),
            Vec3::new(4.0, 0.0, 4.0),
            Vec3::new(4.0, 0.0, -4.0),
        ],
        normals: vec![Vec3::Y; 4],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        colors: Vec::new(),
        uvs: Vec::new(),
    };
    Scene {
        camera: Camera {
            eye: Vec3::new(0.0, 4.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 50.0,
        },
        image: ImageSettings {
            width: 200,
            height: 160,
            background: Vec3::ZERO,
            encoding: Encoding::Linear,
            samples: 1,
        },
        lighting: Lighting {
            ambient: Vec3::splat(0.1),
            ..Lighting::default()
        },
        lights: vec![Light {
            position: Vec4::new(0.7, 4.0, 0.3, 1.0),
            ..Light::default()
        }],
        origin: glam::DVec3::ZERO,
        headlight: false,
        materials: vec![Material {
            ambient: Vec3::ONE,
            diffuse: Vec3::splat(0.5),
            ..Material::default()
        }],
        objects: vec![
            Object {
                shape: Shape::Mesh(floor),
                material: MaterialId(0),
            },
            Object {
                shape: Shape::Sphere(Sphere {
                    center: Vec3::new(0.0, 1.0, 0.0),
                    radius: 0.6,
                    inside: false,
                }),
                material: MaterialId(0),
            },
        ],
        textures: Vec::new(),
        warnings: Vec::new(),
        animation: None,
    }
}

#[test]
fn floor_pixels_are_dark_exactly_where_the_sphere_blocks_the_light() {
    let scene = scene();
    let fb = render(&scene);
    let cam = &scene.camera;
    let (w, h) = (scene.image.width, scene.image.height);
    let light = DVec3::new(0.7, 4.0, 0.3);
    let center = DVec3::new(0.0, 1.0, 0.0);
    let (mut floor, mut shadowed, mut wrong, mut edge) = (0, 0, 0, 0);
    for j in 0..h {
        for i in 0..w {
            let dir = glu_ray(
                &Glu {
                    eye: d(cam.eye),
                    at: d(cam.look_at),
                    up: d(cam.up),
                    fov_y: cam.fov_y as f64,
                    w,
                    h,
                },
                i as f64 + 0.5,
                j as f64 + 0.5,
            );
            let o = d(cam.eye);
            if ray_sphere(o, dir, center, 0.6).is_some() || dir.y >= 0.0 {
                continue;
            }
            let t = -o.y / dir.y;
            let p = o + t * dir;
            if p.x.abs() > 4.0 || p.z.abs() > 4.0 {
                continue;
            }
            floor += 1;
            // The segment from p to the light against the sphere, in f64.
            let to_light = light - p;
            let dist = to_light.length();
            let l = to_light / dist;
            let oc = p - center;
            let b = oc.dot(l);
            let disc = b * b - (oc.dot(oc) - 0.36);
            if disc.abs() < 2e-3 {
                edge += 1; // the penumbra-free shadow edge, either answer is fine
                continue;
            }
            let blocked = disc > 0.0 && -b - disc.sqrt() > 0.0 && -b - disc.sqrt() < dist;
            // Lit: ambient 0.1 + 0.5 * N.L / (1) ; shadowed: 0.1 only.
            let expected_lit = 0.1 + 0.5 * l.y;
            let got = fb.color[(j * w + i) as usize].x as f64;
            let want = if blocked { 0.1 } else { expected_lit };
            if blocked {
                shadowed += 1;
            }
            if (got - want).abs() > 1.0 / 255.0 {
                wrong += 1;
            }
        }
    }
    assert!(floor > 10_000, "floor pixels {floor}");
    assert!(shadowed > 300, "shadowed pixels {shadowed}");
    assert!(edge < shadowed / 5, "edge pixels {edge}");
    assert_eq!(
        wrong, 0,
        "{wrong} floor pixels disagree with the analytic shadow"
    );
}
