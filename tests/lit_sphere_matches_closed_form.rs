//! The Red Book lit sphere, phong-shaded under a directional light with OpenGL's infinite
//! viewer, checked pixel by pixel against the closed-form intensity computed in f64.

mod common;

use common::*;
use glam::DVec3;

#[test]
fn every_pixel_of_the_default_sphere_is_within_one_level_of_the_closed_form() {
    let scene = whitted_scene::default_scene();
    let fb = render(&scene);
    let cam = &scene.camera;
    let (w, h) = (scene.image.width, scene.image.height);
    // Red Book: GL default material with specular 1 and shininess 50, light 0 at (1, 1, 1, 0).
    let material = RefMaterial {
        ambient: DVec3::splat(0.2),
        diffuse: DVec3::splat(0.8),
        specular: DVec3::ONE,
        emission: DVec3::ZERO,
        shininess: 50.0,
    };
    let lights = [RefLight::gl0([1.0, 1.0, 1.0, 0.0])];
    let backward = (d(cam.eye) - d(cam.look_at)).normalize();
    let (mut checked, mut worst, mut silhouette) = (0usize, 0.0f64, 0usize);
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
            let got = d(fb.color[(j * w + i) as usize]);
            let want = match ray_sphere(d(cam.eye), dir, DVec3::ZERO, 1.0) {
                // Rays within a relative 1e-4 of the silhouette may go either way in f32.
                Some((_, disc)) if disc < 1e-4 => {
                    silhouette += 1;
                    continue;
                }
                Some((t, _)) => {
                    let p = d(cam.eye) + t * dir;
                    clamp01(gl_color(
                        p,
                        p.normalize(),
                        backward,
                        &material,
                        &lights,
                        DVec3::splat(0.2),
                        |_| true,
                    ))
                }
                None => DVec3::ZERO,
            };
            worst = worst.max((got - want).abs().max_element());
            checked += 1;
        }
    }
    assert!(silhouette < 64, "{silhouette} pixels sit on the silhouette");
    assert!(checked > 260_000, "checked {checked}");
    assert!(worst <= 1.0 / 255.0, "worst difference {worst} > 1/255");
}
