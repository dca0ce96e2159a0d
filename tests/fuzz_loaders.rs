//! The loaders cannot be crashed: a mutation fuzzer on stable Rust (cargo-fuzz needs nightly).
//!
//! Seeds are the small files in `tests/fuzz_corpus/` plus the repository's `scenes/*.toml`,
//! `scenes/*.nff` and `scenes/meshes/*.obj`, read at run time. Each input is mutated (byte
//! flips, insertions, deletions, line splices between seeds, number tokens replaced by huge,
//! tiny, negative, NaN and infinite ones, hostile lines such as `p 4000000000`, truncation)
//! and fed to `parse_toml`, `parse_nff` or `load` (OBJ + MTL written to a tempdir). For every
//! input: no panic (caught, the input printed), bounded work (a counting global allocator on
//! the loading thread: at most 256 MiB live and 1 GiB allocated in all), and every rejection
//! is one non-empty line that starts with the file's name. Nothing here measures time: a
//! loader stuck in a loop is caught by a watchdog (the input printed) that a working load,
//! taking milliseconds, never comes near however loaded the machine is.
//!
//! `cargo test` runs the random pass with a fixed seed and a fixed number of inputs, so it
//! does the same work on every run. `WHITTED_FUZZ_SEED` sets another seed (`random`: one
//! drawn from the operating system, printed; `.ci/run` runs such an extra pass) and
//! `WHITTED_FUZZ_ITERATIONS` the number of inputs; a failure prints both. `WHITTED_FUZZ_SAVE`
//! names a directory that receives one input per distinct error class (how
//! `tests/fuzz_corpus/found/` was sampled). `tests/fuzz_corpus/found/` is replayed on every
//! run.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

/// Counts, on each thread, the bytes live and their peak since the last reset, and the bytes
/// and the allocations made in all: the measure of a load's work.
struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
    static ALLOCATED: Cell<u64> = const { Cell::new(0) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// Records a change of `delta` live bytes, of which `fresh` newly allocated.
fn track(delta: isize, fresh: usize) {
    // `try_with`: thread-locals may be gone while a thread shuts down.
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|peak| {
            if now > peak.get() {
                peak.set(now);
            }
        });
    });
    if fresh > 0 {
        let _ = ALLOCATED.try_with(|a| a.set(a.get() + fresh as u64));
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            track(layout.size() as isize, layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        track(-(layout.size() as isize), 0);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            // A reallocation counts as a new allocation of the new size (what a copy costs).
            track(new_size as isize - layout.size() as isize, new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The most bytes one load may hold live at once.
const LIVE_CAP: isize = 256 << 20;
/// The most bytes one load may allocate in all: its work, bounded. The most a load of the
/// fixed-seed pass allocates is 0.7 MiB; the cap leaves room for what other seeds find.
const ALLOCATED_CAP: u64 = 1 << 30;
/// How long the worker may take to answer before its load counts as stuck in a loop. Not a
/// measure of speed: loads of these inputs take milliseconds, so only a loader that never
/// finishes reaches it, on any machine.
const HANG_WATCHDOG: Duration = Duration::from_secs(120);
/// The random pass's seed under `cargo test`.
const FIXED_SEED: u64 = 0x5EED_F022;
/// The random pass's inputs under `cargo test`: about 16 s on an idle 2-core machine.
const DEFAULT_ITERATIONS: u64 = 80_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Toml,
    Nff,
    Obj,
}

/// One input: the main file's text and, for OBJ, the MTL next to it.
#[derive(Clone, Debug)]
struct Input {
    kind: Kind,
    text: Vec<u8>,
    mtl: Option<(String, Vec<u8>)>,
    /// Where the file's relative references (a TOML scene's meshes) resolve.
    dir: PathBuf,
}

/// What one load did.
struct Outcome {
    /// `Ok(())` or the error's text, with the error's file.
    result: Result<(), (String, PathBuf)>,
    /// The work it did.
    work: Work,
}

/// A load's work, as the counting allocator saw it on the loading thread.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Work {
    /// The most bytes it held live at once, beyond what was live before it.
    peak: isize,
    /// The bytes it allocated in all.
    allocated: u64,
    /// The allocations it made.
    allocations: u64,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs one load on the current thread, catching panics and measuring the peak allocation.
fn load_once(input: &Input, dir: &Path) -> Result<Outcome, String> {
    let run = || -> Result<(), whitted_scene::SceneError> {
        match input.kind {
            Kind::Toml => {
                let text = String::from_utf8_lossy(&input.text);
                // Beside its seed, so the mesh references resolve.
                whitted_scene::parse_toml(&text, &dir.join("fuzz.toml")).map(drop)
            }
            Kind::Nff => {
                let text = String::from_utf8_lossy(&input.text);
                whitted_scene::parse_nff(&text, &dir.join("fuzz.nff")).map(drop)
            }
            Kind::Obj => whitted_scene::load(&dir.join("fuzz.obj")).map(drop),
        }
    };
    let before = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(before));
    let (allocated, allocations) = (ALLOCATED.with(Cell::get), ALLOCATIONS.with(Cell::get));
    let result = catch_unwind(AssertUnwindSafe(run));
    let work = Work {
        peak: PEAK.with(Cell::get) - before,
        allocated: ALLOCATED.with(Cell::get) - allocated,
        allocations: ALLOCATIONS.with(Cell::get) - allocations,
    };
    match result {
        Ok(r) => Ok(Outcome {
            result: r.map_err(|e| (e.to_string(), e.file.clone())),
            work,
        }),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(format!("panicked: {msg}"))
        }
    }
}

/// A worker thread that loads inputs one at a time, so a loader stuck in a loop is reported
/// (by the watchdog) rather than hanging the suite.
struct Worker {
    send: mpsc::Sender<(Input, PathBuf)>,
    recv: mpsc::Receiver<Result<Outcome, String>>,
}

impl Worker {
    fn new() -> Worker {
        let (send, inputs) = mpsc::channel::<(Input, PathBuf)>();
        let (results, recv) = mpsc::channel();
        std::thread::spawn(move || {
            for (input, dir) in inputs {
                if results.send(load_once(&input, &dir)).is_err() {
                    break;
                }
            }
        });
        Worker { send, recv }
    }

    /// Checks one input: `Ok` with the load's result (the rejection's message) and its work,
    /// or `Err` describing the failure. The OBJ and MTL are written to `tmp`.
    fn check(&self, input: &Input, tmp: &Path) -> Result<(Result<(), String>, Work), String> {
        let dir = match input.kind {
            Kind::Obj => {
                std::fs::write(tmp.join("fuzz.obj"), &input.text).unwrap();
                if let Some((name, mtl)) = &input.mtl {
                    std::fs::write(tmp.join(name), mtl).unwrap();
                }
                tmp.to_path_buf()
            }
            _ => input.dir.clone(),
        };
        self.send.send((input.clone(), dir.clone())).unwrap();
        let outcome = match self.recv.recv_timeout(HANG_WATCHDOG) {
            Ok(outcome) => outcome?,
            Err(_) => return Err(format!("no answer within {HANG_WATCHDOG:?}: stuck")),
        };
        let work = outcome.work;
        if work.peak > LIVE_CAP {
            return Err(format!("held {} MiB live", work.peak >> 20));
        }
        if work.allocated > ALLOCATED_CAP {
            return Err(format!("allocated {} MiB in all", work.allocated >> 20));
        }
        let result = match outcome.result {
            Ok(()) => Ok(()),
            Err((message, file)) => {
                check_message(&message, &file, &dir, input)?;
                Err(message)
            }
        };
        Ok((result, work))
    }
}

/// A rejection is one non-empty line starting with the name of a file in `dir` (the scene,
/// OBJ or MTL, or a mesh the scene names), or of a file the input names by its absolute
/// path (an OBJ's `mtllib /elsewhere.mtl`).
fn check_message(message: &str, file: &Path, dir: &Path, input: &Input) -> Result<(), String> {
    // Control characters in a file name are written escaped (`\r`), so the line stays one line.
    let named: String = file
        .display()
        .to_string()
        .chars()
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    if message.trim().is_empty() || message.contains('\n') || message.contains('\r') {
        return Err(format!("error is not one non-empty line: {message:?}"));
    }
    if named.is_empty() || !message.starts_with(&named) || message.len() <= named.len() + 2 {
        return Err(format!("error does not start with its file: {message:?}"));
    }
    // Paths in the message are the ones the loader was given (or relative to them), or
    // spelled out in the input itself.
    let path = file.as_os_str().as_encoded_bytes();
    let spelled_out = |text: &[u8]| text.windows(path.len()).any(|w| w == path);
    let named_by_input =
        spelled_out(&input.text) || input.mtl.as_ref().is_some_and(|(_, m)| spelled_out(m));
    if file.is_absolute() && !file.starts_with(dir) && !file.starts_with(root()) && !named_by_input
    {
        return Err(format!(
            "error names an unexpected file {named}: {message:?}"
        ));
    }
    Ok(())
}

fn describe(input: &Input) -> String {
    let show = |b: &[u8]| {
        let s = String::from_utf8_lossy(b);
        if s.len() > 4000 {
            format!(
                "{}... ({} bytes)",
                &s[..s.floor_char_boundary_compat(4000)],
                s.len()
            )
        } else {
            s.into_owned()
        }
    };
    let mut out = format!("{:?} input:\n---\n{}\n---", input.kind, show(&input.text));
    if let Some((name, mtl)) = &input.mtl {
        out += &format!("\n{name}:\n---\n{}\n---", show(mtl));
    }
    out
}

trait FloorBoundary {
    fn floor_char_boundary_compat(&self, at: usize) -> usize;
}

impl FloorBoundary for str {
    fn floor_char_boundary_compat(&self, mut at: usize) -> usize {
        while !self.is_char_boundary(at) {
            at -= 1;
        }
        at
    }
}

/// The seeds: the corpus's own files and the repository's scenes.
fn seeds() -> Vec<Input> {
    let mut out = Vec::new();
    let read_dir = |dir: PathBuf, out: &mut Vec<Input>| {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for path in entries {
            if let Some(input) = input_from(&path) {
                out.push(input);
            }
        }
    };
    read_dir(root().join("tests/fuzz_corpus"), &mut out);
    read_dir(root().join("scenes"), &mut out);
    read_dir(root().join("scenes/meshes"), &mut out);
    out
}

/// An input from a file, by extension; an OBJ takes the MTL its `mtllib` names, if it exists.
fn input_from(path: &Path) -> Option<Input> {
    let kind = match path.extension()?.to_str()? {
        "toml" => Kind::Toml,
        "nff" => Kind::Nff,
        "obj" => Kind::Obj,
        _ => return None,
    };
    let text = std::fs::read(path).unwrap();
    let mtl = (kind == Kind::Obj)
        .then(|| {
            let s = String::from_utf8_lossy(&text);
            let name = s
                .lines()
                .find_map(|l| l.trim().strip_prefix("mtllib "))?
                .trim()
                .to_string();
            let bytes = std::fs::read(path.with_file_name(&name)).ok()?;
            Some((name, bytes))
        })
        .flatten();
    let dir = path.parent().unwrap().to_path_buf();
    Some(Input {
        kind,
        text,
        mtl,
        dir,
    })
}

const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "1e39",
    "-1e39",
    "3.4028235e38",
    "1e-45",
    "1e-400",
    "1e308",
    "4000000000",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "-2147483649",
    "9999999999999999999999999",
    "0x10",
    "1.2.3",
    "65536",
    "100000",
    "1e6",
    "0.5",
    "\"\"",
    "[]",
    "[1, 2]",
    "{}",
    "true",
];

const LINES: &[&str] = &[
    "p 4000000000",
    "pp 4000000000",
    "p 3",
    "resolution 100000 100000",
    "resolution 65535 65535",
    "resolution 0 0",
    "s 0 0 0 0",
    "c 0 0 0 0 0 0 0 0",
    "v",
    "f 1 2 4000000000",
    "f 1 2 -4000000000",
    "f 1 1 1",
    "f",
    "v nan nan nan",
    "vn 0 0 0",
    "vt inf",
    "mtllib nowhere.mtl",
    "mtllib ../../../../etc/passwd",
    "usemtl missing",
    "newmtl",
    "Kd",
    "Ka 1",
    "Ns -1",
    "illum 99",
    "width = 100000",
    "height = 100000",
    "width = 65535\nheight = 65535",
    "samples = 4294967295",
    "max_depth = 4294967295",
    "[image]",
    "[camera]",
    "[lighting]",
    "[[lights]]",
    "[[objects]]",
    "[materials.x]",
    "sphere = { center = [0, 0, 0], radius = 1 }",
    "mesh = \"meshes/uv_sphere.obj\"",
    "mesh = \"does_not_exist.obj\"",
    "mesh = \"\"",
    "mesh = \"meshes\"",
    "scale = 0",
    "rotate = [1e39, 0, 0]",
    "translate = [nan, 0, 0]",
    "spot_cutoff = 90.0000001",
    "spot_exponent = 128",
    "attenuation = [0, 0, 0]",
    "position = [0, 0, 0, 0]",
    "fov_y = 180",
    "\u{0}",
    "\u{feff}",
    "\"\\u{110000}\"",
];

/// One random mutation of `text`, using `other` for splices.
fn mutate(text: &[u8], other: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut t = text.to_vec();
    match rng.below(9) {
        0 if !t.is_empty() => {
            // Flip bits of a few bytes.
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(t.len());
                t[i] ^= 1 << rng.below(8);
            }
        }
        1 => {
            // Insert random bytes (mostly printable).
            let at = rng.below(t.len() + 1);
            let n = 1 + rng.below(8);
            let bytes: Vec<u8> = (0..n)
                .map(|_| {
                    if rng.below(4) == 0 {
                        rng.u64() as u8
                    } else {
                        *rng.pick(b" \n\t-+.0123456789e#[]{}=\",/abcfnpsv")
                    }
                })
                .collect();
            t.splice(at..at, bytes);
        }
        2 if !t.is_empty() => {
            // Delete a range.
            let a = rng.below(t.len());
            let b = (a + 1 + rng.below(64)).min(t.len());
            t.drain(a..b);
        }
        3 => {
            // Replace a number-like token with a hostile one.
            let s = String::from_utf8_lossy(&t).into_owned();
            let spans: Vec<(usize, usize)> = token_spans(&s)
                .into_iter()
                .filter(|&(a, b)| s[a..b].bytes().any(|c| c.is_ascii_digit()))
                .collect();
            if spans.is_empty() {
                return t;
            }
            let (a, b) = *rng.pick(&spans);
            let mut out = s[..a].to_string();
            out += *rng.pick(NUMBERS);
            out += &s[b..];
            t = out.into_bytes();
        }
        4 => {
            // Insert a hostile line at a line boundary.
            let s = String::from_utf8_lossy(&t).into_owned();
            let lines: Vec<&str> = s.split('\n').collect();
            let at = rng.below(lines.len() + 1);
            let mut out: Vec<&str> = lines[..at].to_vec();
            out.push(*rng.pick(LINES));
            out.extend_from_slice(&lines[at..]);
            t = out.join("\n").into_bytes();
        }
        5 => {
            // Splice lines from another seed.
            let s = String::from_utf8_lossy(&t).into_owned();
            let o = String::from_utf8_lossy(other).into_owned();
            let mine: Vec<&str> = s.split('\n').collect();
            let theirs: Vec<&str> = o.split('\n').collect();
            let at = rng.below(mine.len() + 1);
            let from = rng.below(theirs.len());
            let to = (from + 1 + rng.below(8)).min(theirs.len());
            let mut out: Vec<&str> = mine[..at].to_vec();
            out.extend_from_slice(&theirs[from..to]);
            out.extend_from_slice(&mine[at..]);
            t = out.join("\n").into_bytes();
        }
        6 => {
            // Duplicate or swap lines.
            let s = String::from_utf8_lossy(&t).into_owned();
            let mut lines: Vec<String> = s.split('\n').map(str::to_string).collect();
            let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
            if rng.below(2) == 0 {
                let l = lines[a].clone();
                lines.insert(b, l);
            } else {
                lines.swap(a, b);
            }
            t = lines.join("\n").into_bytes();
        }
        7 => {
            // Truncate.
            let at = rng.below(t.len() + 1);
            t.truncate(at);
        }
        _ => {
            // Delete a whole line.
            let s = String::from_utf8_lossy(&t).into_owned();
            let mut lines: Vec<&str> = s.split('\n').collect();
            if !lines.is_empty() {
                lines.remove(rng.below(lines.len()));
            }
            t = lines.join("\n").into_bytes();
        }
    }
    t
}

/// Byte spans of the whitespace-, comma- and bracket-separated tokens.
fn token_spans(s: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in s.char_indices() {
        let sep = c.is_whitespace() || ",[]{}=/".contains(c);
        match (sep, start) {
            (true, Some(a)) => {
                out.push((a, i));
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    if let Some(a) = start {
        out.push((a, s.len()));
    }
    out
}

/// An error's class: the message with numbers, quoted text and paths removed.
fn error_class(kind: Kind, message: &str) -> String {
    let body = message.split_once(": ").map_or(message, |(_, rest)| rest);
    let mut class = format!("{kind:?}:");
    let mut quoted = false;
    for c in body.chars() {
        if c == '\'' || c == '"' || c == '`' {
            quoted = !quoted;
            continue;
        }
        if quoted || c.is_ascii_digit() || c == '.' || c == '-' {
            continue;
        }
        class.push(c);
    }
    class
        .split_whitespace()
        .take(8)
        .collect::<Vec<_>>()
        .join(" ")
}

/// The most bytes one load of a found-corpus file may allocate in all. The files are under
/// 1 KiB and name no mesh that exists, so their loads allocate a few KiB (at most 23 KiB
/// measured): the bound is 40 times that, a bound on work rather than a measurement.
const FOUND_ALLOCATED_CAP: u64 = 1 << 20;

#[test]
fn the_found_corpus_replays_cleanly_within_a_bound_on_work() {
    let tmp = tempfile::tempdir().unwrap();
    let worker = Worker::new();
    let mut dir: Vec<PathBuf> = std::fs::read_dir(root().join("tests/fuzz_corpus/found"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dir.sort();
    let (mut ok, mut rejected) = (0, 0);
    for path in dir {
        let Some(input) = input_from(&path) else {
            continue;
        };
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (result, work) = worker
            .check(&input, tmp.path())
            .unwrap_or_else(|failure| panic!("{name}: {failure}\n{}", describe(&input)));
        match result {
            Ok(()) => ok += 1,
            Err(message) => {
                rejected += 1;
                eprintln!("{name}: {message}");
            }
        }
        eprintln!("  {work:?}");
        assert!(
            work.allocated <= FOUND_ALLOCATED_CAP,
            "{name}: allocated {} bytes in {} allocations",
            work.allocated,
            work.allocations
        );
    }
    eprintln!("found corpus: {ok} loaded, {rejected} rejected cleanly");
    assert!(ok + rejected >= 15);
}

/// The most bytes a loader may allocate before refusing a hostile count or size: what
/// reading a few short lines takes (at most 11 KiB measured), nothing that grows with the
/// count or size.
const REFUSAL_ALLOCATED_CAP: u64 = 64 << 10;

/// The hostile sizes are refused up front: before the loader allocates for them, so the
/// refusal's work does not grow with the count or size asked for.
#[test]
fn huge_counts_and_sizes_are_refused_before_allocating_for_them() {
    let tmp = tempfile::tempdir().unwrap();
    let worker = Worker::new();
    let view = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\n";
    let cases: Vec<(Kind, String)> = vec![
        (
            Kind::Nff,
            format!("{view}resolution 32 32\np 4000000000\n0 0 0\n"),
        ),
        (
            Kind::Nff,
            format!("{view}resolution 32 32\npp 4000000000\n0 0 0 0 0 1\n"),
        ),
        (Kind::Nff, format!("{view}resolution 100000 100000\n")),
        (Kind::Nff, format!("{view}resolution 65535 65535\n")),
        (
            Kind::Toml,
            "[image]\nwidth = 100000\nheight = 100000\n".into(),
        ),
        (
            Kind::Toml,
            "[image]\nwidth = 65535\nheight = 65535\n".into(),
        ),
        (Kind::Toml, "[image]\nwidth = 4294967296\n".into()),
        (
            Kind::Obj,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4000000000\n".into(),
        ),
        (
            Kind::Obj,
            "v 0 0 0\nf 4000000000 4000000001 4000000002\n".into(),
        ),
    ];
    for (kind, text) in cases {
        let input = Input {
            kind,
            text: text.into_bytes(),
            mtl: None,
            dir: tmp.path().to_path_buf(),
        };
        let (result, work) = worker
            .check(&input, tmp.path())
            .unwrap_or_else(|f| panic!("{f}\n{}", describe(&input)));
        let message = result.expect_err(&describe(&input));
        eprintln!("refused after {work:?}: {message}");
        assert!(
            work.allocated <= REFUSAL_ALLOCATED_CAP,
            "{work:?} for {message}"
        );
    }
}

/// The random pass's seed and number of inputs, from the environment (module docs).
fn random_pass_settings() -> (u64, u64) {
    if std::env::var_os("WHITTED_FUZZ_SECONDS").is_some() {
        eprintln!(
            "note: WHITTED_FUZZ_SECONDS is no longer read: the pass is bounded by \
             WHITTED_FUZZ_ITERATIONS, not by time"
        );
    }
    let seed = match std::env::var("WHITTED_FUZZ_SEED") {
        Err(_) => FIXED_SEED,
        Ok(s) if s.trim() == "random" => fastrand::u64(..),
        Ok(s) => s
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("WHITTED_FUZZ_SEED={s:?}: expected a number or random")),
    };
    let iterations = match std::env::var("WHITTED_FUZZ_ITERATIONS") {
        Err(_) => DEFAULT_ITERATIONS,
        Ok(s) => s
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("WHITTED_FUZZ_ITERATIONS={s:?}: expected a number")),
    };
    (seed, iterations)
}

#[test]
fn mutated_scenes_never_crash_hang_or_do_unbounded_work() {
    let (seed, iterations) = random_pass_settings();
    let save = std::env::var_os("WHITTED_FUZZ_SAVE").map(PathBuf::from);
    eprintln!("fuzzing the loaders: WHITTED_FUZZ_SEED={seed} WHITTED_FUZZ_ITERATIONS={iterations}");
    let seeds = seeds();
    assert!(seeds.iter().any(|s| s.kind == Kind::Toml));
    assert!(seeds.iter().any(|s| s.kind == Kind::Nff));
    assert!(seeds.iter().any(|s| s.kind == Kind::Obj && s.mtl.is_some()));
    let tmp = tempfile::tempdir().unwrap();
    let worker = Worker::new();
    let mut rng = Rng::new(seed);
    let mut classes: BTreeMap<String, usize> = BTreeMap::new();
    let mut accepted = 0u64;
    let mut most = Work::default();
    for run in 1..=iterations {
        let base = rng.pick(&seeds).clone();
        let mut input = base.clone();
        // Splice partners of the same kind, so the lines make sense to the loader.
        let same: Vec<&Input> = seeds.iter().filter(|s| s.kind == base.kind).collect();
        for _ in 0..1 + rng.below(4) {
            let other = rng.pick(&same).text.clone();
            if input.mtl.is_some() && rng.below(3) == 0 {
                let (name, mtl) = input.mtl.take().unwrap();
                input.mtl = Some((name, mutate(&mtl, &other, &mut rng)));
            } else {
                input.text = mutate(&input.text, &other, &mut rng);
            }
        }
        match worker.check(&input, tmp.path()) {
            Ok((result, work)) => {
                most.peak = most.peak.max(work.peak);
                most.allocated = most.allocated.max(work.allocated);
                most.allocations = most.allocations.max(work.allocations);
                match result {
                    Ok(()) => accepted += 1,
                    Err(message) => {
                        let class = error_class(input.kind, &message);
                        let count = classes.entry(class.clone()).or_insert(0);
                        *count += 1;
                        if *count == 1 {
                            if let Some(dir) = &save {
                                save_input(dir, &input, classes.len());
                            }
                        }
                    }
                }
            }
            Err(failure) => {
                let dump = std::env::temp_dir().join(format!("whitted-fuzz-{seed}-{run}"));
                save_input(&dump, &input, 0);
                panic!(
                    "{failure} (WHITTED_FUZZ_SEED={seed}, input {run} of \
                     WHITTED_FUZZ_ITERATIONS={iterations}, saved in {})\n{}",
                    dump.display(),
                    describe(&input)
                );
            }
        }
    }
    eprintln!(
        "{iterations} inputs: {accepted} accepted, {} rejected in {} distinct error classes; \
         the most work of one load: {most:?}",
        iterations - accepted,
        classes.len()
    );
    // Both outcomes, or the mutations are too tame or too wild to test much.
    if iterations >= 1000 {
        assert!(accepted > 0 && accepted < iterations, "{accepted} accepted");
    }
}

fn save_input(dir: &Path, input: &Input, n: usize) {
    std::fs::create_dir_all(dir).unwrap();
    let ext = match input.kind {
        Kind::Toml => "toml",
        Kind::Nff => "nff",
        Kind::Obj => "obj",
    };
    let name = format!("class_{n:03}");
    let mut text = input.text.clone();
    if let Some((mtl_name, mtl)) = &input.mtl {
        let own = format!("{name}.mtl");
        std::fs::write(dir.join(&own), mtl).unwrap();
        // Point the copy's mtllib at its own MTL.
        let s = String::from_utf8_lossy(&text).replace(mtl_name.as_str(), &own);
        text = s.into_bytes();
    }
    std::fs::write(dir.join(format!("{name}.{ext}")), text).unwrap();
}
