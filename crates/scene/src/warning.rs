//! Warnings: what a loader tolerated in a file (a missing MTL or texture, an unknown material,
//! elements it skips), one line each, deduplicated.

use std::fmt;
use std::path::{Path, PathBuf};

/// Something a loader tolerated: the file, the first line it happened on, and what it did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The file the problem is in.
    pub file: PathBuf,
    /// The 1-based line of its first occurrence, where known.
    pub line: Option<usize>,
    /// What was wrong and what the loader did instead.
    pub message: String,
    /// How many more times the same thing happened in the same file.
    pub more: usize,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut located = crate::SceneError::new(&self.file, self.message.clone());
        located.line = self.line;
        write!(f, "{located}")?;
        if self.more > 0 {
            write!(f, " (and {} more)", self.more)?;
        }
        Ok(())
    }
}

/// The warnings of one load, each (file, message) once, at its first line.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Warnings(Vec<Warning>);

impl Warnings {
    /// Records a warning; the same message about the same file again only counts.
    pub fn push(&mut self, file: &Path, line: Option<usize>, message: impl Into<String>) {
        let message = message.into();
        if let Some(w) = self
            .0
            .iter_mut()
            .find(|w| w.file == file && w.message == message)
        {
            w.more += 1;
            return;
        }
        self.0.push(Warning {
            file: file.to_path_buf(),
            line,
            message,
            more: 0,
        });
    }

    /// The warnings, in the order first met.
    pub fn into_vec(self) -> Vec<Warning> {
        self.0
    }
}
