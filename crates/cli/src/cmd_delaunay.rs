//! `cvdt delaunay POINTS [-o OUT] [--stats-json FILE]`: the Delaunay
//! tetrahedralization of a point set (TetGen .node or .xyz), with the
//! arguments of DESIGN.md's command-line contract. The handler is not built
//! yet: it fails with exit status 3.

use std::path::PathBuf;

use clap::Args;

use crate::error::CliError;

/// Arguments of `cvdt delaunay`.
#[derive(Debug, Clone, Args)]
pub struct DelaunayArgs {
    /// Point set: .node (TetGen) or .xyz (x y z per line).
    #[arg(value_name = "POINTS")]
    pub points: PathBuf,
    /// Output mesh; its extension picks the format (.mesh .msh .vtu .node).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Write { "points", "duplicates", "tets", "seconds" } as JSON
    /// (seconds: the kernel alone, no file I/O).
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
}

/// Run `cvdt delaunay`.
pub fn run(args: &DelaunayArgs) -> Result<(), CliError> {
    crate::cmd_mesh::check_outputs(args.output.as_deref(), args.stats_json.as_deref())?;
    Err(CliError::not_implemented("`cvdt delaunay`"))
}
