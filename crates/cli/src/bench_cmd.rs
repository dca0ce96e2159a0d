//! `whitted bench`: BVH traversal throughput, and run time against error.

use crate::failure::{bad_input, Failure};
use clap::Args;

/// `whitted bench ...`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Which benchmark.
    pub which: String,
}

/// Runs `whitted bench`.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    Err(bad_input(format!("unknown benchmark {:?}", args.which)))
}
