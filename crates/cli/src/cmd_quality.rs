//! `cvdt quality MESH [--json | --markdown]`: the rows of Du–Wang 2003
//! Tables I–III (plus vertices and dihedral extremes) for an existing
//! tetrahedral mesh. Tetrahedra may have either orientation: Q and the
//! dihedral angles do not depend on it.

use std::path::{Path, PathBuf};

use clap::Args;
use cvdt_quality::{tets_stats, Stats, Table};

use crate::error::CliError;
use crate::input::read_tets;

/// Arguments of `cvdt quality`.
#[derive(Debug, Clone, Args)]
pub struct QualityArgs {
    /// Tetrahedral mesh: Medit .mesh, Gmsh .msh 4.1, or TetGen .node with its .ele.
    #[arg(value_name = "MESH")]
    pub mesh: PathBuf,
    /// Print the statistics as one JSON object (the --stats-json schema).
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print the table as markdown instead of aligned text.
    #[arg(long)]
    pub markdown: bool,
}

/// Statistics of the mesh in `path`.
pub fn stats_of_file(path: &Path) -> Result<Stats, CliError> {
    let input = read_tets(path)?;
    tets_stats(&input.points, &input.tets).map_err(|e| CliError::bad_input(path, e))
}

/// Run `cvdt quality`: print the table (or JSON) on stdout.
pub fn run(args: &QualityArgs) -> Result<(), CliError> {
    let stats = stats_of_file(&args.mesh)?;
    let out = if args.json {
        let mut s = stats.to_json();
        s.push('\n');
        s
    } else {
        let name = args
            .mesh
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| args.mesh.display().to_string());
        let table = Table::new().stage(&name, &stats);
        if args.markdown {
            table.to_markdown()
        } else {
            table.to_text()
        }
    };
    print!("{out}");
    Ok(())
}
