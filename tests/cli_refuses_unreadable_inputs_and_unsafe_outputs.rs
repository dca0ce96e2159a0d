//! Inputs must be regular files under the size limit, checked before they are opened (a FIFO
//! would block forever, `/dev/zero` never ends); outputs are checked before any work, so a run
//! writes every output or touches none: never an input, never one output over another, never
//! a device or a symlink replaced.

#[path = "common/cli.rs"]
mod cli;

use cli::{assert_bad_input, limited_command, stderr, whitted};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// `whitted ARGS` in `dir`, killed (and the test failed) if it has not exited after 200 polls
/// 50 ms apart: a guard against a hang, not a measure of speed.
fn run_guarded(dir: &Path, args: &[&str]) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    for _ in 0..200 {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            return (status.code().unwrap_or(-1), err);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    panic!("whitted {args:?} hung");
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

#[test]
fn inputs_that_are_not_regular_files_or_too_large_are_refused_unopened() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mkfifo(&d.join("fifo.nff"));
    mkfifo(&d.join("m.mtl"));
    std::fs::write(
        d.join("mesh.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.nff")).unwrap();
    std::fs::create_dir(d.join("dir.toml")).unwrap();
    let sparse = std::fs::File::create(d.join("big.nff")).unwrap();
    sparse.set_len((1 << 30) + 1).unwrap();
    for (args, expected) in [
        (
            vec!["render", "fifo.nff"],
            "fifo.nff: cannot read NFF file: not a regular file",
        ),
        (
            vec!["render", "mesh.obj"],
            "m.mtl: cannot read MTL file: not a regular file",
        ),
        (
            vec!["render", "zero.nff"],
            "zero.nff: cannot read NFF file: not a regular file",
        ),
        (
            vec!["render", "dir.toml"],
            "dir.toml: cannot read scene file: not a regular file",
        ),
        (
            vec!["render", "big.nff"],
            "larger than the 1073741824-byte limit",
        ),
        (vec!["compare", "fifo.nff"], "not a regular file"),
    ] {
        let (code, err) = run_guarded(d, &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn a_byte_order_mark_is_not_part_of_the_first_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Without the mark skipped the first `v` is lost and `f 1 2 3` names a vertex that is not
    // there; the NFF's first token would be an unknown command.
    std::fs::write(
        d.join("t.obj"),
        "\u{feff}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        d.join("t.nff"),
        "\u{feff}v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 8 8\n\
         s 0 0 0 1\n",
    )
    .unwrap();
    for scene in ["t.obj", "t.nff"] {
        let out = whitted(d, &["render", scene, "--size", "8x8", "-q", "-o", "x.png"]);
        assert!(out.status.success(), "{scene}: {}", stderr(&out));
    }
}

#[test]
fn image_headers_of_any_size_are_checked_not_trusted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("huge.pfm"), b"PF\n2147483648 2147483648\n-1\n").unwrap();
    std::fs::write(d.join("empty.pfm"), b"PF\n0 0\n-1\n").unwrap();
    let made = whitted(d, &["render", "--size", "4x4", "-q", "-o", "a.pfm"]);
    assert!(made.status.success(), "{}", stderr(&made));
    for (bad, expected) in [
        ("huge.pfm", "is too large"),
        ("empty.pfm", "at least one pixel"),
    ] {
        let out = whitted(d, &["compare", bad, "a.pfm", "-q"]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains(expected), "{bad}: {err}");
    }
}

#[test]
fn outputs_are_checked_before_the_render_and_touch_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = "[image]\nwidth = 8\nheight = 8\n[[objects]]\nsphere = { radius = 1 }\n\
                 [camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n";
    std::fs::write(d.join("s.toml"), scene).unwrap();
    std::fs::write(d.join("out.png"), b"keep me").unwrap();
    std::fs::write(d.join("target.png"), b"keep me too").unwrap();
    std::os::unix::fs::symlink("target.png", d.join("link.png")).unwrap();
    std::fs::create_dir(d.join("adir")).unwrap();
    let long = format!("{}.png", "n".repeat(300));
    for (args, expected) in [
        (
            vec!["--stats-json", "s.toml"],
            "s.toml: the output would overwrite an input",
        ),
        (
            vec!["-o", "x.pfm", "--aov", "depth=x.pfm"],
            "x.pfm: written twice",
        ),
        (
            vec!["-o", "x.png", "--stats-json", "./x.png"],
            "written twice",
        ),
        (
            vec!["-o", "out.png", "--aov", "depth=nodir/d.pfm"],
            "nodir/d.pfm: no such directory",
        ),
        (
            vec!["-o", "out.png", "--stats-json", "adir"],
            "adir: exists and is not a regular file",
        ),
        (
            vec!["-o", "link.png"],
            "link.png: exists and is not a regular file",
        ),
        (
            vec!["-o", "y.png", "--stats-json", "/dev/null"],
            "/dev/null: exists and is not a regular file",
        ),
        (vec!["-o", long.as_str()], "longer than 255 bytes"),
    ] {
        let mut full = vec!["render", "s.toml", "-q"];
        full.extend(&args);
        assert_bad_input(d, &full, expected);
    }
    assert_eq!(std::fs::read(d.join("s.toml")).unwrap(), scene.as_bytes());
    assert_eq!(std::fs::read(d.join("out.png")).unwrap(), b"keep me");
    assert_eq!(std::fs::read(d.join("target.png")).unwrap(), b"keep me too");
    assert!(!d.join("x.pfm").exists() && !d.join("x.png").exists());
    let names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp")),
        "left behind: {names:?}"
    );
    // `-` sends the JSON to stdout.
    let out = whitted(
        d,
        &[
            "render",
            "s.toml",
            "-q",
            "-o",
            "ok.png",
            "--stats-json",
            "-",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stats: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(stats["image"]["width"], 8);
}

/// An error quotes at most 40 characters of the user's token, and a list by its first few
/// numbers: a 10 MB token or a 200,000-number array gives one short line, not megabytes.
#[test]
fn errors_quote_huge_tokens_and_lists_in_a_short_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let token = "z".repeat(10 << 20);
    std::fs::write(d.join("token.nff"), format!("{token} 1 2 3\n")).unwrap();
    std::fs::write(
        d.join("index.obj"),
        format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/{token} 2 3\n"),
    )
    .unwrap();
    let list: Vec<String> = (0..200_000).map(|i| i.to_string()).collect();
    std::fs::write(
        d.join("list.toml"),
        format!(
            "[camera]\nlook_at = [0, 0, 0]\neye = [{}]\n",
            list.join(", ")
        ),
    )
    .unwrap();
    std::fs::write(
        d.join("big.toml"),
        "[image]\nbackground = [1e308, 0, -1e300]\n",
    )
    .unwrap();
    for (scene, expected) in [
        (
            "token.nff",
            "token.nff:1: zzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzz...: unknown command",
        ),
        (
            "index.obj",
            "malformed index 'zzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzz...'",
        ),
        ("list.toml", "[0, 1, 2, 3, 4, 5, ... (200000 numbers)]"),
        ("big.toml", "out of range, got 1e308"),
    ] {
        let out = whitted(d, &["render", scene]);
        let err = stderr(&out);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{scene}: {}",
            &err[..err.len().min(300)]
        );
        assert!(err.len() < 300, "{scene}: {} bytes", err.len());
        assert!(err.contains(expected), "{scene}: {err}");
    }
}

/// Messages say what is wrong, where: each of these once named no line, the wrong line or a
/// wrong cause.
#[test]
fn messages_name_the_right_line_and_cause() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let files: &[(&str, String)] = &[
        (
            "light.toml",
            "[[lights]]\nposition = [0, 1, 0, 0]\ndiffuse = [-0.5, 0, 0]\n".into(),
        ),
        ("bg.toml", "[image]\nbackground = [-0.5, 0, 0]\n".into()),
        ("amb.toml", "[lighting]\nambient = -0.5\n".into()),
        ("cr.toml", "# a\rb\n".into()),
        ("two.obj", format!("{tri}f 1 2\n")),
        ("vn.obj", format!("{tri}vn 0 0 x\nf 1 2 3\n")),
    ];
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
    for (args, expected) in [
        (
            vec!["render", "light.toml"],
            "light.toml:3: lights[0].diffuse: must not be negative",
        ),
        (
            vec!["render", "bg.toml"],
            "bg.toml:2: image.background: must not be negative",
        ),
        (
            vec!["render", "amb.toml"],
            "amb.toml:2: lighting.ambient: must not be negative",
        ),
        (
            vec!["render", "cr.toml"],
            "cr.toml:1: invalid TOML: a control character",
        ),
        (
            vec!["render", "two.obj"],
            "two.obj:4: f: a face needs at least 3 vertices, got 2",
        ),
        (
            vec!["render", "vn.obj"],
            "vn.obj:4: vn: not a finite number: x",
        ),
        (
            vec!["bench", "traversal"],
            "not provided: --light <X,Y,Z> <SCENE>",
        ),
    ] {
        assert_bad_input(d, &args, expected);
    }
}

/// Valid scenes once refused: a scale of 1e-20 (its f32 product with the others underflowed
/// to 0, "must be non-zero") and a camera 1e20 or 3e38 units from what it looks at ("up must
/// not be parallel": the view's squared length overflowed).
#[test]
fn tiny_scales_and_far_cameras_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let scenes = [
        "[[objects]]\nmesh = \"tri.obj\"\nscale = 1e-20\n",
        "[camera]\neye = [0, 0, 1e20]\nlook_at = [0, 0, 0]\n[[objects]]\nsphere = { radius = 1 }\n",
        "[camera]\neye = [0, 0, 3e38]\nlook_at = [0, 0, 0]\n[[objects]]\nsphere = { radius = 1 }\n",
    ];
    for (i, text) in scenes.iter().enumerate() {
        let name = format!("s{i}.toml");
        std::fs::write(d.join(&name), text).unwrap();
        let out = whitted(d, &["render", &name, "--size", "8x8", "-q", "-o", "x.png"]);
        assert!(out.status.success(), "{text}: {}", stderr(&out));
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_write_that_fails_midway_leaves_every_output_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = "[image]\nwidth = 64\nheight = 64\n[[objects]]\nsphere = { radius = 1 }\n\
                 [camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n";
    std::fs::write(d.join("s.toml"), scene).unwrap();
    for f in [
        "out.png", "d.exr", "n.pfm", "s.json", "big.exr", "big.pfm", "c.png",
    ] {
        std::fs::write(d.join(f), format!("old {f}")).unwrap();
    }
    let before = names(d);
    // A 64 x 64 PNG of a sphere fits in 8 KiB; a float image of it (48 KiB) does not. The
    // PNG is written first, so only staging every output before committing any keeps it.
    let limit = 8 << 10;
    for (args, failing) in [
        (
            vec![
                "render",
                "s.toml",
                "-q",
                "-o",
                "out.png",
                "--aov",
                "depth=d.exr",
            ],
            "d.exr",
        ),
        (
            vec![
                "render",
                "s.toml",
                "-q",
                "-o",
                "out.png",
                "--stats-json",
                "s.json",
                "--aov",
                "normal=n.pfm",
            ],
            "n.pfm",
        ),
        (vec!["render", "s.toml", "-q", "-o", "big.exr"], "big.exr"),
        (vec!["render", "s.toml", "-q", "-o", "big.pfm"], "big.pfm"),
        (
            vec![
                "compare", "s.toml", "-q", "--size", "256x256", "-o", "c.png",
            ],
            "c.png",
        ),
    ] {
        let out = limited_command(d, &args, Some(limit)).output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        // The system's own reason, for the path the user gave (never a temporary file's).
        assert!(
            err.contains(failing) && err.contains("File too large") && !err.contains(".tmp"),
            "{args:?}: {err}"
        );
        assert_eq!(names(d), before, "{args:?} left files behind");
        for f in [
            "out.png", "d.exr", "n.pfm", "s.json", "big.exr", "big.pfm", "c.png",
        ] {
            assert_eq!(
                std::fs::read_to_string(d.join(f)).unwrap(),
                format!("old {f}"),
                "{args:?} touched {f}"
            );
        }
    }
    // Without the limit the same run writes everything.
    let out = whitted(
        d,
        &[
            "render",
            "s.toml",
            "-q",
            "-o",
            "out.png",
            "--aov",
            "depth=d.exr",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_ne!(std::fs::read(d.join("d.exr")).unwrap(), b"old d.exr");
}
