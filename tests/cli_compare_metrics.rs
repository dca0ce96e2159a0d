//! `whitted compare IMG1 IMG2` against closed forms: synthetic float images written by the test,
//! the metrics read back from `--json` and checked against values derived here in f64.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// Writes a little-endian RGB PFM (rows bottom first) of grey `v(x, y)`, row 0 at the top.
fn write_pfm(path: &Path, w: usize, h: usize, v: impl Fn(usize, usize) -> f32) {
    let mut bytes = format!("PF\n{w} {h}\n-1.0\n").into_bytes();
    for y in (0..h).rev() {
        for x in 0..w {
            for _ in 0..3 {
                bytes.extend(v(x, y).to_le_bytes());
            }
        }
    }
    std::fs::write(path, bytes).unwrap();
}

fn compare_json(dir: &Path, a: &str, b: &str) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["compare", a, b, "--json", "-q", "-o", "heat.png"])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("heat.png").exists());
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

/// SSIM's luminance and contrast-structure factors with L = 1 (Wang et al. 2004, eq. 13).
const C1: f64 = 0.01 * 0.01;
const C2: f64 = 0.03 * 0.03;

#[test]
fn constant_offset_has_rmse_delta_and_psnr_minus_20_log10_delta() {
    let dir = tempfile::tempdir().unwrap();
    let delta = 0.125f64; // exactly representable: the RMSE must come out exact
    write_pfm(&dir.path().join("a.pfm"), 24, 16, |_, _| 0.5);
    write_pfm(&dir.path().join("b.pfm"), 24, 16, |_, _| {
        (0.5 + delta) as f32
    });
    let m = compare_json(dir.path(), "a.pfm", "b.pfm");
    assert_eq!(num(&m, "rmse"), delta);
    let psnr = -20.0 * delta.log10();
    assert!((num(&m, "psnr_db") - psnr).abs() < 1e-12, "{m}");
    assert_eq!(num(&m, "max_difference"), delta);
    assert_eq!(num(&m, "fraction_above_1_255"), 1.0);
    assert_eq!(num(&m, "fraction_above_8_255"), 1.0); // 0.125 = 31.9 levels
                                                      // Constant images: every window has sigma = 0, so SSIM is the luminance factor alone.
    let (mx, my) = (0.5, 0.5 + delta);
    let want = (2.0 * mx * my + C1) / (mx * mx + my * my + C1);
    assert!(
        (num(&m, "ssim") - want).abs() < 1e-9,
        "{} vs {want}",
        num(&m, "ssim")
    );
    let flip = num(&m, "flip");
    assert!(flip > 0.0 && flip <= 1.0, "{flip}");
    assert_eq!(m["width"], 24);
    assert_eq!(m["height"], 16);
}

#[test]
fn identical_images_have_zero_rmse_unit_ssim_and_null_psnr() {
    let dir = tempfile::tempdir().unwrap();
    let f = |x: usize, y: usize| ((x * 7 + y * 3) % 11) as f32 / 10.0;
    write_pfm(&dir.path().join("a.pfm"), 20, 13, f);
    write_pfm(&dir.path().join("b.pfm"), 20, 13, f);
    let m = compare_json(dir.path(), "a.pfm", "b.pfm");
    assert_eq!(num(&m, "rmse"), 0.0);
    assert!(m["psnr_db"].is_null(), "{m}");
    assert!((num(&m, "ssim") - 1.0).abs() < 1e-12, "{m}");
    assert_eq!(num(&m, "flip"), 0.0);
    assert_eq!(num(&m, "fraction_above_1_255"), 0.0);
    // The text form says "inf".
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["compare", "a.pfm", "b.pfm", "-q"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("PSNR       inf"), "{text}");
}

/// The 11x11 Gaussian window of sigma 1.5, normalised, as a full 2-D table.
fn window() -> [[f64; 11]; 11] {
    let mut w = [[0.0; 11]; 11];
    let mut sum = 0.0;
    for (i, row) in w.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            let (dx, dy) = (i as f64 - 5.0, j as f64 - 5.0);
            *v = (-(dx * dx + dy * dy) / (2.0 * 1.5 * 1.5)).exp();
            sum += *v;
        }
    }
    for row in &mut w {
        for v in row {
            *v /= sum;
        }
    }
    w
}

/// Mean SSIM straight from the definition: every 11x11 window wholly inside the image.
fn reference_ssim(w: usize, h: usize, x: &[f64], y: &[f64]) -> f64 {
    let g = window();
    let mut total = 0.0;
    let mut count = 0;
    for top in 0..=h - 11 {
        for left in 0..=w - 11 {
            let (mut mx, mut my) = (0.0, 0.0);
            for (i, row) in g.iter().enumerate() {
                for (j, wt) in row.iter().enumerate() {
                    let k = (top + i) * w + left + j;
                    mx += wt * x[k];
                    my += wt * y[k];
                }
            }
            let (mut vx, mut vy, mut cxy) = (0.0, 0.0, 0.0);
            for (i, row) in g.iter().enumerate() {
                for (j, wt) in row.iter().enumerate() {
                    let k = (top + i) * w + left + j;
                    vx += wt * (x[k] - mx).powi(2);
                    vy += wt * (y[k] - my).powi(2);
                    cxy += wt * (x[k] - mx) * (y[k] - my);
                }
            }
            total += (2.0 * mx * my + C1) * (2.0 * cxy + C2)
                / ((mx * mx + my * my + C1) * (vx + vy + C2));
            count += 1;
        }
    }
    total / count as f64
}

#[test]
fn ssim_of_a_textured_image_and_its_offset_copy_matches_the_formula() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (32, 24);
    let tex =
        |x: usize, y: usize| (0.3 + 0.2 * (x as f64 * 0.7).sin() * (y as f64 * 0.45).cos()) as f32;
    let off = |x: usize, y: usize| tex(x, y) + 0.1;
    write_pfm(&dir.path().join("a.pfm"), w, h, tex);
    write_pfm(&dir.path().join("b.pfm"), w, h, off);
    let grid = |f: &dyn Fn(usize, usize) -> f32| -> Vec<f64> {
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f64::from(f(x, y)))
            .collect()
    };
    let (x, y) = (grid(&tex), grid(&off));
    let want = reference_ssim(w, h, &x, &y);
    let m = compare_json(dir.path(), "a.pfm", "b.pfm");
    let got = num(&m, "ssim");
    assert!((got - want).abs() < 1e-9, "ssim {got} vs reference {want}");
    // An offset changes only the means: SSIM is below 1 but close to it.
    assert!(want < 0.999 && want > 0.9, "{want}");
    // RMSE of a constant offset (in f32) is the offset.
    let rmse =
        (x.iter().zip(&y).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / x.len() as f64).sqrt();
    assert!((num(&m, "rmse") - rmse).abs() < 1e-12);
}

#[test]
fn difference_fractions_count_pixels_above_1_and_8_levels() {
    let dir = tempfile::tempdir().unwrap();
    // 8-bit PNGs: a quarter of the pixels differ by 1 level (not counted), a quarter by
    // 2 levels, a quarter by 9 levels.
    let (w, h) = (16u32, 16u32);
    let a = image::RgbImage::from_pixel(w, h, image::Rgb([100, 100, 100]));
    let b = image::RgbImage::from_fn(w, h, |x, _| {
        let v = [100, 101, 102, 109][(x / 4) as usize];
        image::Rgb([100, v, 100])
    });
    a.save(dir.path().join("a.png")).unwrap();
    b.save(dir.path().join("b.png")).unwrap();
    let m = compare_json(dir.path(), "a.png", "b.png");
    assert_eq!(num(&m, "fraction_above_1_255"), 0.5);
    assert_eq!(num(&m, "fraction_above_8_255"), 0.25);
    assert!((num(&m, "max_difference") - 9.0 / 255.0).abs() < 1e-6);
    // MSE over 3 channels: (0 + 1 + 4 + 81) / 4 levels^2 in one channel of three.
    let rmse = ((1.0 + 4.0 + 81.0) / 4.0 / 3.0f64).sqrt() / 255.0;
    assert!((num(&m, "rmse") - rmse).abs() < 1e-6, "{m}");
}

/// Float images are also compared as stored: 2.0 against 1.0, +inf against 1, -5 against 0 and
/// NaN against NaN are not "identical" (they are once clamped to [0, 1], which the display
/// metrics still report).
#[test]
fn float_images_are_compared_as_stored_and_non_finite_pixels_counted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pfm = |name: &str, v: f32| {
        let mut bytes = b"PF\n2 1\n-1\n".to_vec();
        for _ in 0..6 {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        std::fs::write(d.join(name), bytes).unwrap();
    };
    pfm("two.pfm", 2.0);
    pfm("one.pfm", 1.0);
    pfm("inf.pfm", f32::INFINITY);
    pfm("neg.pfm", -5.0);
    pfm("zero.pfm", 0.0);
    pfm("nan.pfm", f32::NAN);
    let stored = |a: &str, b: &str| {
        let out = whitted(d, &["compare", a, b, "--json", "-q", "-o", "c.png"]);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["stored"].clone()
    };
    let s = stored("two.pfm", "one.pfm");
    assert_eq!(
        (s["rmse"].as_f64(), s["identical"].as_bool()),
        (Some(1.0), Some(false)),
        "{s}"
    );
    let s = stored("inf.pfm", "one.pfm");
    assert_eq!(
        (s["nonfinite_a"].as_u64(), s["nonfinite_b"].as_u64()),
        (Some(2), Some(0)),
        "{s}"
    );
    let s = stored("neg.pfm", "zero.pfm");
    assert_eq!(s["rmse"].as_f64(), Some(5.0), "{s}");
    let s = stored("nan.pfm", "nan.pfm");
    assert_eq!(
        (s["nonfinite_a"].as_u64(), s["identical"].as_bool()),
        (Some(2), Some(false)),
        "{s}"
    );
    assert_eq!(
        stored("one.pfm", "one.pfm")["identical"].as_bool(),
        Some(true)
    );
}

#[path = "common/cli.rs"]
mod cli;
use cli::{stderr, whitted};
