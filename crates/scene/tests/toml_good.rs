//! A scene using every key the README documents parses to exactly the values written (and
//! the README's key list is checked against it); omitted keys take OpenGL's defaults (the
//! numbers below are the OpenGL 2.1 specification's, written out literally).

mod common;
use common::placed;

use std::fs;

use glam::{Vec3, Vec4};
use whitted_scene::*;

const FULL: &str = r#"
[camera]
eye = [1, 2, 10]
look_at = [0, 1, 0]
up = [0, 0.5, 0.1]
fov_y = 35.5

[image]
width = 640
height = 480
background = [0.1, 0.2, 0.3, 1.0]
encoding = "srgb"
samples = 4

[lighting]
ambient = [0.05, 0.06, 0.07]
local_viewer = true
two_sided = true
shading = "gouraud"
specular = "phong"
shadows = false
max_depth = 3
transparent_shadows = false
adaptive_threshold = 0.25
fresnel = "schlick"
shadow_terminator = false
color_control = "separate"
ray_differentials = false

[[lights]]
position = [1, 2, 3, 1]
ambient = [0.1, 0.1, 0.1]
diffuse = [0.9, 0.8, 0.7]
specular = 0.5
spot_direction = [0, -2, 0]
spot_exponent = 12.5
spot_cutoff = 45
attenuation = [1, 0.1, 0.01]

[[lights]]
position = [0, 1, 0, 0]

[materials.gold]
ambient = [0.24725, 0.1995, 0.0745]
diffuse = [0.75164, 0.60648, 0.22648, 1.0]
specular = [0.628281, 0.555802, 0.366065]
emission = 0.1
shininess = 51.2
reflectivity = 0.3
transparency = [0.1, 0.2, 0.3]
ior = 1.5
fresnel = true
color_material = "emission"
diffuse_map = { file = "t.png", filter = "nearest", wrap = "clamp_to_edge", offset = [0.5, 0], scale = [2, 3], encoding = "srgb" }
specular_map = "t.png"
bump_scale = 0.25

[materials.gold.back]
ambient = [0.01, 0.02, 0.03]
diffuse = [0, 0, 1]
specular = 0.25
emission = [0.3, 0.2, 0.1]
shininess = 7.5

[materials.plain]

[[objects]]
sphere = { center = [1, 2, 3], radius = 0.5 }
material = "gold"

[[objects]]
sphere = { radius = 2 }
translate = [0, 0, -4]

[[objects]]
mesh = "tri.obj"
material = "plain"

[[objects]]
mesh = "tri.obj"

[[objects]]
mesh = "tri.obj"
material = "plain"
scale = [2, 3, 4]
rotate = [0, 0, 90]
translate = [1, 0, 0]

[[objects]]
sphere = { radius = 0.25 }
material = "plain"

[[objects.keys]]
frame = 2
translate = [5, 0, 0]
rotate = [0, 45, 0]

[[objects.keys]]
frame = 6
translate = [7, 0, 0]
rotate = [0, 90, 0]

[animation]
frames = [4, 9]
fps = 30
"#;

#[test]
fn every_documented_key_parses_to_the_value_written() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    image::RgbImage::new(4, 2)
        .save(dir.path().join("t.png"))
        .unwrap();
    let path = dir.path().join("full.toml");
    fs::write(&path, FULL).unwrap();
    let s = load(&path).unwrap();

    assert_eq!(s.camera.eye, Vec3::new(1.0, 2.0, 10.0));
    assert_eq!(s.camera.look_at, Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(s.camera.up, Vec3::new(0.0, 0.5, 0.1));
    assert_eq!(s.camera.fov_y, 35.5);

    assert_eq!(s.image.width, 640);
    assert_eq!(s.image.height, 480);
    assert_eq!(s.image.background, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(s.image.encoding, Encoding::Srgb);
    assert_eq!(s.image.samples, 4);

    assert_eq!(s.lighting.ambient, Vec3::new(0.05, 0.06, 0.07));
    assert!(s.lighting.local_viewer);
    assert!(s.lighting.two_sided);
    assert_eq!(s.lighting.shading, ShadingMode::Gouraud);
    assert_eq!(s.lighting.specular, SpecularModel::Phong);
    assert!(!s.lighting.shadows);
    assert_eq!(s.lighting.max_depth, 3);
    assert!(!s.lighting.transparent_shadows);
    assert_eq!(s.lighting.adaptive_threshold, 0.25);
    assert_eq!(s.lighting.color_control, ColorControl::Separate);
    assert!(!s.lighting.ray_differentials);
    assert_eq!(s.lighting.fresnel, FresnelModel::Schlick);
    assert!(!s.lighting.shadow_terminator);

    assert_eq!(s.lights.len(), 2);
    let l = &s.lights[0];
    assert_eq!(l.position, Vec4::new(1.0, 2.0, 3.0, 1.0));
    assert_eq!(l.ambient, Vec3::splat(0.1));
    assert_eq!(l.diffuse, Vec3::new(0.9, 0.8, 0.7));
    assert_eq!(l.specular, Vec3::splat(0.5));
    assert_eq!(l.spot_direction, Vec3::new(0.0, -1.0, 0.0)); // normalised
    assert_eq!(l.spot_exponent, 12.5);
    assert_eq!(l.spot_cutoff, 45.0);
    assert_eq!(l.attenuation, [1.0, 0.1, 0.01]);
    assert_eq!(s.lights[1].position, Vec4::new(0.0, 1.0, 0.0, 0.0));

    // TOML materials first, in file order, then the default material (used once, by both the
    // second sphere and the MTL-less mesh).
    assert_eq!(s.materials.len(), 3);
    let g = &s.materials[0];
    assert_eq!(g.name, "gold");
    assert_eq!(g.ambient, Vec3::new(0.24725, 0.1995, 0.0745));
    assert_eq!(g.diffuse, Vec3::new(0.75164, 0.60648, 0.22648));
    assert_eq!(g.specular, Vec3::new(0.628281, 0.555802, 0.366065));
    assert_eq!(g.emission, Vec3::splat(0.1));
    assert_eq!(g.shininess, 51.2);
    assert_eq!(g.reflectivity, Vec3::splat(0.3));
    assert_eq!(g.transparency, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(g.ior, 1.5);
    assert!(g.fresnel);
    assert_eq!(g.color_material, ColorMaterial::Emission);
    let map = g.maps.diffuse.expect("diffuse_map");
    assert_eq!(map.filter, Filter::Nearest);
    assert_eq!(map.wrap, Wrap::ClampToEdge);
    assert_eq!(
        (map.offset, map.scale),
        (glam::Vec2::new(0.5, 0.0), glam::Vec2::new(2.0, 3.0))
    );
    // sRGB and linear readings of one file are two textures.
    let specular = g.maps.specular.expect("specular_map");
    assert_ne!(specular.texture, map.texture);
    assert_eq!(s.textures.len(), 2);
    assert!(s.textures[map.texture.0 as usize].srgb);
    assert_eq!(specular.filter, Filter::Mipmap);
    assert_eq!(g.maps.bump_scale, 0.25);
    assert_eq!(
        g.back,
        Some(FaceMaterial {
            ambient: Vec3::new(0.01, 0.02, 0.03),
            diffuse: Vec3::new(0.0, 0.0, 1.0),
            specular: Vec3::splat(0.25),
            emission: Vec3::new(0.3, 0.2, 0.1),
            shininess: 7.5,
        })
    );
    assert_eq!(g.illum, None);
    assert_eq!(s.materials[1].name, "plain");
    assert_eq!(s.materials[2], Material::default());

    assert_eq!(s.objects.len(), 6);
    // The keyed sphere, as loaded: posed at the first frame of [animation]'s range, 4,
    // halfway between its keys at 2 and 6.
    let a = s.animation.as_ref().expect("the animation");
    assert_eq!((a.range, a.fps), ((4, 9), 30.0));
    assert!(a.is_moving(5) && !a.is_moving(4));
    assert_eq!(
        s.objects[5].shape,
        Shape::Sphere(Sphere {
            center: Vec3::new(6.0, 0.0, 0.0),
            radius: 0.25,
            inside: false
        })
    );
    assert_eq!(
        s.objects[0].shape,
        Shape::Sphere(Sphere {
            center: Vec3::new(1.0, 2.0, 3.0),
            radius: 0.5,
            inside: false
        })
    );
    assert_eq!(s.objects[0].material, MaterialId(0));
    assert_eq!(
        s.objects[1].shape,
        Shape::Sphere(Sphere {
            center: Vec3::new(0.0, 0.0, -4.0),
            radius: 2.0,
            inside: false
        })
    );
    assert_eq!(s.objects[1].material, MaterialId(2));
    assert_eq!(s.objects[2].material, MaterialId(1));
    assert_eq!(s.objects[3].material, MaterialId(2));
    // tri.obj is named three times, so each object is an instance of one shared mesh.
    let m = &placed(&s.objects[2].shape);
    assert_eq!(m.indices, vec![[0, 1, 2]]);
    assert_eq!(m.normals, vec![Vec3::Z; 3]);

    // scale, then rotate 90 degrees about z, then translate: (x, y, z) -> (1 - 3y, 2x, 4z).
    assert_eq!(s.objects[4].material, MaterialId(1));
    let m = &placed(&s.objects[4].shape);
    let expected = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 2.0, 0.0),
        Vec3::new(-2.0, 0.0, 0.0),
    ];
    for (got, want) in m.positions.iter().zip(expected) {
        assert!((*got - want).length() < 1e-6, "{got} vs {want}");
    }
    assert_eq!(m.positions.len(), 3);
    for n in &m.normals {
        assert!((*n - Vec3::Z).length() < 1e-6, "{n}");
    }
}

/// The keys of a TOML text by section, `[materials.NAME]` and `[materials.NAME.back]` written
/// as `[materials.*]` and `[materials.*.back]`; keys inside inline tables and comments are
/// not counted.
fn keys_by_section(text: &str) -> std::collections::BTreeSet<(String, String)> {
    let mut section = String::new();
    let mut keys = std::collections::BTreeSet::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if let Some(header) = line.strip_prefix('[') {
            let name = header.trim_matches(|c| c == '[' || c == ']');
            let mut parts: Vec<&str> = name.split('.').collect();
            if parts[0] == "materials" && parts.len() > 1 {
                parts[1] = "*";
            }
            section = parts.join(".");
        } else if let Some((key, _)) = line.split_once('=') {
            keys.insert((section.clone(), key.trim().to_string()));
        }
    }
    keys
}

#[test]
fn the_full_scene_uses_every_key_the_readme_documents() {
    let readme = fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("the workspace README");
    let block = readme
        .split("### TOML")
        .nth(1)
        .and_then(|rest| rest.split("```toml").nth(1))
        .and_then(|rest| rest.split("```").next())
        .expect("the README's TOML block");
    let documented = keys_by_section(block);
    assert!(documented.len() > 40, "{documented:?}");
    let used = keys_by_section(FULL);
    let missing: Vec<_> = documented.difference(&used).collect();
    assert!(
        missing.is_empty(),
        "documented keys FULL does not set: {missing:?}"
    );
}

#[test]
fn omitted_keys_take_opengl_defaults() {
    let text = r#"
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
[image]
[lighting]
[[lights]]
[materials.m]
[[objects]]
sphere = {}
material = "m"
"#;
    let s = parse_toml(text, "defaults.toml".as_ref()).unwrap();
    assert_eq!(s.camera.up, Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(s.camera.fov_y, 45.0);
    assert_eq!((s.image.width, s.image.height), (512, 512));
    assert_eq!(s.image.background, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(s.image.encoding, Encoding::Linear);
    assert_eq!(s.image.samples, 1);
    // glLightModel: GL_LIGHT_MODEL_AMBIENT (0.2, 0.2, 0.2), LOCAL_VIEWER and TWO_SIDE false.
    assert_eq!(s.lighting.ambient, Vec3::new(0.2, 0.2, 0.2));
    assert!(!s.lighting.local_viewer);
    assert!(!s.lighting.two_sided);
    assert_eq!(s.lighting.shading, ShadingMode::Phong);
    assert_eq!(s.lighting.specular, SpecularModel::Blinn);
    assert!(s.lighting.shadows);
    assert_eq!(s.lighting.max_depth, 5);
    // glLight: position (0, 0, 1, 0), ambient 0, diffuse/specular 1 (light 0), spot direction
    // (0, 0, -1), exponent 0, cutoff 180, attenuation (1, 0, 0).
    let l = &s.lights[0];
    assert_eq!(l.position, Vec4::new(0.0, 0.0, 1.0, 0.0));
    assert_eq!(l.ambient, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(l.diffuse, Vec3::new(1.0, 1.0, 1.0));
    assert_eq!(l.specular, Vec3::new(1.0, 1.0, 1.0));
    assert_eq!(l.spot_direction, Vec3::new(0.0, 0.0, -1.0));
    assert_eq!(l.spot_exponent, 0.0);
    assert_eq!(l.spot_cutoff, 180.0);
    assert_eq!(l.attenuation, [1.0, 0.0, 0.0]);
    // glMaterial: ambient 0.2, diffuse 0.8, specular 0, emission 0, shininess 0.
    let m = &s.materials[0];
    assert_eq!(m.name, "m");
    assert_eq!(m.ambient, Vec3::new(0.2, 0.2, 0.2));
    assert_eq!(m.diffuse, Vec3::new(0.8, 0.8, 0.8));
    assert_eq!(m.specular, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(m.emission, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(m.shininess, 0.0);
    assert_eq!(m.reflectivity, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(m.transparency, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(m.ior, 1.0);
    // sphere = {} is the unit sphere at the origin.
    assert_eq!(
        s.objects[0].shape,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: false
        })
    );
}

#[test]
fn no_camera_frames_the_bounds_and_no_lights_adds_a_headlight() {
    let s = parse_toml(
        "[[objects]]\nsphere = { center = [1, 2, 3], radius = 1 }\n",
        "s.toml".as_ref(),
    )
    .unwrap();
    assert_eq!(s.camera.look_at, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(s.camera.fov_y, 45.0);
    assert_eq!(s.camera.up, Vec3::Y);
    // The bounding box [0,1,2]..[2,3,4] has half-diagonal sqrt(3); the bounding sphere fits
    // the 45 degree fov at distance sqrt(3) / sin(22.5 degrees).
    let expected = 3f32.sqrt() / (22.5f32).to_radians().sin();
    let view = s.camera.eye - s.camera.look_at;
    assert!((view.length() - expected).abs() < 1e-4, "{view}");
    assert!(view.z > 0.0 && view.y > 0.0 && view.x == 0.0, "{view}");
    assert!(s.camera.validate().is_ok());
    assert_eq!(s.lights.len(), 1);
    let dir = view.normalize();
    let l = s.lights[0];
    assert_eq!(l.position, Vec4::new(dir.x, dir.y, dir.z, 0.0));
    assert_eq!(l.diffuse, Vec3::ONE);
    assert_eq!(l.specular, Vec3::ONE);
    assert_eq!(l.ambient, Vec3::ZERO);
}

#[test]
fn camera_validate_accepts_a_good_camera_and_rejects_each_bad_field() {
    let good = Camera {
        eye: Vec3::new(0.0, 0.0, 5.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 45.0,
    };
    assert!(good.validate().is_ok());
    let bad = [
        Camera { fov_y: 0.0, ..good },
        Camera {
            fov_y: 180.0,
            ..good
        },
        Camera {
            fov_y: f32::NAN,
            ..good
        },
        Camera {
            eye: Vec3::ZERO,
            ..good
        },
        Camera {
            up: Vec3::ZERO,
            ..good
        },
        Camera {
            up: Vec3::new(0.0, 0.0, -3.0),
            ..good
        },
        Camera {
            eye: Vec3::new(f32::INFINITY, 0.0, 0.0),
            ..good
        },
    ];
    for c in bad {
        assert!(c.validate().is_err(), "{c:?}");
    }
}

#[test]
fn relative_mesh_paths_resolve_against_the_scene_directory() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir(dir.path().join("meshes")).unwrap();
    fs::write(
        dir.path().join("meshes/t.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let path = dir.path().join("s.toml");
    fs::write(&path, "[[objects]]\nmesh = \"meshes/t.obj\"\n").unwrap();
    let s = load(&path).unwrap();
    assert_eq!(s.objects.len(), 1);
}
