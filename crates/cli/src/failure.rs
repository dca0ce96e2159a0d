//! Errors of the binary and their exit codes: 2 for bad input, 1 for anything else.

use std::fmt;

/// Which exit code a failure earns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The user's input (scene, arguments, paths) is wrong: exit code 2.
    BadInput,
    /// Something else failed (I/O, resources): exit code 1.
    Failed,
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
