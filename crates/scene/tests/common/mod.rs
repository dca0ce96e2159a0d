//! Helpers the scene crate's integration tests share.
#![allow(dead_code)]

use whitted_scene::{Mesh, Shape};

/// A mesh or an instance as scene-space geometry: an instance's positions through its
/// transform, its normals through the inverse transpose.
pub fn placed(shape: &Shape) -> Mesh {
    match shape {
        Shape::Mesh(m) => m.clone(),
        Shape::Instance(i) => {
            let normal = i.to_scene.matrix3.inverse().transpose();
            Mesh {
                positions: i
                    .mesh
                    .positions
                    .iter()
                    .map(|&p| i.to_scene.transform_point3(p))
                    .collect(),
                normals: i
                    .mesh
                    .normals
                    .iter()
                    .map(|&n| (normal * n).normalize())
                    .collect(),
                ..(*i.mesh).clone()
            }
        }
        other => panic!("not a mesh: {other:?}"),
    }
}

/// A GLB assembled byte by byte: header, JSON chunk padded with spaces, BIN chunk.
pub fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut json = json.as_bytes().to_vec();
    json.resize(json.len().div_ceil(4) * 4, b' ');
    let mut bin = bin.to_vec();
    bin.resize(bin.len().div_ceil(4) * 4, 0);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A bad scene: (description, scene text, expected line, expected key path, expected message
/// fragment).
pub type BadCase = (
    &'static str,
    &'static str,
    usize,
    &'static str,
    &'static str,
);

/// Loads each case's text (written into `dir`, beside whatever files the cases name) and
/// checks it is one error of one line: `FILE:LINE: KEY: ...` with the fragment in it, and the
/// error's own file, line and key fields. Panics listing every case that failed.
pub fn assert_bad_scenes(dir: &std::path::Path, cases: &[BadCase]) {
    let mut failures = Vec::new();
    for (i, &(what, text, line, key, fragment)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let err = match whitted_scene::load(&path) {
            Ok(_) => {
                failures.push(format!("{what}: loaded without error"));
                continue;
            }
            Err(e) => e,
        };
        let shown = err.to_string();
        let prefix = format!("{}:{line}: {key}: ", path.display());
        let fields = err.file == path && err.line == Some(line) && err.key.as_deref() == Some(key);
        if !fields
            || !shown.starts_with(&prefix)
            || !shown.contains(fragment)
            || shown.lines().count() != 1
        {
            failures.push(format!(
                "{what}: got {shown:?}, wanted {prefix:?} and {fragment:?}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
