//! The one error type of every loader.

use std::fmt;
use std::path::{Path, PathBuf};

/// Why a scene could not be loaded: the file, and where known the 1-based line and the key path
/// (`lights[0].spot_cutoff`), plus a human-readable message.
///
/// Displays as `file:line: key: message`, leaving out the parts that are `None`, e.g.
/// `scenes/foo.toml:12: lights[0].spot_cutoff: must be in [0, 90] or 180, got 95`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SceneError {
    /// The file the problem is in (a scene, OBJ or MTL file).
    pub file: PathBuf,
    /// The 1-based line in `file`, where known.
    pub line: Option<usize>,
    /// The key path (TOML) or statement keyword (OBJ/MTL), where known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl SceneError {
    /// An error about a whole file, with no line or key.
    pub fn new(file: &Path, message: impl Into<String>) -> Self {
        SceneError {
            file: file.to_path_buf(),
            line: None,
            key: None,
            message: message.into(),
        }
    }

    /// Sets the 1-based line.
    pub fn at_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }

    /// Sets the key path.
    pub fn with_key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Every error is one line: control characters from a user's file (a carriage return
        // in an `mtllib` name, say) are written escaped, never raw.
        let one_line = |text: &str| -> String {
            text.chars()
                .flat_map(|c| {
                    if c.is_control() {
                        c.escape_default().collect::<Vec<_>>()
                    } else {
                        vec![c]
                    }
                })
                .collect()
        };
        write!(f, "{}", one_line(&self.file.display().to_string()))?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(key) = &self.key {
            write!(f, ": {}", one_line(key))?;
        }
        write!(f, ": {}", one_line(&self.message))
    }
}

/// The 1-based line holding byte `offset` of `text`.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_from_user_files_are_escaped_so_errors_stay_one_line() {
        // Found by tests/fuzz_loaders.rs: an `mtllib` name with a carriage return in it.
        let err = SceneError {
            file: PathBuf::from("dir/a\rb.mtl"),
            line: Some(3),
            key: Some("k\n".into()),
            message: "cannot read\r\nit".into(),
        };
        let text = err.to_string();
        assert_eq!(text, "dir/a\\rb.mtl:3: k\\n: cannot read\\r\\nit");
        assert_eq!(text.lines().count(), 1);
    }
}
