//! Image files, checked with independent readers (the `image` crate, or PFM parsed here).

use std::fs;
use std::path::{Path, PathBuf};

use glam::Vec3;
use whitted_render::output::{read_image, write_aov, write_color};
use whitted_render::{Aov, Framebuffer, ImageFormat, OutputError};
use whitted_scene::Encoding;

/// A 3x2 framebuffer whose rows differ. Colours are chosen with known 8-bit values.
fn sample_fb() -> Framebuffer {
    let mut fb = Framebuffer::new(3, 2).unwrap();
    fb.color = vec![
        // top row
        Vec3::new(0.5, 1.0 / 255.0, 0.0),
        Vec3::new(1.0, 0.25, 0.2),
        Vec3::new(2.0, -1.0, 0.999),
        // bottom row
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(0.6, 0.7, 0.8),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    fb.depth = vec![1.5, 2.5, 0.0, 10.0, 20.0, 30.0];
    fb.normal = vec![
        Vec3::X,
        Vec3::Y,
        Vec3::ZERO,
        -Vec3::Z,
        Vec3::new(0.6, 0.0, -0.8),
        -Vec3::X,
    ];
    fb
}

/// Hand-computed round(v * 255) of `sample_fb` after clamping, row-major, top row first.
const LINEAR_BYTES: [u8; 18] = [
    128, 1, 0, //     0.5 -> 127.5 -> 128; 1/255 -> 1
    255, 64, 51, //   0.25 -> 63.75 -> 64; 0.2 -> 51
    255, 0, 255, //   clamped; 0.999 -> 254.745 -> 255
    26, 51, 77, //    25.5 -> 26; 51; 76.5 -> 77
    153, 178, 204, // 153; f32 0.7 = 0.69999999 -> 178.49999 -> 178; 204
    0, 0, 255,
];

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn png_bytes(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgb8().into_raw()
}

/// An independent PFM parser: (magic, width, height, scale, floats in file order).
fn parse_pfm(bytes: &[u8]) -> (String, usize, usize, f32, Vec<f32>) {
    let mut lines = 0;
    let mut end = 0;
    for (i, b) in bytes.iter().enumerate() {
        if *b == b'\n' {
            lines += 1;
            if lines == 3 {
                end = i + 1;
                break;
            }
        }
    }
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let mut parts = header.split_whitespace();
    let magic = parts.next().unwrap().to_string();
    let w: usize = parts.next().unwrap().parse().unwrap();
    let h: usize = parts.next().unwrap().parse().unwrap();
    let scale: f32 = parts.next().unwrap().parse().unwrap();
    let floats = bytes[end..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    (magic, w, h, scale, floats)
}

#[test]
fn png_linear_bytes_exact() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.png");
    write_color(&p, &sample_fb(), Encoding::Linear).unwrap();
    let img = image::open(&p).unwrap();
    assert_eq!((img.width(), img.height()), (3, 2));
    assert_eq!(img.to_rgb8().into_raw(), LINEAR_BYTES);
    assert_eq!(files_in(dir.path()), ["a.png"]);
}

#[test]
fn png_srgb_of_half_is_188() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.png");
    let mut fb = Framebuffer::new(2, 1).unwrap();
    fb.color = vec![Vec3::new(0.5, 0.0, 1.0), Vec3::new(0.002, 0.2, 0.8)];
    write_color(&p, &fb, Encoding::Srgb).unwrap();
    // 1.055*0.5^(1/2.4)-0.055 = 0.73536 -> 187.5 -> 188; 12.92*0.002*255 = 6.59 -> 7;
    // 0.2 -> 0.48453 -> 123.55 -> 124; 0.8 -> 0.90633 -> 231.11 -> 231.
    assert_eq!(png_bytes(&p), [188, 0, 255, 7, 124, 231]);
}

#[test]
fn ppm_is_binary_p6_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.PPM");
    write_color(&p, &sample_fb(), Encoding::Linear).unwrap();
    let raw = fs::read(&p).unwrap();
    assert!(raw.starts_with(b"P6\n3 2\n255\n"));
    assert_eq!(raw.len(), 11 + 18);
    let img = image::load_from_memory_with_format(&raw, image::ImageFormat::Pnm).unwrap();
    assert_eq!(img.to_rgb8().into_raw(), LINEAR_BYTES);
}

#[test]
fn pfm_rows_bottom_to_top_little_endian() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.pfm");
    let fb = sample_fb();
    write_color(&p, &fb, Encoding::Srgb).unwrap(); // encoding ignored by float formats
    let (magic, w, h, scale, f) = parse_pfm(&fs::read(&p).unwrap());
    assert_eq!((magic.as_str(), w, h, scale), ("PF", 3, 2, -1.0));
    assert_eq!(f.len(), 18);
    // First row in the file is the image's BOTTOM row.
    assert_eq!(&f[..9], &[0.1, 0.2, 0.3, 0.6, 0.7, 0.8, 0.0, 0.0, 1.0]);
    assert_eq!(&f[9..12], &[0.5, 1.0 / 255.0, 0.0]);
    assert_eq!(&f[15..18], &[2.0, -1.0, 0.999]); // float formats are not clamped
}

#[test]
fn pfm_depth_is_one_channel() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("d.pfm");
    write_aov(&p, &sample_fb(), Aov::Depth).unwrap();
    let (magic, w, h, _, f) = parse_pfm(&fs::read(&p).unwrap());
    assert_eq!((magic.as_str(), w, h), ("Pf", 3, 2));
    assert_eq!(f, [10.0, 20.0, 30.0, 1.5, 2.5, 0.0]);
    let n = dir.path().join("n.pfm");
    write_aov(&n, &sample_fb(), Aov::Normal).unwrap();
    let (magic, _, _, _, f) = parse_pfm(&fs::read(&n).unwrap());
    assert_eq!(magic, "PF");
    assert_eq!(&f[..3], &[0.0, 0.0, -1.0]);
}

#[test]
fn exr_float_exact() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.exr");
    let fb = sample_fb();
    write_color(&p, &fb, Encoding::Linear).unwrap();
    let img = image::open(&p).unwrap().to_rgb32f();
    assert_eq!((img.width(), img.height()), (3, 2));
    let got: Vec<Vec3> = img.pixels().map(|p| Vec3::from_array(p.0)).collect();
    assert_eq!(got, fb.color);

    let d = dir.path().join("d.exr");
    write_aov(&d, &fb, Aov::Depth).unwrap();
    let img = image::open(&d).unwrap().to_rgb32f();
    let got: Vec<[f32; 3]> = img.pixels().map(|p| p.0).collect();
    let want: Vec<[f32; 3]> = fb.depth.iter().map(|&v| [v; 3]).collect();
    assert_eq!(got, want);

    let n = dir.path().join("n.exr");
    write_aov(&n, &fb, Aov::Normal).unwrap();
    let img = image::open(&n).unwrap().to_rgb32f();
    let got: Vec<Vec3> = img.pixels().map(|p| Vec3::from_array(p.0)).collect();
    assert_eq!(got, fb.normal);
}

#[test]
fn read_image_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let fb = sample_fb();
    for ext in ["png", "ppm", "pfm", "exr"] {
        let p = dir.path().join(format!("r.{ext}"));
        write_color(&p, &fb, Encoding::Linear).unwrap();
        let (w, h, px) = read_image(&p).unwrap();
        assert_eq!((w, h), (3, 2), "{ext}");
        if ext == "pfm" || ext == "exr" {
            assert_eq!(px, fb.color, "{ext}");
        } else {
            let want: Vec<f32> = LINEAR_BYTES.iter().map(|&b| f32::from(b) / 255.0).collect();
            let got: Vec<f32> = px.iter().flat_map(|c| c.to_array()).collect();
            assert_eq!(got, want, "{ext}");
        }
    }
    let d = dir.path().join("d.pfm");
    write_aov(&d, &fb, Aov::Depth).unwrap();
    let (_, _, px) = read_image(&d).unwrap();
    assert_eq!(px[1], Vec3::splat(2.5));
}

#[test]
fn nan_is_never_written() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nan.png");
    let mut fb = Framebuffer::new(1, 1).unwrap();
    fb.color[0] = Vec3::new(f32::NAN, 0.5, f32::NAN);
    let result = std::panic::catch_unwind(|| write_color(&p, &fb, Encoding::Srgb));
    if cfg!(debug_assertions) {
        // Debug builds assert finiteness; the unwinding write leaves no file at all.
        assert!(result.is_err(), "debug build should assert on NaN");
        assert!(files_in(dir.path()).is_empty());
    } else {
        result.unwrap().unwrap();
        assert_eq!(png_bytes(&p), [0, 188, 0]);
    }
}

#[test]
fn missing_directory_fails_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("no/such/dir/a.png");
    let err = write_color(&p, &sample_fb(), Encoding::Linear).unwrap_err();
    assert!(matches!(err, OutputError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no/such/dir/a.png"), "{err}");
    assert!(files_in(dir.path()).is_empty());
}

fn existing(dir: &Path, name: &str) -> (PathBuf, Vec<u8>) {
    let p = dir.join(name);
    let old = b"precious old contents".to_vec();
    fs::write(&p, &old).unwrap();
    (p, old)
}

#[test]
fn aov_to_8bit_is_an_error_and_keeps_existing_file() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["keep.png", "keep.ppm"] {
        let (p, old) = existing(dir.path(), name);
        let err = write_aov(&p, &sample_fb(), Aov::Depth).unwrap_err();
        assert!(matches!(err, OutputError::AovFormat { .. }), "{err:?}");
        let msg = err.to_string();
        assert!(
            msg.contains(name) && msg.contains(".pfm") && msg.contains("depth"),
            "{msg}"
        );
        assert_eq!(fs::read(&p).unwrap(), old);
    }
    assert_eq!(files_in(dir.path()), ["keep.png", "keep.ppm"]);
}

#[test]
fn aov_of_a_color_only_framebuffer_is_an_error_and_keeps_existing_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut fb = Framebuffer::color_only(3, 2).unwrap();
    fb.color = sample_fb().color;
    for (name, aov) in [("keep.pfm", Aov::Depth), ("keep.exr", Aov::Normal)] {
        let (p, old) = existing(dir.path(), name);
        let err = write_aov(&p, &fb, aov).unwrap_err();
        assert!(matches!(err, OutputError::NoAovs { .. }), "{err:?}");
        let msg = err.to_string();
        assert!(msg.contains(name) && msg.contains(aov.name()), "{msg}");
        assert_eq!(fs::read(&p).unwrap(), old);
    }
    // The colour itself is written as from a full framebuffer.
    let (a, b) = (dir.path().join("a.pfm"), dir.path().join("b.pfm"));
    write_color(&a, &fb, Encoding::Linear).unwrap();
    write_color(&b, &sample_fb(), Encoding::Linear).unwrap();
    assert_eq!(fs::read(&a).unwrap(), fs::read(&b).unwrap());
}

#[test]
fn unknown_extension_names_it_and_the_list() {
    let dir = tempfile::tempdir().unwrap();
    let (p, old) = existing(dir.path(), "keep.tiff");
    let err = write_color(&p, &sample_fb(), Encoding::Linear).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("'.tiff'") && msg.contains(".png, .jpg, .ppm, .pfm, .exr"),
        "{msg}"
    );
    assert!(msg.contains("keep.tiff"), "{msg}");
    assert_eq!(fs::read(&p).unwrap(), old);
    assert_eq!(
        ImageFormat::from_path(Path::new("x.PFM")).unwrap(),
        ImageFormat::Pfm
    );
}

#[test]
fn inconsistent_framebuffer_keeps_existing_file() {
    let dir = tempfile::tempdir().unwrap();
    let (p, old) = existing(dir.path(), "keep.exr");
    let mut fb = sample_fb();
    fb.color.pop();
    assert!(write_color(&p, &fb, Encoding::Linear).is_err());
    assert_eq!(fs::read(&p).unwrap(), old);
    assert_eq!(files_in(dir.path()), ["keep.exr"]);
}

#[test]
fn failure_at_rename_leaves_no_temp_file() {
    // The target is a non-empty directory: the image is fully written to the temporary file,
    // then the rename fails. Nothing may remain but the directory, untouched.
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("out.pfm");
    fs::create_dir(&target).unwrap();
    fs::write(target.join("inside"), b"x").unwrap();
    let err = write_color(&target, &sample_fb(), Encoding::Linear).unwrap_err();
    assert!(err.to_string().contains("out.pfm"), "{err}");
    assert_eq!(files_in(dir.path()), ["out.pfm"]);
    assert_eq!(files_in(&target), ["inside"]);
}

#[test]
fn overwrite_replaces_atomically_without_leftovers() {
    let dir = tempfile::tempdir().unwrap();
    let (p, _) = existing(dir.path(), "img.png");
    write_color(&p, &sample_fb(), Encoding::Linear).unwrap();
    assert_eq!(png_bytes(&p), LINEAR_BYTES);
    assert_eq!(files_in(dir.path()), ["img.png"]);
}

#[test]
fn bytes_are_written_atomically_in_the_targets_directory_and_cleaned_up_on_failure() {
    use whitted_render::output::write_bytes_atomic;
    let dir = tempfile::tempdir().unwrap();
    // Replaces an existing file, leaving nothing else.
    let (p, _) = existing(dir.path(), "stats.json");
    write_bytes_atomic(&p, b"{\"new\": 1}").unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"{\"new\": 1}");
    assert_eq!(files_in(dir.path()), ["stats.json"]);
    // A missing directory: an I/O error naming the file, and nothing created.
    let missing = dir.path().join("no/such/dir/a.csv");
    let err = write_bytes_atomic(&missing, b"x").unwrap_err();
    assert!(matches!(err, OutputError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no/such/dir/a.csv"), "{err}");
    // The rename fails (the target is a non-empty directory): the temporary file, made in the
    // target's directory, is removed again.
    let target = dir.path().join("out.svg");
    fs::create_dir(&target).unwrap();
    fs::write(target.join("inside"), b"x").unwrap();
    let err = write_bytes_atomic(&target, b"<svg/>").unwrap_err();
    assert!(err.to_string().contains("out.svg"), "{err}");
    assert_eq!(files_in(dir.path()), ["out.svg", "stats.json"]);
    assert_eq!(files_in(&target), ["inside"]);
}
