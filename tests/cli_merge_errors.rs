//! `whitted render --tile/--crop` and `whitted merge` end to end: the merged files are the
//! bytes of a one-machine render (PNG, AOV EXRs, alpha PNG) for uniform, adaptive and SPD
//! sampling; a tile render prints one plain line; and every way a set of tiles can be wrong
//! (missing, overlapping, foreign, truncated, not whitted's, lacking a channel) and every bad
//! flag is one line and exit 2.

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use std::path::Path;

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn ok(dir: &Path, args: &[&str]) -> String {
    let out = whitted(dir, args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    stderr(&out)
}

fn same_bytes(dir: &Path, a: &str, b: &str, what: &str) {
    let (x, y) = (
        std::fs::read(dir.join(a)).unwrap(),
        std::fs::read(dir.join(b)).unwrap(),
    );
    assert!(x == y, "{what}: {a} and {b} differ");
}

fn same_pixels(dir: &Path, a: &str, b: &str, what: &str) {
    let read = |name: &str| {
        let (w, h, pixels) = whitted_render::output::read_image(&dir.join(name)).unwrap();
        let bits: Vec<[u32; 3]> = pixels
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        (w, h, bits)
    };
    assert!(
        read(a) == read(b),
        "{what}: {a} and {b} hold different pixels"
    );
}

/// Renders `scene` whole and as `count` tiles with `flags`, merges, and compares the bytes of
/// the PNG and of the depth and normal EXRs.
fn merged_equals_full(scene: &str, flags: &[&str], count: u32) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut full = vec!["render", scene, "-o", "full.png", "-q"];
    full.extend_from_slice(flags);
    full.extend_from_slice(&[
        "--aov",
        "depth=full_depth.exr",
        "--aov",
        "normal=full_normal.pfm",
    ]);
    ok(d, &full);
    let mut tiles = Vec::new();
    for i in 0..count {
        let (spec, name) = (format!("{i}/{count}"), format!("tile_{i}.exr"));
        let mut args = vec!["render", scene, "--tile", &spec, "-o", &name];
        args.extend_from_slice(flags);
        args.extend_from_slice(&["--aov", "depth", "--aov", "normal"]);
        let err = ok(d, &args);
        // One plain line, the kind a scheduler's log keeps.
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!("whitted: tile {i}/{count} (")),
            "{err}"
        );
        assert!(!err.contains('\x1b') && !err.contains('\r'), "{err:?}");
        tiles.push(name);
    }
    let mut merge = vec!["merge"];
    merge.extend(tiles.iter().map(String::as_str));
    merge.extend_from_slice(&[
        "-o",
        "merged.png",
        "--aov",
        "depth=merged_depth.exr",
        "--aov",
        "normal=merged_normal.pfm",
        "-q",
    ]);
    ok(d, &merge);
    let what = format!("{scene} {flags:?}, {count} tiles");
    same_bytes(d, "full.png", "merged.png", &what);
    // EXR blocks may be stored in any order (the exr crate compresses them in parallel), so
    // its pixels are compared, bit for bit.
    same_pixels(d, "full_depth.exr", "merged_depth.exr", &what);
    same_bytes(d, "full_normal.pfm", "merged_normal.pfm", &what);
}

#[test]
fn merged_tiles_are_the_one_machine_files_for_every_sampling_mode() {
    let glass = scene("glass_sphere.toml");
    merged_equals_full(&glass, &["--size", "83x59", "--spp", "4"], 4);
    merged_equals_full(&glass, &["--size", "83x59", "--adaptive", "0.02"], 7);
    merged_equals_full(&glass, &["--size", "83x59", "--encoding", "srgb"], 3);
    // The SPD's 512 x 512 from corner rays, on a cheap scene.
    merged_equals_full(&scene("lit_sphere.toml"), &["--spd"], 16);
}

#[test]
fn crops_that_tile_the_image_merge_and_alpha_travels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = scene("glass_sphere.toml");
    let base = ["--size", "40x30", "--alpha", "-q"];
    let mut full = vec!["render", &s, "-o", "full.png"];
    full.extend_from_slice(&base);
    ok(d, &full);
    for (crop, name) in [
        ("0,0,40,11", "a.exr"),
        ("0,11,17,30", "b.exr"),
        ("17,11,40,30", "c.exr"),
    ] {
        let mut args = vec!["render", &s, "--crop", crop, "-o", name];
        args.extend_from_slice(&base);
        ok(d, &args);
    }
    ok(
        d,
        &[
            "merge",
            "a.exr",
            "b.exr",
            "c.exr",
            "--alpha",
            "-o",
            "merged.png",
            "-q",
        ],
    );
    same_bytes(d, "full.png", "merged.png", "alpha crops");
    // Without --alpha at merge, the colour alone, as render without --alpha writes it.
    ok(
        d,
        &["merge", "a.exr", "b.exr", "c.exr", "-o", "plain.ppm", "-q"],
    );
    let mut plain = vec![
        "render",
        &s,
        "-o",
        "plain_full.ppm",
        "--size",
        "40x30",
        "-q",
    ];
    plain.push("--spp");
    plain.push("1");
    ok(d, &plain);
    same_bytes(d, "plain_full.ppm", "plain.ppm", "crops, colour only");
}

#[test]
fn bad_tiles_and_bad_flags_are_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = scene("lit_sphere.toml");
    for i in 0..4 {
        let (spec, name) = (format!("{i}/4"), format!("t{i}.exr"));
        ok(
            d,
            &[
                "render", &s, "--size", "30x20", "--tile", &spec, "-o", &name, "-q",
            ],
        );
    }
    ok(
        d,
        &[
            "render", &s, "--size", "30x20", "--spp", "4", "--tile", "2/4", "-o", "spp4.exr", "-q",
        ],
    );
    ok(
        d,
        &[
            "render",
            &scene("shadow.toml"),
            "--size",
            "30x20",
            "--tile",
            "2/4",
            "-o",
            "other.exr",
            "-q",
        ],
    );
    ok(
        d,
        &[
            "render",
            &s,
            "--size",
            "30x20",
            "--crop",
            "10,5,20,15",
            "-o",
            "middle.exr",
            "-q",
        ],
    );
    ok(
        d,
        &["render", &s, "--size", "30x20", "-o", "plain.exr", "-q"],
    );
    let bytes = std::fs::read(d.join("t3.exr")).unwrap();
    std::fs::write(d.join("cut.exr"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(d.join("junk.exr"), b"not an exr at all").unwrap();

    let merge = |tiles: &[&str], expected: &str| {
        let mut args = vec!["merge"];
        args.extend_from_slice(tiles);
        args.extend_from_slice(&["-o", "m.png"]);
        assert_bad_input(d, &args, expected);
        assert!(!d.join("m.png").exists(), "{tiles:?} wrote an image");
    };
    merge(
        &["t0.exr", "t1.exr", "t3.exr"],
        "tile 2/4 (0..15, 10..20) is missing",
    );
    merge(
        &["t0.exr", "t1.exr", "t2.exr", "t3.exr", "middle.exr"],
        "overlap",
    );
    merge(
        &["t0.exr", "t1.exr", "spp4.exr", "t3.exr"],
        "spp4.exr is foreign",
    );
    merge(
        &["t0.exr", "t1.exr", "other.exr", "t3.exr"],
        "other.exr is foreign",
    );
    merge(&["t0.exr", "t1.exr", "t2.exr", "cut.exr"], "cut.exr");
    merge(&["t0.exr", "t1.exr", "t2.exr", "junk.exr"], "junk.exr");
    merge(
        &["t0.exr", "plain.exr"],
        "plain.exr: malformed image: not a whitted tile",
    );
    // A gap that is no missing tile number: the first missing pixels.
    merge(&["middle.exr"], "columns 0..30 of row 0 are in no tile");
    assert_bad_input(
        d,
        &[
            "merge",
            "t0.exr",
            "t1.exr",
            "t2.exr",
            "t3.exr",
            "-o",
            "m.png",
            "--aov",
            "depth=d.exr",
        ],
        "t0.exr: carries no depth",
    );
    // The good set merges.
    ok(
        d,
        &[
            "merge", "t0.exr", "t1.exr", "t2.exr", "t3.exr", "-o", "m.png", "-q",
        ],
    );

    let render = |extra: &[&str], expected: &str| {
        let mut args = vec!["render", s.as_str(), "--size", "30x20", "-q"];
        args.extend_from_slice(extra);
        assert_bad_input(d, &args, expected);
    };
    render(&["--tile", "1/4", "-o", "x.png"], "--tile writes an .exr");
    render(&["--tile", "4/4", "-o", "x.exr"], "--tile");
    render(&["--tile", "0/0", "-o", "x.exr"], "--tile");
    render(&["--tile", "0/5000", "-o", "x.exr"], "--tile");
    render(&["--tile", "3", "-o", "x.exr"], "--tile");
    render(
        &["--tile", "0/601", "-o", "x.exr"],
        "--tile 0/601: 601 tiles do not fit a 30x20 image",
    );
    render(&["--crop", "0,0,31,5", "-o", "x.exr"], "--crop 0,0,31,5");
    render(&["--crop", "5,5,5,6", "-o", "x.exr"], "--crop 5,5,5,6");
    render(&["--crop", "1,2,3", "-o", "x.exr"], "--crop");
    render(
        &["--crop", "0,0,1,1", "--tile", "0/2", "-o", "x.exr"],
        "cannot be used with",
    );
    render(
        &["--tile", "0/2", "--aov", "depth=d.exr", "-o", "x.exr"],
        "--aov",
    );
    assert!(!d.join("x.exr").exists());
}
