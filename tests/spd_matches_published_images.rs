//! The seven SPD databases at their benchmark sizes, rendered under `--spd`, against the
//! images published with the SPD: the same background regions (geometry and camera) and
//! correlated shading. Runs only where `../shared/external/spd` exists (CI has it).

mod common;

#[path = "common/cli.rs"]
mod cli;

use cli::*;

/// (file, reference image, least background agreement, least luminance correlation).
/// The floors sit just under the figures measured on 2026-12-14 (0.932 .. 1.0 and
/// 0.54 .. 0.99): whitted's ambient (the SPD's suggested sqrt(n)/2n) is brighter than
/// whatever the published renderer used, which is what lowers the correlation.
const SCENES: &[(&str, &str, f64, f64)] = &[
    ("balls_s4", "balls", 0.99, 0.70),
    ("gears_s4", "gears", 0.99, 0.80),
    ("mount_s6", "mount", 0.92, 0.50),
    ("rings_s7", "rings", 0.99, 0.95),
    ("teapot_s12", "teapot", 0.99, 0.60),
    ("tetra_s6", "tetra", 0.97, 0.50),
    ("tree_s11", "tree", 0.97, 0.90),
];

fn luminance(img: &image::RgbImage) -> Vec<f64> {
    img.pixels()
        .map(|p| 0.299 * p.0[0] as f64 + 0.587 * p.0[1] as f64 + 0.114 * p.0[2] as f64)
        .collect()
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn every_spd_database_matches_its_published_image() {
    let Some(spd) = common::external("spd", "every_spd_database_matches_its_published_image")
    else {
        return;
    };
    let out = tempfile::tempdir().unwrap();
    for &(file, reference, min_agree, min_corr) in SCENES {
        let png = out.path().join(format!("{file}.png"));
        let stats = out.path().join(format!("{file}.json"));
        let nff = spd.join(format!("{file}.nff"));
        let mut args = vec![
            "render",
            nff.to_str().unwrap(),
            "--spd",
            "-o",
            png.to_str().unwrap(),
            "--stats-json",
            stats.to_str().unwrap(),
            "--quiet",
        ];
        if file.starts_with("teapot") {
            args.push("--two-sided"); // the SPD's rule: the lid does not fit
        }
        let run = whitted(out.path(), &args);
        assert!(run.status.success(), "{file}: {}", stderr(&run));
        let ours = image::open(&png).unwrap().to_rgb8();
        let theirs = image::open(spd.join("reference").join(format!("{reference}.png")))
            .unwrap()
            .to_rgb8();
        assert_eq!(ours.dimensions(), (512, 512));
        assert_eq!(theirs.dimensions(), (512, 512));
        // Every SPD file sets the background to b 0.078 0.361 0.753.
        let bg = [20u8, 92, 192];
        let is_bg = |p: &image::Rgb<u8>| p.0.iter().zip(bg).all(|(&c, b)| c.abs_diff(b) <= 3);
        let agree = ours
            .pixels()
            .zip(theirs.pixels())
            .filter(|(a, b)| is_bg(a) == is_bg(b))
            .count() as f64
            / (512.0 * 512.0);
        let corr = correlation(&luminance(&ours), &luminance(&theirs));
        eprintln!("{file}: background agreement {agree:.4}, luminance correlation {corr:.3}");
        assert!(
            agree >= min_agree,
            "{file}: background regions agree on {agree:.4} of the pixels"
        );
        assert!(corr >= min_corr, "{file}: luminance correlation {corr:.3}");
        // SPD rule 1: 513 x 513 eye rays.
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
        assert_eq!(v["rays"]["eye"], 513 * 513, "{file}");
    }
}
