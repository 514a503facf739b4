//! `cvdt config [--surface PATH]`: print a case file with every option at
//! its default, to start a new case from.

use std::path::PathBuf;

use clap::Args;

use crate::error::CliError;

/// Arguments of `cvdt config`.
#[derive(Debug, Clone, Args)]
pub struct ConfigArgs {
    /// The surface the case names (relative to where the case file will be).
    #[arg(long, value_name = "PATH", default_value = "surface.mesh")]
    pub surface: PathBuf,
}

/// Print the template on stdout.
pub fn run(args: &ConfigArgs) -> Result<(), CliError> {
    crate::error::print(&cvdt_pipeline::case::template(&args.surface))
}
