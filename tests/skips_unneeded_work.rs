//! whitted casts no ray a scene does not need, shown by the ray counts against counts derived
//! independently from the scene.

mod common;

use common::*;
use glam::{Vec3, Vec4};
use whitted_scene::*;

fn lit_scene() -> Scene {
    let mut scene = empty_scene(Vec3::new(0.0, 1.0, 5.0), Vec3::ZERO, 40.0, 64, 48);
    scene.lights.push(Light {
        position: Vec4::new(1.0, 2.0, 3.0, 0.0),
        ..Light::default()
    });
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-3.0, -1.0, 3.0),
            Vec3::new(6.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -6.0),
        )),
        Material::default(),
    );
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: false,
        }),
        Material::default(),
    );
    scene.lighting.max_depth = 10;
    scene
}

#[test]
fn no_secondary_rays_when_nothing_reflects_or_refracts() {
    let (_, stats) = render_with_stats(&lit_scene());
    assert!(stats.eye_hits > 1000);
    assert_eq!(
        (stats.reflection, stats.refraction, stats.adaptive_saved),
        (0, 0, 0)
    );
}

#[test]
fn no_shadow_rays_when_shadows_are_off_or_lights_cannot_add_direct_light() {
    let mut off = lit_scene();
    off.lighting.shadows = false;
    assert_eq!(render_with_stats(&off).1.shadow, 0);

    let mut ambient = lit_scene();
    ambient.lights[0].diffuse = Vec3::ZERO;
    ambient.lights[0].specular = Vec3::ZERO;
    ambient.lights[0].ambient = Vec3::splat(0.3);
    assert_eq!(render_with_stats(&ambient).1.shadow, 0);

    // With shadows on, one shadow ray per eye hit that faces the light: the floor faces it
    // everywhere (N.L = 2/sqrt(14) > 0); the sphere on its lit side only.
    let (_, stats) = render_with_stats(&lit_scene());
    assert!(
        stats.shadow < stats.eye_hits && stats.shadow > stats.eye_hits / 2,
        "{stats:?}"
    );
}

#[test]
fn gouraud_and_flat_shade_once_per_vertex_or_face_never_per_pixel() {
    for (mode, per) in [
        (ShadingMode::Gouraud, "vertex"),
        (ShadingMode::Flat, "face"),
        (ShadingMode::FlatProvoking, "face"),
    ] {
        let mut scene = lit_scene();
        scene.objects.pop(); // the floor alone: a mesh, so every hit uses the cache
        scene.lighting.shading = mode;
        let valid = scene.clone().validate().expect("a valid scene");
        let tracer =
            whitted_shade::Tracer::new(&valid, &whitted_accel::BuildOptions::default()).unwrap();
        let setup = tracer.setup_stats();
        // The quad's 4 vertices (or 2 faces) all face the light: one shadow ray each, cast
        // when the tracer is built.
        let expected = if per == "vertex" { 4 } else { 2 };
        assert_eq!(setup.shadow, expected, "{mode:?}");
        let (_, stats) = render_with_stats(&scene);
        assert!(stats.eye_hits > 1000);
        assert_eq!(stats.shadow, 0, "{mode:?}: shadow rays in the pixel loop");
    }
}
