//! Hostile surroundings and hostile numbers: a closed stdout or stderr, or a full device,
//! never panics the binary (the exit code stays the one its work earned), and every count past
//! its documented bound is exit 2 with one line, before any work or allocation for it.

#[path = "common/cli.rs"]
mod cli;

use cli::{assert_bad_input, stderr, whitted};
use std::path::Path;
use std::process::{Command, Stdio};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_whitted"));
    c.stdin(Stdio::null());
    c
}

/// Runs `whitted ARGS` in `dir` with stdout (or stderr) a pipe whose reader is closed at once.
fn with_closed(dir: &Path, args: &[&str], stdout: bool) -> i32 {
    let mut cmd = bin();
    cmd.args(args).current_dir(dir);
    if stdout {
        cmd.stdout(Stdio::piped()).stderr(Stdio::null());
    } else {
        cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    }
    let mut child = cmd.spawn().unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    child.wait().unwrap().code().expect("exited, not killed")
}

/// Runs `whitted ARGS` in `dir` with stderr writing to /dev/full (every write fails, ENOSPC).
fn with_full_stderr(dir: &Path, args: &[&str]) -> i32 {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    bin()
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::from(full))
        .status()
        .unwrap()
        .code()
        .expect("exited, not killed")
}

fn lit_sphere() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/lit_sphere.toml")
        .display()
        .to_string()
}

#[test]
fn closed_pipes_and_full_devices_keep_the_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let made = whitted(d, &["render", "--size", "16x12", "-q", "-o", "a.png"]);
    assert!(made.status.success(), "{}", stderr(&made));
    std::fs::write(d.join("bad.toml"), "[image]\nwidth = 0\n").unwrap();
    let scene = lit_sphere();
    // stdout closed: the report is lost, the work and its exit code are not.
    assert_eq!(
        with_closed(d, &["compare", "a.png", "a.png", "-q"], true),
        0
    );
    assert_eq!(
        with_closed(d, &["compare", "a.png", "a.png", "--json", "-q"], true),
        0
    );
    let bench = [
        "bench",
        "traversal",
        &scene,
        "--light",
        "1,1,5",
        "--size",
        "16x12",
        "--repeat",
        "1",
        "--json",
    ];
    assert_eq!(with_closed(d, &bench, true), 0);
    // stderr closed or full: bad input is still 2, a good render still 0.
    assert_eq!(with_closed(d, &["render", "bad.toml"], false), 2);
    assert_eq!(with_full_stderr(d, &["render", "bad.toml"]), 2);
    assert_eq!(
        with_full_stderr(d, &["render", "--size", "16x12", "-o", "x.png"]),
        0
    );
    assert!(d.join("x.png").is_file());
    assert_eq!(with_full_stderr(d, &["render", "--no-such-flag"]), 2);
}

#[test]
fn counts_past_their_bounds_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = lit_sphere();
    std::fs::write(d.join("spp.toml"), "[image]\nsamples = 4294967295\n").unwrap();
    std::fs::write(d.join("depth.toml"), "\n[lighting]\nmax_depth = 3500\n").unwrap();
    // A whole polygon of 100,000 vertices: ear clipping it took most of a minute.
    let mut circle = String::from(
        "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 8 8\np 100000\n",
    );
    for i in 0..100_000 {
        let a = i as f64 * std::f64::consts::TAU / 100_000.0;
        circle.push_str(&format!("{:.7} {:.7} 0\n", a.cos(), a.sin()));
    }
    std::fs::write(d.join("circle.nff"), circle).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["render", "--threads", "100000"], "--threads"),
        (
            vec!["render", "--threads", "18446744073709551615"],
            "--threads",
        ),
        (vec!["render", "--threads", "0"], "--threads"),
        (
            vec!["render", "--spp", "4294967295"],
            "--spp must be 1 to 65536",
        ),
        (
            vec!["render", "--max-depth", "3500"],
            "--max-depth must be 1 to 256",
        ),
        (
            vec!["render", "spp.toml"],
            "spp.toml:2: image.samples: must be at most 65536",
        ),
        (
            vec!["render", "depth.toml"],
            "depth.toml:3: lighting.max_depth: must be at most 256",
        ),
        (vec!["compare", &scene, "--threads", "5000"], "--threads"),
        (
            vec!["render", "circle.nff"],
            "circle.nff:8: p: vertex count 100000 exceeds the limit 10000",
        ),
        (
            vec![
                "bench",
                "traversal",
                &scene,
                "--light",
                "1,1,1",
                "--repeat",
                "4294967295",
            ],
            "--repeat must be 1 to 1000",
        ),
        (
            vec!["bench", "error", &scene, "--reference-spp", "4294967295"],
            "--reference-spp must be 1 to 65536",
        ),
        (
            vec!["bench", "error", &scene, "--repeat", "100000"],
            "--repeat must be 1 to 1000",
        ),
    ];
    for (args, expected) in cases {
        assert_bad_input(d, &args, expected);
    }
    assert!(!d.join("whitted.png").exists(), "nothing was rendered");
}

/// Inside a closed mirror (kr = 1, no adaptive cutoff) every ray bounces down to the deepest
/// allowed depth: on rayon's worker threads the recursion fits their stacks.
#[test]
fn a_closed_mirror_renders_at_the_deepest_depth_on_worker_threads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("mirror.toml"),
        "[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, -1]\n\
         [image]\nwidth = 8\nheight = 6\n\
         [lighting]\nmax_depth = 256\nadaptive_threshold = 0\nshadows = false\n\
         [[lights]]\nposition = [0, 0.5, 0, 1]\n\
         [materials.mirror]\ndiffuse = 0.05\nreflectivity = 1\n\
         [[objects]]\nsphere = { center = [0, 0, 0], radius = 2 }\nmaterial = \"mirror\"\n",
    )
    .unwrap();
    let out = whitted(
        d,
        &[
            "render",
            "mirror.toml",
            "--threads",
            "2",
            "-q",
            "-o",
            "m.png",
            "--stats-json",
            "s.json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("s.json")).unwrap()).unwrap();
    // Every eye ray reflects 255 times.
    assert_eq!(stats["rays"]["reflection"], 48 * 255, "{stats}");
}

/// Two nested spheres that reflect and transmit everything (kr = kt = 1, no adaptive cutoff)
/// grow a tree that doubles at every level; at depth 40 the per-sample ray budget
/// (whitted_shade::MAX_TREE_RAYS) bounds it, and the rays it cut are counted.
#[test]
fn a_ray_tree_that_cannot_fade_stops_at_its_budget() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("glass.toml"),
        "[camera]\neye = [0, 0, 4]\nlook_at = [0, 0, 0]\n\
         [image]\nwidth = 6\nheight = 4\n\
         [lighting]\nmax_depth = 40\nadaptive_threshold = 0\nshadows = false\n\
         [materials.glass]\ndiffuse = 0\nreflectivity = 1\ntransparency = 1\nior = 1.5\n\
         [[objects]]\nsphere = { center = [0, 0, 0], radius = 1 }\nmaterial = \"glass\"\n\
         [[objects]]\nsphere = { center = [0, 0, 0], radius = 0.5 }\nmaterial = \"glass\"\n",
    )
    .unwrap();
    let out = whitted(
        d,
        &[
            "render",
            "glass.toml",
            "-q",
            "-o",
            "g.png",
            "--stats-json",
            "s.json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("s.json")).unwrap()).unwrap();
    let rays = &stats["rays"];
    let hits = rays["eye_hits"].as_u64().unwrap();
    let secondary = rays["reflection"].as_u64().unwrap() + rays["refraction"].as_u64().unwrap();
    assert!(hits > 0, "{stats}");
    assert!(secondary <= hits * 1024, "{stats}");
    assert!(rays["budget_cut"].as_u64().unwrap() > 0, "{stats}");
}
