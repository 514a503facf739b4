//! `cvdt quality MESH [--json | --markdown] [--size H | --case FILE.ron]`:
//! the rows of Du–Wang 2003 Tables I–III (plus vertices and dihedral
//! extremes) for an existing tetrahedral mesh, and with a sizing field how
//! closely the mesh follows it (`edge_h_volume`, `edge_h_surface`: mean
//! edge length over H). Tetrahedra may have either orientation: Q and the
//! dihedral angles do not depend on it.

use std::path::{Path, PathBuf};

use clap::Args;
use cvdt_quality::{tets_stats, Stats, Table};
use cvdt_sizing::SizingField;

use crate::error::CliError;
use crate::input::read_tets;

/// Arguments of `cvdt quality`.
#[derive(Debug, Clone, Args)]
pub struct QualityArgs {
    /// Tetrahedral mesh: Medit .mesh, Gmsh .msh (MSH 4.1 or 2.2, ASCII or binary), or TetGen .node
    /// with its .ele (.vtu is written by cvdt but not read).
    #[arg(value_name = "MESH")]
    pub mesh: PathBuf,
    /// Print the statistics as one JSON object (the --stats-json schema).
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print the table as markdown instead of aligned text.
    #[arg(long)]
    pub markdown: bool,
    /// Also measure how the mesh follows a constant size H: mean length of
    /// the volume and of the surface edges over H (rows edge_h_volume,
    /// edge_h_surface).
    #[arg(long, value_name = "H", value_parser = crate::cmd_mesh::positive_f64, conflicts_with = "case", allow_hyphen_values = true)]
    pub size: Option<f64>,
    /// Like --size, with the closed-form sizing field of a .ron case file
    /// (constant or analytic; per-vertex sizes need the surface and are
    /// refused).
    #[arg(long, value_name = "FILE.ron")]
    pub case: Option<PathBuf>,
}

/// Statistics of a mesh read already.
fn stats_of(path: &Path, input: &crate::input::Tets) -> Result<Stats, CliError> {
    tets_stats(&input.points, &input.tets).map_err(|e| CliError::bad_input(path, e))
}

/// Why a case whose sizing is `what` (per-vertex sizes) is refused.
fn per_vertex_refused(what: &str) -> String {
    format!(
        "the case's sizing is {what}, not in closed form (constant or analytic): cvdt mesh interpolates such \
         sizes over the boundary tetrahedralization of the case's surface, which cvdt quality does not build: \
         use --size"
    )
}

/// The sizing field asked for by `--size` or `--case`, if any.
fn sizing(args: &QualityArgs) -> Result<Option<SizingField>, CliError> {
    if let Some(h) = args.size {
        return Ok(Some(SizingField::Constant(h)));
    }
    let Some(path) = &args.case else {
        return Ok(None);
    };
    let (input, config) =
        cvdt_pipeline::case::load(path).map_err(|e| crate::cmd_mesh::case_error(path, e))?;
    // `case::load` turns `PerVertex(FILE.sol)` into the input's point sizes
    // and leaves no `sizing`: that case does give a field, not in closed form.
    if input.point_sizes.is_some() {
        let sol = std::fs::read_to_string(path)
            .ok()
            .and_then(|text| cvdt_pipeline::case::parse(&text, path).ok())
            .and_then(|case| match case.config.sizing {
                Some(cvdt_sizing::SizingSpec::PerVertex(sol)) => Some(format!(" ({})", sol.display())),
                _ => None,
            })
            .unwrap_or_default();
        return Err(CliError::bad_input(
            path,
            per_vertex_refused(&format!("per-vertex sizes{sol}")),
        ));
    }
    let field = match config.sizing.as_ref() {
        None => return Err(CliError::bad_input(
            path,
            "the case gives no sizing field (cvdt mesh would size by the surface's own edges): use --size",
        )),
        Some(spec) => spec
            .closed_form()
            .ok_or_else(|| CliError::bad_input(path, per_vertex_refused("per-vertex sizes (Values)")))?,
    };
    // With a gradation limit, the field cvdt mesh uses for this case.
    cvdt_pipeline::graded_sizing(field, config.gradation, &input.points)
        .map(Some)
        .map_err(|e| CliError::bad_input(path, e))
}

/// Run `cvdt quality`: print the table (or JSON) on stdout.
pub fn run(args: &QualityArgs) -> Result<(), CliError> {
    let field = sizing(args)?;
    let input = read_tets(&args.mesh)?;
    let mut stats = stats_of(&args.mesh, &input)?;
    if let Some(field) = field {
        // Surface edges: the file's triangles and the faces of one
        // tetrahedron only (the boundary, when the file lists no faces).
        let mut faces: Vec<[u32; 3]> = input
            .tets
            .iter()
            .flat_map(|t| {
                [
                    [t[1], t[2], t[3]],
                    [t[0], t[2], t[3]],
                    [t[0], t[1], t[3]],
                    [t[0], t[1], t[2]],
                ]
            })
            .map(|mut f| {
                f.sort_unstable();
                f
            })
            .collect();
        faces.sort_unstable();
        let mut boundary: Vec<[u32; 3]> = faces
            .chunk_by(|a, b| a == b)
            .filter(|run| run.len() == 1)
            .map(|run| run[0])
            .collect();
        boundary.extend_from_slice(&input.triangles);
        let c = cvdt_pipeline::conformity(&input.points, &input.tets, &boundary, &field);
        for (key, value) in [("edge_h_volume", c.volume), ("edge_h_surface", c.surface)] {
            if value.is_finite() {
                stats.set_extra(key, value);
            }
        }
    }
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
    crate::error::print(&out)
}
