//! `cvdt mesh INPUT ...` (and `cvdt` with no arguments, which meshes the
//! built-in cube case): the full Du–Wang 2003 pipeline — initial
//! constrained Delaunay mesh, CCVDT by Lloyd's iteration, local flips —
//! with the arguments of DESIGN.md's command-line contract. Nothing is
//! written to OUT or the stats file unless the whole run succeeded.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use cvdt_pipeline::{
    self as pipeline, case, to_volume_mesh, Config, Error as PipelineError, Input, Outcome, Progress, Stage,
};
use cvdt_quality::Table;
use cvdt_sizing::SizingSpec;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::{count, CliError};

/// The last stage to run (`--until`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Until {
    /// The initial constrained Delaunay mesh (§2).
    Initial,
    /// The constrained centroidal Voronoi–Delaunay triangulation (§3–4).
    Ccvdt,
    /// CCVDT, then the local stage: the flips of §5, by default alternated
    /// with Laplacian smoothing and followed by the dihedral-angle clean-up
    /// (a case's `smooth_after_ccvdt: false` and `angles: None` leave the
    /// paper's flips alone).
    Local,
}

/// Arguments of `cvdt mesh`.
#[derive(Debug, Clone, Args)]
pub struct MeshArgs {
    /// Closed surface (.stl .obj .off .mesh, .msh in Gmsh MSH 4.1 or 2.2, ASCII or binary, TetGen
    /// .poly .smesh), or a .ron case file (surface, sizing and options; see fixtures/*.ron, or start one with `cvdt
    /// config`). Polygons (OBJ, OFF, .poly facets, Medit Quadrilaterals) are split into triangles
    /// on their own corners. A shell oriented outwards bounds material, inwards a cavity; in a
    /// TetGen file the facets may be listed in any order, and a shell is a cavity where a volume
    /// hole point lies directly inside it (part 4's region attributes are ignored, with a
    /// warning).
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// Output mesh; its extension picks the format (.mesh .msh .vtu .node;
    /// .node also writes .ele and .face beside it). Without -o nothing is
    /// written: only the quality table is printed.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Constant target edge length H (default: the case's sizing, else at
    /// each surface vertex the harmonic mean of its surface edges' lengths,
    /// which follows the short edges of long thin triangles).
    #[arg(long, value_name = "H", value_parser = positive_f64, conflicts_with = "sizing", allow_hyphen_values = true)]
    pub size: Option<f64>,
    /// Per-surface-vertex sizes H_B (Medit .sol): one value > 0 per vertex of
    /// INPUT, in its vertex order (for an STL, the welded vertices in order of
    /// first appearance); replaces a case's sizing.
    #[arg(long, value_name = "FILE.sol")]
    pub sizing: Option<PathBuf>,
    /// Stop after this stage (default: the case's `until`, else local).
    #[arg(long, value_enum)]
    pub until: Option<Until>,
    /// Also run the paper's LOCAL baseline (Laplacian smoothing + flips) on
    /// the initial mesh: its column ("Local mesh") is printed and its stats
    /// written (key local), but -o writes the last stage of the main run
    /// (--until), never the baseline.
    #[arg(long)]
    pub baseline: bool,
    /// Maximum number of Lloyd iterations (default 200; 0 skips Lloyd).
    #[arg(long, value_name = "N")]
    pub lloyd_iters: Option<u32>,
    /// Lloyd stops when the relative displacement D falls below T (default 1e-5).
    #[arg(long, value_name = "T", value_parser = positive_f64, allow_hyphen_values = true)]
    pub lloyd_tol: Option<f64>,
    /// Keep every surface vertex where it is. Without it surface vertices
    /// move only within flat axis-aligned faces: by §4.3 projection/merge,
    /// when a Lloyd centre comes within 0.25 H of the boundary (stats
    /// lloyd_projected, lloyd_boundary_moved; the paper's three cases: 0),
    /// and, on a refined surface (not --keep-surface), in the
    /// dihedral-angle clean-up (those of faces of one surface id), which
    /// keeps the boundary the same set.
    #[arg(long)]
    pub fixed_boundary: bool,
    /// Mesh the input surface triangles as they are, their vertices kept
    /// in place by the angle clean-up. By default edges longer than 1.6 H
    /// are split and the flat faces around them retriangulated to the
    /// size: new vertices exactly on axis-aligned faces, within rounding of
    /// tilted and curved ones.
    #[arg(long)]
    pub keep_surface: bool,
    /// Lloyd over-relaxation factor in (0, 2): vertices move to z + W (c - z);
    /// default 1.6, 1 is the paper's plain Lloyd.
    #[arg(long, value_name = "W", value_parser = relaxation_f64, allow_hyphen_values = true)]
    pub over_relaxation: Option<f64>,
    /// Limit the growth of the sizing field to G per unit length (e.g. 0.3):
    /// finer elements only where the given size rises faster. The limit is
    /// computed on a grid, so the growth measured along the mesh's edges
    /// (stats key sizing_growth) can pass G a little (within about 1.13 G
    /// along grid diagonals; within a grid cell of the smallest sizes the
    /// field keeps its own slope: paper3 at 0.3 measures 0.38-0.40). A constant or
    /// analytic sizing whose slope is at most G already (a ramp's slope, a
    /// linear field's gradient, the steepest part of a min or max, times any
    /// scale) is used as it is: the same mesh as without --gradation.
    #[arg(long, value_name = "G", value_parser = positive_f64, allow_hyphen_values = true)]
    pub gradation: Option<f64>,
    /// L-BFGS acceleration of Lloyd: secant pairs kept, e.g. 5 (default 0:
    /// plain Lloyd). About 2-3x fewer iterations; F still never rises, but
    /// each iteration also integrates the boundary vertices' cells, which
    /// does not pay where surface vertices far outnumber interior ones.
    #[arg(long, value_name = "M")]
    pub lbfgs: Option<usize>,
    /// Refuse sizes that would need more than N tetrahedra (estimated
    /// before meshing; default 50000000).
    #[arg(long, value_name = "N")]
    pub max_elements: Option<u64>,
    /// Density rho = H^-E (the paper uses E = 5).
    #[arg(long, value_name = "E", value_parser = exponent_f64, allow_hyphen_values = true)]
    pub density_exponent: Option<f64>,
    /// Write per-stage statistics as JSON (keys initial, ccvdt, ccvdt_local,
    /// local); counts (elements, steiner_points, flips_32, ...) are integers,
    /// measurements (q_avg, seconds, lloyd_d, edge_h_volume, ...) floats.
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// No progress display on stderr, and no `wrote OUT` line; warnings and
    /// errors are still printed on stderr, the result table on stdout.
    #[arg(short = 'q', long)]
    pub quiet: bool,
}

/// A density exponent in [0, MAX_DENSITY_EXPONENT] (for clap).
pub fn exponent_f64(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    let max = cvdt_pipeline::MAX_DENSITY_EXPONENT;
    if (0.0..=max).contains(&x) {
        Ok(x)
    } else {
        Err(format!("{s} is not in [0, {max}] (the paper uses 5)"))
    }
}

/// A number in (0, 2) (for clap).
pub fn relaxation_f64(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if x > 0.0 && x < 2.0 {
        Ok(x)
    } else {
        Err(format!("{s} is not in (0, 2)"))
    }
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
        // A .node output also writes its .ele and .face.
        let mut written = vec![out.to_path_buf()];
        if ext == "node" {
            written.extend(["ele", "face"].map(|e| out.with_extension(e)));
        }
        if let Some(same) = stats_json.and_then(|st| written.iter().find(|w| w.as_path() == st)) {
            return Err(CliError::Usage(format!(
                "-o {} and --stats-json both write {}",
                out.display(),
                same.display()
            )));
        }
    }
    Ok(())
}

/// Refuses an output that names a file the run reads (`cvdt mesh a.mesh -o
/// a.mesh` would replace the surface with the result): a usage error, found
/// before anything is read. Paths are compared after resolving `.`, `..` and
/// links, so `./a.mesh` and `sub/../a.mesh` are `a.mesh` too; a `.node`
/// output also writes `.ele` and `.face` beside it.
pub fn check_not_inputs(
    output: Option<&Path>,
    stats_json: Option<&Path>,
    inputs: &[PathBuf],
) -> Result<(), CliError> {
    let mut written: Vec<(&str, PathBuf)> = Vec::new();
    if let Some(out) = output {
        written.push(("-o", out.to_path_buf()));
        if out.extension().is_some_and(|e| e.eq_ignore_ascii_case("node")) {
            written.push(("-o", out.with_extension("ele")));
            written.push(("-o", out.with_extension("face")));
        }
    }
    if let Some(stats) = stats_json {
        written.push(("--stats-json", stats.to_path_buf()));
    }
    for (flag, path) in &written {
        let Ok(target) = std::fs::canonicalize(path) else {
            continue; // not there yet: it cannot be an input
        };
        if let Some(input) = inputs
            .iter()
            .find(|i| std::fs::canonicalize(i).is_ok_and(|i| i == target))
        {
            return Err(CliError::Usage(format!(
                "{flag} {}: this file is an input of the run ({}); writing it would replace it: choose another output file",
                path.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

/// The files a `cvdt mesh` run reads: INPUT, the `--sizing` file, and for a
/// `.ron` case the surface and sizes it names (when it parses).
fn mesh_inputs(args: &MeshArgs) -> Vec<PathBuf> {
    let mut inputs = vec![args.input.clone()];
    inputs.extend(args.sizing.clone());
    let is_case = args
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if is_case {
        if let Some(case) = std::fs::read_to_string(&args.input)
            .ok()
            .and_then(|text| case::parse(&text, &args.input).ok())
        {
            let dir = args.input.parent().unwrap_or(Path::new("."));
            inputs.push(dir.join(&case.surface));
            if let Some(SizingSpec::PerVertex(sol)) = &case.config.sizing {
                inputs.push(dir.join(sol));
            }
        }
    }
    inputs
}

/// The built-in cube case (paper Example 1), embedded in the binary.
const BUILTIN_SURFACE: &[u8] = include_bytes!("../../../fixtures/paper1_cube.mesh");
const BUILTIN_CASE: &str = include_str!("../../../fixtures/paper1_cube.ron");

/// Checks that OUT (with its `.ele`/`.face` siblings for `.node`) and the
/// stats file can be created — each is not a folder and its folder exists —
/// so a bad path fails in a moment instead of after the whole run.
pub fn check_destinations(output: Option<&Path>, stats_json: Option<&Path>) -> Result<(), CliError> {
    if let Some(out) = output {
        cvdt_io::check_volume_output(out)?;
    }
    if let Some(stats) = stats_json {
        cvdt_io::check_output_path(stats)?;
    }
    Ok(())
}

/// The surface file a `.ron` case names (relative to the case file), for
/// messages about its defects; `None` when the case cannot be parsed.
fn case_surface(case_path: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(case_path).ok()?;
    let case = case::parse(&text, case_path).ok()?;
    Some(case_path.parent().unwrap_or(Path::new(".")).join(case.surface))
}

/// Where the input came from, for error messages: the file given on the
/// command line, and the surface file (the same file, or the one a `.ron`
/// case names).
struct Source<'a> {
    input: &'a Path,
    surface: Option<PathBuf>,
}

impl Source<'_> {
    /// The file the surface was read from.
    fn surface_file(&self) -> &Path {
        self.surface.as_deref().unwrap_or(self.input)
    }
}

/// A case that failed to load, as bad input: its own defects already name
/// the case file; a defect of a file it names says which case named it.
pub fn case_error(case_path: &Path, e: case::CaseError) -> CliError {
    match e {
        case::CaseError::Io(e) => match CliError::from(e) {
            CliError::BadInput(m) => {
                CliError::BadInput(format!("{}: a file this case names: {m}", case_path.display()))
            }
            other => other,
        },
        other => CliError::BadInput(other.to_string()),
    }
}

/// Read the input: a `.ron` case, or a surface file; then apply the
/// command-line overrides.
fn load(args: &MeshArgs) -> Result<(Input, Config), CliError> {
    let ext = args
        .input
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let (mut input, mut config, notes) = if ext == "ron" {
        case::load_with_notes(&args.input).map_err(|e| case_error(&args.input, e))?
    } else {
        let (input, notes) = pipeline::read_surface(&args.input).map_err(|e| match e {
            // cvdt mesh also reads cases, which the surface readers do not list.
            cvdt_io::Error::UnsupportedExtension { path, supported } => CliError::BadInput(format!(
                "{}: unsupported file extension, expected a surface ({supported}) or a case (.ron)",
                path.display()
            )),
            e => CliError::from(e),
        })?;
        (input, Config::default(), notes)
    };
    // What of the surface file is not used (a TetGen file's regions, hole
    // points outside it).
    for note in &notes {
        warning(note);
    }
    if let Some(h) = args.size {
        config.sizing = Some(SizingSpec::Constant(h));
        input.point_sizes = None;
    }
    if let Some(sol) = &args.sizing {
        input.point_sizes = Some(cvdt_io::sol::read_sizes_for(sol, input.points.len())?);
        config.sizing = None;
    }
    apply_overrides(args, &mut config);
    Ok((input, config))
}

fn apply_overrides(args: &MeshArgs, config: &mut Config) {
    // Only when given: a case's own `until` used to be replaced by the
    // flag's default (local) and so was never honoured.
    if let Some(until) = args.until {
        config.until = match until {
            Until::Initial => Stage::Initial,
            Until::Ccvdt => Stage::Ccvdt,
            Until::Local => Stage::Local,
        };
    }
    config.baseline |= args.baseline;
    if let Some(n) = args.lloyd_iters {
        config.lloyd.max_iters = n as usize;
    }
    if let Some(t) = args.lloyd_tol {
        config.lloyd.tol = t;
    }
    if let Some(e) = args.density_exponent {
        config.lloyd.density_exponent = e;
    }
    if let Some(w) = args.over_relaxation {
        config.lloyd.over_relaxation = w;
    }
    if let Some(g) = args.gradation {
        config.gradation = Some(g);
    }
    if let Some(m) = args.lbfgs {
        config.lloyd.lbfgs_memory = m;
    }
    if let Some(n) = args.max_elements {
        config.max_elements = n;
    }
    config.lloyd.fixed_boundary |= args.fixed_boundary;
    if args.keep_surface {
        config.surface_refine = None;
    }
}

/// Map a pipeline failure to the CLI's error classes: a bad surface or
/// sizing is bad input (exit 1), an invalid mesh is internal (exit 3). A
/// surface defect names the surface file (for a `.ron` case, the file the
/// case names, so its triangle numbers point into the right file), and for
/// an OBJ or OFF file its faces, lines and vertices as the file numbers
/// them (`faces`).
fn pipeline_error(source: &Source<'_>, faces: Option<&cvdt_io::FaceMap>, e: PipelineError) -> CliError {
    match e {
        PipelineError::Invalid { .. } => CliError::Internal(e.to_string()),
        // The limit as it is set here: the option, or the case's field.
        PipelineError::TooLarge { estimated, limit } => {
            let option = if source.surface.is_some() {
                "--max-elements, or max_elements in the case"
            } else {
                "--max-elements"
            };
            CliError::bad_input(source.input, pipeline::too_large(estimated, limit, option))
        }
        PipelineError::Surface(_) | PipelineError::Recovery(_) => {
            let e = e.describe(faces);
            match &source.surface {
                Some(surface) if surface != source.input => CliError::BadInput(format!(
                    "{} (the surface of {}): {e}",
                    surface.display(),
                    source.input.display()
                )),
                _ => CliError::bad_input(source.input, e),
            }
        }
        other => CliError::bad_input(source.input, other),
    }
}

/// Run the pipeline and write the outputs (all or nothing).
fn mesh(source: &Source<'_>, input: &Input, config: &Config, args: &MeshArgs) -> Result<Outcome, CliError> {
    let quiet = args.quiet;
    // Progress on stderr (indicatif): a spinner per stage and a bar for the
    // Lloyd iterations with D, F and the ETA; hidden with --quiet or when
    // stderr is not a terminal.
    let target = if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(None, target);
    // Lloyd stops on D long before max_iters, so no bar to max_iters (its
    // ETA was wrong): the iteration, D against the tolerance, and F, in
    // less than 80 columns.
    let lloyd_style = ProgressStyle::with_template("{prefix:>12} {spinner} iteration {pos:>4}  {msg}")
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
    let stage_style = ProgressStyle::with_template("{prefix:>12} {spinner} {msg}")
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
    let tol = config.lloyd.tol;
    let mut progress = |p: Progress| match p {
        Progress::Stage(s) => {
            bar.set_style(stage_style.clone());
            bar.set_prefix(s);
            bar.set_message("");
            bar.set_position(0);
            bar.tick();
        }
        Progress::Refine { inserted } => bar.set_message(format!("{inserted} interior points")),
        Progress::Lloyd { iteration, d, f } => {
            if iteration == 1 {
                bar.set_style(lloyd_style.clone());
            }
            bar.set_position(iteration as u64);
            bar.set_message(format!("D {d:.1e} (stops below {tol:.0e})  F {f:.4e}"));
        }
    };
    let outcome = pipeline::run(input, config, &mut progress).map_err(|e| {
        bar.finish_and_clear();
        pipeline_error(source, input.faces.as_ref(), e)
    })?;
    bar.finish_and_clear();
    warn(source, input, config, &outcome);
    let mut json = serde_json::Map::new();
    json.insert(
        "initial".into(),
        serde_json::to_value(&outcome.initial.stats).map_err(internal)?,
    );
    for (k, s) in &outcome.stages {
        json.insert((*k).into(), serde_json::to_value(&s.stats).map_err(internal)?);
    }
    // All or nothing: stage the statistics in a temporary file first (so an
    // unwritable stats path fails before anything is written), then write
    // the mesh atomically, then move the statistics into place.
    let staged = match &args.stats_json {
        Some(path) => {
            let text = serde_json::to_string_pretty(&serde_json::Value::Object(json)).map_err(internal)?;
            Some(cvdt_io::Staged::bytes(path, text.as_bytes())?)
        }
        None => None,
    };
    let mut wrote = None;
    if let Some(out) = &args.output {
        let (_, last) = outcome.final_stage();
        let vm = to_volume_mesh(&last.mesh, last.face_refs(&outcome));
        let q = cvdt_quality::tets_qualities(&vm.points, &vm.tets).map_err(internal)?;
        let cells = [cvdt_io::Field {
            name: "quality",
            values: cvdt_io::Values::F64(&q),
        }];
        cvdt_io::write_volume(
            out,
            &vm,
            &cvdt_io::Fields {
                cells: &cells,
                points: &[],
            },
        )?;
        wrote = Some((out, vm.tets.len()));
    }
    if let Some(s) = staged {
        s.commit()?;
    }
    if let Some((out, tets)) = wrote.filter(|_| !args.quiet) {
        eprintln!("cvdt: {}", wrote_message(out, tets));
    }
    Ok(outcome)
}

/// `wrote OUT (N tetrahedra)`, naming the `.ele` and `.face` files a
/// `.node` output writes beside it.
pub(crate) fn wrote_message(out: &Path, tets: usize) -> String {
    let mut files = out.display().to_string();
    if out.extension().is_some_and(|e| e.eq_ignore_ascii_case("node")) {
        for ext in ["ele", "face"] {
            files += &format!(", {}", out.with_extension(ext).display());
        }
    }
    format!("wrote {files} ({})", count(tets, "tetrahedron", "tetrahedra"))
}

/// `x` to `digits` significant digits, in scientific notation outside
/// [1e-4, 1e6).
fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if (-4..6).contains(&magnitude) {
        let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.prec$e}", prec = digits.saturating_sub(1))
    }
}

/// The sizing field's growth per unit length (stats key `sizing_growth`)
/// above which the tetrahedra across it are stretched (see `warn`).
const FAST_GROWTH: f64 = 0.5;

/// Print a warning on stderr. Warnings are printed with `--quiet` too,
/// which hides only the progress display and the `wrote OUT` line.
fn warning(text: &str) {
    eprintln!("cvdt: warning: {text}");
}

/// The warnings about a finished run, on stderr: surface patches that could
/// not be refined, a surface much coarser or much finer than the sizing
/// field, a sizing field growing too fast, slivers between surface
/// vertices, a domain thinner than its surface's edges, generators Lloyd
/// lost, and the input points on no triangle
/// (which were meshed as interior points and which were dropped).
fn warn(source: &Source<'_>, input: &Input, config: &Config, outcome: &Outcome) {
    let initial = &outcome.initial.stats;
    if let Some(t) = initial.count("surface_refine_failed") {
        let t = match &input.faces {
            Some(faces) => faces.name(t as usize),
            None => format!("surface triangle {t}"),
        };
        match initial.count("surface_refine_kept_patches") {
            Some(n) => warning(&format!(
                "the flat patch of {t} cannot be retriangulated in its plane (nearly degenerate) and keeps \
                 its triangles ({n} such patch{}); the rest of the surface is refined to the size",
                if n == 1 { "" } else { "es" }
            )),
            None => warning(&format!(
                "the flat patch of {t} cannot be retriangulated in its plane (nearly degenerate); the surface \
                 is meshed as it is, not refined to the size"
            )),
        }
    }
    if initial.extra().contains_key("surface_refine_rejected") {
        warning(
            "the surface refined to the size could not be recovered (rounding on a nearly degenerate patch); \
             the surface is meshed as it is, not refined to the size",
        );
    }
    let coarse = outcome.surface_coarseness();
    if coarse > 2.0 {
        warning(&format!(
            "the surface edges are on average {coarse:.1} times longer than the sizing field asks and are kept \
             (--keep-surface, or the case's surface_refine: None), so elements at the boundary follow the \
             surface, not the size"
        ));
    }
    // The opposite: a size much larger than the surface's edges (which are
    // never coarsened). The elements between the fine surface and the
    // coarse interior are then badly shaped; `cvdt mesh fixtures/torus.mesh
    // --size H` (surface edges 0.088), mean Q of the default output at
    // surface edges / H = 0.98 (H 0.09): 0.794, 0.74: 0.764, 0.59: 0.692,
    // 0.49: 0.626, 0.44: 0.578, 0.33: 0.444, 0.25: 0.318, 0.18 (H 0.5):
    // 0.124 with 30% of the elements below Q 0.1. Below 1/2 (the mirror of
    // the 2 above) a fifth of the mean quality is lost: warn. H is capped at
    // the domain's smallest extent (`SurfaceEdges::ratio`): a 12-triangle
    // unit cube meshes the same at any H above 1.
    let fine = outcome.surface_edges();
    if fine.ratio > 0.0 && fine.ratio < 0.5 {
        let ratio = fine.ratio;
        let (edge, h) = (significant(fine.mean_length, 3), significant(fine.mean_size, 3));
        let cap = if fine.mean_size > fine.thickness {
            format!(
                ", where the domain's smallest extent, {}, caps what a size can change",
                significant(fine.thickness, 3)
            )
        } else {
            String::new()
        };
        warning(&format!(
            "the surface edges are on average {ratio:.2} times the size the sizing field asks (mean edge \
             length {edge}, H {h} on average at them{cap}): the surface is kept as it is, and the elements \
             between it and the coarser interior are badly shaped. Use a size near the surface's edges (about \
             {edge}; without a size cvdt sizes by the surface's own edges), or a sizing field that fine at \
             the surface and coarser inside (e.g. an analytic Ramp in a case file, its growth limited by \
             --gradation G)"
        ));
    }
    // A size that grows fast between neighbouring vertices: the tetrahedra
    // across the growth are stretched whatever the optimisation. Measured
    // on paper3_inclusions (H = min(0.1, 0.02 + 0.9 d), growth 0.90): the
    // default output's smallest dihedral angle 8.0°, 601 tetrahedra outside
    // [25°, 150°], mean Q 0.634; with --gradation 0.5: 17.3°, mean Q 0.730
    // at 1.8 times the elements; 0.3: 17.8°, 0.765, 3.0 times. paper1
    // (growth 0.19), paper2 (0.025), the torus and the shell (constant
    // sizes) are not concerned. Warn where the growth passes 0.5 and the
    // mesh shows it (a dihedral angle under 20°).
    // The stage -o writes (not the --baseline column, which comes last),
    // unless that is the initial mesh.
    let last = Some(outcome.final_stage())
        .filter(|(k, _)| *k != "initial")
        .map(|(_, stage)| stage);
    let growth = last.and_then(|l| l.stats.measure("sizing_growth")).unwrap_or(0.0);
    if let Some(last) = last {
        let min_angle = last.stats.dihedral_min_deg();
        if growth > FAST_GROWTH && min_angle < 20.0 {
            let out = last
                .stats
                .count("angles_out_after")
                .map(|n| {
                    let (noun, verb) = if n == 1 {
                        ("tetrahedron", "has")
                    } else {
                        ("tetrahedra", "have")
                    };
                    format!(", and {n} {noun} {verb} one outside [25°, 150°]")
                })
                .unwrap_or_default();
            // With a limit already set, what is left is where the sizes vary
            // faster than the limit's grid resolves (next to its smallest
            // sizes) or the mesh's own shortest edges: no advice to repeat.
            let advice = match config.gradation {
                Some(g) => format!(
                    "; --gradation {g} is set, and limits the growth on its grid: what is left lies next to \
                     the smallest sizes"
                ),
                None => ". --gradation 0.3 limits the growth, with more elements where the size grew faster"
                    .to_string(),
            };
            warning(&format!(
                "the sizing field grows by up to {growth:.2} per unit length between neighbouring vertices: \
                 a size that grows by more than about half itself over its own length stretches the elements \
                 across the growth (here the smallest dihedral angle is {min_angle:.1}°{out}){advice}"
            ));
        }
    }
    // Flat tetrahedra whose four vertices are all on the surface: no
    // interior vertex moves them, and the flips may not touch the surface.
    // fixtures/torus.mesh (surface edges 0.09) at --size 0.055 left 24
    // under 10° (smallest 0.2°), silently; the new-user trial measured
    // --keep-surface there at 25.0°, and faster; at 0.07 none either way.
    if let Some(last) = last {
        let (flat, smallest) = cvdt_pipeline::surface_slivers(&last.mesh, 10.0);
        if flat > 0 {
            // Not where the size grows fast (warned above): there the
            // surface's own triangles are usually the trouble, and keeping
            // them is worse (the trial's fan-capped cylinder: mean Q 0.693
            // refined, 0.236 kept, 0.698 and 14.7° with --gradation 0.3).
            // Nor on parts of flat faces (the trial's L-bracket: kept, its
            // sliver went from 7.9° to 3.2° and Lloyd lost 1777 vertices).
            let curved = cvdt_pipeline::has_curved_parts(&outcome.surface);
            // And only where the surface was refined (`--size 3` on a
            // sphere keeps it, and said so just above).
            let was_refined = initial.count("surface_refined_edges").is_some_and(|n| n > 0);
            let refined = if was_refined && growth <= FAST_GROWTH && curved {
                ". The surface was refined to the size; where it is curved and finer than its own triangles, \
                 --keep-surface meshes it as it is and avoids them"
            } else {
                ""
            };
            warning(&format!(
                "{flat} tetrahedr{} with all four vertices on the surface {} a dihedral angle under 10° \
                 (smallest {smallest:.1}°): no interior vertex can move them and the flips do not change \
                 the surface{refined}",
                if flat == 1 { "on" } else { "a" },
                if flat == 1 { "keeps" } else { "keep" },
            ));
        }
    }
    // A domain thinner than its surface's edges (a plate meshed at a size
    // above its thickness): the tetrahedra across it are flat whatever the
    // optimisation. New-user trial: a 1 x 1 x 0.01 plate at --size 0.05,
    // Q_min 0.168 and 8.2°, silently. The smallest side of the bounding box
    // stands for the thickness (a thin part inside a thick one is missed).
    if fine.thickness > 0.0 && fine.mean_length > 2.0 * fine.thickness {
        let (edge, thick) = (significant(fine.mean_length, 3), significant(fine.thickness, 3));
        warning(&format!(
            "the surface edges are on average {edge} long, {:.1} times the domain's smallest extent ({thick}, \
             the smallest side of its bounding box): the tetrahedra across it are flat. Use a size near {thick} \
             or below",
            fine.mean_length / fine.thickness
        ));
    }
    // No size given: the sizes follow the surface's own edges, which on a
    // CAD tessellation (long thin facets, fan caps) vary wildly. New-user
    // trial: a 96-facet cylinder (radius 1, height 2, fan caps) gets sizes
    // from 0.154 at its rims to 1.0 at its cap centres and a mean Q of
    // 0.33; with --size 0.1, 0.78. Say so where the mesh shows it.
    if let Some(last) = last.filter(|_| input.point_sizes.is_none() && config.sizing.is_none()) {
        let q = last.stats.q_avg();
        let h = cvdt_pipeline::surface_spacing(&input.points, &input.triangles);
        let (lo, hi) = h
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        if q < 0.6 && hi > 2.0 * lo {
            warning(&format!(
                "no size was given, so the sizes follow the surface's own edges: from {} to {} here, and the \
                 mesh's mean Q is {q:.3}. Give a size (--size H, e.g. --size {} for the finest of them \
                 everywhere, or a sizing field) for elements of one size",
                significant(lo, 3),
                significant(hi, 3),
                significant(lo, 2),
            ));
        }
    }
    // Generators the Lloyd rebuild could not insert (next to constrained
    // faces much larger than H, whose huge circumspheres block the
    // cavities) are lost for good: say so when they are many.
    if let Some((_, ccvdt)) = outcome.stages.iter().find(|(k, _)| *k == "ccvdt") {
        let refused = ccvdt.stats.count("lloyd_dropped_rejected").unwrap_or(0);
        let before = outcome.initial.stats.vertices();
        if refused as f64 > 0.05 * before as f64 {
            warning(&format!(
                "Lloyd's iteration lost {refused} of {before} vertices that the constrained rebuild could \
                 not insert, next to surface triangles much larger than the size; a surface mesh with edges \
                 near the size avoids this"
            ));
        }
        if ccvdt.stats.count("lloyd_stalled").is_some() {
            let d = ccvdt.stats.measure("lloyd_d").unwrap_or(f64::NAN);
            warning(&format!(
                "Lloyd's iteration stopped after {} iterations without converging: its displacement D \
                 (last {}) had stopped falling, as generators were dropped or held every time (usually \
                 next to surface triangles much larger than the size)",
                ccvdt.stats.iterations().unwrap_or(0),
                significant(d, 2),
            ));
        }
    }
    let loose = loose_vertices(input);
    if !loose.is_empty() {
        let kept = loose.iter().filter(|&&v| outcome.point_in_domain(v)).count();
        warning(&loose_message(
            source.surface_file(),
            input.points.len(),
            loose.len(),
            kept,
        ));
    }
}

/// The warning about `loose` of `total` input points on no triangle, of
/// which `kept` are inside the domain (meshed as interior points) and the
/// others outside the surface or in a cavity (dropped).
fn loose_message(file: &Path, total: usize, loose: usize, kept: usize) -> String {
    let dropped = loose - kept;
    let head = format!(
        "{}: {loose} of {total} vertices are on no triangle (a volume mesh?)",
        file.display()
    );
    // "1 ... is kept as an interior point, so the mesh inside follows it".
    let kept_part = |n: usize| match n {
        1 => "is kept as an interior point, so the mesh inside follows it, not only the size",
        _ => "are kept as interior points, so the mesh inside follows them, not only the size",
    };
    let dropped_part = |n: usize| match n {
        1 => "is dropped",
        _ => "are dropped",
    };
    match (kept, dropped) {
        (1, 0) => format!(
            "{head}; it is inside the domain and kept as an interior point, so the mesh inside follows it, \
             not only the size"
        ),
        (_, 0) => format!(
            "{head}; they are inside the domain and kept as interior points, so the mesh inside follows \
             them, not only the size"
        ),
        (0, _) => format!(
            "{head}; outside the surface or in a cavity, {} {}",
            if loose == 1 { "it" } else { "they" },
            dropped_part(loose)
        ),
        _ => format!(
            "{head}: {kept} inside the domain {}; {dropped} outside the surface or in a cavity {}",
            kept_part(kept),
            dropped_part(dropped)
        ),
    }
}
fn internal(e: impl std::fmt::Display) -> CliError {
    CliError::Internal(e.to_string())
}

/// The heading of the local stage after CCVDT, saying what ran: the
/// paper's "CCVDT + Local mesh" is the flips alone (§5); by default cvdt
/// alternates them with Laplacian smoothing (`smooth_after_ccvdt`) and ends
/// with the dihedral-angle clean-up (`angles`).
pub fn local_label(config: &Config) -> &'static str {
    match (config.smooth_after_ccvdt, config.angles.is_some()) {
        (false, false) => "CCVDT + Local mesh",
        (true, false) => "CCVDT + smoothing/flips",
        (false, true) => "CCVDT + flips + angles",
        (true, true) => "CCVDT + smoothing/flips + angles",
    }
}

/// The table of every stage run, in the paper's layout.
fn table(outcome: &Outcome, config: &Config, reference: Option<usize>) -> String {
    let mut t = Table::new().stage("Initial mesh", &outcome.initial.stats);
    for (k, s) in &outcome.stages {
        let name = match *k {
            "ccvdt_local" => local_label(config),
            k => cvdt_quality::paper::stage_name(k).unwrap_or(k),
        };
        t = t.stage(name, &s.stats);
    }
    if let Some(cols) = reference.and_then(cvdt_quality::paper::table) {
        for c in cols.iter() {
            t = t.reference(&format!("paper: {}", c.name), c);
        }
    }
    t.to_text()
}

/// Run `cvdt mesh`.
pub fn run(args: &MeshArgs) -> Result<(), CliError> {
    check_outputs(args.output.as_deref(), args.stats_json.as_deref())?;
    check_not_inputs(
        args.output.as_deref(),
        args.stats_json.as_deref(),
        &mesh_inputs(args),
    )?;
    check_destinations(args.output.as_deref(), args.stats_json.as_deref())?;
    with_threads(args.threads, || {
        let (input, config) = load(args)?;
        let is_case = args
            .input
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ron"));
        let source = Source {
            input: &args.input,
            surface: if is_case { case_surface(&args.input) } else { None },
        };
        let outcome = mesh(&source, &input, &config, args).inspect_err(|_| {
            // The run failed: no domain to say which of them it keeps, but
            // they may explain the failure (a volume mesh given as a surface).
            let loose = loose_vertices(&input).len();
            if loose > 0 {
                warning(&format!(
                    "{}: {loose} of {} vertices are on no triangle (a volume mesh?)",
                    source.surface_file().display(),
                    input.points.len()
                ));
            }
        })?;
        crate::error::print(&table(&outcome, &config, None))?;
        Ok(())
    })
}

/// The input points no triangle uses: a volume mesh's interior vertices,
/// or stray points of an OBJ or OFF file.
fn loose_vertices(input: &Input) -> Vec<usize> {
    let mut used = vec![false; input.points.len()];
    for &v in input.triangles.iter().flatten() {
        if let Some(u) = used.get_mut(v as usize) {
            *u = true;
        }
    }
    (0..used.len()).filter(|&v| !used[v]).collect()
}

/// Run `f` in a rayon pool of `threads` threads (default: all cores).
fn with_threads<T>(threads: Option<u32>, f: impl FnOnce() -> T + Send) -> T
where
    T: Send,
{
    match threads {
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n as usize).build() {
            Ok(pool) => pool.install(f),
            Err(_) => f(),
        },
        None => f(),
    }
}

/// Run `cvdt` without arguments: mesh the built-in cube case (paper
/// Example 1) and print its table beside the paper's Table I.
pub fn run_builtin() -> Result<(), CliError> {
    let builtin = Path::new("<built-in paper1_cube.mesh>");
    let s = cvdt_io::medit::parse_mesh(BUILTIN_SURFACE, builtin)?;
    let case = case::parse(BUILTIN_CASE, Path::new("<built-in paper1_cube.ron>"))
        .map_err(|e| CliError::Internal(e.to_string()))?;
    let input = Input {
        points: s.points,
        triangles: s.triangles,
        tri_refs: s.tri_refs,
        point_sizes: None,
        faces: None,
    };
    let mut config = case.config;
    config.baseline = true;
    // Beside the paper's Table I, the paper's column definitions: CCVDT +
    // Local is flips only there (`cvdt mesh` also smooths by default).
    config.smooth_after_ccvdt = false;
    config.angles = None;
    config.split_flat = false;
    let args = MeshArgs {
        input: builtin.to_path_buf(),
        output: None,
        size: None,
        sizing: None,
        until: None,
        baseline: true,
        lloyd_iters: None,
        lloyd_tol: None,
        density_exponent: None,
        fixed_boundary: false,
        keep_surface: false,
        over_relaxation: None,
        gradation: None,
        lbfgs: None,
        max_elements: None,
        stats_json: None,
        threads: None,
        quiet: false,
    };
    crate::error::print("cvdt: meshing the built-in case (Du & Wang 2003, Example 1: graded unit cube)\n")?;
    let source = Source {
        input: builtin,
        surface: None,
    };
    let outcome = mesh(&source, &input, &config, &args)?;
    crate::error::print(&table(&outcome, &config, Some(1)))?;
    Ok(())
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
        for (out, stats) in [
            (p("out.txt"), None),
            (p("out"), None),
            (p("a.mesh"), p("a.mesh")),
            (p("a.node"), p("a.ele")),
            (p("a.NODE"), p("a.face")),
        ] {
            let e = check_outputs(out, stats).unwrap_err();
            assert_eq!(e.exit_status(), crate::error::EXIT_USAGE, "{e}");
        }
    }

    /// The local stage's heading says what ran: the paper's name only for
    /// the paper's flips alone (`cvdt` with no arguments).
    #[test]
    fn the_local_column_is_labelled_by_what_ran() {
        let with = |smooth: bool, angles: bool| Config {
            smooth_after_ccvdt: smooth,
            angles: if angles { Config::default().angles } else { None },
            ..Config::default()
        };
        assert_eq!(
            local_label(&Config::default()),
            "CCVDT + smoothing/flips + angles"
        );
        assert_eq!(local_label(&with(false, false)), "CCVDT + Local mesh");
        assert_eq!(local_label(&with(true, false)), "CCVDT + smoothing/flips");
        assert_eq!(local_label(&with(false, true)), "CCVDT + flips + angles");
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
