//! Every validation rule, through the binary: a non-zero exit (2), one line on stderr naming
//! the file, the line and the key, and the existing output left byte for byte as it was.

mod common;

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use std::path::Path;

/// A valid scene's tail, appended to cases that test something else.
const SPHERE: &str = "[[objects]]\nsphere = { center = [0, 0, 0], radius = 1 }\n";

/// One case: (name, scene text, extra files, substrings the message must contain).
type Case = (
    &'static str,
    String,
    Vec<(&'static str, &'static str)>,
    Vec<&'static str>,
);

fn cases() -> Vec<Case> {
    let s = |text: &str| format!("{text}{SPHERE}");
    vec![
        ("unknown key", s("[camera]\nfovy = 30\n"), vec![], vec![":2", "fovy"]),
        ("unknown section", s("[lightning]\nambient = 0.1\n"), vec![], vec![":1", "lightning"]),
        ("nan", s("[lighting]\nambient = [nan, 0, 0]\n"), vec![], vec![":2", "ambient"]),
        ("infinity", s("\n[[lights]]\nposition = [1, inf, 0, 0]\n"), vec![], vec![":3", "position"]),
        ("zero width", s("[image]\nwidth = 0\n"), vec![], vec![":2", "width"]),
        ("negative height", s("[image]\nheight = -5\n"), vec![], vec![":2", "height"]),
        ("zero samples", s("[image]\nsamples = 0\n"), vec![], vec![":2", "samples"]),
        ("too large", s("[image]\nwidth = 60000\nheight = 60000\n"), vec![], vec!["too large"]),
        ("fov zero", s("[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov_y = 0\n"), vec![], vec![":4", "fov_y"]),
        ("fov 180", s("[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov_y = 180\n"), vec![], vec![":4", "fov_y"]),
        ("up parallel", s("[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nup = [0, 0, 2]\n"), vec![], vec!["up"]),
        ("eye is look_at", s("[camera]\neye = [1, 2, 3]\nlook_at = [1, 2, 3]\n"), vec![], vec!["eye"]),
        ("attenuation zero", s("[[lights]]\nposition = [0, 0, 1, 1]\nattenuation = [0, 0, 0]\n"), vec![], vec![":3", "attenuation"]),
        ("spot cutoff 95", s("[[lights]]\nposition = [0, 0, 1, 1]\nspot_cutoff = 95\n"), vec![], vec![":3", "spot_cutoff"]),
        ("spot cutoff negative", s("[[lights]]\nposition = [0, 0, 1, 1]\nspot_cutoff = -1\n"), vec![], vec![":3", "spot_cutoff"]),
        ("negative shininess", "[materials.m]\nshininess = -2\n[[objects]]\nsphere = { center = [0, 0, 0], radius = 1 }\nmaterial = \"m\"\n".into(), vec![], vec![":2", "shininess"]),
        ("negative radius", "[[objects]]\nsphere = { center = [0, 0, 0], radius = -1 }\n".into(), vec![], vec![":2", "radius"]),
        ("zero radius", "[[objects]]\nsphere = { center = [0, 0, 0], radius = 0 }\n".into(), vec![], vec![":2", "radius"]),
        ("missing material", "[[objects]]\nsphere = { center = [0, 0, 0], radius = 1 }\nmaterial = \"nope\"\n".into(), vec![], vec![":3", "nope"]),
        ("missing mesh file", "[[objects]]\nmesh = \"missing.obj\"\n".into(), vec![], vec![":2", "missing.obj"]),
        ("mesh without faces", "[[objects]]\nmesh = \"empty.obj\"\n".into(), vec![("empty.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")], vec!["empty.obj", "face"]),
        ("face index out of range", "[[objects]]\nmesh = \"bad.obj\"\n".into(), vec![("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")], vec!["bad.obj"]),
        ("mesh and sphere", "[[objects]]\nmesh = \"m.obj\"\nsphere = { center = [0, 0, 0], radius = 1 }\n".into(), vec![("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")], vec![":1"]),
        ("not toml", "[camera\n".into(), vec![], vec![":1"]),
    ]
}

const KEEP: &[u8] = b"an existing image that must survive";

fn check_rejected(dir: &Path, args: &[&str], expect: &[&str], name: &str) {
    let keep = dir.join("keep.png");
    std::fs::write(&keep, KEEP).unwrap();
    let mut full = args.to_vec();
    full.extend_from_slice(&["-o", keep.to_str().unwrap(), "--quiet"]);
    let out = whitted(dir, &full);
    let err = stderr(&out);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{name}: exit {:?}, stderr {err}",
        out.status.code()
    );
    assert_eq!(err.trim().lines().count(), 1, "{name}: not one line: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    for needle in expect {
        assert!(
            err.contains(needle),
            "{name}: {err:?} does not contain {needle:?}"
        );
    }
    assert_eq!(
        std::fs::read(&keep).unwrap(),
        KEEP,
        "{name}: the existing output changed"
    );
    // Nothing else appeared next to it (no temporary files left behind).
    let names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        names.iter().all(|n| !n.to_string_lossy().contains("tmp")),
        "{name}: leftovers {names:?}"
    );
}

#[test]
fn each_scene_validation_rule_is_a_clear_error_that_touches_nothing() {
    for (name, text, files, expect) in cases() {
        let dir = tempfile::tempdir().unwrap();
        for (file, body) in &files {
            std::fs::write(dir.path().join(file), body).unwrap();
        }
        std::fs::write(dir.path().join("scene.toml"), &text).unwrap();
        let mut expect = expect;
        expect.push("scene.toml");
        if files.iter().any(|(f, _)| expect.contains(f)) {
            // Errors inside a mesh name the mesh; the scene file is named too where the line is.
            expect.retain(|e| *e != "scene.toml");
        }
        check_rejected(dir.path(), &["render", "scene.toml"], &expect, name);
    }
}

#[test]
fn bad_command_line_values_are_rejected_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["render", "--size", "0x10"], "size"),
        (&["render", "--size", "abc"], "size"),
        (&["render", "--fov", "180"], "fov"),
        (&["render", "--fov", "-3"], "fov"),
        (&["render", "--eye", "0,0,0", "--look-at", "0,0,0"], "eye"),
        (&["render", "--up", "0,0,1"], "up"),
        (&["render", "--spp", "0"], "spp"),
        (&["render", "--aov", "depth=d.png"], "aov"),
        (&["render", "--aov", "albedo=d.pfm"], "albedo"),
        (&["render", "no/such/scene.toml"], "no/such/scene.toml"),
        (&["render", "scene.xyz"], "xyz"),
    ];
    std::fs::write(dir.path().join("scene.xyz"), "whatever").unwrap();
    for (args, needle) in cases {
        check_rejected(dir.path(), args, &[needle], &args.join(" "));
    }
}

#[test]
fn an_unknown_output_extension_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let out = whitted(dir.path(), &["render", "-o", "out.tif", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("tif"));
    assert!(!dir.path().join("out.tif").exists());
}

#[test]
fn jpeg_output_decodes_close_to_the_png() {
    // The image crate's decoder reads whitted's JPEG; at quality 95 the embedded scene
    // differs from its PNG by about a level on average.
    let dir = tempfile::tempdir().unwrap();
    for out in ["a.png", "a.jpg"] {
        let run = whitted(dir.path(), &["render", "-q", "--size", "64x48", "-o", out]);
        assert!(run.status.success(), "{}", stderr(&run));
    }
    let png = image::open(dir.path().join("a.png")).unwrap().to_rgb8();
    let jpg = image::open(dir.path().join("a.jpg")).unwrap().to_rgb8();
    assert_eq!(jpg.dimensions(), (64, 48));
    let total: u64 = png
        .as_raw()
        .iter()
        .zip(jpg.as_raw())
        .map(|(&a, &b)| u64::from(a.abs_diff(b)))
        .sum();
    let mean = total as f64 / png.as_raw().len() as f64;
    assert!(mean < 2.0, "mean difference {mean} levels");
}

#[test]
fn a_one_number_mtl_colour_does_not_crash() {
    // tobj 4.0.5 panics on `Kd 0.8`; whitted must read it as grey and render.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.mtl"), "newmtl grey\nKd 0.8\nKa 0.1\n").unwrap();
    std::fs::write(
        dir.path().join("t.obj"),
        "mtllib m.mtl\nusemtl grey\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let out = whitted(
        dir.path(),
        &[
            "render", "t.obj", "-o", "t.png", "--size", "16x16", "--quiet",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(dir.path().join("t.png").exists());
}
