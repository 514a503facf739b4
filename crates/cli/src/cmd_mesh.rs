//! `cvdt mesh INPUT ...` (and `cvdt` with no arguments, which meshes the
//! built-in cube case): the full Du–Wang 2003 pipeline — initial
//! constrained Delaunay mesh, CCVDT by Lloyd's iteration, local flips —
//! with the arguments of DESIGN.md's command-line contract. The handler is
//! not built yet: it fails with exit status 3.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use crate::error::CliError;

/// The last stage to run (`--until`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Until {
    /// The initial constrained Delaunay mesh (§2).
    Initial,
    /// The constrained centroidal Voronoi–Delaunay triangulation (§3–4).
    Ccvdt,
    /// CCVDT followed by local flips (§5).
    Local,
}

/// Arguments of `cvdt mesh`.
#[derive(Debug, Clone, Args)]
pub struct MeshArgs {
    /// Closed surface: .stl .obj .off .mesh .msh .poly/.smesh, or a .ron case.
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// Output mesh; its extension picks the format (.mesh .msh .vtu .node).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Constant target edge length H.
    #[arg(long, value_name = "H", value_parser = positive_f64, conflicts_with = "sizing")]
    pub size: Option<f64>,
    /// Per-surface-vertex sizes H_B (Medit .sol).
    #[arg(long, value_name = "FILE.sol")]
    pub sizing: Option<PathBuf>,
    /// Stop after this stage.
    #[arg(long, value_enum, default_value_t = Until::Local)]
    pub until: Until,
    /// Also run the LOCAL baseline (Laplacian smoothing + flips) on INITIAL.
    #[arg(long)]
    pub baseline: bool,
    /// Maximum number of Lloyd iterations.
    #[arg(long, value_name = "N")]
    pub lloyd_iters: Option<u32>,
    /// Lloyd stops when the relative displacement D falls below T.
    #[arg(long, value_name = "T", value_parser = positive_f64)]
    pub lloyd_tol: Option<f64>,
    /// Density rho = H^-E (the paper uses E = 5).
    #[arg(long, value_name = "E", value_parser = finite_f64)]
    pub density_exponent: Option<f64>,
    /// Write per-stage statistics as JSON (keys initial, ccvdt, ccvdt_local, local).
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

/// A finite number (for clap).
pub fn finite_f64(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("`{s}` is not finite"))
    }
}

/// A finite number > 0 (for clap).
pub fn positive_f64(s: &str) -> Result<f64, String> {
    let x = finite_f64(s)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("`{s}` is not positive"))
    }
}

/// Output extensions (DESIGN.md: OUT's extension picks the format).
pub const OUTPUT_EXTENSIONS: [&str; 4] = ["mesh", "msh", "vtu", "node"];

/// Cross-argument checks clap cannot express: OUT has a known extension
/// and is not also the `--stats-json` file.
pub fn check_outputs(output: Option<&Path>, stats_json: Option<&Path>) -> Result<(), CliError> {
    if let Some(out) = output {
        let ext = out
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if !OUTPUT_EXTENSIONS.contains(&ext.as_str()) {
            return Err(CliError::Usage(format!(
                "-o {}: unknown output format, expected an extension among .mesh .msh .vtu .node",
                out.display()
            )));
        }
        if stats_json == Some(out) {
            return Err(CliError::Usage(format!(
                "-o and --stats-json both name {}",
                out.display()
            )));
        }
    }
    Ok(())
}

/// Run `cvdt mesh`.
pub fn run(args: &MeshArgs) -> Result<(), CliError> {
    check_outputs(args.output.as_deref(), args.stats_json.as_deref())?;
    Err(CliError::not_implemented("`cvdt mesh`"))
}

/// Run `cvdt` without arguments: mesh the built-in cube case (paper
/// Example 1) and print its table.
pub fn run_builtin() -> Result<(), CliError> {
    Err(CliError::not_implemented("`cvdt` (built-in cube case)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_are_checked_before_running() {
        let p = |s: &'static str| Some(Path::new(s));
        assert!(check_outputs(p("out.vtu"), p("stats.json")).is_ok());
        assert!(check_outputs(None, p("stats.json")).is_ok());
        assert!(check_outputs(p("OUT.MESH"), None).is_ok());
        for (out, stats) in [(p("out.txt"), None), (p("out"), None), (p("a.mesh"), p("a.mesh"))] {
            let e = check_outputs(out, stats).unwrap_err();
            assert_eq!(e.exit_status(), crate::error::EXIT_USAGE, "{e}");
        }
    }

    #[test]
    fn number_parsers_reject_junk() {
        assert_eq!(positive_f64("0.05"), Ok(0.05));
        assert!(positive_f64("0").is_err());
        assert!(positive_f64("-1").is_err());
        assert!(positive_f64("inf").is_err());
        assert!(finite_f64("NaN").is_err());
        assert!(finite_f64("abc").is_err());
        assert_eq!(finite_f64("-2.5"), Ok(-2.5));
    }
}
