//! `whitted compare SCENE` renders every scene of scenes/*.toml two ways and writes one
//! picture three panels wide.

use std::path::Path;
use std::process::Command;

fn compare(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .arg("compare")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn every_toml_scene_compares_into_a_three_panel_picture() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let dir = tempfile::tempdir().unwrap();
    let mut count = 0;
    for entry in std::fs::read_dir(&scenes).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let out_file = dir.path().join(format!("{name}.png"));
        let out = compare(
            dir.path(),
            &[
                path.to_str().unwrap(),
                "--size",
                "64x48",
                "-q",
                "--json",
                "-o",
                out_file.to_str().unwrap(),
            ],
        );
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["width"], 64, "{name}");
        assert_eq!(json["a"]["shading"], "gouraud");
        assert_eq!(json["a"]["shadows"], false);
        assert_eq!(json["a"]["max_depth"], 1);
        assert_eq!(json["b"]["shading"], "phong");
        let img = image::open(&out_file).unwrap();
        assert_eq!(img.width(), 3 * 64, "{name}");
        assert!(img.height() > 48, "{name}: no caption band");
        count += 1;
    }
    assert!(count >= 5, "only {count} scenes found");
}

#[test]
fn the_default_output_is_compare_png_and_modes_are_configurable() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/lit_sphere.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = compare(
        dir.path(),
        &[
            scene.to_str().unwrap(),
            "--size",
            "40x30",
            "--modes",
            "phong+noshadows+depth=3,flat",
            "--threads",
            "1",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        json["a"]["label"],
        "phong+noshadows+depth=3 (phong, no shadows, depth 3)"
    );
    assert_eq!(json["a"]["max_depth"], 3);
    assert_eq!(json["b"]["shading"], "flat");
    let img = image::open(dir.path().join("compare.png")).unwrap();
    assert_eq!(img.width(), 120);
    // Comparing a mode with itself gives identical renders.
    let same = compare(
        dir.path(),
        &[
            scene.to_str().unwrap(),
            "--size",
            "40x30",
            "--modes",
            "rt,rt",
            "--json",
            "-q",
        ],
    );
    let json: serde_json::Value = serde_json::from_slice(&same.stdout).unwrap();
    assert_eq!(json["rmse"], 0.0);
    assert!(json["psnr_db"].is_null());
}
