//! The embedded default scene.

use glam::{Vec3, Vec4};

use crate::model::{
    Camera, Encoding, ImageSettings, Light, Lighting, Material, MaterialId, Object, Scene,
    ShadingMode, Shape, SpecularModel, Sphere,
};

/// The OpenGL Red Book's lit sphere (the `light.c` example): a unit sphere at the origin with
/// OpenGL's default material except specular 1 and shininess 50 (ambient 0.2, diffuse 0.8),
/// lit by one directional light at position (1, 1, 1, 0) with GL_LIGHT0's defaults (diffuse 1,
/// specular 1, ambient 0), global ambient 0.2, an infinite viewer, one-sided lighting, smooth
/// (Phong-interpolated) shading with the Blinn specular term, on black. The camera sits at
/// (0, 0, 5) looking at the origin with up +y and a 30 degree vertical field of view, so the
/// sphere fills most of the 512x512 frame.
pub fn default_scene() -> Scene {
    Scene {
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 30.0,
        },
        image: ImageSettings {
            width: 512,
            height: 512,
            background: Vec3::ZERO,
            encoding: Encoding::Linear,
            samples: 1,
        },
        lighting: Lighting {
            ambient: Vec3::splat(0.2),
            local_viewer: false,
            two_sided: false,
            shading: ShadingMode::Phong,
            specular: SpecularModel::Blinn,
            shadows: true,
            max_depth: 5,
            ..Lighting::default()
        },
        lights: vec![Light {
            position: Vec4::new(1.0, 1.0, 1.0, 0.0),
            ..Light::default()
        }],
        origin: glam::DVec3::ZERO,
        headlight: false,
        materials: vec![Material {
            name: String::from("red_book"),
            specular: Vec3::ONE,
            shininess: 50.0,
            ..Material::default()
        }],
        objects: vec![Object {
            shape: Shape::Sphere(Sphere {
                center: Vec3::ZERO,
                radius: 1.0,
                inside: false,
            }),
            material: MaterialId(0),
        }],
        textures: Vec::new(),
        warnings: Vec::new(),
        animation: None,
    }
}
