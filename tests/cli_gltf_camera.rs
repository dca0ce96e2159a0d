//! `--camera NAME` looks through a glTF file's named camera; any other format refuses it.
//! A triangle right of the origin shows right of centre from the front camera and left of
//! it from the camera behind (turned half a turn about y), as the node transforms say.

#[path = "common/cli.rs"]
mod cli;

use cli::{assert_bad_input, read_pfm, stderr, whitted};

/// One triangle at x in [0.2, 1] and two cameras: "front" at z = 3, "back" at z = -3 turned
/// by the quaternion (0, 1, 0, 0).
const GLTF: &str = r#"{
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0, 1, 2]}],
  "nodes": [
    {"mesh": 0},
    {"name": "front", "camera": 0, "translation": [0, 0, 3]},
    {"name": "back", "camera": 0, "translation": [0, 0, -3], "rotation": [0, 1, 0, 0]}
  ],
  "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
  "buffers": [{"byteLength": 36,
    "uri": "data:application/octet-stream;base64,zcxMPgAAAL8AAAAAAACAPwAAAL8AAAAAmpkZPwAAAD8AAAAA"}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "min": [0.2, -0.5, 0], "max": [1, 0.5, 0]}]
}"#;

/// The mean column of the pixels the depth AOV says were hit, over the image width.
fn hit_centre(dir: &std::path::Path, camera: Option<&str>) -> f64 {
    let mut args = vec!["render", "t.gltf", "--size", "64x64", "-q", "-o", "c.png"];
    args.extend(["--aov", "depth=d.pfm", "--two-sided"]);
    if let Some(name) = camera {
        args.extend(["--camera", name]);
    }
    let out = whitted(dir, &args);
    assert!(out.status.success(), "{camera:?}: {}", stderr(&out));
    let (w, _, channels, depth) = read_pfm(&std::fs::read(dir.join("d.pfm")).unwrap());
    let hits: Vec<usize> = (0..depth.len() / channels)
        .filter(|&i| depth[i * channels] > 0.0)
        .map(|i| i % w)
        .collect();
    assert!(!hits.is_empty(), "{camera:?}: nothing hit");
    hits.iter().sum::<usize>() as f64 / hits.len() as f64 / w as f64
}

#[test]
fn camera_picks_a_gltf_camera_by_name() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.gltf"), GLTF).unwrap();
    let first = hit_centre(dir.path(), None);
    let front = hit_centre(dir.path(), Some("front"));
    let back = hit_centre(dir.path(), Some("back"));
    assert_eq!(first, front, "the first camera is the default");
    assert!(
        front > 0.6,
        "from the front the triangle is right of centre: {front}"
    );
    assert!(back < 0.4, "from behind it is left of centre: {back}");
}

#[test]
fn camera_names_must_exist_and_belong_to_a_gltf_scene() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.gltf"), GLTF).unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "[[objects]]\nsphere = { radius = 1 }\n",
    )
    .unwrap();
    let out = whitted(
        dir.path(),
        &["render", "t.gltf", "--camera", "side", "-q", "-o", "x.png"],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("side"), "{}", stderr(&out));
    assert_bad_input(
        dir.path(),
        &["render", "s.toml", "--camera", "front", "-q", "-o", "x.png"],
        "s.toml: --camera names a glTF camera",
    );
    assert_bad_input(
        dir.path(),
        &["render", "--camera", "front", "-q", "-o", "x.png"],
        "only a glTF file names its cameras",
    );
}
