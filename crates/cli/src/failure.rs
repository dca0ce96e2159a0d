//! Errors of the binary and their exit codes: 2 for bad input, 130 when interrupted (Ctrl-C,
//! as a shell reports SIGINT), 1 for anything else: what a scheduler needs to decide whether a
//! retry can help.

use std::fmt;

/// Which exit code a failure earns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The user's input (scene, arguments, paths) is wrong: exit code 2.
    BadInput,
    /// Something else failed (I/O, resources): exit code 1.
    Failed,
    /// Ctrl-C stopped the work before any output was written: exit code 130.
    Interrupted,
}

/// The exit code of an interrupted run (128 + SIGINT).
pub const EXIT_INTERRUPTED: i32 = 130;

/// The failure of a run stopped by Ctrl-C.
pub fn interrupted() -> Failure {
    Failure {
        kind: Kind::Interrupted,
        error: anyhow::anyhow!("interrupted; no image written"),
    }
}

/// A flag that the first Ctrl-C raises (the render stops at its next chunk of rays and writes
/// nothing); a second Ctrl-C exits at once with [`EXIT_INTERRUPTED`]. SIGTERM and SIGHUP do
/// the same (ctrlc's `termination` feature): a scheduler preempting a task sends SIGTERM, and
/// exit 130 tells it the task was interrupted, not broken. Best effort: without a
/// handler Ctrl-C still kills the process, and the atomic writes still leave no partial file.
pub fn cancel_on_ctrl_c() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let cancel = std::sync::Arc::new(AtomicBool::new(false));
    let flag = std::sync::Arc::clone(&cancel);
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(EXIT_INTERRUPTED);
        }
    });
    cancel
}

/// An error with its exit code.
#[derive(Debug)]
pub struct Failure {
    /// Which exit code.
    pub kind: Kind,
    /// What went wrong.
    pub error: anyhow::Error,
}

impl Failure {
    /// The exit code for this failure.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            Kind::BadInput => 2,
            Kind::Failed => 1,
            Kind::Interrupted => EXIT_INTERRUPTED,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // One line: the chain of causes joined, most general first.
        write!(f, "{:#}", self.error)
    }
}

/// Marks a result's error as bad input or as a failure.
pub trait Classify<T> {
    /// The user's fault: exit code 2.
    fn bad_input(self) -> Result<T, Failure>;
    /// Not the user's fault: exit code 1.
    fn failed(self) -> Result<T, Failure>;
}

impl<T, E: Into<anyhow::Error>> Classify<T> for Result<T, E> {
    fn bad_input(self) -> Result<T, Failure> {
        self.map_err(|e| Failure {
            kind: Kind::BadInput,
            error: e.into(),
        })
    }
    fn failed(self) -> Result<T, Failure> {
        self.map_err(|e| Failure {
            kind: Kind::Failed,
            error: e.into(),
        })
    }
}

/// A bad-input failure from a message.
pub fn bad_input(message: impl fmt::Display) -> Failure {
    Failure {
        kind: Kind::BadInput,
        error: anyhow::anyhow!("{message}"),
    }
}
