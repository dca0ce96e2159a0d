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
