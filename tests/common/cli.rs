//! Running the `whitted` binary from tests.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs `whitted ARGS...` in `dir` with stdin closed.
pub fn whitted(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("the whitted binary runs")
}

/// The address space a hostile-input case may take (a regression that allocates for a huge
/// count fails instead of taking the machine down).
pub const LIMIT_BYTES: u64 = 4 << 30;

/// The CPU seconds a hostile-input case may take (a regression that loops is killed).
pub const LIMIT_CPU_SECONDS: u64 = 20;

/// `whitted ARGS...` in `dir` with stdin closed, to run under `setrlimit`: at most
/// [`LIMIT_BYTES`] of address space and [`LIMIT_CPU_SECONDS`] of CPU time, and, with
/// `file_bytes`, files of at most that size (SIGXFSZ ignored, so a write past it fails with
/// EFBIG as on a full disk instead of killing the process).
pub fn limited_command(dir: &Path, args: &[&str], file_bytes: Option<u64>) -> Command {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_whitted"));
    cmd.args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null());
    // SAFETY: only async-signal-safe calls (setrlimit, signal) between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            let set = |what, value: u64| {
                let limit = libc::rlimit {
                    rlim_cur: value as libc::rlim_t,
                    rlim_max: value as libc::rlim_t,
                };
                if libc::setrlimit(what, &limit) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            };
            set(libc::RLIMIT_AS, LIMIT_BYTES)?;
            set(libc::RLIMIT_CPU, LIMIT_CPU_SECONDS)?;
            if let Some(bytes) = file_bytes {
                set(libc::RLIMIT_FSIZE, bytes)?;
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            }
            Ok(())
        });
    }
    cmd
}

/// [`whitted`] under [`limited_command`]'s address-space and CPU limits.
pub fn whitted_limited(dir: &Path, args: &[&str]) -> Output {
    limited_command(dir, args, None)
        .output()
        .expect("the whitted binary runs")
}

/// Runs `whitted ARGS` in `dir` under [`whitted_limited`]'s limits and checks that it is bad
/// input: exit code 2 and one line on stderr that contains `expected`.
pub fn assert_bad_input(dir: &Path, args: &[&str], expected: &str) {
    let out = whitted_limited(dir, args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(expected), "{args:?}: {err}");
}

/// stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Reads a PFM by hand: (width, height, channels, values with row 0 at the top).
pub fn read_pfm(bytes: &[u8]) -> (usize, usize, usize, Vec<f32>) {
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 {
        while bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        fields.push(String::from_utf8(bytes[start..pos].to_vec()).unwrap());
    }
    pos += 1; // the single whitespace after the scale
    let channels = match fields[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        other => panic!("not a PFM: {other}"),
    };
    let (w, h): (usize, usize) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    let scale: f32 = fields[3].parse().unwrap();
    assert!(scale < 0.0, "whitted writes little-endian PFM");
    let data = &bytes[pos..];
    assert_eq!(data.len(), w * h * channels * 4);
    let mut out = vec![0.0; w * h * channels];
    for row in 0..h {
        // PFM stores the bottom row first.
        let file_row = h - 1 - row;
        for k in 0..w * channels {
            let at = (file_row * w * channels + k) * 4;
            out[row * w * channels + k] = f32::from_le_bytes(data[at..at + 4].try_into().unwrap());
        }
    }
    (w, h, channels, out)
}

/// [`whitted`], also returning the child's peak resident set in bytes (`ru_maxrss` of
/// `wait4`, so other children of the test process do not count).
// The child is reaped by wait4, which std's lint cannot see.
#[allow(clippy::zombie_processes)]
pub fn whitted_peak_rss(dir: &Path, args: &[&str]) -> (Output, u64) {
    use std::os::unix::process::ExitStatusExt;
    let (out_path, err_path) = (dir.join(".whitted-stdout"), dir.join(".whitted-stderr"));
    let child = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .expect("the whitted binary runs");
    let mut status = 0;
    // SAFETY: `rusage` is plain data that wait4 fills; the pid is our own child's.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as libc::pid_t, "wait4 reaps the child");
    let output = Output {
        status: std::process::ExitStatus::from_raw(status),
        stdout: std::fs::read(&out_path).expect("stdout"),
        stderr: std::fs::read(&err_path).expect("stderr"),
    };
    let _ = std::fs::remove_file(out_path);
    let _ = std::fs::remove_file(err_path);
    // Linux reports ru_maxrss in KiB.
    (output, usage.ru_maxrss as u64 * 1024)
}
