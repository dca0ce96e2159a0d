//! Ctrl-C stops a render at the next chunk of rays, writes nothing, and exits 130 (as a shell
//! reports SIGINT, so a scheduler can tell an interruption from a failure); a second Ctrl-C
//! exits at once. SIGTERM, what a scheduler sends a task it preempts, does the same.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// A render of the default scene that would take many minutes.
fn long_render(dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args([
            "render",
            "--size",
            "4096x4096",
            "--spp",
            "256",
            "--threads",
            "2",
            "-o",
            "out.png",
        ])
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn sigint(child: &Child) {
    signal(child, "-INT");
}

fn signal(child: &Child, which: &str) {
    let ok = Command::new("kill")
        .args([which, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

/// The exit code, polling up to 200 times 50 ms apart (a guard against a hang, not a timing).
fn wait_bounded(mut child: Child) -> Option<i32> {
    for _ in 0..200 {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    panic!("the render did not stop after Ctrl-C");
}

#[test]
fn ctrl_c_stops_the_render_with_exit_130_and_no_image() {
    let dir = tempfile::tempdir().unwrap();
    let child = long_render(dir.path());
    // Time for the scene to load and the handler to be installed (the default scene builds in
    // well under a millisecond); the render itself would run for many minutes.
    std::thread::sleep(Duration::from_millis(1500));
    sigint(&child);
    assert_eq!(wait_bounded(child), Some(130));
    assert!(!dir.path().join("out.png").exists());
}

#[test]
fn a_second_ctrl_c_exits_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let child = long_render(dir.path());
    std::thread::sleep(Duration::from_millis(1500));
    sigint(&child);
    sigint(&child);
    assert_eq!(wait_bounded(child), Some(130));
    assert!(!dir.path().join("out.png").exists());
}

#[test]
fn sigterm_stops_the_render_with_exit_130_and_no_image() {
    let dir = tempfile::tempdir().unwrap();
    let child = long_render(dir.path());
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "-TERM");
    assert_eq!(wait_bounded(child), Some(130));
    assert!(!dir.path().join("out.png").exists());
}
