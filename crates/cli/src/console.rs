//! Writing to the terminal. Text is the program's report, not its result: a closed pipe
//! (`whitted compare ... | head -1`) or a full device (`2>/dev/full`) loses the text and never
//! panics, so the exit code stays the one the work earned (0, or 2 for bad input).

/// `print!` to stdout, ignoring a failed write.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `println!` to stdout, ignoring a failed write.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `eprintln!` to stderr, ignoring a failed write.
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

/// `--deny-warnings` was given.
static DENY_WARNINGS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Makes every later [`show_warnings`] with a warning a bad-input failure.
pub fn deny_warnings(deny: bool) {
    DENY_WARNINGS.store(deny, std::sync::atomic::Ordering::Relaxed);
}

/// Shows a loaded scene's warnings, one line each on stderr; under `--deny-warnings` any
/// warning is then bad input (exit 2).
pub fn show_warnings(warnings: &[whitted_scene::Warning]) -> Result<(), crate::failure::Failure> {
    for warning in warnings {
        note!("whitted: warning: {warning}");
    }
    if !warnings.is_empty() && DENY_WARNINGS.load(std::sync::atomic::Ordering::Relaxed) {
        let n = warnings.len();
        let s = if n == 1 { "" } else { "s" };
        return Err(crate::failure::bad_input(format!(
            "{n} warning{s} and --deny-warnings"
        )));
    }
    Ok(())
}
