//! `whitted compare`: one scene rendered two ways, or two images, with error metrics.

use crate::failure::{bad_input, Failure};
use clap::Args;
use std::path::PathBuf;

/// `whitted compare SCENE | IMG1 IMG2`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A scene, or two images.
    #[arg(num_args = 1..=2, required = true)]
    pub inputs: Vec<PathBuf>,
}

/// Runs `whitted compare`.
pub fn run(args: &CompareArgs) -> Result<(), Failure> {
    Err(bad_input(format!("compare is not implemented yet ({} inputs)", args.inputs.len())))
}
