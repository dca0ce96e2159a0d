//! The `whitted` binary: argument parsing, progress, error reporting. All rendering lives in
//! the library crates; this crate only wires them to a terminal.

#[macro_use]
mod console;

mod args;
mod bench_cmd;
mod bench_error;
mod compare_cmd;
mod compare_modes;
mod failure;
mod frames;
mod merge_cmd;
mod outputs;
mod render_cmd;
mod tile_meta;

#[global_allocator]
static ALLOCATOR: whitted_accel::HugePageAllocator = whitted_accel::HugePageAllocator;

use clap::error::ErrorKind;
use clap::Parser;

fn main() {
    let cli = match args::Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => match error.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => error.exit(),
            _ => {
                // One line, like every other error: clap's lines up to its usage hint (the
                // names of missing arguments follow the first line), joined.
                let text = error.to_string();
                let message: Vec<&str> = text
                    .lines()
                    .map(str::trim)
                    .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more"))
                    .filter(|l| !l.is_empty())
                    .collect();
                let message = match message.join(" ") {
                    m if m.is_empty() => "invalid arguments".to_string(),
                    m => m,
                };
                note!("whitted: {message} (see whitted --help)");
                std::process::exit(2);
            }
        },
    };
    console::deny_warnings(cli.deny_warnings);
    // The BVH build and the loaders work on rayon's global pool, outside the render's own:
    // `--threads` bounds them too. Only fails if the pool already exists, which it cannot here.
    if let Some(n) = cli.command.threads() {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    let result = match cli.command {
        args::Command::Render(args) => render_cmd::run(&args),
        args::Command::Compare(args) => compare_cmd::run(&args),
        args::Command::Bench(args) => bench_cmd::run(&args),
        args::Command::Merge(args) => merge_cmd::run(&args),
    };
    if let Err(failure) = result {
        note!("whitted: error: {failure}");
        std::process::exit(failure.exit_code());
    }
}
