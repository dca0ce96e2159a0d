//! `whitted render --encoding`: the 8-bit image is the float image through the sRGB transfer
//! curve (IEC 61966-2-1, written out here in f64) or as computed, whatever the scene says.

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use std::path::Path;

/// The sRGB encoding of a linear value in [0, 1], as the standard writes it.
fn srgb(v: f64) -> f64 {
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The PNG's bytes and the PFM's floats of one render with `flags`.
fn render(dir: &Path, flags: &[&str]) -> (Vec<u8>, Vec<f32>) {
    let mut images = Vec::new();
    for out in ["a.png", "a.pfm"] {
        let mut args = vec!["render", "-q", "--size", "48x40", "-o", out];
        args.extend_from_slice(flags);
        let run = whitted(dir, &args);
        assert!(run.status.success(), "{args:?}: {}", stderr(&run));
        images.push(dir.join(out));
    }
    let png = image::open(&images[0]).unwrap().to_rgb8().into_raw();
    let (w, h, pfm) = whitted_render::output::read_image(&images[1]).unwrap();
    assert_eq!((w, h), (48, 40));
    (png, pfm.iter().flat_map(|c| c.to_array()).collect())
}

/// The largest difference in levels between `png` and `encode` of the float image.
fn worst(png: &[u8], floats: &[f32], encode: impl Fn(f64) -> f64) -> u8 {
    png.iter()
        .zip(floats)
        .map(|(&b, &v)| {
            let want = (255.0 * encode(f64::from(v).clamp(0.0, 1.0))).round() as u8;
            b.abs_diff(want)
        })
        .max()
        .unwrap()
}

#[test]
fn srgb_applies_the_transfer_curve_and_linear_writes_values_as_computed() {
    let dir = tempfile::tempdir().unwrap();
    let (png, floats) = render(dir.path(), &["--encoding", "srgb"]);
    assert_eq!(worst(&png, &floats, srgb), 0);
    // The lit sphere spans dark and bright values: the curve is visible.
    assert!(worst(&png, &floats, |v| v) > 20);
    // A scene that asks for sRGB written linear by the flag.
    std::fs::write(
        dir.path().join("s.toml"),
        "[image]\nencoding = \"srgb\"\n[[objects]]\nsphere = { radius = 1 }\n",
    )
    .unwrap();
    let (png, floats) = render(dir.path(), &["s.toml", "--encoding", "linear"]);
    assert_eq!(worst(&png, &floats, |v| v), 0);
    let (png, floats) = render(dir.path(), &["s.toml"]);
    assert_eq!(worst(&png, &floats, srgb), 0);
}

#[test]
fn an_unknown_encoding_is_exit_2_naming_the_choices() {
    let dir = tempfile::tempdir().unwrap();
    assert_bad_input(
        dir.path(),
        &["render", "--encoding", "gamma"],
        "linear, srgb",
    );
}
