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
mod output;
pub mod refine;

pub use output::{boundary_face_refs, to_volume_mesh};
pub use refine::{refine_interior, RefineConfig, RefineReport};

use cvdt_boundary_recovery::surface::{validate_surface, Surface, SurfaceError, SurfaceOptions};
use cvdt_boundary_recovery::{classify_regions, recover, OnSurface, RecoveryError, RecoveryOptions};
use cvdt_delaunay3d::Delaunay;
use cvdt_flips::{local_baseline, optimise, FlipConfig, FlipReport, LocalConfig};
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
}

impl Default for Config {
    fn default() -> Self {
        Config {
            sizing: None,
            until: Stage::Local,
            baseline: false,
            feature_angle_deg: 60.0,
            refine: RefineConfig::default(),
            lloyd: LloydOptions::default(),
            flips: FlipConfig::default(),
            local: LocalConfig::default(),
            verify: true,
            accept_non_delaunay: true,
        }
    }
}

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
    /// lines, re-recovering the boundary.
    pub fixed_boundary: bool,
    /// Centres closer than this times H to the boundary get the §4.3
    /// treatment (dropped, or projection/merge). Default 0.25.
    pub boundary_distance: f64,
    /// Measure the energy F over every cell, fixed vertices' too (the
    /// quantity Lloyd provably decreases). Default false: F over the free
    /// vertices' cells only, which skips the costly clipped cells of the
    /// surface vertices (several times faster on curved surfaces).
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
    /// The sizing field is invalid.
    #[error("invalid sizing field: {0}")]
    Sizing(#[from] SizingError),
    /// A per-point size array of the wrong length.
    #[error("{got} sizes given for {expected} surface points")]
    SizeCount {
        /// Points.
        expected: usize,
        /// Sizes.
        got: usize,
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
    /// Mean over the input surface edges of (edge length / H at its
    /// midpoint). cvdt keeps the input surface as it is (it never remeshes
    /// it), so a value well above 1 means the boundary elements will be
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

fn flip_extras(stats: &mut Stats, rep: &FlipReport) {
    stats.set_extra("flips_23", rep.flips23 as f64);
    stats.set_extra("flips_32", rep.flips32 as f64);
    stats.set_extra("flips_44", rep.flips44 as f64);
}

/// Run the pipeline.
pub fn run(input: &Input, config: &Config, progress: &mut dyn FnMut(Progress)) -> Result<Outcome, Error> {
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

    progress(Progress::Stage("initial"));
    let t0 = Instant::now();
    let recovery = RecoveryOptions::default();
    let mut rec = recover(&surface, &recovery)?;
    classify_regions(&mut rec, &surface);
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
    let sizing = match (
        &input.point_sizes,
        config.sizing.as_ref().and_then(SizingSpec::closed_form),
    ) {
        (None, Some(field)) => field,
        (given, _) => {
            let surface_sizes = match (given, &config.sizing) {
                (Some(s), _) => s.clone(),
                (None, Some(SizingSpec::Values(v))) => v.clone(),
                _ => mean_edge_lengths(&input.points, &input.triangles),
            };
            if surface_sizes.len() != input.points.len() {
                return Err(Error::SizeCount {
                    expected: input.points.len(),
                    got: surface_sizes.len(),
                });
            }
            let values = steiner_sizes(&boundary, &surface, &rec.edges, &rec.on_surface, &surface_sizes);
            SizingField::Control(ControlSpace::new(boundary.clone(), values)?)
        }
    };

    let mut d = Delaunay::from_mesh(boundary.clone());
    d.set_accept_non_delaunay(config.accept_non_delaunay);
    let h = |p: DVec3| sizing.eval(p);
    let report = refine_interior(&mut d, &h, &config.refine);
    let non_delaunay = d.non_delaunay_stars();
    progress(Progress::Refine {
        inserted: report.inserted,
    });
    let initial_mesh = d.into_mesh();
    verify("initial", &initial_mesh, config.verify, non_delaunay)?;
    let mut stats = mesh_stats(&initial_mesh);
    if non_delaunay > 0 {
        stats.set_extra("non_delaunay_stars", non_delaunay as f64);
    }
    stats.set_seconds(t0.elapsed().as_secs_f64());
    stats.set_extra("steiner_points", steiner_points as f64);
    stats.set_extra("refine_rounds", report.rounds as f64);
    stats.set_extra("refine_blocked", report.rejected_blocked as f64);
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
        let non_delaunay = out.records.last().map_or(0, |r| r.non_delaunay_stars);
        verify("ccvdt", &out.mesh, config.verify, non_delaunay)?;
        let mut stats = mesh_stats(&out.mesh);
        if non_delaunay > 0 {
            stats.set_extra("non_delaunay_stars", non_delaunay as f64);
        }
        stats.set_seconds(t1.elapsed().as_secs_f64());
        stats.set_iterations(out.iterations as u64);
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
        stats.set_extra("lloyd_boundary_moved", out.boundary_moved as f64);
        let projected: usize = out.records.iter().map(|r| r.projected).sum();
        stats.set_extra("lloyd_projected", projected as f64);
        stats.set_extra("lloyd_dropped", out.dropped.total() as f64);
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
            let rep = optimise(&mut m, &config.flips);
            verify_closed("ccvdt_local", &m, config.verify)?;
            let mut stats = mesh_stats(&m);
            stats.set_seconds(t2.elapsed().as_secs_f64());
            flip_extras(&mut stats, &rep);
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
        let mut stats = mesh_stats(&m);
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

/// Mean length of the surface edges at each point (0 for unused points).
pub fn mean_edge_lengths(points: &[DVec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut sum = vec![0.0; points.len()];
    let mut count = vec![0u32; points.len()];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let l = (points[a] - points[b]).length();
            sum[a] += l;
            sum[b] += l;
            count[a] += 1;
            count[b] += 1;
        }
    }
    sum.iter()
        .zip(&count)
        .map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 })
        .collect()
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
