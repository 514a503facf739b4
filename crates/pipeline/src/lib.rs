//! The cvdt pipeline (Du–Wang 2003): composes the stages from a serde/RON
//! [`Config`]:
//!
//! 1. surface validation and classification (`cvdt-boundary-recovery`);
//! 2. conforming boundary tetrahedralization and regions (§2.1);
//! 3. the sizing field H (§2.1: given, or interpolated from the surface
//!    sizes over the boundary tetrahedralization — the control space);
//! 4. interior refinement (§2.2) → the **initial** mesh;
//! 5. constrained Lloyd iteration with rho = H^-5 (§3–4) → **ccvdt**;
//! 6. 2-3 / 3-2 / 4-4 flips (§5) → **ccvdt_local**;
//! 7. optionally the LOCAL baseline on the initial mesh → **local**.
//!
//! The library prints nothing: progress goes through a callback.

pub mod case;
mod conformity;
mod messages;
mod output;
pub mod refine;
pub mod steiner;
mod surface_file;

pub use conformity::{conformity, has_curved_parts, sizing_conformity, surface_slivers, Conformity};
pub use output::{boundary_face_refs, to_volume_mesh};
pub use refine::{refine_interior, RefineConfig, RefineReport};
pub use surface_file::read_surface;

use cvdt_boundary_recovery::surface::{validate_surface, Surface, SurfaceError, SurfaceOptions};
use cvdt_boundary_recovery::{
    classify_regions, count_folds, face_patches, open_folds, recover, refine_surface, OnSurface,
    RecoveryError, RecoveryOptions, RefineSurfaceError, SurfaceRefineOptions,
};
use cvdt_delaunay3d::Delaunay;
use cvdt_flips::{
    improve_angles_sliding, local_baseline, local_baseline_near, optimise, AngleConfig, AngleReport,
    FlipConfig, FlipReport, LocalConfig,
};
use cvdt_quality::{mesh_stats, Stats};
use cvdt_sizing::{
    interpolate_on_segment, interpolate_on_triangle, ControlSpace, SizingError, SizingField, SizingSpec,
};
use cvdt_tetmesh::{CheckOptions, InvariantError, TetId, TetMesh, VertId};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::time::Instant;

/// The last stage to run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// Stop after the initial mesh.
    Initial,
    /// Stop after the CCVDT (Lloyd).
    Ccvdt,
    /// CCVDT followed by the local flips (the default).
    #[default]
    Local,
}

/// Every option of the pipeline, with documented defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The sizing field. `None`: per-vertex sizes from the surface itself
    /// (the mean length of the edges at each surface vertex), interpolated
    /// over the boundary tetrahedralization.
    pub sizing: Option<SizingSpec>,
    /// Limit the growth of the sizing field to this much per unit length
    /// (`cvdt_sizing::Graded`: the size is lowered only where it rises
    /// faster, in cones of this slope around the fine places; 0.2-0.5 is
    /// usual). `None` (the default): the field as given. A constant or
    /// analytic field whose slope is at most this already (its
    /// `lipschitz_bound`: a ramp's slope, a linear field's gradient, the
    /// steepest part of a min or max, times any scale) is used as it is,
    /// the same mesh as without the limit ([`graded_sizing`]).
    pub gradation: Option<f64>,
    /// Last stage to run (default: `local`).
    pub until: Stage,
    /// Also run the LOCAL baseline on the initial mesh.
    pub baseline: bool,
    /// Surface classification options.
    pub feature_angle_deg: f64,
    /// Interior refinement.
    pub refine: RefineConfig,
    /// Lloyd iteration (CCVDT).
    pub lloyd: LloydOptions,
    /// Local flips (§5), for CCVDT + Local and the LOCAL baseline.
    pub flips: FlipConfig,
    /// LOCAL baseline: Laplacian smoothing alternated with the flips.
    pub local: LocalConfig,
    /// Verify every stage's mesh with the exact checker (default true).
    pub verify: bool,
    /// Let interior refinement and the Lloyd rebuilds accept constrained
    /// stars that are valid but not locally Delaunay, where strict
    /// constrained Delaunay insertion refuses every point (a region bounded
    /// by a slightly non-convex, nearly cospherical surface, such as some
    /// sphere meshes: see `Delaunay::set_accept_non_delaunay`). The stage's
    /// mesh is then checked for validity, not Delaunay, and its stats hold
    /// `non_delaunay_stars`. Default true: it changes nothing where strict
    /// insertion succeeds (paper1, paper2, torus, shell: identical meshes),
    /// and on paper3_inclusions it fills the two inclusions strict mode
    /// leaves empty (Q < 0.1 after CCVDT + Local: 219 -> 0).
    pub accept_non_delaunay: bool,
    /// Refuse to mesh when the sizing field asks for more tetrahedra than
    /// this (estimated before refinement as the domain's volume in units
    /// of the regular tetrahedron of edge H at the boundary mesh's
    /// centroids: 11k / 13k / 13k for the paper cases' 7k / 11k / 28k, so
    /// an order of magnitude; about 50 bytes of mesh per tetrahedron,
    /// several times that during Lloyd). Default 50 million.
    pub max_elements: u64,
    /// The local stage after CCVDT also smooths: the LOCAL baseline's
    /// constrained Laplacian smoothing alternated with the flips, instead of
    /// the flips alone as in the paper's "CCVDT + Local" column. Default
    /// true: measured with `cvdt mesh fixtures/NAME.ron`, mean Q / Q_min
    /// flips only -> with smoothing: paper1 0.732 / 0.372 -> 0.741 / 0.358,
    /// paper2 0.713 / 0.238 -> 0.717 / 0.327, paper3 0.630 / 0.163 -> 0.632
    /// / 0.163, torus 0.765 / 0.200 -> 0.778 / 0.242, shell 0.761 / 0.310 ->
    /// 0.773 / 0.403; a plate with through-holes thinner than 2 H: 508 -> 15
    /// elements with Q < 0.1. `cargo xtask tables` runs both.
    pub smooth_after_ccvdt: bool,
    /// Most rounds of that smoothing (each a sweep, then the flips) after
    /// CCVDT; the LOCAL baseline keeps [`LocalConfig::rounds`]. Default 4:
    /// the mesh out of Lloyd is smooth already, and rounds 5 to 10 changed
    /// nothing measurable but the time. Measured with `cvdt mesh` on the
    /// five fixtures, a 320-triangle icosphere at `--size 0.1` and a
    /// 48-sided disc (r 1, height 0.2) at 0.05 (rounds 10 -> 4: seconds of
    /// the local stage on the shared VM, tetrahedra out of [25°, 150°]):
    /// torus 0.62 -> 0.30 s, shell 0.41 -> 0.24, icosphere 0.95 -> 0.49,
    /// disc 1.20 -> 0.65 (22 -> 23 out, 23.8° -> 21.6°), paper3 1.68 ->
    /// 1.56 (8 -> 6 out, 19.6° -> 24.2°); mean Q within 0.0003 and Q_min
    /// within 0.006 on all seven. The counts out of bounds move either way
    /// with the rounds (shell: 0 at 4 and 6, 1 at 3 and 5). 0 skips the
    /// smoothing and its flips.
    pub smooth_rounds: usize,
    /// Dihedral-angle clean-up at the end of the local stage after CCVDT
    /// (`cvdt_flips::improve_angles`): the few tetrahedra with a dihedral
    /// angle outside `[min_deg, max_deg]` get compass-search vertex moves
    /// and flips that raise the worst of Q and the angles' scores. `None`
    /// skips it. Default `Some` with `[25°, 150°]`.
    pub angles: Option<AngleConfig>,
    /// Refine the input surface to the sizing field before meshing
    /// (`cvdt_boundary_recovery::refine_surface`): edges longer than this
    /// many times `H` are split and their flat patches retriangulated in
    /// their plane: new vertices exactly on axis-aligned patches, within
    /// rounding of tilted and curved ones (flat tetrahedra between two
    /// faces of one of those: `cvdt_boundary_recovery::folds`).
    /// `None` keeps the surface as it is. Default `Some(1.6)`:
    /// surfaces meshed at the size asked for (the fixtures' edges are about
    /// 0.95 H) are untouched; a 12-triangle unit cube at `--size 0.1` gets
    /// about 1200 surface vertices instead of 8.
    pub surface_refine: Option<f64>,
    /// At the end of the local stage after CCVDT, split the tetrahedra
    /// still under Q 0.1, and those of four surface vertices with a
    /// dihedral angle under 10°, by a vertex at their centroid where its
    /// star is valid and better ([`steiner::split_flat`]), then smooth,
    /// flip and clean the angles again. Default true. The five fixtures'
    /// meshes are unchanged (none is split); the new-user trial's 10 x 1 x
    /// 0.05 slab at `--size 0.05` kept one of volume 6.6e-20 between its
    /// two faces, its L-bracket at 0.1 one of 7.9° across a convex edge.
    pub split_flat: bool,
    /// Rounds of vertex insertion, after the angle clean-up, for the poor
    /// tetrahedra left (Q under 0.4 or a dihedral angle out of the clean-up's
    /// bounds; [`steiner::split_poor`]: each gets the best of a few
    /// candidate vertices, filled as the star of a small cavity of its own,
    /// where that star scores better), each round followed by the smoothing
    /// near the new vertices, the flips and the angle clean-up again; a
    /// round that adds nothing ends them. 0 (or `angles: None`) skips them.
    /// Default 2. Measured with `cvdt mesh fixtures/paper3_inclusions.ron`
    /// (rounds: tetrahedra left out of [25°, 150°] / dihedral range / Q_min
    /// / mean Q / vertices / seconds of the local stage on the shared VM):
    /// 0: 601 / 8.0-161.5° / 0.163 / 0.634 / 5227 / 0.7; 1: 23 /
    /// 19.5-144.4° / 0.278 / 0.637 / 5736 / 1.5; 2: 11 / 19.5-142.3° /
    /// 0.310 / 0.641 / 5875 / 2.1 with ten smoothing rounds after each
    /// insertion round, 8 / 19.6-142.3° / 0.312 / 0.641 / 5875 / 1.5-1.7
    /// with four (the default); 3: 8 / 19.6-142.3° / 0.312 / 0.642 /
    /// 5943 / 2.5; 5: 6 / 0.312 / 0.643 / 6004 / 4.5 (Gmsh + Netgen on the
    /// same input, docs/gmsh.md: 14.0-147.1°, Q_min 0.306, mean 0.637,
    /// 28165 elements to our 30508). paper2: 44 -> 7 out of bounds, Q_min
    /// 0.358 -> 0.402, mean 0.718 -> 0.720, 28 vertices; shell: 2 -> 0,
    /// 23.1 -> 25.1°; paper1 and torus unchanged (nothing poor). With the
    /// centroid and circumcentre alone, and the apex over surface faces
    /// only (one round): paper3 121 left, 14.7°, Q_min 0.232, mean 0.632.
    /// The whole mesh smoothed after each round instead of two edge rings
    /// around the new vertices: the same quality within 0.001, 1.2 s slower
    /// on paper3 (three rounds).
    pub split_poor: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            sizing: None,
            gradation: None,
            until: Stage::Local,
            baseline: false,
            feature_angle_deg: 60.0,
            refine: RefineConfig::default(),
            lloyd: LloydOptions::default(),
            flips: FlipConfig::default(),
            local: LocalConfig::default(),
            verify: true,
            accept_non_delaunay: true,
            max_elements: 50_000_000,
            smooth_after_ccvdt: true,
            smooth_rounds: 4,
            angles: Some(AngleConfig::default()),
            surface_refine: Some(SurfaceRefineOptions::default().max_edge),
            split_flat: true,
            split_poor: 2,
        }
    }
}

impl Config {
    /// Check every option's range before any work, so that a bad value in a
    /// case file or on the command line fails at once, naming the option
    /// (not after the initial mesh, or silently).
    pub fn validate(&self) -> Result<(), Error> {
        let bad =
            |what: &str, v: f64, range: &str| Err(Error::Config(format!("{what} = {v}: must be {range}")));
        if let Some(s) = &self.sizing {
            s.validate()?;
        }
        let (r, l) = (&self.refine, &self.lloyd);
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let nonneg = |x: f64| x.is_finite() && x >= 0.0;
        if !(0.0..=180.0).contains(&self.feature_angle_deg) {
            return bad("feature_angle_deg", self.feature_angle_deg, "in [0, 180]");
        }
        if !pos(r.filter) {
            return bad("refine.filter", r.filter, "finite and > 0");
        }
        if !pos(r.split) {
            return bad("refine.split", r.split, "finite and > 0");
        }
        if !nonneg(r.offset) {
            return bad("refine.offset", r.offset, "finite and >= 0");
        }
        if !nonneg(l.tol) {
            return bad("lloyd.tol", l.tol, "finite and >= 0");
        }
        if !(l.density_exponent.is_finite() && (0.0..=MAX_DENSITY_EXPONENT).contains(&l.density_exponent)) {
            return bad(
                "lloyd.density_exponent",
                l.density_exponent,
                &format!("in [0, {MAX_DENSITY_EXPONENT}] (the paper uses 5)"),
            );
        }
        if !(l.over_relaxation > 0.0 && l.over_relaxation < 2.0) {
            return bad("lloyd.over_relaxation", l.over_relaxation, "in (0, 2)");
        }
        if !nonneg(l.boundary_distance) {
            return bad("lloyd.boundary_distance", l.boundary_distance, "finite and >= 0");
        }
        if let Some(g) = self.gradation {
            if !(g.is_finite() && g > 0.0) {
                return bad("gradation", g, "finite and > 0");
            }
        }
        if l.lbfgs_memory > cvdt_cvt::MAX_LBFGS_MEMORY {
            return bad(
                "lloyd.lbfgs_memory",
                l.lbfgs_memory as f64,
                &format!("at most {}", cvdt_cvt::MAX_LBFGS_MEMORY),
            );
        }
        for (name, f) in [("flips", &self.flips), ("local.flips", &self.local.flips)] {
            if !(f.bad_quality.is_finite() && (0.0..=1.0).contains(&f.bad_quality)) {
                return bad(&format!("{name}.bad_quality"), f.bad_quality, "in [0, 1]");
            }
            if !nonneg(f.min_gain) {
                return bad(&format!("{name}.min_gain"), f.min_gain, "finite and >= 0");
            }
        }
        if let Some(m) = self.surface_refine {
            if !(m.is_finite() && m >= 1.0) {
                return bad("surface_refine", m, "finite and >= 1");
            }
        }
        if !pos(self.local.relaxation) {
            return bad("local.relaxation", self.local.relaxation, "finite and > 0");
        }
        if !nonneg(self.local.converged_fraction) {
            return bad(
                "local.converged_fraction",
                self.local.converged_fraction,
                "finite and >= 0",
            );
        }
        Ok(())
    }
}

/// Tetrahedra a mesh of the domain of `boundary` at the sizes `sizing`
/// would have: the sum over its domain tetrahedra of their volume over the
/// regular tetrahedron's at H of their centroid, `H³ / (6√2)`.
fn estimated_elements(boundary: &TetMesh, sizing: &SizingField) -> f64 {
    boundary
        .domain_tets()
        .map(|t| {
            let p = boundary.tet(t).map(|v| boundary.point(v));
            let h = sizing.eval((p[0] + p[1] + p[2] + p[3]) * 0.25);
            boundary.volume(t).abs() * 6.0 * std::f64::consts::SQRT_2 / (h * h * h)
        })
        .sum()
}

/// The largest density exponent accepted: `H^-E` of sizes spanning a factor
/// of 100 already spans 1e40 at E = 20, near where the moments lose all
/// precision. The paper compares 2 to 6.
pub const MAX_DENSITY_EXPONENT: f64 = 20.0;

/// Options of the Lloyd iteration (CCVDT, Du–Wang 2003 §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LloydOptions {
    /// Maximum number of iterations (default 200; the paper needed < 200
    /// for Examples 1 and 3).
    pub max_iters: usize,
    /// Stop when the normalised displacement D falls below this.
    pub tol: f64,
    /// Density rho = H^-exponent (default 5, paper §4.1).
    pub density_exponent: f64,
    /// Restrict Voronoi cells with the paper's rule instead of exact clipping.
    pub paper_rule: bool,
    /// Keep every surface vertex where it is (the paper's first run of
    /// Example 2). Default false: §4.3 projection/merge moves surface
    /// vertices within their planar patches and along straight feature
    /// lines, re-recovering the boundary, and, on a refined surface
    /// ([`Config::surface_refine`]), the angle clean-up after CCVDT slides
    /// those of flat axis-aligned faces of one surface id in their plane
    /// (`local_after_ccvdt`).
    pub fixed_boundary: bool,
    /// Centres closer than this times H to the boundary get the §4.3
    /// treatment (dropped, or projection/merge). Default 0.25.
    pub boundary_distance: f64,
    /// Measure the energy F over every cell, fixed vertices' too (the
    /// quantity Lloyd provably decreases). Default false: F over the free
    /// vertices' cells only, which skips the cells of the surface vertices
    /// (each about twice a free cell's cost). With
    /// `lbfgs_memory > 0` the whole F is always measured (the stats key
    /// `lloyd_f` is then the whole energy).
    pub full_energy: bool,
    /// Surface relaxation: surface vertices in axis-aligned planar patches
    /// and on straight feature lines take Lloyd steps too, inside their
    /// plane or line (the geometry is kept exactly; the input triangles are
    /// not). Default false: only §4.3 moves surface vertices.
    pub surface_relax: bool,
    /// Over-relaxation factor ω in (0, 2): free vertices move to
    /// `z + ω (c - z)`; F still never rises (see
    /// `cvdt_cvt::LloydConfig::over_relaxation`). Default 1.6, about 1.6×
    /// fewer iterations than plain Lloyd (1.0, the paper's) for the same
    /// quality on the paper cases.
    pub over_relaxation: f64,
    /// L-BFGS acceleration: secant pairs kept, 0 for plain (over-relaxed)
    /// Lloyd (see `cvdt_cvt::LloydConfig::lbfgs_memory`). Default 0.
    pub lbfgs_memory: usize,
}

impl Default for LloydOptions {
    fn default() -> Self {
        LloydOptions {
            max_iters: 200,
            tol: 1e-5,
            density_exponent: cvdt_sizing::DEFAULT_DENSITY_EXPONENT,
            paper_rule: false,
            fixed_boundary: false,
            boundary_distance: 0.25,
            full_energy: false,
            surface_relax: false,
            over_relaxation: 1.6,
            lbfgs_memory: 0,
        }
    }
}

/// The input surface: points, 0-based triangles, a surface id per triangle,
/// and optionally a size per point (H_B, e.g. from a `.sol` file).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Input {
    /// Points.
    pub points: Vec<DVec3>,
    /// Triangles (0-based).
    pub triangles: Vec<[u32; 3]>,
    /// Surface id per triangle.
    pub tri_refs: Vec<i32>,
    /// Per-point sizes, overriding `Config::sizing` when present.
    pub point_sizes: Option<Vec<f64>>,
    /// Where each triangle is in the surface file (OBJ and OFF, whose
    /// polygons are split into triangles, and Medit), for
    /// [`Error::describe`].
    pub faces: Option<cvdt_io::FaceMap>,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The surface is not a valid closed surface.
    #[error("invalid surface (triangle and vertex numbers count from 0 in file order): {0}")]
    Surface(#[from] SurfaceError),
    /// Boundary recovery failed.
    #[error("boundary recovery failed: {0}")]
    Recovery(#[from] RecoveryError),
    /// Surface refinement to the sizing field failed.
    #[error("surface refinement: {0}")]
    SurfaceRefine(#[from] RefineSurfaceError),
    /// The sizing field is invalid (its messages say so).
    #[error("sizing: {0}")]
    Sizing(#[from] SizingError),
    /// A per-point size array of the wrong length.
    #[error("{got} sizes given for {expected} surface points")]
    SizeCount {
        /// Points.
        expected: usize,
        /// Sizes.
        got: usize,
    },
    /// An option out of its range (checked before any work).
    #[error("invalid option: {0}")]
    Config(String),
    /// The sizing field asks for more elements than `Config::max_elements`.
    #[error("{}", too_large(*estimated, *limit, "max_elements"))]
    TooLarge {
        /// The estimate.
        estimated: f64,
        /// The limit.
        limit: u64,
    },
    /// The Lloyd iteration failed.
    #[error("Lloyd iteration failed: {0}")]
    Lloyd(#[from] cvdt_cvt::Error),
    /// A stage produced an invalid mesh (a bug).
    #[error("the {stage} mesh is invalid (a bug in cvdt): {source}")]
    Invalid {
        /// The stage.
        stage: &'static str,
        /// The violated invariant.
        source: InvariantError,
    },
}

/// The message of [`Error::TooLarge`], naming the limit's option as
/// `option` (`max_elements` in a case file, `--max-elements` on the
/// command line). An estimate too large to represent (a size like 1e-300,
/// whose cube underflows) is said to be so, not "about inf".
pub fn too_large(estimated: f64, limit: u64, option: &str) -> String {
    let asks = if estimated.is_finite() {
        format!("about {estimated:.2e} tetrahedra")
    } else if estimated.is_nan() {
        "a number of tetrahedra that cannot be estimated (the size is not a positive number everywhere in the \
         domain)"
            .to_owned()
    } else {
        "more tetrahedra than can be counted (over 1e308: the size is far too small for the domain)"
            .to_owned()
    };
    format!(
        "the sizing field asks for {asks}, more than the limit of {limit} ({option}): use a larger size, or raise \
         the limit if the machine can hold it"
    )
}

/// Progress events.
#[derive(Clone, Debug, PartialEq)]
pub enum Progress {
    /// A stage started.
    Stage(&'static str),
    /// A round of interior refinement finished.
    Refine {
        /// Points inserted so far.
        inserted: usize,
    },
    /// A Lloyd iteration finished.
    Lloyd {
        /// Iteration number (1-based).
        iteration: usize,
        /// Normalised displacement D.
        d: f64,
        /// Energy F.
        f: f64,
    },
}

/// One stage's result.
#[derive(Clone, Debug)]
pub struct StageResult {
    /// The mesh (with exterior and hull tetrahedra kept; see
    /// [`to_volume_mesh`] for export).
    pub mesh: TetMesh,
    /// The paper's statistics.
    pub stats: Stats,
    /// Surface id of every boundary face of `mesh` (sorted vertex triple)
    /// when it differs from [`Outcome::face_refs`] (after §4.3 boundary
    /// moves); `None`: use [`Outcome::face_refs`].
    pub face_refs: Option<HashMap<[VertId; 3], i32>>,
}

impl StageResult {
    /// The surface id map of this stage's boundary faces.
    pub fn face_refs<'a>(&'a self, outcome: &'a Outcome) -> &'a HashMap<[VertId; 3], i32> {
        self.face_refs.as_ref().unwrap_or(&outcome.face_refs)
    }
}

/// The meshed surface's edges against the sizing field
/// ([`Outcome::surface_edges`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceEdges {
    /// Mean length of the edges.
    pub mean_length: f64,
    /// Mean of H at their midpoints.
    pub mean_size: f64,
    /// Mean of (edge length / H at its midpoint), H capped at the smallest
    /// side of the surface's bounding box: a larger size changes nothing,
    /// no interior point fitting in the domain (a unit cube of 12
    /// triangles meshes the same at H = 1 and H = 5). Well below 1, the
    /// surface is much finer than the interior it bounds.
    pub ratio: f64,
    /// The smallest side of the surface's bounding box.
    pub thickness: f64,
}

/// Everything a run produced.
#[derive(Debug)]
pub struct Outcome {
    /// The validated surface.
    pub surface: Surface,
    /// The conforming boundary tetrahedralization (surface and Steiner
    /// points only, constrained faces marked, regions set).
    pub boundary: TetMesh,
    /// The sizing field used.
    pub sizing: SizingField,
    /// Surface id of every boundary face (sorted vertex triple) of the
    /// boundary and initial meshes, and of later stages unless their
    /// [`StageResult::face_refs`] says otherwise.
    pub face_refs: HashMap<[VertId; 3], i32>,
    /// Steiner points inserted by the recovery.
    pub steiner_points: usize,
    /// The initial mesh.
    pub initial: StageResult,
    /// Stage results after the initial one, in order, keyed
    /// `ccvdt`, `ccvdt_local`, `local`.
    pub stages: Vec<(&'static str, StageResult)>,
}

impl Outcome {
    /// Mean over the meshed surface's edges of (edge length / H at its
    /// midpoint). With [`Config::surface_refine`] no edge is longer than
    /// its bound (1.6 by default); without, the input surface is kept as it
    /// is, and a value well above 1 means the boundary elements will be
    /// larger and worse than the sizing field asks.
    pub fn surface_coarseness(&self) -> f64 {
        let pts = self.surface.points();
        let mut sum = 0.0;
        let mut n = 0usize;
        for t in self.surface.triangles() {
            for k in 0..3 {
                let (a, b) = (pts[t[k] as usize], pts[t[(k + 1) % 3] as usize]);
                let h = self.sizing.eval((a + b) * 0.5);
                if h > 0.0 && h.is_finite() {
                    sum += (b - a).length() / h;
                    n += 1;
                }
            }
        }
        if n == 0 {
            0.0
        } else {
            sum / n as f64
        }
    }

    /// How the meshed surface's edges compare with the sizing field where
    /// the field is finer than the surface's own edges could show: see
    /// [`SurfaceEdges`].
    pub fn surface_edges(&self) -> SurfaceEdges {
        let pts = self.surface.points();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &v in self.surface.triangles().iter().flatten() {
            lo = lo.min(pts[v as usize]);
            hi = hi.max(pts[v as usize]);
        }
        let thickness = (hi - lo).min_element();
        let (mut len, mut h, mut ratio, mut n) = (0.0, 0.0, 0.0, 0usize);
        for t in self.surface.triangles() {
            for k in 0..3 {
                let (a, b) = (pts[t[k] as usize], pts[t[(k + 1) % 3] as usize]);
                let (l, size) = ((b - a).length(), self.sizing.eval((a + b) * 0.5));
                if size > 0.0 && size.is_finite() {
                    len += l;
                    h += size;
                    ratio += l / size.min(thickness);
                    n += 1;
                }
            }
        }
        let n = n.max(1) as f64;
        SurfaceEdges {
            mean_length: len / n,
            mean_size: h / n,
            ratio: ratio / n,
            thickness,
        }
    }

    /// Whether input point `v` (an index into [`Input::points`]) is a vertex
    /// of the domain: of a tetrahedron of some region in the boundary
    /// tetrahedralization. For a point no triangle uses (a volume mesh's
    /// interior vertex, a stray OBJ point) this is decided combinatorially
    /// by the region flood fill: `true` inside the matrix or an inclusion,
    /// where it is meshed as an interior point; `false` outside the surface
    /// or in a cavity, where it is dropped (as is an exact duplicate of
    /// another point, which is no vertex at all).
    pub fn point_in_domain(&self, v: usize) -> bool {
        if v >= self.boundary.num_points() {
            return false;
        }
        let t = self.boundary.vert_tet(VertId(v as u32));
        t != TetId::NONE && self.boundary.is_live(t) && self.boundary.region(t) != cvdt_tetmesh::EXTERIOR
    }

    /// The last mesh produced.
    pub fn final_stage(&self) -> (&'static str, &StageResult) {
        match self.stages.iter().rev().find(|(k, _)| *k != "local") {
            Some((k, s)) => (k, s),
            None => ("initial", &self.initial),
        }
    }
}

/// A stage's mesh is checked for (constrained) Delaunay unless the kernel
/// accepted non-Delaunay stars in it ([`Config::accept_non_delaunay`]):
/// then everything else is checked.
fn verify(stage: &'static str, mesh: &TetMesh, on: bool, non_delaunay_stars: usize) -> Result<(), Error> {
    if on && non_delaunay_stars > 0 {
        return verify_closed(stage, mesh, on);
    }
    if on {
        mesh.check(CheckOptions::delaunay())
            .map_err(|source| Error::Invalid { stage, source })?;
    }
    Ok(())
}

/// Flipped meshes are no longer Delaunay: check everything else.
fn verify_closed(stage: &'static str, mesh: &TetMesh, on: bool) -> Result<(), Error> {
    if on {
        mesh.check(CheckOptions::closed())
            .map_err(|source| Error::Invalid { stage, source })?;
    }
    Ok(())
}

/// [`mesh_stats`] plus the sizing conformity (`edge_h_volume`,
/// `edge_h_surface`: mean edge length over H; `sizing_growth`: the size's
/// largest change per unit length along an edge; see [`Conformity`]).
fn stage_stats(mesh: &TetMesh, sizing: &SizingField) -> Stats {
    let mut stats = mesh_stats(mesh);
    let c = sizing_conformity(mesh, sizing);
    for (key, value) in [
        ("edge_h_volume", c.volume),
        ("edge_h_surface", c.surface),
        ("sizing_growth", c.growth),
    ] {
        if value.is_finite() {
            stats.set_extra(key, value);
        }
    }
    stats
}

fn flip_extras(stats: &mut Stats, rep: &FlipReport) {
    stats.set_count("flips_23", rep.flips23 as u64);
    stats.set_count("flips_32", rep.flips32 as u64);
    stats.set_count("flips_44", rep.flips44 as u64);
}

/// Run the pipeline.
pub fn run(input: &Input, config: &Config, progress: &mut dyn FnMut(Progress)) -> Result<Outcome, Error> {
    config.validate()?;
    progress(Progress::Stage("surface"));
    let opts = SurfaceOptions {
        feature_angle_deg: config.feature_angle_deg,
        ..SurfaceOptions::default()
    };
    let surface = validate_surface(&input.points, &input.triangles, &input.tri_refs, &opts)?;
    if let Some(s) = &input.point_sizes {
        if s.len() != input.points.len() {
            return Err(Error::SizeCount {
                expected: input.points.len(),
                got: s.len(),
            });
        }
    }
    // Sizes per surface vertex, where the sizing is not in closed form.
    let closed = match &input.point_sizes {
        None => config.sizing.as_ref().and_then(SizingSpec::closed_form),
        Some(_) => None,
    };
    let surface_sizes = match (&closed, &input.point_sizes, &config.sizing) {
        (Some(_), _, _) => None,
        (None, Some(s), _) => Some(s.clone()),
        (None, None, Some(SizingSpec::Values(v))) => Some(v.clone()),
        (None, None, _) => Some(surface_spacing(&input.points, &input.triangles)),
    };
    if let Some(s) = &surface_sizes {
        if s.len() != input.points.len() {
            return Err(Error::SizeCount {
                expected: input.points.len(),
                got: s.len(),
            });
        }
    }
    progress(Progress::Stage("initial"));
    let t0 = Instant::now();
    let built = build_boundary(
        input,
        &surface,
        None,
        closed.clone(),
        surface_sizes.clone(),
        config,
    )?;
    // Surface refinement, once the size is known to be within
    // `max_elements` (on the input surface, which bounds the same volume).
    let mut refine_failed = None;
    let mut refine_kept = 0;
    let refined = match config.surface_refine {
        Some(max_edge) => {
            // With a gradation the field meshed is the graded one, finer
            // than the size given where that rises fast: refine to it (the
            // field built on the input surface), not to the raw size.
            let size = |t: usize, p: DVec3| -> f64 {
                if matches!(built.sizing, SizingField::Graded(_)) {
                    return built.sizing.eval(p);
                }
                match (&closed, &surface_sizes) {
                    (Some(f), _) => f.eval(p),
                    (None, Some(s)) => {
                        let tri = input.triangles[t];
                        let c = tri.map(|v| input.points[v as usize]);
                        let w = cvdt_boundary_recovery::refine_surface::barycentric(c, p);
                        (0..3).map(|k| w[k] * s[tri[k] as usize]).sum()
                    }
                    (None, None) => f64::NAN,
                }
            };
            let opts = SurfaceRefineOptions {
                max_edge,
                ..SurfaceRefineOptions::default()
            };
            match refine_surface(&surface, &size, &opts) {
                // `refine_surface` keeps a patch it cannot retriangulate
                // (rounding on a nearly degenerate one) as it is and refines
                // the rest; should it still fail so, the surface is meshed
                // as it is, and the stats say so (`surface_refine_failed`
                // without `surface_refine_kept_patches`).
                Err(RefineSurfaceError::Degenerate { triangle }) => {
                    refine_failed = Some(triangle);
                    None
                }
                other => other?,
            }
        }
        None => None,
    };
    // A refined surface that does not validate or cannot be recovered
    // (rounding on a nearly degenerate patch) is not the user's input's
    // fault: the input surface, already
    // recovered above, is meshed as it is, and the stats say so
    // (`surface_refine_rejected`).
    let mut refine_rejected = false;
    let (surface, built, refined_stats) = match refined {
        None => (surface, built, None),
        Some(r) => {
            // Patches kept as they are (nearly degenerate): the rest is
            // refined; the stats name the first and count them.
            if let Some(&t) = r.kept_degenerate.first() {
                refine_failed = Some(t);
                refine_kept = r.kept_degenerate.len();
            }
            let sizes = surface_sizes.map(|s| {
                let mut s2 = s.clone();
                s2.extend(r.parents.iter().map(|&(t, w)| {
                    let tri = input.triangles[t as usize];
                    (0..3).map(|k| w[k] * s[tri[k] as usize]).sum::<f64>()
                }));
                s2
            });
            let tri_patch = r.tri_patch;
            let refined_input = Input {
                points: r.points,
                triangles: r.triangles,
                tri_refs: r.tri_refs,
                point_sizes: None,
                faces: None,
            };
            let added = refined_input.points.len() - input.points.len();
            let rebuilt = validate_surface(
                &refined_input.points,
                &refined_input.triangles,
                &refined_input.tri_refs,
                &opts,
            )
            .map_err(Error::from)
            .and_then(|s2| {
                let b2 = build_boundary(&refined_input, &s2, Some(&tri_patch), closed, sizes, config)?;
                Ok((b2, s2))
            });
            match rebuilt {
                Ok((b2, s2)) => (s2, b2, Some((r.split_edges, r.patches, added))),
                Err(Error::Surface(_) | Error::Recovery(_)) => {
                    refine_rejected = true;
                    (surface, built, None)
                }
                Err(e) => return Err(e),
            }
        }
    };
    let recovery = RecoveryOptions::default();
    let Built {
        boundary,
        sizing,
        face_refs,
        steiner_points,
        folds,
        face_patch,
    } = built;
    let mut d = Delaunay::from_mesh(boundary.clone());
    d.set_fully_delaunay(cvdt_delaunay3d::is_fully_delaunay(&boundary));
    d.set_accept_non_delaunay(config.accept_non_delaunay);
    let h = |p: DVec3| sizing.eval(p);
    let report = refine_interior(&mut d, &h, &config.refine);
    let non_delaunay = d.non_delaunay_stars();
    progress(Progress::Refine {
        inserted: report.inserted,
    });
    let initial_mesh = d.into_mesh();
    verify("initial", &initial_mesh, config.verify, non_delaunay)?;
    let mut stats = stage_stats(&initial_mesh, &sizing);
    if non_delaunay > 0 {
        stats.set_count("non_delaunay_stars", non_delaunay as u64);
    }
    stats.set_seconds(t0.elapsed().as_secs_f64());
    stats.set_count("steiner_points", steiner_points as u64);
    if let Some(t) = refine_failed {
        stats.set_count("surface_refine_failed", t as u64);
        if refine_kept > 0 {
            stats.set_count("surface_refine_kept_patches", refine_kept as u64);
        }
    }
    if refine_rejected {
        stats.set_count("surface_refine_rejected", 1);
    }
    if let Some((edges, patches, added)) = refined_stats {
        stats.set_count("surface_refined_edges", edges as u64);
        stats.set_count("surface_refined_patches", patches as u64);
        stats.set_count("surface_refined_vertices", added as u64);
        stats.set_count("surface_folds_opened", folds as u64);
        if let Some(fp) = &face_patch {
            stats.set_count("surface_folds_left", count_folds(&initial_mesh, fp) as u64);
        }
    }
    stats.set_count("refine_rounds", report.rounds as u64);
    stats.set_count("refine_blocked", report.rejected_blocked as u64);
    let initial = StageResult {
        mesh: initial_mesh,
        stats,
        face_refs: None,
    };
    let mut stages = Vec::new();
    if config.until != Stage::Initial {
        progress(Progress::Stage("ccvdt"));
        let t1 = Instant::now();
        let cfg = cvdt_cvt::LloydConfig {
            max_iters: config.lloyd.max_iters,
            tol: config.lloyd.tol,
            density_exponent: config.lloyd.density_exponent,
            restrict: if config.lloyd.paper_rule {
                cvdt_cvt::Restriction::PaperRule
            } else {
                cvdt_cvt::Restriction::Clip
            },
            fixed_boundary: config.lloyd.fixed_boundary,
            boundary_distance: config.lloyd.boundary_distance,
            full_energy: config.lloyd.full_energy,
            surface_relax: config.lloyd.surface_relax,
            accept_non_delaunay: config.accept_non_delaunay,
            over_relaxation: config.lloyd.over_relaxation,
            lbfgs_memory: config.lloyd.lbfgs_memory,
            ..cvdt_cvt::LloydConfig::default()
        };
        let mut cb = |r: &cvdt_cvt::IterationRecord, _: &TetMesh| {
            progress(Progress::Lloyd {
                iteration: r.iteration + 1,
                d: r.d,
                f: r.energy,
            })
        };
        let lloyd_boundary = cvdt_cvt::Boundary {
            mesh: &boundary,
            surface: Some(cvdt_cvt::SurfaceInput {
                surface: &surface,
                options: &opts,
                recovery: &recovery,
            }),
        };
        let out = cvdt_cvt::lloyd(lloyd_boundary, &initial.mesh, &sizing, &cfg, &mut cb)?;
        // Without a single iteration (`max_iters: 0`) the mesh is the initial
        // one, with the non-Delaunay stars refinement accepted in it.
        let non_delaunay = out.records.last().map_or(non_delaunay, |r| r.non_delaunay_stars);
        verify("ccvdt", &out.mesh, config.verify, non_delaunay)?;
        let mut stats = stage_stats(&out.mesh, &sizing);
        if non_delaunay > 0 {
            stats.set_count("non_delaunay_stars", non_delaunay as u64);
        }
        stats.set_seconds(t1.elapsed().as_secs_f64());
        stats.set_iterations(out.iterations as u64);
        if out.stalled {
            stats.set_count("lloyd_stalled", 1);
        }
        if let Some(last) = out.records.last() {
            stats.set_extra("lloyd_d", last.d);
            stats.set_extra("lloyd_f", last.energy);
        }
        // Where the iteration's time goes (seconds in all, and per iteration
        // in milliseconds): cells and centres, boundary moves with their
        // re-recovery, the Delaunay rebuild.
        let sum = |f: fn(&cvdt_cvt::IterationRecord) -> f64| out.records.iter().map(f).sum::<f64>();
        let (cells, boundary_s, rebuild) = (
            sum(|r| r.centroid_seconds),
            sum(|r| r.boundary_seconds),
            sum(|r| r.rebuild_seconds),
        );
        stats.set_extra("lloyd_cells_seconds", cells);
        stats.set_extra("lloyd_boundary_seconds", boundary_s);
        stats.set_extra("lloyd_rebuild_seconds", rebuild);
        if out.iterations > 0 {
            let ms = 1e3 / out.iterations as f64;
            stats.set_extra("lloyd_ms_per_iteration", (cells + boundary_s + rebuild) * ms);
        }
        // Iterations whose mesh was updated by relocation and flips rather
        // than rebuilt, the flips they took and the vertices they removed
        // and inserted again.
        let relocated = out.records.iter().filter(|r| r.relocated).count();
        stats.set_count("lloyd_relocated", relocated as u64);
        let flips: usize = out.records.iter().map(|r| r.repair_flips).sum();
        stats.set_count("lloyd_repair_flips", flips as u64);
        let reinserted: usize = out.records.iter().map(|r| r.reinserted).sum();
        stats.set_count("lloyd_reinserted", reinserted as u64);
        let held: usize = out.records.iter().map(|r| r.held).sum();
        stats.set_count("lloyd_held", held as u64);
        stats.set_count("lloyd_boundary_moved", out.boundary_moved as u64);
        let projected: usize = out.records.iter().map(|r| r.projected).sum();
        stats.set_count("lloyd_projected", projected as u64);
        stats.set_count("lloyd_dropped", out.dropped.total() as u64);
        // By cause, when any: centre outside its region, near the boundary
        // next to a fixed or a movable vertex, refused by the rebuild.
        let d = &out.dropped;
        for (key, n) in [
            ("lloyd_dropped_outside", d.outside),
            ("lloyd_dropped_near_fixed", d.near_fixed),
            ("lloyd_dropped_near_movable", d.near_movable),
            ("lloyd_dropped_rejected", d.rejected),
        ] {
            if n > 0 {
                stats.set_count(key, n as u64);
            }
        }
        if config.lloyd.lbfgs_memory > 0 {
            let count = |f: fn(&cvdt_cvt::IterationRecord) -> bool| {
                out.records.iter().filter(|r| f(r)).count() as u64
            };
            stats.set_count("lloyd_lbfgs_steps", count(|r| r.lbfgs_step));
            stats.set_count("lloyd_lbfgs_rejected", count(|r| r.lbfgs_rejected));
        }
        let ccvdt_mesh = out.mesh;
        let ccvdt_refs = out.face_refs;
        stages.push((
            "ccvdt",
            StageResult {
                mesh: ccvdt_mesh.clone(),
                stats,
                face_refs: ccvdt_refs.clone(),
            },
        ));
        if config.until == Stage::Local {
            progress(Progress::Stage("ccvdt_local"));
            let t2 = Instant::now();
            let mut m = ccvdt_mesh;
            let LocalAfter {
                flips: rep,
                angles,
                split,
                poor_split,
            } = local_after_ccvdt(&mut m, ccvdt_refs.as_ref().unwrap_or(&face_refs), config);
            verify_closed("ccvdt_local", &m, config.verify)?;
            let mut stats = stage_stats(&m, &sizing);
            if split > 0 {
                stats.set_count("flat_split", split as u64);
            }
            if poor_split > 0 {
                stats.set_count("poor_split", poor_split as u64);
            }
            stats.set_seconds(t2.elapsed().as_secs_f64());
            flip_extras(&mut stats, &rep);
            if let Some(a) = angles {
                stats.set_count("angles_out_before", a.out_before as u64);
                stats.set_count("angles_out_after", a.out_after as u64);
                stats.set_count("angles_moves", a.moves as u64);
                stats.set_count("angles_flips", a.flips.flips() as u64);
            }
            stages.push((
                "ccvdt_local",
                StageResult {
                    mesh: m,
                    stats,
                    face_refs: ccvdt_refs,
                },
            ));
        }
    }
    if config.baseline {
        progress(Progress::Stage("local"));
        let t3 = Instant::now();
        let mut m = initial.mesh.clone();
        let rep = local_baseline(&mut m, &config.local);
        verify_closed("local", &m, config.verify)?;
        let mut stats = stage_stats(&m, &sizing);
        stats.set_seconds(t3.elapsed().as_secs_f64());
        stats.set_iterations(rep.rounds as u64);
        stages.push((
            "local",
            StageResult {
                mesh: m,
                stats,
                face_refs: None,
            },
        ));
    }
    Ok(Outcome {
        surface,
        boundary,
        sizing,
        face_refs,
        steiner_points,
        initial,
        stages,
    })
}

/// What [`local_after_ccvdt`] did.
#[derive(Clone, Debug)]
pub struct LocalAfter {
    /// The flips (of the smoothing rounds, or of the flips alone), over
    /// every run after a split too.
    pub flips: FlipReport,
    /// The angle clean-up, when it ran (a second run after splits adds its
    /// moves and flips, and gives the count left).
    pub angles: Option<AngleReport>,
    /// Flat tetrahedra split ([`Config::split_flat`]).
    pub split: usize,
    /// Vertices added for poor tetrahedra ([`Config::split_poor`]).
    pub poor_split: usize,
}

/// The boundary and interface vertices the angle clean-up may slide in the
/// plane of their faces ([`cvdt_flips::improve_angles_sliding`], which
/// checks that the faces lie in one axis-aligned plane): every vertex of a
/// constrained face whose faces all carry one surface id in `face_refs`
/// (between faces of different ids a move would shift the border between
/// them); none with a fixed boundary ([`LloydOptions::fixed_boundary`]) or
/// with the surface kept as given ([`Config::surface_refine`] `None`: a
/// surface mesh made to match another part's must keep its vertices; on a
/// 12-triangle cube kept at `--size 0.1` sliding also left more tetrahedra
/// out of bounds, 506 against 429, where on refined surfaces it leaves
/// fewer).
fn sliding_vertices(m: &TetMesh, face_refs: &HashMap<[VertId; 3], i32>, config: &Config) -> Vec<bool> {
    if config.lloyd.fixed_boundary || config.surface_refine.is_none() {
        return Vec::new();
    }
    // The one surface id of each vertex's faces: `Some(Some(id))`, or
    // `Some(None)` when they differ or one is unknown.
    let mut id: Vec<Option<Option<i32>>> = vec![None; m.num_points()];
    for t in m.live_tets() {
        for i in 0..4 {
            if !m.is_constrained(t, i) {
                continue;
            }
            let mut key = m.face_verts(t, i);
            key.sort_unstable();
            let r = face_refs.get(&key).copied();
            for w in key {
                if w.is_infinite() {
                    continue;
                }
                let e = &mut id[w.idx()];
                *e = match (*e, r) {
                    (None, r) => Some(r),
                    (Some(Some(a)), Some(b)) if a == b => Some(Some(a)),
                    _ => Some(None),
                };
            }
        }
    }
    id.into_iter().map(|e| matches!(e, Some(Some(_)))).collect()
}

/// The local stage after CCVDT as `config` says: the smoothing alternated
/// with the flips ([`Config::smooth_after_ccvdt`]) or the flips alone, the
/// angle clean-up ([`Config::angles`]), and where tetrahedra under Q 0.1
/// are left, their split ([`Config::split_flat`]) and the same again. The
/// angle clean-up also slides boundary vertices within flat axis-aligned
/// faces of one surface id (`face_refs`, the mesh's faces' ids), unless
/// the boundary is fixed or the surface kept as given.
pub fn local_after_ccvdt(
    m: &mut TetMesh,
    face_refs: &HashMap<[VertId; 3], i32>,
    config: &Config,
) -> LocalAfter {
    let slide = sliding_vertices(m, face_refs, config);
    let smooth_or_flip = |m: &mut TetMesh| {
        if config.smooth_after_ccvdt {
            let after = LocalConfig {
                rounds: config.smooth_rounds,
                ..config.local
            };
            local_baseline(m, &after).flips
        } else {
            optimise(m, &config.flips)
        }
    };
    let flips = smooth_or_flip(m);
    let mut angles = config.angles.map(|a| improve_angles_sliding(m, &a, &slide));
    let split = if config.split_flat {
        steiner::split_flat(m)
    } else {
        0
    };
    // The angle clean-up after a change, its figures added to the first run's.
    let again = |m: &mut TetMesh, angles: &mut Option<AngleReport>| {
        if let (Some(a), Some(first)) = (config.angles, angles.as_mut()) {
            let again = improve_angles_sliding(m, &a, &slide);
            first.out_after = again.out_after;
            first.moves += again.moves;
            first.flips.accumulate(&again.flips);
        }
    };
    let mut flips = flips;
    if split > 0 {
        let more = smooth_or_flip(m);
        flips.accumulate(&more);
        again(m, &mut angles);
    }
    let mut poor_split = 0;
    if let Some(a) = config.angles {
        for _ in 0..config.split_poor {
            let added = steiner::split_poor(m, &a);
            if added.is_empty() {
                break;
            }
            poor_split += added.len();
            if config.smooth_after_ccvdt {
                // Four rounds: on paper3 as good as ten (8 poor left
                // against 11, Q_min 0.312 against 0.310) and 0.2-0.4 s
                // sooner; paper2, shell unchanged.
                let near = LocalConfig {
                    rounds: 4,
                    ..config.local
                };
                let more = local_baseline_near(m, &near, &added, 2).flips;
                flips.accumulate(&more);
            } else {
                let more = optimise(m, &config.flips);
                flips.accumulate(&more);
            }
            again(m, &mut angles);
        }
    }
    LocalAfter {
        flips,
        angles,
        split,
        poor_split,
    }
}

/// The recovered boundary tetrahedralization of a validated surface and
/// the sizing field over it, after the `max_elements` check.
struct Built {
    boundary: TetMesh,
    sizing: SizingField,
    face_refs: HashMap<[VertId; 3], i32>,
    steiner_points: usize,
    /// Flat tetrahedra moved out of the domain ([`open_folds`]).
    folds: usize,
    /// With a refined surface, the flat patch of each constrained face
    /// ([`face_patches`]), to count the folds left ([`count_folds`]).
    face_patch: Option<HashMap<[VertId; 3], u32>>,
}

/// Recover `surface` (of `input`), classify its regions, move the folds of
/// refined patches out of the domain (`tri_patch`: the flat patch of the
/// input each triangle of a refined surface lies in), and build the
/// sizing field: `closed` when given in closed form, else the per-vertex
/// `surface_sizes` interpolated over the boundary tetrahedralization; then
/// refuse it when it asks for more than `max_elements` tetrahedra.
fn build_boundary(
    input: &Input,
    surface: &Surface,
    tri_patch: Option<&[u32]>,
    closed: Option<SizingField>,
    surface_sizes: Option<Vec<f64>>,
    config: &Config,
) -> Result<Built, Error> {
    let recovery = RecoveryOptions::default();
    let mut rec = recover(surface, &recovery)?;
    classify_regions(&mut rec, surface);
    let folds = tri_patch.map_or(0, |p| open_folds(&mut rec, p));
    let face_patch = tri_patch.map(|p| face_patches(&rec, p));
    let steiner_points = rec.steiner_edge + rec.steiner_face;
    let mut face_refs = HashMap::new();
    for (t, faces) in rec.subfaces.iter().enumerate() {
        for f in faces {
            let mut k = *f;
            k.sort_unstable();
            face_refs.insert(k, input.tri_refs[t]);
        }
    }
    let boundary = rec.delaunay.mesh().clone();
    verify("boundary", &boundary, config.verify, 0)?;

    // Sizing: given in closed form, or per-vertex values interpolated over
    // the boundary tetrahedralization.
    let sizing = match (closed, surface_sizes) {
        (Some(field), _) => field,
        (None, surface_sizes) => {
            let surface_sizes = surface_sizes.expect("sizes per vertex where not in closed form");
            let values = steiner_sizes(&boundary, surface, &rec.edges, &rec.on_surface, &surface_sizes);
            SizingField::Control(ControlSpace::new(boundary.clone(), values)?)
        }
    };

    let sizing = graded_sizing(sizing, config.gradation, &input.points)?;
    let estimated = estimated_elements(&boundary, &sizing);
    if estimated.is_nan() || estimated > config.max_elements as f64 {
        return Err(Error::TooLarge {
            estimated,
            limit: config.max_elements,
        });
    }
    Ok(Built {
        boundary,
        sizing,
        face_refs,
        steiner_points,
        folds,
        face_patch,
    })
}

/// The sizing field meshed for a [`Config::gradation`] limit `g`:
/// `sizing` with its growth limited to `g` per unit length
/// ([`cvdt_sizing::Graded`] over the bounding box of `points`, which enter
/// exactly), or `sizing` itself when there is no limit or when it is in
/// closed form and grows no faster already ([`SizingField::lipschitz_bound`]
/// at most `g`): the limit would change nothing but for the rounding of
/// the grid `Graded` interpolates on, and cost its construction (the
/// paper's Example 1, slope 0.19, at `--gradation 0.3` took twice the time
/// for a different mesh of the same quality).
pub fn graded_sizing(
    sizing: SizingField,
    gradation: Option<f64>,
    points: &[DVec3],
) -> Result<SizingField, SizingError> {
    let Some(g) = gradation else {
        return Ok(sizing);
    };
    if sizing.lipschitz_bound().is_some_and(|l| l <= g) {
        return Ok(sizing);
    }
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    Ok(SizingField::Graded(Box::new(cvdt_sizing::Graded::new(
        sizing, g, lo, hi, points,
    )?)))
}

/// The default size at each point: the harmonic mean of the lengths of the
/// surface edges at it, `n / Σ 1/l` (each edge counted once per triangle
/// holding it). The harmonic mean follows the short edges: at the rim of a
/// CAD cylinder's fan-triangulated cap (radius 0.5, 64 rim edges of 0.05,
/// spokes of 0.5, side edges of 2) the arithmetic mean followed the long
/// edges and the mesh came out flat (`cvdt mesh cyl.stl` without `--size`:
/// mean Q 0.027); with the harmonic mean it is 0.693.
/// On well-shaped surfaces the two differ by a few percent (the torus
/// fixture's default mesh: mean Q 0.789 with the arithmetic mean, 0.792).
/// A point on no triangle (a volume mesh's interior vertex, a stray OBJ
/// point: kept as an interior point) gets the mean over the points on
/// triangles. A zero-length edge is skipped (the surface check refuses
/// coincident points before any size is used).
pub fn surface_spacing(points: &[DVec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut inv_sum = vec![0.0; points.len()];
    let mut count = vec![0u32; points.len()];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let l = (points[a] - points[b]).length();
            if l.is_nan() || l <= 0.0 {
                continue;
            }
            for v in [a, b] {
                inv_sum[v] += 1.0 / l;
                count[v] += 1;
            }
        }
    }
    let spacing: Vec<Option<f64>> = inv_sum
        .iter()
        .zip(&count)
        .map(|(s, &c)| (c > 0).then(|| c as f64 / s))
        .collect();
    let used = spacing.iter().flatten().count();
    let fill = spacing.iter().flatten().sum::<f64>() / used.max(1) as f64;
    spacing.into_iter().map(|m| m.unwrap_or(fill)).collect()
}

/// Sizes of all boundary-mesh vertices: the input values for surface
/// points, linear interpolation along the input edge or over the input
/// triangle for Steiner points.
fn steiner_sizes(
    mesh: &TetMesh,
    surface: &Surface,
    edges: &[[u32; 2]],
    on: &[OnSurface],
    sizes: &[f64],
) -> Vec<f64> {
    let mut out = sizes.to_vec();
    let pts = surface.points();
    for v in sizes.len()..mesh.num_points() {
        let p = mesh.point(VertId(v as u32));
        let h = match on.get(v) {
            Some(OnSurface::Edge(e)) => {
                let [a, b] = edges[*e as usize];
                interpolate_on_segment(
                    pts[a as usize],
                    pts[b as usize],
                    sizes[a as usize],
                    sizes[b as usize],
                    p,
                )
            }
            Some(OnSurface::Triangle(t)) => {
                let tri = surface.triangles()[*t as usize];
                interpolate_on_triangle(tri.map(|i| pts[i as usize]), tri.map(|i| sizes[i as usize]), p)
            }
            _ => sizes.iter().copied().fold(f64::INFINITY, f64::min),
        };
        out.push(h);
    }
    out
}

/// A tetrahedron of the domain near `p`, for walks (or NONE).
pub fn any_domain_tet(mesh: &TetMesh) -> TetId {
    mesh.domain_tets().next().unwrap_or(TetId::NONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default size at a point is the harmonic mean of its edges (each
    /// counted once per triangle): a long thin fan gives its apex and rim
    /// sizes near their short edges, a regular grid its edge length, and a
    /// point on no triangle the mean of the others.
    #[test]
    fn surface_spacing_is_the_harmonic_mean_of_the_edges_at_each_point() {
        // A fan of two thin triangles: 0-1 and 0-2 long (2), 1-2, 2-3 short.
        let points = vec![
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 0.05, 0.0),
            DVec3::new(2.0, 0.1, 0.0),
            DVec3::new(9.0, 9.0, 9.0),
        ];
        let triangles = [[0, 1, 2], [0, 2, 3]];
        let h = surface_spacing(&points, &triangles);
        let len = |a: usize, b: usize| (points[a] - points[b]).length();
        let harmonic = |ls: &[f64]| ls.len() as f64 / ls.iter().map(|l| 1.0 / l).sum::<f64>();
        let want = [
            harmonic(&[len(0, 1), len(0, 2), len(0, 2), len(0, 3)]),
            harmonic(&[len(0, 1), len(1, 2)]),
            harmonic(&[len(1, 2), len(0, 2), len(0, 2), len(2, 3)]),
            harmonic(&[len(2, 3), len(0, 3)]),
        ];
        for v in 0..4 {
            assert!(
                (h[v] - want[v]).abs() <= 1e-14 * want[v],
                "{v}: {} against {}",
                h[v],
                want[v]
            );
        }
        // The rim points follow their short edges, far below the mean.
        assert!(h[2] < 0.2 && h[1] < 0.1, "{h:?}");
        assert!((h[4] - h[..4].iter().sum::<f64>() / 4.0).abs() < 1e-15);
        // A regular grid of squares split in two: the sides and diagonals.
        let (points, triangles) = cvdt_test_support::box_mesh(DVec3::ZERO, DVec3::ONE, 4);
        let h = surface_spacing(&points, &triangles);
        assert!(h.iter().all(|&x| x > 0.25 && x < 0.25 * 2f64.sqrt()), "{h:?}");
    }

    /// The unit cube as 12 triangles, one surface id.
    fn unit_box_12() -> Input {
        let (points, triangles) = cvdt_test_support::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
        Input {
            tri_refs: vec![1; triangles.len()],
            points,
            triangles,
            point_sizes: None,
            faces: None,
        }
    }

    /// A box given as 12 triangles and meshed at H = 0.1: its surface is
    /// refined to the size (the input triangles exactly tiled: same
    /// volume), so the elements at the boundary follow H; kept as it is,
    /// they stretch from 0.1 inside to 1 on the surface.
    #[test]
    fn a_coarse_surface_is_refined_to_the_size() {
        let input = unit_box_12();
        let config = Config {
            sizing: Some(SizingSpec::Constant(0.1)),
            ..Config::default()
        };
        let refined = run(&input, &config, &mut |_| {}).unwrap();
        let kept = run(
            &input,
            &Config {
                surface_refine: None,
                ..config.clone()
            },
            &mut |_| {},
        )
        .unwrap();
        let last = |o: &Outcome| o.stages.last().unwrap().1.stats.clone();
        let (r, k) = (last(&refined), last(&kept));
        assert!(refined.surface.points().len() > 500);
        assert_eq!(kept.surface.points().len(), 8);
        assert!(
            refined.surface_coarseness() < 1.1,
            "{}",
            refined.surface_coarseness()
        );
        assert!(kept.surface_coarseness() > 5.0);
        assert!(
            r.q_avg() > 0.74 && r.q_min() > 0.25,
            "{} {}",
            r.q_avg(),
            r.q_min()
        );
        assert!(r.q_avg() > k.q_avg() + 0.05, "{} vs {}", r.q_avg(), k.q_avg());
        let volume: f64 = refined
            .stages
            .last()
            .unwrap()
            .1
            .mesh
            .domain_tets()
            .map(|t| refined.stages.last().unwrap().1.mesh.volume(t))
            .sum();
        assert!((volume - 1.0).abs() < 1e-12, "{volume}");
    }

    /// The angle clean-up slides the boundary vertices of the box's faces
    /// within their faces: each keeps the coordinate of its face bit for
    /// bit, edge and corner vertices stay, the boundary faces keep their
    /// surface ids, area 6 and volume 1; with `fixed_boundary`, or with the
    /// surface kept as given, no boundary vertex moves after CCVDT.
    #[test]
    fn boundary_vertices_slide_in_their_faces_unless_the_boundary_is_fixed() {
        let input = unit_box_12();
        let config = Config {
            sizing: Some(SizingSpec::Constant(0.1)),
            ..Config::default()
        };
        let mut fixed = config.clone();
        fixed.lloyd.fixed_boundary = true;
        let kept = Config {
            surface_refine: None,
            ..config.clone()
        };
        for (config, sliding) in [(config, true), (fixed, false), (kept, false)] {
            let out = run(&input, &config, &mut |_| {}).unwrap();
            let stage = |name: &str| &out.stages.iter().find(|(k, _)| *k == name).unwrap().1;
            let (before, after) = (&stage("ccvdt").mesh, &stage("ccvdt_local").mesh);
            let faces = after.boundary_faces();
            let on_box = |c: f64| c == 0.0 || c == 1.0;
            let mut moved = 0;
            let mut seen = vec![false; after.num_points()];
            for f in &faces {
                for v in after.face(*f) {
                    if std::mem::replace(&mut seen[v.idx()], true) {
                        continue;
                    }
                    let (p0, p1) = (before.point(v), after.point(v));
                    let axes: Vec<usize> = (0..3).filter(|&a| on_box(p0[a])).collect();
                    assert!(!axes.is_empty(), "{v:?} at {p0} is not on the box");
                    for &a in &axes {
                        assert_eq!(p0[a].to_bits(), p1[a].to_bits(), "{v:?} left its face");
                    }
                    if axes.len() > 1 {
                        assert_eq!(p0, p1, "edge or corner vertex {v:?} moved");
                    }
                    moved += usize::from(p0 != p1);
                }
            }
            if sliding {
                assert!(moved > 0, "no boundary vertex slid");
            } else {
                assert_eq!(moved, 0, "a boundary vertex moved with a fixed or kept surface");
            }
            let area: f64 = faces
                .iter()
                .map(|f| {
                    let [a, b, c] = after.face(*f).map(|v| after.point(v));
                    (b - a).cross(c - a).length() / 2.0
                })
                .sum();
            assert!((area - 6.0).abs() < 1e-12, "{area}");
            let volume: f64 = after.domain_tets().map(|t| after.volume(t)).sum();
            assert!((volume - 1.0).abs() < 1e-12, "{volume}");
            let vm = to_volume_mesh(after, stage("ccvdt_local").face_refs(&out));
            assert_eq!(vm.triangles.len(), faces.len());
            assert!(vm.tri_refs.iter().all(|&r| r == 1));
        }
    }

    /// A rotated 12-triangle box, an icosahedron, and an axis-aligned box
    /// holding a rotated one (two regions), meshed at a size far below
    /// their triangles: tilted and curved faces are refined too, in their
    /// planes, with no flat tetrahedron left at a surface (`open_folds`,
    /// and the shifted symmetric vertices). Kept as they are, the boundary
    /// elements stretch to the surface triangles (mean Q 0.47 and 7
    /// elements below 0.1 for the nested boxes at H = 0.12).
    #[test]
    fn coarse_tilted_and_curved_surfaces_are_refined_without_flat_elements() {
        let rot = glam::DMat3::from_euler(glam::EulerRot::XYZ, 0.3, 0.7, -0.4);
        let mut tilted = unit_box_12();
        for p in &mut tilted.points {
            *p = rot * *p + DVec3::new(3.0, -1.0, 0.5);
        }
        let (points, triangles) = cvdt_test_support::icosphere(DVec3::ZERO, 1.0, 0, true);
        let ico = Input {
            tri_refs: vec![1; triangles.len()],
            points,
            triangles,
            point_sizes: None,
            faces: None,
        };
        let (outer, inner) = (
            cvdt_test_support::box_mesh(DVec3::ZERO, DVec3::splat(2.0), 1),
            cvdt_test_support::box_mesh(DVec3::splat(-0.5), DVec3::splat(0.5), 1),
        );
        let inner = (inner.0.iter().map(|&p| rot * p + DVec3::ONE).collect(), inner.1);
        let (points, triangles) = cvdt_test_support::merge(outer, inner);
        let nested = Input {
            tri_refs: (0..24).map(|k| if k < 12 { 1 } else { 2 }).collect(),
            points,
            triangles,
            point_sizes: None,
            faces: None,
        };
        let cases = [
            ("tilted box", &tilted, 0.2, vec![1.0]),
            ("icosahedron", &ico, 0.2, vec![2.5361507101204]),
            ("nested boxes", &nested, 0.2, vec![7.0, 1.0]),
        ];
        for (name, input, h, volumes) in cases {
            let config = Config {
                sizing: Some(SizingSpec::Constant(h)),
                ..Config::default()
            };
            let refined = run(input, &config, &mut |_| {}).unwrap();
            let kept = run(
                input,
                &Config {
                    surface_refine: None,
                    ..config.clone()
                },
                &mut |_| {},
            )
            .unwrap();
            let (mesh, r) = {
                let s = &refined.stages.last().unwrap().1;
                (&s.mesh, &s.stats)
            };
            let k = &kept.stages.last().unwrap().1.stats;
            assert!(
                refined.surface_coarseness() < 1.1,
                "{name}: {}",
                refined.surface_coarseness()
            );
            assert_eq!(
                refined.initial.stats.count("surface_folds_left"),
                Some(0),
                "{name}"
            );
            assert!(r.q_min() > 0.2, "{name}: Q_min {}", r.q_min());
            assert!(
                r.q_avg() > k.q_avg() + 0.05,
                "{name}: {} vs {}",
                r.q_avg(),
                k.q_avg()
            );
            // The volume of each region, to rounding (the icosahedron's
            // from its formula, to 13 digits).
            let mut got = std::collections::BTreeMap::new();
            for t in mesh.domain_tets() {
                *got.entry(mesh.region(t)).or_insert(0.0) += mesh.volume(t);
            }
            let mut got: Vec<f64> = got.into_values().collect();
            got.sort_by(|a, b| b.total_cmp(a));
            assert_eq!(got.len(), volumes.len(), "{name}");
            for (g, v) in got.iter().zip(&volumes) {
                assert!((g - v).abs() < 1e-12 * v, "{name}: {got:?} for {volumes:?}");
            }
        }
    }

    /// A size that would need 1e19 tetrahedra is refused at once.
    /// With a gradation the surface is refined to the graded field (finer
    /// than the sizes given where they rise fast), not to the raw sizes: it
    /// used to keep surface edges 1.3 times longer than the field meshed.
    #[test]
    fn the_surface_is_refined_to_the_graded_size() {
        let mut input = unit_box_12();
        let sizes = input
            .points
            .iter()
            .map(|p| if p.x == 0.0 && p.y == 0.0 { 0.05 } else { 0.3 })
            .collect();
        input.point_sizes = Some(sizes);
        let config = Config {
            gradation: Some(0.1),
            until: Stage::Initial,
            ..Config::default()
        };
        let out = run(&input, &config, &mut |_| {}).unwrap();
        let c = out.surface_coarseness();
        assert!(c < 1.1, "surface edges {c} H of the graded field");
    }

    #[test]
    fn absurd_sizes_are_refused_before_refinement() {
        let input = unit_box_12();
        let config = Config {
            sizing: Some(SizingSpec::Constant(1e-6)),
            ..Config::default()
        };
        let e = run(&input, &config, &mut |_| {}).unwrap_err();
        let Error::TooLarge { estimated, limit } = e else {
            panic!("{e}")
        };
        // The unit cube over the regular tetrahedron of edge 1e-6.
        assert!((estimated / (6.0 * 2f64.sqrt() * 1e18) - 1.0).abs() < 1e-9);
        assert_eq!(limit, 50_000_000);
    }

    /// Each out-of-range option is refused by name before any work.
    #[test]
    fn options_out_of_range_are_refused_by_name() {
        Config::default().validate().unwrap();
        type Set = Box<dyn Fn(&mut Config)>;
        let cases: Vec<(&str, Set)> = vec![
            (
                "sizing",
                Box::new(|c| c.sizing = Some(SizingSpec::Constant(-0.3))),
            ),
            ("sizing", Box::new(|c| c.sizing = Some(SizingSpec::Constant(0.0)))),
            ("density_exponent", Box::new(|c| c.lloyd.density_exponent = -5.0)),
            ("density_exponent", Box::new(|c| c.lloyd.density_exponent = 1e300)),
            ("over_relaxation", Box::new(|c| c.lloyd.over_relaxation = 2.5)),
            ("lbfgs_memory", Box::new(|c| c.lloyd.lbfgs_memory = 1 << 40)),
            ("gradation", Box::new(|c| c.gradation = Some(0.0))),
            ("refine.filter", Box::new(|c| c.refine.filter = f64::NAN)),
            ("refine.offset", Box::new(|c| c.refine.offset = -1.0)),
            ("lloyd.tol", Box::new(|c| c.lloyd.tol = -1.0)),
            ("feature_angle_deg", Box::new(|c| c.feature_angle_deg = 200.0)),
            ("flips.bad_quality", Box::new(|c| c.flips.bad_quality = 2.0)),
        ];
        for (name, set) in cases {
            let mut c = Config::default();
            set(&mut c);
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(name) || name == "sizing", "{name}: {e}");
            // And run() refuses it before validating the surface.
            let r = run(&Input::default(), &c, &mut |_| {});
            assert!(
                matches!(r, Err(Error::Config(_) | Error::Sizing(_))),
                "{name}: {r:?}"
            );
        }
    }
}
