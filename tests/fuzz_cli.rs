//! The command line cannot be made to crash, hang, lose a file or leave one behind: a fuzzer
//! over the families the loader fuzzer (`tests/fuzz_loaders.rs`) cannot reach, since they live
//! in the file system and the process: device files, FIFOs, symlinks, directories and huge
//! sparse files as inputs; the same and bad paths (missing directories, directories, devices,
//! symlinks, inputs, duplicates, 300-byte names) as outputs; resource bombs in the counts
//! (`--spp`, `--threads`, `--size`, `--max-depth`); and writes interrupted by a file-size limit
//! (`RLIMIT_FSIZE`, a disk that fills mid-write).
//!
//! Every case runs the binary under an address-space and CPU limit, with a watchdog that
//! fails the test if it has not exited after 200 polls 50 ms apart (a guard against a hang,
//! not a measure of speed). For every case: a normal exit with code 0, 1 or 2 (never a panic,
//! an abort or a signal); a failure says so in exactly one line that names no temporary
//! file; nothing is left behind; a failed run changes no file, and a successful one only its
//! own outputs; the device nodes stay devices.
//!
//! `cargo test` runs a fixed seed and number of cases. `WHITTED_FUZZ_SEED` (a number, or
//! `random`: drawn and printed) and `WHITTED_CLI_FUZZ_CASES` change them; `.ci/run` runs an
//! extra pass with a random seed.

#[path = "common/cli.rs"]
mod cli;
#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

use std::collections::BTreeMap;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

const FIXED_SEED: u64 = 0x5eed_c11f;
const DEFAULT_CASES: usize = 160;

/// One case under [`cli::limited_command`]'s limits, optionally with a file-size limit.
fn run(dir: &Path, args: &[String], file_limit: Option<u64>) -> (Option<i32>, String) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut cmd = cli::limited_command(dir, &args, file_limit);
    cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    // Read stderr on the side so a chatty child never blocks on a full pipe.
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut text);
        text
    });
    for _ in 0..200 {
        if let Some(status) = child.try_wait().unwrap() {
            use std::os::unix::process::ExitStatusExt;
            let text = reader.join().unwrap();
            if let Some(signal) = status.signal() {
                panic!("whitted {args:?} was killed by signal {signal}: {text}");
            }
            return (status.code(), text);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    panic!("whitted {args:?} hung");
}

/// Every regular file in `dir` (not descending) with its contents.
fn snapshot(dir: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let meta = std::fs::symlink_metadata(e.path()).unwrap();
            // Large sparse files and FIFOs are compared by kind, not read.
            let small_file = meta.file_type().is_file() && meta.len() < (1 << 20);
            (name, small_file.then(|| std::fs::read(e.path()).unwrap()))
        })
        .collect()
}

fn setup(dir: &Path) {
    let scene = "[image]\nwidth = 16\nheight = 16\n[[objects]]\nsphere = { radius = 1 }\n\
                 [camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n";
    std::fs::write(dir.join("s.toml"), scene).unwrap();
    std::fs::write(dir.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        dir.join("n.nff"),
        "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 16 16\n\
         l 1 1 1\nf 1 0 0 1 0 0 0 1\ns 0 0 0 1\n",
    )
    .unwrap();
    for (name, v) in [("a.png", 10u8), ("b.png", 120u8)] {
        image::RgbImage::from_pixel(16, 16, image::Rgb([v, 2 * v, 3]))
            .save(dir.join(name))
            .unwrap();
    }
    std::fs::write(dir.join("old.png"), b"keep me").unwrap();
    std::fs::write(dir.join("old.json"), b"keep me too").unwrap();
    for fifo in ["fifo.toml", "fifo.png"] {
        let ok = Command::new("mkfifo").arg(dir.join(fifo)).status().unwrap();
        assert!(ok.success(), "mkfifo");
    }
    std::os::unix::fs::symlink("a.png", dir.join("link.png")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.nff")).unwrap();
    std::fs::create_dir(dir.join("adir")).unwrap();
    std::fs::create_dir(dir.join("adir.png")).unwrap();
    // 2 GiB of nothing: refused by size, never read.
    std::fs::File::create(dir.join("sparse.nff"))
        .unwrap()
        .set_len(2 << 30)
        .unwrap();
}

/// The first `GOOD_*` of each list are valid; a case picks from them most of the time, so
/// that hostile items meet otherwise working command lines.
const GOOD_SCENES: usize = 3;
const GOOD_IMAGES: usize = 2;
const GOOD_OUTPUTS: usize = 10;

const SCENES: &[&str] = &[
    "s.toml",
    "m.obj",
    "n.nff",
    "fifo.toml",
    "zero.nff",
    "sparse.nff",
    "/dev/zero",
    "/dev/urandom",
    "/dev/null",
    "adir",
    "missing.toml",
    "a.png",
];
const IMAGES: &[&str] = &[
    "a.png",
    "b.png",
    "link.png",
    "fifo.png",
    "/dev/zero",
    "adir.png",
    "missing.png",
    "s.toml",
];
const OUTPUTS: &[&str] = &[
    "f_##.png",
    "out.png",
    "out.exr",
    "out.pfm",
    "out.jpg",
    "out.ppm",
    "old.png",
    "old.json",
    "adir/x.png",
    "adir/y.exr",
    "adir",
    "adir.png",
    "nodir/x.png",
    "link.png",
    "fifo.png",
    "/dev/null",
    "/dev/full",
    "s.toml",
    "a.png",
    "out.txt",
    ".",
    "LONG",
];
const COUNTS: &[(&str, &[&str])] = &[
    ("--spp", &["1", "4", "0", "65537", "4294967295", "-1"]),
    (
        "--threads",
        &["1", "2", "0", "1025", "100000", "18446744073709551615"],
    ),
    (
        "--size",
        &[
            "8x8",
            "0x0",
            "100000x100000",
            "65536x65536",
            "4294967296x1",
            "x",
        ],
    ),
    ("--max-depth", &["1", "5", "0", "257", "3500", "4294967295"]),
    // One frame at most: a run of several frames keeps the frames finished before a failure
    // (each all or nothing), which `tests/frames_and_turntable.rs` checks on its own.
    (
        "--frames",
        &["0", "2", "2..1", "x", "1..2:0", "0..99999999"],
    ),
    ("--turntable", &["3", "1", "0", "1000001", "-2", "x"]),
];

/// An item of `list`, from its first `good` with probability 0.75.
fn pick(rng: &mut Rng, list: &[&'static str], good: usize) -> &'static str {
    if rng.chance(0.75) {
        list[rng.below(good)]
    } else {
        list[good + rng.below(list.len() - good)]
    }
}

fn output(rng: &mut Rng) -> String {
    match pick(rng, OUTPUTS, GOOD_OUTPUTS) {
        "LONG" => format!("{}.png", "n".repeat(300)),
        other => other.to_string(),
    }
}

/// One random command line.
fn case(rng: &mut Rng) -> Vec<String> {
    let mut args: Vec<String> = Vec::new();
    if rng.chance(0.25) {
        args.push("compare".into());
        if rng.chance(0.5) {
            args.push(pick(rng, IMAGES, GOOD_IMAGES).to_string());
            args.push(pick(rng, IMAGES, GOOD_IMAGES).to_string());
        } else {
            args.push(pick(rng, SCENES, GOOD_SCENES).to_string());
            if rng.chance(0.5) {
                args.extend(["--size".into(), "8x8".into()]);
            }
        }
        args.extend(["-q".into(), "-o".into(), output(rng)]);
        return args;
    }
    args.extend([
        "render".into(),
        pick(rng, SCENES, GOOD_SCENES).to_string(),
        "-q".into(),
    ]);
    args.extend(["-o".into(), output(rng)]);
    for _ in 0..rng.below(2) + usize::from(rng.chance(0.2)) {
        let name = if rng.chance(0.5) { "depth" } else { "normal" };
        args.extend(["--aov".into(), format!("{name}={}", output(rng))]);
    }
    if rng.chance(0.3) {
        let path = if rng.chance(0.2) {
            "-".into()
        } else {
            output(rng)
        };
        args.extend(["--stats-json".into(), path]);
    }
    // Each list's first two values are valid.
    for &(flag, values) in COUNTS {
        if rng.chance(0.2) {
            args.extend([flag.to_string(), pick(rng, values, 2).to_string()]);
        }
    }
    if args.iter().any(|a| a == "--turntable") && !args.iter().any(|a| a == "--frames") {
        args.extend(["--frames".into(), "1".into()]);
    }
    if rng.chance(0.1) {
        args.push("--resume".into());
    }
    if !args.iter().any(|a| a == "--size") {
        args.extend(["--size".into(), "8x8".into()]);
    }
    args
}

fn settings() -> (u64, usize) {
    let seed = match std::env::var("WHITTED_FUZZ_SEED") {
        Err(_) => FIXED_SEED,
        Ok(s) if s.trim() == "random" => fastrand::u64(..),
        Ok(s) => s
            .trim()
            .parse()
            .expect("WHITTED_FUZZ_SEED: a number or random"),
    };
    let cases = std::env::var("WHITTED_CLI_FUZZ_CASES")
        .map_or(DEFAULT_CASES, |s| s.trim().parse().expect("a number"));
    (seed, cases)
}

#[test]
fn hostile_paths_counts_and_interrupted_writes_never_crash_hang_or_lose_a_file() {
    let (seed, cases) = settings();
    eprintln!("fuzzing the command line: WHITTED_FUZZ_SEED={seed} WHITTED_CLI_FUZZ_CASES={cases}");
    let mut rng = Rng::new(seed);
    let mut outcomes = BTreeMap::new();
    for n in 1..=cases {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        setup(d);
        std::fs::create_dir(d.join("adir").join("keep")).unwrap();
        let args = case(&mut rng);
        // One case in four may write only 100 or 600 bytes per file: a disk that fills in the
        // middle of an output (the small images here are 200 bytes to 3 KiB).
        let file_limit = rng.chance(0.25).then(|| *rng.pick(&[100, 600]));
        let before = snapshot(d);
        let (code, err) = run(d, &args, file_limit);
        let what =
            format!("case {n} (WHITTED_FUZZ_SEED={seed}): whitted {args:?} limit {file_limit:?}");
        assert!(matches!(code, Some(0..=2)), "{what}: exit {code:?}: {err}");
        *outcomes.entry(code.unwrap_or(-1)).or_insert(0) += 1;
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        if code != Some(0) {
            // Warnings may precede the error; the error is the last line, and there is one.
            let errors = lines.iter().filter(|l| !l.contains("warning")).count();
            assert_eq!(errors, 1, "{what}: {err}");
        }
        assert!(
            !err.contains(".tmp") && !err.contains("/proc/self"),
            "{what}: names a temporary file: {err}"
        );
        let after = snapshot(d);
        let leftovers: Vec<&String> = after
            .keys()
            .filter(|k| k.contains(".tmp") || k.starts_with(".whitted"))
            .collect();
        assert!(leftovers.is_empty(), "{what}: left behind {leftovers:?}");
        for (name, contents) in &before {
            let now = after
                .get(name)
                .unwrap_or_else(|| panic!("{what}: {name} vanished"));
            let output = args
                .iter()
                .any(|a| a == name || a.ends_with(&format!("={name}")));
            if code != Some(0) || !output {
                assert_eq!(now, contents, "{what}: changed {name}");
            }
        }
        if code != Some(0) {
            let new: Vec<&String> = after.keys().filter(|k| !before.contains_key(*k)).collect();
            assert!(new.is_empty(), "{what}: a failed run created {new:?}");
        }
        assert!(
            std::fs::symlink_metadata(d.join("link.png"))
                .unwrap()
                .file_type()
                .is_symlink(),
            "{what}: the symlink was replaced"
        );
        for dev in ["/dev/null", "/dev/full", "/dev/zero"] {
            let kind = std::fs::metadata(dev).unwrap().file_type();
            assert!(kind.is_char_device(), "{what}: {dev} is no longer a device");
        }
    }
    eprintln!("{cases} command lines, by exit code: {outcomes:?}");
    // Both outcomes, or the cases are too tame or too wild to test much.
    if cases >= 100 {
        for code in [0, 1, 2] {
            assert!(
                outcomes.get(&code).copied().unwrap_or(0) > 0,
                "{outcomes:?}"
            );
        }
    }
}
