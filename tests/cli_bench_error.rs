//! `whitted bench error` through the binary, at a small size: every output file exists, the
//! JSON has one row per setting with finite errors, 64 spp is closer to the reference than
//! 1 spp, and the reference against itself has RMSE 0. No timing is asserted.

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use std::path::Path;

fn scene() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/aa_edges.toml")
        .display()
        .to_string()
}

#[test]
fn writes_every_output_with_one_row_per_setting() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    let out_s = out.display().to_string();
    let scene = scene();
    let run = whitted(
        dir.path(),
        &[
            "bench",
            "error",
            &scene,
            "--size",
            "40x30",
            "--reference-spp",
            "100",
            "--repeat",
            "1",
            "--threads",
            "2",
            "--out",
            &out_s,
            "--quiet",
        ],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("adaptive vs 16 spp"), "{stdout}");

    for name in [
        "bench_error.csv",
        "bench_error.json",
        "bench_error.svg",
        "bench_error.png",
    ] {
        let meta = std::fs::metadata(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(meta.len() > 0, "{name} is empty");
    }
    let png = image::open(out.join("bench_error.png")).expect("the PNG decodes");
    assert!(png.width() > 100 && png.height() > 100);
    let svg = std::fs::read_to_string(out.join("bench_error.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Pareto front"));

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench_error.json")).unwrap())
            .unwrap();
    assert!(!json["machine"].as_str().unwrap().is_empty());
    assert!(json["date_utc"].as_str().unwrap().ends_with("UTC"));
    assert_eq!(json["width"], 40);
    let rows = json["rows"].as_array().unwrap();
    let count = |group: &str| rows.iter().filter(|r| r["group"] == group).count();
    assert_eq!(count("uniform"), 4);
    assert_eq!(count("adaptive"), 10);
    assert_eq!(count("max_depth"), 8);
    assert_eq!(count("depth_threshold"), 4);
    assert_eq!(count("reference"), 1);
    assert_eq!(rows.len(), 27);
    let mut labels: Vec<&str> = rows.iter().map(|r| r["label"].as_str().unwrap()).collect();
    labels.sort_unstable();
    labels.dedup();
    assert_eq!(labels.len(), rows.len(), "one row per setting");
    for r in rows.iter().filter(|r| r["group"] != "reference") {
        for key in ["rmse", "psnr_db", "ssim", "flip", "time_s"] {
            let v = r[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "{}: {key} = {}", r["label"], r[key]);
        }
        assert!(r["rmse"].as_f64().unwrap() > 0.0, "{}", r["label"]);
        assert!(r["eye_rays"].as_u64().unwrap() >= 40 * 30);
    }
    let rmse = |spp: u64| {
        rows.iter()
            .find(|r| r["group"] == "uniform" && r["spp"] == spp)
            .unwrap()["rmse"]
            .as_f64()
            .unwrap()
    };
    assert!(
        rmse(64) < rmse(1),
        "64 spp {} vs 1 spp {}",
        rmse(64),
        rmse(1)
    );
    let reference = rows.iter().find(|r| r["group"] == "reference").unwrap();
    assert_eq!(reference["rmse"].as_f64(), Some(0.0));
    assert!(reference["psnr_db"].is_null(), "infinite PSNR is null");
    assert!(rows.iter().any(|r| r["pareto"] == true));
    assert!(json["target"]["uniform16_rmse"].as_f64().unwrap() > 0.0);

    let csv = std::fs::read_to_string(out.join("bench_error.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("# whitted bench error") && lines[0].contains("machine"));
    assert!(lines[1].starts_with("group,label,"));
    assert_eq!(lines.len(), 2 + rows.len());
}

#[test]
fn bad_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene();
    for args in [
        vec!["bench", "error", scene.as_str(), "--repeat", "0"],
        vec!["bench", "error", scene.as_str(), "--reference-spp", "0"],
        vec!["bench", "error", "missing.toml"],
        vec!["bench", "error", scene.as_str(), "--size", "0x4"],
    ] {
        let run = whitted(dir.path(), &args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
        assert_eq!(stderr(&run).trim().lines().count(), 1, "{args:?}");
    }
}
