//! Animation: tracks against closed forms, scene files posed at frames against f64 references
//! written here from the files' own numbers, the purity of `Scene::pose`, the turntable
//! against Rodrigues' rotation, the overrides that drop tracks, and every bad key one error
//! naming its line.

// The references are matrices written out by index, as on paper.
#![allow(clippy::needless_range_loop)]

mod common;
use common::glb;

use std::fs;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use whitted_scene::animation::MAX_FRAME;
use whitted_scene::*;

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    fs::write(&path, bytes).unwrap();
    path
}

fn track<T: Copy>(keys: &[(f64, T)], interpolation: Interpolation) -> Track<T> {
    Track {
        keys: keys
            .iter()
            .map(|&(frame, value)| Key { frame, value })
            .collect(),
        interpolation,
    }
}

/// |a - b| within `tol` relative to the larger magnitude (absolute below 1).
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

// ----- tracks against closed forms -----

#[test]
fn linear_is_the_straight_line_and_holds_outside_the_keys() {
    let t = track(
        &[(2.0, 1.0), (6.0, 9.0), (10.0, -3.0)],
        Interpolation::Linear,
    );
    for (frame, want) in [
        (-5.0, 1.0),
        (2.0, 1.0),
        (3.0, 3.0),
        (5.0, 7.0),
        (6.0, 9.0),
        (7.0, 6.0),
        (10.0, -3.0),
        (1e6, -3.0),
    ] {
        assert_eq!(t.at(frame), want, "frame {frame}");
    }
    let one = track(
        &[(4.0, DVec3::new(1.0, 2.0, 3.0))],
        Interpolation::CatmullRom,
    );
    for frame in [-1.0, 4.0, 9.5] {
        assert_eq!(one.at(frame), DVec3::new(1.0, 2.0, 3.0));
    }
    // A NaN frame gives a key's value, not NaN.
    assert_eq!(t.at(f64::NAN), 1.0);
}

/// q(t) = 0.75 t^2 - 3 t + 2, and a vector of three quadratics.
fn q(t: f64) -> f64 {
    0.75 * t * t - 3.0 * t + 2.0
}
fn qv(t: f64) -> DVec3 {
    DVec3::new(q(t), -2.0 * t * t + 5.0, 0.125 * t * t + t)
}

#[test]
fn catmull_rom_reproduces_a_quadratic_at_even_keys_between_interior_keys() {
    // Keys every 3 frames from 0 to 18: the segments from the second key to the second last
    // have central-difference tangents, exact for a quadratic, and a cubic Hermite with exact
    // tangents is exact for it.
    let frames: Vec<f64> = (0..7).map(|k| 3.0 * k as f64).collect();
    let scalar = track(
        &frames.iter().map(|&t| (t, q(t))).collect::<Vec<_>>(),
        Interpolation::CatmullRom,
    );
    let vector = track(
        &frames.iter().map(|&t| (t, qv(t))).collect::<Vec<_>>(),
        Interpolation::CatmullRom,
    );
    for step in 0..=120 {
        let t = 3.0 + 12.0 * f64::from(step) / 120.0;
        assert!(
            close(scalar.at(t), q(t), 1e-12),
            "t {t}: {} vs {}",
            scalar.at(t),
            q(t)
        );
        let (got, want) = (vector.at(t), qv(t));
        for axis in 0..3 {
            assert!(
                close(got[axis], want[axis], 1e-12),
                "t {t}: {got} vs {want}"
            );
        }
    }
    // The end segments use one-sided tangents: not exact there (the check has teeth).
    assert!(!close(scalar.at(1.5), q(1.5), 1e-6));
}

/// Uneven keys with arbitrary values, from the tests' seeded generator.
fn uneven_keys(rng: &mut fastrand::Rng, n: usize) -> Vec<(f64, f64)> {
    let mut t = rng.f64() * 5.0;
    (0..n)
        .map(|_| {
            t += 0.25 + rng.f64() * 7.0;
            (t, rng.f64() * 200.0 - 100.0)
        })
        .collect()
}

#[test]
fn catmull_rom_passes_through_every_key_and_is_c1_there() {
    let mut rng = fastrand::Rng::with_seed(0x5eed_a11e);
    for _ in 0..50 {
        let n = 2 + rng.usize(..8);
        let keys = uneven_keys(&mut rng, n);
        let t = track(&keys, Interpolation::CatmullRom);
        for &(frame, value) in &keys {
            assert_eq!(t.at(frame), value);
        }
        // At each interior key both one-sided difference quotients approach the tangent the
        // key's neighbours define, (p+ - p-) / (t+ - t-), within the step times a bound on
        // the second derivative (values within 100 over gaps of at least 0.25 frames).
        for k in 1..keys.len() - 1 {
            let ((t0, p0), (t1, _), (t2, p2)) = (keys[k - 1], keys[k], keys[k + 1]);
            let tangent = (p2 - p0) / (t2 - t0);
            let h = 1e-6;
            let right = (t.at(t1 + h) - t.at(t1)) / h;
            let left = (t.at(t1) - t.at(t1 - h)) / h;
            let bound = 1e-6 * 200.0 * 6.0 / (0.25 * 0.25) + 1e-6;
            assert!((right - tangent).abs() < bound, "{right} vs {tangent}");
            assert!((left - tangent).abs() < bound, "{left} vs {tangent}");
        }
    }
}

#[test]
fn catmull_rom_with_two_keys_is_linear() {
    let (a, b) = ((3.0, -7.5), (11.0, 42.0));
    let spline = track(&[a, b], Interpolation::CatmullRom);
    for step in 0..=64 {
        let t = 3.0 + 8.0 * f64::from(step) / 64.0;
        let line = a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0);
        assert!(close(spline.at(t), line, 1e-12), "t {t}");
    }
}

#[test]
fn a_track_without_keys_and_unsorted_keys_do_not_panic() {
    let empty: Track<f64> = Track {
        keys: Vec::new(),
        interpolation: Interpolation::CatmullRom,
    };
    assert_eq!(empty.at(3.0), 0.0);
    let unsorted = track(
        &[(5.0, 1.0), (2.0, 2.0), (9.0, 3.0)],
        Interpolation::CatmullRom,
    );
    let _ = unsorted.at(6.0);
}

// ----- scene files -----

const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// T * Rz * Ry * Rx * S in f64, written out by hand: `(linear rows, translation)`.
fn trs(t: DVec3, r_deg: DVec3, s: DVec3) -> ([[f64; 3]; 3], DVec3) {
    let (x, y, z) = (
        r_deg.x.to_radians(),
        r_deg.y.to_radians(),
        r_deg.z.to_radians(),
    );
    let rx = [
        [1.0, 0.0, 0.0],
        [0.0, x.cos(), -x.sin()],
        [0.0, x.sin(), x.cos()],
    ];
    let ry = [
        [y.cos(), 0.0, y.sin()],
        [0.0, 1.0, 0.0],
        [-y.sin(), 0.0, y.cos()],
    ];
    let rz = [
        [z.cos(), -z.sin(), 0.0],
        [z.sin(), z.cos(), 0.0],
        [0.0, 0.0, 1.0],
    ];
    let sd = [[s.x, 0.0, 0.0], [0.0, s.y, 0.0], [0.0, 0.0, s.z]];
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    (mul(mul(mul(rz, ry), rx), sd), t)
}

/// An instance's f32 transform against the f64 matrix `(rows, translation)`, relative to
/// `origin`: each entry within a few f32 roundings.
fn assert_instance(shape: &Shape, (rows, t): ([[f64; 3]; 3], DVec3), origin: DVec3) {
    let Shape::Instance(instance) = shape else {
        panic!("an animated mesh is an instance: {shape:?}")
    };
    let m = instance.to_scene;
    for i in 0..3 {
        for j in 0..3 {
            let got = f64::from(m.matrix3.col(j)[i]);
            assert!(
                close(got, rows[i][j], 1e-6),
                "[{i}][{j}]: {got} vs {}",
                rows[i][j]
            );
        }
        let got = f64::from(m.translation[i]);
        assert!(close(got, t[i] - origin[i], 1e-6), "t[{i}]: {got}");
    }
}

const KEYED: &str = r#"
[animation]
fps = 24

[camera]
look_at = [0, 0, 0]
[[camera.keys]]
frame = 0
eye = [-4, 2, 6]
[[camera.keys]]
frame = 24
eye = [4, 2, 6]
fov_y = 30

[[objects]]
sphere = { center = [1, 0, 0], radius = 0.5 }

[[objects]]
mesh = "tri.obj"
translate = [1, 2, 3]
[[objects.keys]]
frame = 0
rotate = [10, 0, 30]
scale = [1, 2, 3]
[[objects.keys]]
frame = 24
rotate = [50, 180, -30]
scale = [2, 2, 1]

[[objects]]
sphere = { center = [0, 1, 0], radius = 0.5 }
translate = [0, 0, -1]
[[objects.keys]]
time = 0.25
scale = 2
translate = [0, 0, -1]
[[objects.keys]]
time = 0.75
scale = 4
translate = [2, 0, -1]

[[lights]]
position = [0, 5, 0, 1]
[[lights.keys]]
frame = 10
position = [1, 5, 0]
[[lights.keys]]
frame = 20
position = [3, 5, 8]

[[lights]]
position = [0, 0, 1, 0]
"#;

fn keyed_scene(anchor: Anchor) -> (tempfile::TempDir, Scene) {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tri.obj", TRI_OBJ);
    let path = write(dir.path(), "keyed.toml", KEYED);
    let scene = load_with(&path, anchor).unwrap();
    (dir, scene)
}

#[test]
fn a_keyed_file_poses_against_references_from_its_own_numbers() {
    let (_dir, mut scene) = keyed_scene(Anchor::World);
    let animation = scene.animation.clone().expect("keys make an animation");
    // Keys from frame 0 to 24 (time 0.75 s is frame 18 at 24 fps).
    assert_eq!(animation.range, (0, 24));
    assert_eq!(animation.frame_count(), 25);
    assert_eq!(animation.fps, 24.0);
    // The sphere, the triangle's one instance (a file named once, still instanced), the
    // keyed sphere.
    assert_eq!(scene.objects.len(), 3);
    assert!(!animation.is_moving(0) && animation.is_moving(1) && animation.is_moving(2));
    assert!(!animation.is_moving(3));
    let still = scene.objects[0].clone();
    let directional = scene.lights[1];

    for frame in [0.0, 6.0, 12.0, 15.0, 24.0, 30.0] {
        scene.pose(frame).unwrap();
        let s = (frame / 24.0_f64).min(1.0);
        // Camera: eye from (-4, 2, 6) to (4, 2, 6); fov_y keyed once, so 30 throughout.
        let eye = DVec3::new(-4.0 + 8.0 * s, 2.0, 6.0);
        assert_eq!(scene.camera.eye, eye.as_vec3(), "frame {frame}");
        assert_eq!(scene.camera.look_at, Vec3::ZERO);
        assert_eq!(scene.camera.fov_y, 30.0);
        // The triangle: translate static, rotate and scale keyed.
        let rotate = DVec3::new(10.0, 0.0, 30.0).lerp(DVec3::new(50.0, 180.0, -30.0), s);
        let scale = DVec3::new(1.0, 2.0, 3.0).lerp(DVec3::new(2.0, 2.0, 1.0), s);
        assert_instance(
            &scene.objects[1].shape,
            trs(DVec3::new(1.0, 2.0, 3.0), rotate, scale),
            DVec3::ZERO,
        );
        // The keyed sphere: frames 6 to 18, scale 2 to 4, translate (0,0,-1) to (2,0,-1).
        let u = ((frame - 6.0) / 12.0).clamp(0.0, 1.0);
        let k = 2.0 + 2.0 * u;
        let center = DVec3::new(2.0 * u, 0.0, -1.0) + DVec3::new(0.0, k, 0.0);
        let Shape::Sphere(sphere) = scene.objects[2].shape else {
            panic!("still a sphere")
        };
        assert!(
            (sphere.center.as_dvec3() - center).length() < 1e-6,
            "{}",
            sphere.center
        );
        assert!(close(f64::from(sphere.radius), 0.5 * k, 1e-7));
        // The light: held at (1, 5, 0) before frame 10, then to (3, 5, 8) at 20.
        let v = ((frame - 10.0) / 10.0).clamp(0.0, 1.0);
        let light = DVec3::new(1.0, 5.0, 0.0).lerp(DVec3::new(3.0, 5.0, 8.0), v);
        assert_eq!(scene.lights[0].position, light.as_vec3().extend(1.0));
        // What has no keys does not move.
        assert_eq!(scene.objects[0], still);
        assert_eq!(scene.lights[1], directional);
        scene.clone().validate().unwrap();
    }
}

#[test]
fn the_loaded_scene_is_the_first_frame_and_pose_is_pure() {
    let (_dir, loaded) = keyed_scene(Anchor::World);
    let mut at0 = loaded.clone();
    at0.pose(0.0).unwrap();
    assert_eq!(at0, loaded);
    let mut direct = loaded.clone();
    direct.pose(3.0).unwrap();
    let mut wandered = loaded.clone();
    for frame in [7.0, 24.0, 12.5, 100.0, 3.0] {
        wandered.pose(frame).unwrap();
    }
    assert_eq!(wandered, direct);
    // Every posed frame differs from frame 0 where something moves.
    assert_ne!(direct, loaded);
    // A failed pose changes nothing.
    let mut bad = direct.clone();
    assert!(matches!(bad.pose(f64::NAN), Err(PoseError::Frame(_))));
    assert_eq!(bad, direct);
}

#[test]
fn posing_after_recentring_on_the_eye_gives_the_same_world_positions() {
    let far = DVec3::new(1e6, -2e5, 3e5);
    let (_dir, mut plain) = keyed_scene(Anchor::World);
    let (_dir2, mut moved) = keyed_scene(Anchor::At(far));
    moved.recenter_on_eye();
    assert_ne!(moved.origin, far);
    for frame in [5.0, 17.0] {
        plain.pose(frame).unwrap();
        moved.pose(frame).unwrap();
        let world = |s: &Scene, p: Vec3| s.origin + p.as_dvec3();
        let (a, b) = (
            world(&plain, plain.camera.eye),
            world(&moved, moved.camera.eye),
        );
        assert!((a - b).length() < 1e-5, "{a} vs {b}");
        let pos = |s: &Scene| world(s, s.lights[0].position.truncate());
        assert!((pos(&plain) - pos(&moved)).length() < 1e-5);
        let (Shape::Instance(i), Shape::Instance(j)) =
            (&plain.objects[1].shape, &moved.objects[1].shape)
        else {
            panic!("instances")
        };
        let (ti, tj) = (
            world(&plain, i.to_scene.translation.into()),
            world(&moved, j.to_scene.translation.into()),
        );
        assert!((ti - tj).length() < 1e-5);
        assert_eq!(i.to_scene.matrix3, j.to_scene.matrix3);
    }
}

#[test]
fn a_camera_that_meets_its_look_at_is_a_pose_error_at_that_frame() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[camera]\nlook_at = [0, 0, 0]\n[[camera.keys]]\nframe = 0\neye = [-5, 0, 0]\n[[camera.keys]]\nframe = 24\neye = [5, 0, 0]\n";
    let path = write(dir.path(), "s.toml", text);
    let mut scene = load(&path).unwrap();
    scene.pose(11.0).unwrap();
    let before = scene.clone();
    let err = scene.pose(12.0).unwrap_err();
    assert_eq!(
        err.to_string(),
        "frame 12: camera: eye and look_at must differ"
    );
    assert_eq!(scene, before);
    // The same camera starting at that frame: a load error at the camera's keys.
    let path = write(
        dir.path(),
        "t.toml",
        format!("[animation]\nframes = [12, 24]\n{text}"),
    );
    let err = load(&path).unwrap_err();
    assert_eq!(err.line, Some(5), "{err}");
    assert_eq!(err.key.as_deref(), Some("camera.keys"));
    assert!(err.message.contains("frame 12"), "{err}");
}

#[test]
fn a_scale_through_zero_is_a_pose_error_naming_the_object() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tri.obj", TRI_OBJ);
    let text = "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = 0\nscale = 1\n[[objects.keys]]\nframe = 10\nscale = -1\n";
    let mut scene = load(&write(dir.path(), "s.toml", text)).unwrap();
    let err = scene.pose(5.0).unwrap_err();
    assert!(
        matches!(err, PoseError::Transform { entry: 0, .. }),
        "{err}"
    );
    assert!(
        err.to_string().starts_with("frame 5: objects[0]: "),
        "{err}"
    );
    scene.pose(7.0).unwrap();
}

#[test]
fn default_range_and_given_range() {
    let dir = tempfile::tempdir().unwrap();
    let camera = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n";
    let keys =
        "[[camera.keys]]\nframe = 2.5\nfov_y = 30\n[[camera.keys]]\nframe = 9.25\nfov_y = 40\n";
    let range = |text: String| {
        let s = load(&write(dir.path(), "r.toml", text)).unwrap();
        s.animation.map(|a| (a.range, a.frame_count()))
    };
    assert_eq!(range(format!("{camera}{keys}")), Some(((2, 10), 9)));
    assert_eq!(
        range(format!("[animation]\nframes = [0, 47]\n{camera}{keys}")),
        Some(((0, 47), 48))
    );
    // No keys: no animation, whatever [animation] says.
    assert_eq!(range(format!("[animation]\nfps = 30\n{camera}")), None);
}

#[test]
fn a_glb_under_an_animated_object_composes_its_node_matrix_each_frame() {
    let dir = tempfile::tempdir().unwrap();
    let json = r#"{"asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0, "translation": [0, 0, -3], "scale": [2, 2, 2]}]}"#;
    let bin: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    write(dir.path(), "tri.glb", glb(json, &bin));
    let text = "[[objects]]\nmesh = \"tri.glb\"\n[[objects.keys]]\nframe = 0\ntranslate = [0, 0, 0]\n[[objects.keys]]\nframe = 8\ntranslate = [8, 0, 0]\nrotate = [0, 0, 90]\n";
    let mut scene = load(&write(dir.path(), "s.toml", text)).unwrap();
    scene.pose(4.0).unwrap();
    // M(4) = T(4, 0, 0) * Rz(90) (one rotate key: held), then the node's T(0, 0, -3) * S(2).
    let (rows, t) = trs(
        DVec3::new(4.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, 90.0),
        DVec3::ONE,
    );
    let node_t = DVec3::new(0.0, 0.0, -3.0);
    let rows2 = rows.map(|r| r.map(|x| 2.0 * x));
    let t2 = t + DVec3::new(
        (0..3).map(|k| rows[0][k] * node_t[k]).sum(),
        (0..3).map(|k| rows[1][k] * node_t[k]).sum(),
        (0..3).map(|k| rows[2][k] * node_t[k]).sum(),
    );
    assert_instance(&scene.objects[0].shape, (rows2, t2), DVec3::ZERO);
}

// ----- the turntable -----

/// `p` turned by `angle` radians about the unit axis `k` through `c`, by the rotation matrix
/// `cos I + sin [k]x + (1 - cos) k k^T`.
fn turned(p: DVec3, c: DVec3, k: DVec3, angle: f64) -> DVec3 {
    let (s, co) = angle.sin_cos();
    let v = p - c;
    let kk = [k.x, k.y, k.z];
    let cross = [[0.0, -k.z, k.y], [k.z, 0.0, -k.x], [-k.y, k.x, 0.0]];
    let mut out = [0.0; 3];
    for (i, o) in out.iter_mut().enumerate() {
        for j in 0..3 {
            let id = if i == j { 1.0 } else { 0.0 };
            let r = co * id + s * cross[i][j] + (1.0 - co) * kk[i] * kk[j];
            *o += r * v[j];
        }
    }
    c + DVec3::from(out)
}

fn check_turntable(mut scene: Scene, n: u32, up: Option<Vec3>) {
    let overrides = Overrides {
        turntable: Some(n),
        up,
        ..Overrides::default()
    };
    scene.apply_overrides(&overrides).unwrap();
    let unposed = scene.clone();
    let animation = scene.animation.clone().expect("a turntable animates");
    assert_eq!(animation.range, (0, n - 1));
    let (lo, hi) = scene_bounds(&scene).unwrap();
    let center = scene.origin + (lo.as_dvec3() + hi.as_dvec3()) / 2.0;
    let axis = scene.camera.up.as_dvec3().normalize();
    let world = |s: &Scene, p: Vec3| s.origin + p.as_dvec3();
    let (eye0, look0) = (
        world(&scene, scene.camera.eye),
        world(&scene, scene.camera.look_at),
    );
    let axis_distance = |p: DVec3| (p - center).reject_from(axis).length();
    for k in 0..n {
        scene.pose(f64::from(k)).unwrap();
        let angle = 2.0 * std::f64::consts::PI * f64::from(k) / f64::from(n);
        let eye = world(&scene, scene.camera.eye);
        let want = turned(eye0, center, axis, angle);
        assert!(
            (eye - want).length() < 1e-5 * want.length().max(1.0),
            "frame {k}: {eye} vs {want}"
        );
        let look = world(&scene, scene.camera.look_at);
        assert!((look - turned(look0, center, axis, angle)).length() < 1e-5);
        assert!(close(axis_distance(eye), axis_distance(eye0), 1e-6));
        if k == 0 {
            assert_eq!(scene, unposed, "frame 0 is the camera as it is");
        }
        if scene.headlight {
            assert_eq!(scene.lights, vec![headlight(&scene.camera)]);
        }
        scene.clone().validate().unwrap();
    }
}

#[test]
fn a_turntable_turns_the_eye_about_the_bounds_centre() {
    let dir = tempfile::tempdir().unwrap();
    // An off-centre tetrahedron, so the axis is not the world's.
    let obj = "v 3 1 -2\nv 5 1 -2\nv 3 4 -2\nv 3 1 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let path = write(dir.path(), "tet.obj", obj);
    let scene = load(&path).unwrap();
    assert!(scene.animation.is_none());
    check_turntable(scene, 8, None);
    // A tilted up vector: the axis follows it.
    check_turntable(load(&path).unwrap(), 5, Some(Vec3::new(0.3, 1.0, 0.2)));
    check_turntable(default_scene(), 12, None);
    // Over a keyed file: it replaces the eye track and the file's range.
    let (_dir, keyed) = keyed_scene(Anchor::World);
    let mut turned = keyed.clone();
    turned
        .apply_overrides(&Overrides {
            turntable: Some(30),
            ..Overrides::default()
        })
        .unwrap();
    let a = turned.animation.as_ref().unwrap();
    assert!(a.camera.eye.is_none() && a.camera.orbit.is_some() && a.camera.fov_y.is_some());
    assert_eq!(a.range, (0, 29));
    assert_eq!(a.objects.len(), 2);
}

#[test]
fn turntable_zero_is_an_override_error() {
    let mut scene = default_scene();
    let err = scene
        .apply_overrides(&Overrides {
            turntable: Some(0),
            ..Overrides::default()
        })
        .unwrap_err();
    assert_eq!(err, OverrideError::Turntable(0));
    assert_eq!(
        err.to_string(),
        format!("--turntable must be 1 to {MAX_FRAME} frames, got 0")
    );
}

// ----- overrides -----

#[test]
fn a_camera_override_drops_that_components_track() {
    let (_dir, keyed) = keyed_scene(Anchor::World);
    let mut scene = keyed.clone();
    let eye = DVec3::new(0.0, 3.0, 9.0);
    scene
        .apply_overrides(&Overrides {
            eye: Some(eye),
            ..Overrides::default()
        })
        .unwrap();
    let a = scene.animation.clone().unwrap();
    assert!(a.camera.eye.is_none());
    assert!(a.camera.fov_y.is_some(), "only the eye's track goes");
    scene.pose(20.0).unwrap();
    assert_eq!(scene.camera.eye, eye.as_vec3());
    // The original keeps its tracks (the animation is shared, changed by copy).
    assert!(keyed.animation.as_ref().unwrap().camera.eye.is_some());

    let mut viewed = keyed.clone();
    viewed
        .apply_overrides(&Overrides {
            view: Some(View::Top),
            fov_y: Some(50.0),
            ..Overrides::default()
        })
        .unwrap();
    let c = &viewed.animation.as_ref().unwrap().camera;
    assert!(c.eye.is_none() && c.look_at.is_none() && c.up.is_none() && c.fov_y.is_none());
    let before = viewed.camera;
    viewed.pose(13.0).unwrap();
    assert_eq!(viewed.camera, before);
}

// ----- errors -----

/// (description, scene text, expected line, expected key path, expected message fragment)
const BAD: &[(&str, &str, usize, &str, &str)] = &[
    ("keys out of order", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[camera.keys]]\nframe = 10\nfov_y = 30\n[[camera.keys]]\nframe = 4\nfov_y = 40\n", 8, "camera.keys[1].frame", "strictly increasing"),
    ("a repeated frame", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = 3\nrotate = [0, 0, 0]\n[[objects.keys]]\ntime = 0.125\nrotate = [0, 90, 0]\n", 7, "objects[0].keys[1].time", "strictly increasing"),
    ("frame and time", "[[objects]]\nmesh = \"tri.obj\"\n\n[[objects.keys]]\nframe = 1\ntime = 1\nrotate = [0, 0, 0]\n", 4, "objects[0].keys[0]", "not both"),
    ("neither frame nor time", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nrotate = [0, 0, 0]\n", 3, "objects[0].keys[0]", "needs frame"),
    ("negative frame", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = -1\nrotate = [0, 0, 0]\n", 4, "objects[0].keys[0].frame", "start at 0"),
    ("frame past the last", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = 1000001\nrotate = [0, 0, 0]\n", 4, "objects[0].keys[0].frame", "1000000"),
    ("time past the last frame", "[animation]\nfps = 1000\n[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\ntime = 1001\nrotate = [0, 0, 0]\n", 6, "objects[0].keys[0].time", "1000000"),
    ("nan frame", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = nan\nrotate = [0, 0, 0]\n", 4, "objects[0].keys[0].frame", "finite"),
    ("infinite value", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = 0\ntranslate = [0, inf, 0]\n", 5, "objects[0].keys[0].translate", "finite"),
    ("nan eye", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[camera.keys]]\nframe = 0\neye = [nan, 0, 5]\n", 6, "camera.keys[0].eye", "finite"),
    ("a key naming nothing", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[camera.keys]]\nframe = 0\n", 4, "camera.keys[0]", "none of"),
    ("scale 0", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = 0\nscale = [1, 0, 1]\n", 5, "objects[0].keys[0].scale", "non-zero"),
    ("non-uniform sphere scale key", "[[objects]]\nsphere = { radius = 1 }\n[[objects.keys]]\nframe = 0\nscale = [1, 2, 1]\n", 5, "objects[0].keys[0].scale", "uniform"),
    ("keys on a directional light", "[[lights]]\nposition = [0, 0, 1, 0]\n[[lights.keys]]\nframe = 0\nposition = [1, 2, 3]\n", 3, "lights[0].keys[0]", "positional"),
    ("keys on the default (directional) light", "[[lights]]\ndiffuse = 1\n\n[[lights.keys]]\nframe = 0\nposition = [1, 2, 3]\n", 4, "lights[0].keys[0]", "positional"),
    ("a light key of 4 numbers", "[[lights]]\nposition = [0, 0, 1, 1]\n[[lights.keys]]\nframe = 0\nposition = [1, 2, 3, 1]\n", 5, "lights[0].keys[0].position", "3 numbers"),
    ("fov_y key out of range", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[camera.keys]]\nframe = 0\nfov_y = 190\n", 6, "camera.keys[0].fov_y", "(0, 180)"),
    ("zero up key", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[camera.keys]]\nframe = 0\nup = [0, 0, 0]\n", 6, "camera.keys[0].up", "zero"),
    ("bad interpolation", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\ninterpolation = \"cubic\"\n[[camera.keys]]\nframe = 0\nfov_y = 30\n", 4, "camera.interpolation", "\"catmull_rom\""),
    ("fps zero", "[animation]\nfps = 0\n", 2, "animation.fps", "> 0"),
    ("frames reversed", "[animation]\n\nframes = [5, 2]\n", 3, "animation.frames", "first <= last"),
    ("frames of 3 numbers", "[animation]\nframes = [0, 1, 2]\n", 2, "animation.frames", "[first, last]"),
    ("unknown key in a key", "[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = 0\nrotation = [0, 0, 0]\n", 5, "objects[0].keys[0].rotation", "unknown field"),
    ("no eye, static or keyed", "[camera]\nlook_at = [0, 0, 0]\n[[camera.keys]]\nframe = 0\nfov_y = 30\n", 1, "camera", "eye"),
    ("an uninvertible first frame", "[animation]\nframes = [5, 9]\n[[objects]]\nmesh = \"tri.obj\"\n[[objects.keys]]\nframe = 0\nscale = 1\n[[objects.keys]]\nframe = 10\nscale = -1\n", 5, "objects[0].keys", "frame 5"),
    ("a sphere through radius 0 at the first frame", "[animation]\nframes = [5, 9]\n[[objects]]\nsphere = { radius = 1 }\n[[objects.keys]]\nframe = 0\nscale = 1\n[[objects.keys]]\nframe = 10\nscale = -1\n", 5, "objects[0].keys", "frame 5"),
];

#[test]
fn every_bad_key_is_one_error_naming_its_line() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tri.obj", TRI_OBJ);
    common::assert_bad_scenes(dir.path(), BAD);
}

#[test]
fn validate_refuses_an_animation_pose_could_not_follow() {
    let (_dir, keyed) = keyed_scene(Anchor::World);
    keyed.clone().validate().unwrap();
    let broken = |change: &dyn Fn(&mut Animation)| {
        let mut scene = keyed.clone();
        change(std::sync::Arc::make_mut(scene.animation.as_mut().unwrap()));
        scene.validate().unwrap_err().path
    };
    // Keys out of order, a light track on the directional light, an object range past the
    // scene's objects, a zero frame rate.
    let unsorted = |a: &mut Animation| a.lights[0].position.keys.reverse();
    assert_eq!(broken(&unsorted), "animation.lights[0].position.keys[1]");
    assert_eq!(broken(&|a| a.lights[0].light = 1), "animation.lights[0]");
    assert_eq!(
        broken(&|a| a.objects[1].objects = 2..4),
        "animation.objects[1]"
    );
    assert_eq!(broken(&|a| a.fps = 0.0), "animation.fps");
}
