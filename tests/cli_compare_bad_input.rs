//! `whitted compare` on bad input: one line on stderr, exit code 2, and an existing output file
//! left exactly as it was.

use std::path::Path;
use std::process::{Command, Output};

const SENTINEL: &[u8] = b"not a picture: must survive every failed compare";

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .arg("compare")
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap()
}

/// Asserts exit 2, one stderr line containing `needle`, no panic, and the output untouched.
fn assert_rejected(dir: &Path, args: &[&str], needle: &str) {
    std::fs::write(dir.join("out.png"), SENTINEL).unwrap();
    let mut full = args.to_vec();
    full.extend(["-o", "out.png"]);
    let out = run(dir, &full);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.stdout.is_empty(), "{args:?} printed metrics");
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        SENTINEL,
        "{args:?}"
    );
    let stray: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(stray.is_empty(), "temporary files left: {stray:?}");
}

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    image::RgbImage::from_pixel(8, 6, image::Rgb([10, 20, 30]))
        .save(dir.path().join("small.png"))
        .unwrap();
    image::RgbImage::from_pixel(9, 6, image::Rgb([10, 20, 30]))
        .save(dir.path().join("wide.png"))
        .unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/lit_sphere.toml"),
        dir.path().join("scene.toml"),
    )
    .unwrap();
    dir
}

#[test]
fn unknown_or_malformed_modes_are_rejected() {
    let dir = setup();
    let d = dir.path();
    assert_rejected(
        d,
        &["scene.toml", "--modes", "gl,raytrace"],
        "unknown token \"raytrace\"",
    );
    assert_rejected(d, &["scene.toml", "--modes", "gl"], "two modes");
    assert_rejected(d, &["scene.toml", "--modes", "gl,rt,flat"], "two modes");
    assert_rejected(
        d,
        &["scene.toml", "--modes", "phong+flat,rt"],
        "shading is set twice",
    );
    assert_rejected(d, &["scene.toml", "--modes", "gl,depth=0"], "depth=0");
    assert_rejected(
        d,
        &["scene.toml", "--modes", "gl,phong+rt"],
        "may only come first",
    );
    assert_rejected(d, &["scene.toml", "--modes", ",rt"], "empty");
}

#[test]
fn images_of_different_sizes_are_rejected() {
    let dir = setup();
    assert_rejected(
        dir.path(),
        &["small.png", "wide.png"],
        "8x6 but wide.png is 9x6",
    );
}

#[test]
fn missing_and_unreadable_inputs_are_rejected() {
    let dir = setup();
    let d = dir.path();
    assert_rejected(d, &["small.png", "missing.png"], "missing.png");
    assert_rejected(d, &["missing.toml"], "missing.toml");
    std::fs::write(d.join("broken.png"), b"\x89PNG garbage").unwrap();
    assert_rejected(d, &["small.png", "broken.png"], "broken.png");
    assert_rejected(d, &["small.png", "small.jpg"], ".jpg");
}

#[test]
fn bad_options_are_rejected() {
    let dir = setup();
    let d = dir.path();
    assert_rejected(d, &["scene.toml", "--size", "0x10"], "--size");
    assert_rejected(d, &["scene.toml", "--size", "big"], "WIDTHxHEIGHT");
    assert_rejected(d, &["scene.toml", "--threads", "0"], "--threads");
    assert_rejected(
        d,
        &["small.png", "small.png", "--modes", "gl,rt"],
        "--modes applies to a scene",
    );
    assert_rejected(
        d,
        &["small.png", "small.png", "--size", "4x4"],
        "--size applies to a scene",
    );
    // The picture is 8-bit, and must not replace an input.
    let out = run(d, &["small.png", "small.png", "-o", "x.exr"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.join("x.exr").exists());
    let before = std::fs::read(d.join("small.png")).unwrap();
    let out = run(d, &["small.png", "wide.png", "-o", "small.png"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read(d.join("small.png")).unwrap(), before);
    let out = run(d, &["small.png", "small.png", "-o", "no/such/dir/c.png"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_successful_compare_replaces_the_output() {
    let dir = setup();
    std::fs::write(dir.path().join("out.png"), SENTINEL).unwrap();
    let out = run(
        dir.path(),
        &["small.png", "small.png", "-o", "out.png", "-q"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(dir.path().join("out.png")).unwrap();
    assert_eq!(img.width(), 24);
}
