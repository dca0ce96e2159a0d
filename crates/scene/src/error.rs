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

    /// Sets the key path (quoted as [`quote`] does: a key can be a user's token).
    pub fn with_key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(quote(&key.into()));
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

/// How many characters of a user's token an error quotes: enough to recognise it, never a
/// whole line of someone else's file (a symlink to `/etc/shadow`) or a 10 MB token.
pub(crate) const QUOTE_CHARS: usize = 40;

/// `text` as an error message quotes it: at most [`QUOTE_CHARS`] characters, then `...`.
/// (Control characters are escaped when the error is displayed.)
pub(crate) fn quote(text: &str) -> String {
    match text.char_indices().nth(QUOTE_CHARS) {
        Some((cut, _)) => format!("{}...", &text[..cut]),
        None => text.to_owned(),
    }
}

/// A number as an error message shows it: plain in the usual range, in exponent form past it
/// (1e308 is not printed with 309 digits).
pub(crate) fn show_number(x: f64) -> String {
    if x == 0.0 || (1e-4..1e15).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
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
    fn quotes_keep_forty_characters_and_huge_numbers_an_exponent() {
        let long = "x".repeat(10_000_000);
        assert_eq!(quote(&long), format!("{}...", "x".repeat(40)));
        assert_eq!(quote("short"), "short");
        // Cut on a character boundary, not a byte.
        assert_eq!(quote(&"é".repeat(50)), format!("{}...", "é".repeat(40)));
        assert_eq!(show_number(1e308), "1e308");
        assert_eq!(show_number(-2.5e-20), "-2.5e-20");
        assert_eq!(show_number(0.25), "0.25");
        assert_eq!(show_number(123456.0), "123456");
    }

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
