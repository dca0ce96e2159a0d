//! Peak memory, measured on the whole process (`ru_maxrss`), against the formulas the
//! README's reliability section states. Each bound is well below what the previous designs
//! took (whole-image float copies, an image-sized picture, whole-image FLIP planes), so a
//! regression to any of them fails.

#[path = "common/cli.rs"]
mod cli;

use cli::{stderr, whitted_peak_rss};

const MIB: u64 = 1 << 20;

/// A 8-bit RGB PNG of `side` x `side` pixels with detail everywhere (so FLIP and SSIM work).
fn write_png(path: &std::path::Path, side: u32, seed: u32) {
    let img = image::RgbImage::from_fn(side, side, |x, y| {
        let n = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed)
            .wrapping_mul(2_654_435_761)
            >> 24;
        image::Rgb([(x % 256) as u8, n as u8, ((x / 8 + y / 8) % 2 * 200) as u8])
    });
    img.save(path).unwrap();
}

#[test]
fn compare_holds_two_8_bit_images_at_3_bytes_a_pixel_plus_a_constant() {
    let dir = tempfile::tempdir().unwrap();
    let side = 2048u32;
    write_png(&dir.path().join("a.png"), side, 1);
    write_png(&dir.path().join("b.png"), side, 2);
    let (out, peak) = whitted_peak_rss(
        dir.path(),
        &["compare", "a.png", "b.png", "-o", "c.png", "-q", "--json"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let n = u64::from(side * side);
    // The README's formula: each image at its file's precision (3 bytes a pixel here), plus
    // 32 MiB (the program, the decoder's state) and 8 MiB per thread (a FLIP tile, rows).
    // Image comparison runs FLIP's tiles on every core.
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get() as u64);
    let bound = 2 * 3 * n + 32 * MIB + threads * 8 * MIB;
    eprintln!(
        "compare of two {side}^2 PNGs: peak {} MiB, bound {} MiB",
        peak / MIB,
        bound / MIB
    );
    assert!(peak < bound, "peak {peak} bytes, bound {bound}");
    // The picture was written whole: three panels over the caption band.
    let picture = image::open(dir.path().join("c.png")).unwrap();
    assert_eq!(picture.width(), 3 * side);
}

#[test]
fn a_render_with_aovs_holds_the_framebuffer_and_a_constant_per_thread() {
    let dir = tempfile::tempdir().unwrap();
    let side = 2048u32;
    let size = format!("{side}x{side}");
    let (out, peak) = whitted_peak_rss(
        dir.path(),
        &[
            "render",
            "--size",
            &size,
            "--threads",
            "2",
            "-o",
            "x.png",
            "--aov",
            "depth=d.exr",
            "--aov",
            "normal=n.pfm",
            "-q",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let n = u64::from(side * side);
    // The README's formula: the framebuffer (28 bytes a pixel with AOVs: colour 12, depth 4,
    // normal 12), the scene and its BVH (the default scene's are tiny), plus 8 MiB and
    // 16 MiB per thread; the writers add no image-sized buffer (PNG, PFM and EXR are
    // written a row or a block at a time).
    let bound = 28 * n + 8 * MIB + 2 * 16 * MIB;
    eprintln!(
        "render of {side}^2 with AOVs: peak {} MiB, bound {} MiB",
        peak / MIB,
        bound / MIB
    );
    assert!(peak < bound, "peak {peak} bytes, bound {bound}");
    for f in ["x.png", "d.exr", "n.pfm"] {
        assert!(dir.path().join(f).is_file(), "{f} written");
    }
}
