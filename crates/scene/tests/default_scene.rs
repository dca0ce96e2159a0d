//! The embedded default scene is the OpenGL Red Book's lit sphere.

use glam::{Vec3, Vec4};
use whitted_scene::*;

#[test]
fn the_default_scene_has_the_red_book_lit_sphere_numbers() {
    let s = default_scene();
    assert_eq!(s.camera.eye, Vec3::new(0.0, 0.0, 5.0));
    assert_eq!(s.camera.look_at, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(s.camera.up, Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(s.camera.fov_y, 30.0);
    assert!(s.camera.validate().is_ok());
    assert_eq!(
        (s.image.width, s.image.height, s.image.samples),
        (512, 512, 1)
    );
    assert_eq!(s.image.background, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(s.image.encoding, Encoding::Linear);

    assert_eq!(s.lighting.ambient, Vec3::new(0.2, 0.2, 0.2));
    assert!(!s.lighting.local_viewer);
    assert!(!s.lighting.two_sided);
    assert_eq!(s.lighting.shading, ShadingMode::Phong);
    assert_eq!(s.lighting.specular, SpecularModel::Blinn);

    assert_eq!(s.lights.len(), 1);
    let l = s.lights[0];
    assert_eq!(l.position, Vec4::new(1.0, 1.0, 1.0, 0.0));
    assert!(l.is_directional());
    assert_eq!(l.ambient, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(l.diffuse, Vec3::new(1.0, 1.0, 1.0));
    assert_eq!(l.specular, Vec3::new(1.0, 1.0, 1.0));
    assert_eq!(l.spot_cutoff, 180.0);
    assert_eq!(l.attenuation, [1.0, 0.0, 0.0]);

    assert_eq!(s.materials.len(), 1);
    let m = &s.materials[0];
    assert_eq!(m.ambient, Vec3::new(0.2, 0.2, 0.2));
    assert_eq!(m.diffuse, Vec3::new(0.8, 0.8, 0.8));
    assert_eq!(m.specular, Vec3::new(1.0, 1.0, 1.0));
    assert_eq!(m.emission, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(m.shininess, 50.0);
    assert_eq!(m.reflectivity, Vec3::ZERO);
    assert_eq!(m.transparency, Vec3::ZERO);

    assert_eq!(s.objects.len(), 1);
    assert_eq!(s.objects[0].material, MaterialId(0));
    assert_eq!(
        s.objects[0].shape,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: false
        })
    );
    // The sphere fills most of the frame: its angular radius asin(1/5) is over 70% of the
    // half field of view.
    let angular = (1.0f32 / 5.0).asin().to_degrees();
    assert!(angular / (s.camera.fov_y / 2.0) > 0.7);
}
