//! `Scene::validate` holds the model's rules: every scene the loaders make passes it, and a
//! scene with one rule broken fails it with that value's key path.

use glam::{Vec3, Vec4};
use std::path::Path;
use whitted_scene::*;

fn dir_scenes(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if matches!(ext, "toml" | "nff" | "obj") {
            out.push(path);
        }
    }
}

#[test]
fn every_loaded_scene_is_valid() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    dir_scenes(&root.join("scenes"), &mut files);
    dir_scenes(&root.join("scenes/meshes"), &mut files);
    let external = root.join("../shared/external");
    if external.is_dir() {
        dir_scenes(&external.join("spd"), &mut files);
        dir_scenes(&external.join("models"), &mut files);
    } else {
        eprintln!(
            "skipped: {} not found (only the repository's scenes checked)",
            external.display()
        );
    }
    assert!(files.len() >= 12, "{files:?}");
    for file in &files {
        for anchor in [Anchor::World, Anchor::Eye] {
            let scene = load_with(file, anchor).unwrap_or_else(|e| panic!("{e}"));
            if let Err(e) = scene.validate() {
                panic!("{}: {e}", file.display());
            }
        }
    }
    default_scene()
        .validate()
        .expect("the default scene is valid");
}

#[test]
fn each_broken_rule_is_named_by_its_key_path() {
    let base = || {
        let mut s = default_scene();
        s.lights.push(Light {
            position: Vec4::new(0.0, 3.0, 0.0, 1.0),
            spot_cutoff: 30.0,
            spot_direction: Vec3::NEG_Y,
            ..Light::default()
        });
        s.objects.push(Object {
            shape: Shape::Mesh(Mesh {
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                normals: vec![Vec3::Z; 3],
                indices: vec![[0, 1, 2]],
                colors: Vec::new(),
                uvs: Vec::new(),
            }),
            material: MaterialId(0),
        });
        s
    };
    base().validate().expect("the base scene is valid");
    type Break = fn(&mut Scene);
    let cases: &[(&str, Break)] = &[
        ("camera", |s| s.camera.fov_y = 180.0),
        ("image", |s| s.image.width = 0),
        ("image", |s| s.image.height = 70_000),
        ("image.samples", |s| s.image.samples = 0),
        ("image.background", |s| {
            s.image.background = Vec3::new(-0.5, 0.0, 0.0)
        }),
        ("lighting.ambient", |s| {
            s.lighting.ambient = Vec3::splat(f32::NAN)
        }),
        ("lighting.max_depth", |s| s.lighting.max_depth = 0),
        ("lighting.adaptive_threshold", |s| {
            s.lighting.adaptive_threshold = -1.0
        }),
        ("lights[0].position", |s| s.lights[0].position = Vec4::ZERO),
        ("lights[1].diffuse", |s| {
            s.lights[1].diffuse = Vec3::new(0.0, -1.0, 0.0)
        }),
        ("lights[1].spot_direction", |s| {
            s.lights[1].spot_direction = Vec3::new(0.0, -2.0, 0.0)
        }),
        ("lights[1].spot_exponent", |s| {
            s.lights[1].spot_exponent = 129.0
        }),
        ("lights[1].spot_cutoff", |s| s.lights[1].spot_cutoff = 95.0),
        ("lights[1].attenuation", |s| {
            s.lights[1].attenuation = [0.0; 3]
        }),
        ("materials.red_book.diffuse", |s| {
            s.materials[0].diffuse = Vec3::splat(-0.1)
        }),
        ("materials.red_book.shininess", |s| {
            s.materials[0].shininess = f32::INFINITY
        }),
        ("materials.red_book.ior", |s| s.materials[0].ior = 0.0),
        ("objects[0].material", |s| {
            s.objects[0].material = MaterialId(5)
        }),
        ("objects[0].sphere", |s| {
            if let Shape::Sphere(sphere) = &mut s.objects[0].shape {
                sphere.radius = 0.0;
            }
        }),
        ("objects[1].mesh.normals", |s| {
            if let Shape::Mesh(m) = &mut s.objects[1].shape {
                m.normals.pop();
            }
        }),
        ("objects[1].mesh.normals[2]", |s| {
            if let Shape::Mesh(m) = &mut s.objects[1].shape {
                m.normals[2] = Vec3::ZERO;
            }
        }),
        ("objects[1].mesh.positions[1]", |s| {
            if let Shape::Mesh(m) = &mut s.objects[1].shape {
                m.positions[1].x = f32::INFINITY;
            }
        }),
        ("objects[1].mesh.colors", |s| {
            if let Shape::Mesh(m) = &mut s.objects[1].shape {
                m.colors = vec![Vec3::ONE; 2];
            }
        }),
        ("objects[1].mesh.colors[1]", |s| {
            if let Shape::Mesh(m) = &mut s.objects[1].shape {
                m.colors = vec![Vec3::ONE, Vec3::new(0.5, 1.5, 0.0), Vec3::ZERO];
            }
        }),
        ("objects[1].mesh.indices[0]", |s| {
            if let Shape::Mesh(m) = &mut s.objects[1].shape {
                m.indices[0][2] = 3;
            }
        }),
    ];
    for (path, break_it) in cases {
        let mut scene = base();
        break_it(&mut scene);
        let err = scene.validate().expect_err(path);
        assert_eq!(err.path, *path, "{err}");
        assert!(!err.message.is_empty());
    }
}
