//! The data in `../shared/external` beside the repository (the SPD, large models; CI has it,
//! a fresh clone may not). Every test that needs it asks here, so a missing folder is said
//! out loud, never passed silently. `tests/common/mod.rs` re-exports it; the scene crate's
//! tests include this file by `#[path]`.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// `../shared/external/RELATIVE` beside the workspace, when it exists. When it does not,
/// prints `skipped: ../shared/external/RELATIVE not found (WHAT)` and returns `None`. The
/// line goes straight to the process's stderr, past the test harness's capture, so it shows
/// in every `cargo test` run, not only with `--nocapture` or on a failure.
pub fn external(relative: &str, what: &str) -> Option<PathBuf> {
    let path = workspace_root().join("../shared/external").join(relative);
    if path.exists() {
        return Some(path);
    }
    let _ = writeln!(
        std::io::stderr(),
        "skipped: ../shared/external/{relative} not found ({what}; looked for {})",
        path.display()
    );
    None
}

/// The workspace root: the nearest directory at or above the compiling crate's manifest that
/// holds `Cargo.lock`.
fn workspace_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .find(|dir| dir.join("Cargo.lock").is_file())
        .unwrap_or(manifest)
        .to_path_buf()
}
