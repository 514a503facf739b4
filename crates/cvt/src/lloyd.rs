//! The constrained Lloyd iteration of Du–Wang 2003 §4 (steps 1–4).
//!
//! Each iteration: (1) the mass centre of every free vertex's restricted
//! Voronoi cell under `rho = H^-exponent` ([`crate::cell`]), with the energy
//! `F = Σ_i ∫_{V_i} rho |x - z_i|^2` of the current generators — every
//! vertex of the mesh, fixed ones included, since the constrained CVT
//! functional (Definition 3.2) sums over all generators (only the free
//! ones without [`LloydConfig::full_energy`]); (2) §4.3: a centre
//! outside its vertex's region or near a fixed boundary vertex is dropped
//! ([`crate::boundary`]); a centre near a movable boundary vertex `B` is
//! dropped too and `B` moves by projection/merge within its planar patch
//! or along its straight feature line, after which the boundary
//! tetrahedralization is rebuilt from the moved surface
//! ([`crate::surface_move`]; needs [`Boundary::surface`], off with
//! [`LloydConfig::fixed_boundary`]); (3) the paper's "reinsertion into the stored
//! boundary tetrahedralization": `Delaunay::from_mesh(boundary.clone())`
//! and constrained insertion of all new points in BRIO/Hilbert order; a
//! point the kernel rejects (a duplicate, on a constrained face, or with its
//! cavity blocked by constrained faces) is dropped and counted; (4) stop when
//! `D = Σ_i |P_i - P_i,mc|^2 / (n · h̄^2)` is below `tol`, where `n` is the
//! number of free vertices with a centre and `h̄` the mean of `H` at their
//! current positions — `D` is the mean squared move in units of the local
//! size — or after `max_iters`.
//!
//! Determinism: the cells are computed in parallel (rayon), each vertex's
//! sum in a fixed order, the results collected in vertex order and reduced
//! sequentially, so the output is bit-identical for any thread count.

use crate::boundary::{decide, BoundaryIndex, NearBoundary};
use crate::cell::{cell_moments, tet_duals, CellScratch, KnownClearance, RegionSel};
use crate::lbfgs::Lbfgs;
use crate::quad::Moments;
use crate::surface_move::{Mobility, SurfaceState};
use crate::{Error, Restriction};
use cvdt_boundary_recovery::surface::{Surface, SurfaceOptions};
use cvdt_boundary_recovery::RecoveryOptions;
use cvdt_delaunay3d::{locate, sort::brio_order, Delaunay, Inserted, Location};
use cvdt_predicates::{orient3d, Sign};
use cvdt_sizing::SizingField;
use cvdt_tetmesh::{TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;
use std::time::Instant;

/// The boundary the iteration works on: the conforming boundary
/// tetrahedralization, and optionally the input surface it was recovered
/// from (needed for the §4.3 projection/merge moves; without it the
/// boundary is fixed).
#[derive(Clone, Copy, Debug)]
pub struct Boundary<'a> {
    /// The boundary tetrahedralization (constrained faces, regions set);
    /// with a surface, its first vertices are the surface points, in order
    /// (as `cvdt_boundary_recovery::recover` numbers them).
    pub mesh: &'a TetMesh,
    /// The input surface, to move boundary vertices on.
    pub surface: Option<SurfaceInput<'a>>,
}

/// The input surface and the options to re-validate and re-recover it with
/// after boundary vertices moved.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInput<'a> {
    /// The validated input surface `mesh` was recovered from.
    pub surface: &'a Surface,
    /// The options it was validated with.
    pub options: &'a SurfaceOptions,
    /// The options it was recovered with.
    pub recovery: &'a RecoveryOptions,
}

impl<'a> From<&'a TetMesh> for Boundary<'a> {
    fn from(mesh: &'a TetMesh) -> Self {
        Boundary { mesh, surface: None }
    }
}

/// Options of [`lloyd`].
#[derive(Clone, Debug, PartialEq)]
pub struct LloydConfig {
    /// Maximum number of iterations. Default 200.
    pub max_iters: usize,
    /// Stop, not converged, when `D` has not reached a new low for this
    /// many iterations: the iteration is stuck (generators dropped, held
    /// or rejected every time change the cells faster than they settle).
    /// Default 30: the fixtures reach their tolerance with `D` falling
    /// steadily; a coarse surface kept as it is (`--keep-surface` on a
    /// 12-triangle box holding an icosahedron at H 0.1) ran all 200
    /// iterations with `D` near 0.07. 0 never stops so.
    pub stall_window: usize,
    /// Stop when `D` (see the module docs) falls below this. Default `1e-5`
    /// (an RMS move of about 0.3% of `H`). Measured on a unit cube (fixed
    /// 5×5 grid per face, 800 random interior points, `H = 0.11`, Clip):
    /// `D` = 1.7e-3 / 4.5e-4 / 1.3e-4 / 3.7e-5 / 9.2e-6 after 5 / 10 / 20 /
    /// 40 / 80 iterations while the mean `Q` rose 0.62 / 0.65 / 0.67 / 0.69
    /// / 0.70 (initial 0.46), so `1e-4` stops too early and `1e-5` is
    /// reached after about 75 iterations. With [`Restriction::PaperRule`]
    /// `D` stalls near 1.7e-2 on the same case (truncated cells make the
    /// centres jump as the connectivity changes) and the run ends at
    /// `max_iters`.
    pub tol: f64,
    /// `rho = H^-density_exponent`. Default 5 (§4.1).
    pub density_exponent: f64,
    /// How cells reaching past the region are restricted. Default
    /// [`Restriction::Clip`].
    pub restrict: Restriction,
    /// A centre closer than `boundary_distance · H(centre)` to the region's
    /// boundary is treated by §4.3 (dropped next to a fixed vertex). Where
    /// the region is thinner than `4 boundary_distance · H` (a thin wall,
    /// measured across the nearest face to the opposite one) the band is at
    /// most a quarter of the thickness, so the centres in the middle of the
    /// wall are kept: with the plain band every free vertex of a 1/20 wall
    /// at H = 0.1 was dropped and the mean Q fell from 0.515 to 0.439; with
    /// the cap it rises to 0.534. Default 0.25; 0 disables the test.
    pub boundary_distance: f64,
    /// Seed of the BRIO insertion order. Default `0x5EED`.
    pub seed: u64,
    /// Also integrate the cells of the fixed (boundary) vertices, so that
    /// [`IterationRecord::energy`] is the whole CCVT functional, which
    /// Lloyd's iteration never increases. Off: `energy` holds only the
    /// free cells' part and the iteration is faster. Default true.
    pub full_energy: bool,
    /// Keep every surface vertex where it is (the paper's first run of
    /// Example 2): a centre near the boundary is always dropped. Default
    /// false: §4.3 projection/merge within planar patches and along
    /// straight feature lines (when [`Boundary::surface`] is given).
    pub fixed_boundary: bool,
    /// A moved boundary vertex keeps every triangle around it at least
    /// this high, in units of `h = min(H, mean link edge)`. Default 0.2.
    pub move_clearance: f64,
    /// A moved boundary vertex stays at least this far from its surface
    /// neighbours, in units of `h`. Default 0.3.
    pub move_separation: f64,
    /// Surface relaxation (§3.4's second approach, within the geometry):
    /// every movable surface vertex (axis-aligned planar patches and
    /// straight feature lines, see [`crate::surface_move`]) also takes a
    /// Lloyd step, towards the centre of its Voronoi cell restricted to the
    /// domain, projected into its plane or line, whenever that move is
    /// longer than `surface_relax_min · H`. Needs [`Boundary::surface`];
    /// ignored with [`LloydConfig::fixed_boundary`]. Default false (the
    /// paper moves surface points only by §4.3's projection/merge).
    pub surface_relax: bool,
    /// The shortest surface-relaxation move applied, in units of `H` at the
    /// vertex. Default 0.02.
    pub surface_relax_min: f64,
    /// Over-relaxed Lloyd: a free vertex moves to `z + ω (c - z)` (`c` its
    /// cell's centre) when that point lies inside its region away from the
    /// boundary, else to `c`. For fixed cells the energy F is a quadratic in
    /// each generator with its minimum at `c`, so any `ω` in `(0, 2)`
    /// lowers it (by `M (2ω - ω²) |c - z|²`), and the Voronoi update only
    /// lowers it further: F still never rises. Default 1.6: measured on the
    /// paper cases (`cvdt mesh fixtures/NAME.ron`), Lloyd iterations to the
    /// tolerance 86 / 75 / 58 with `ω = 1` and 42 / 48 / 37 with 1.6, the
    /// CCVDT + Local mean Q within 0.001. `D` (the stopping test) measures
    /// `|c - z|`, not the relaxed step.
    pub over_relaxation: f64,
    /// Let the rebuild accept constrained stars that are valid but not
    /// locally Delaunay ([`cvdt_delaunay3d::Delaunay::set_accept_non_delaunay`]),
    /// so that centres in regions where a constrained Delaunay
    /// tetrahedralization does not exist are kept, not dropped. Default
    /// false; [`IterationRecord::non_delaunay_stars`] counts them.
    pub accept_non_delaunay: bool,
    /// Quasi-Newton acceleration: the number of secant pairs of the
    /// L-BFGS memory ([`crate::lbfgs`]); 0 is plain (over-relaxed) Lloyd.
    /// Lloyd's step is the energy gradient preconditioned by the inverse
    /// cell masses, so L-BFGS starts from it and corrects it with the
    /// curvature of the last steps. A step is taken only when every free
    /// vertex moves (no drop, projection or boundary move this iteration)
    /// and every target stays in its region away from the boundary, within
    /// `H` of its vertex; it is kept only if the energy `F` of the rebuilt
    /// mesh is no higher, else it is undone and Lloyd's step is taken from
    /// the same generators (counted in [`IterationRecord::lbfgs_rejected`]),
    /// so F still never rises. It needs the whole energy, so it computes
    /// the fixed vertices' cells as [`LloydConfig::full_energy`] does.
    ///
    /// Default 0. Measured with `cvdt mesh fixtures/NAME.ron --until ccvdt
    /// --lbfgs 5` (iterations, CCVDT mean Q, seconds on the shared 2-core
    /// VM): to `tol` 1e-6, paper1 at the default filter 175 / 0.774 / 6.8
    /// -> 55 / 0.773 / 3.3 and the random-cube test 155 -> 48 iterations;
    /// to 1e-5, paper1's case 50 / 0.715 / 1.3 -> 27 / 0.721 / 1.35 and
    /// paper3's 36 / 0.617 / 3.9 -> 18 / 0.619 / 2.2. The fixed cells are
    /// computed through their umbrellas ([`crate::umbrella`]); measured
    /// again on the shared 2-core VM (loaded), with those: paper1 50 /
    /// 0.715 / 0.9 -> 27 / 0.721 / 0.7 (22 ms per iteration, was 54);
    /// paper2 42 / 0.695 / 1.1 -> 19 / 0.698 / 5.8 (296 ms per iteration,
    /// was 2470: its 2500 fixed vertices outnumber the 530 free ones five to
    /// one, and their stars hold the flat exterior tetrahedra filling the
    /// tubes); paper3 takes no L-BFGS step at all now (36 iterations, every
    /// step has a target inside a band). So it is not the default: it
    /// pays only where the free vertices dominate. `MAX_LBFGS_MEMORY`
    /// bounds it.
    pub lbfgs_memory: usize,
    /// Update the mesh by relocation when no generator is dropped and the
    /// boundary does not move: move the vertices in place and restore the
    /// constrained Delaunay property by flips
    /// ([`cvdt_flips::restore_delaunay`]); a vertex whose move would
    /// invert a tetrahedron is removed first and inserted again at its
    /// target ([`IterationRecord::reinserted`]). Falls back to the rebuild
    /// by reinsertion when a removal or reinsertion is refused, a
    /// tetrahedron still inverts, or a face cannot be flipped
    /// ([`IterationRecord::relocated`]). Both give a constrained
    /// Delaunay mesh of the same points (the same one in general position);
    /// relocation keeps the vertex ids. Default true.
    pub relocate: bool,
}

impl Default for LloydConfig {
    fn default() -> Self {
        LloydConfig {
            max_iters: 200,
            stall_window: 30,
            tol: 1e-5,
            density_exponent: cvdt_sizing::DEFAULT_DENSITY_EXPONENT,
            restrict: Restriction::Clip,
            boundary_distance: 0.25,
            seed: 0x5EED,
            full_energy: true,
            fixed_boundary: false,
            move_clearance: 0.2,
            move_separation: 0.3,
            surface_relax: false,
            surface_relax_min: 0.02,
            accept_non_delaunay: false,
            over_relaxation: 1.6,
            lbfgs_memory: 0,
            relocate: true,
        }
    }
}

/// Vertices deleted during the iteration, by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DropCounts {
    /// The mass centre lay outside the vertex's region.
    pub outside: usize,
    /// The mass centre lay near the boundary, next to a fixed vertex.
    pub near_fixed: usize,
    /// The mass centre lay near a movable boundary vertex: it was projected
    /// and dropped, the vertex moved (§4.3 projection/merge) unless the
    /// move was refused ([`IterationRecord::moves_refused`]).
    pub near_movable: usize,
    /// The kernel rejected the point (duplicate or on a constrained face).
    pub rejected: usize,
}

impl DropCounts {
    fn add(&mut self, o: &DropCounts) {
        self.outside += o.outside;
        self.near_fixed += o.near_fixed;
        self.near_movable += o.near_movable;
        self.rejected += o.rejected;
    }

    /// All drops.
    pub fn total(&self) -> usize {
        self.outside + self.near_fixed + self.near_movable + self.rejected
    }
}

/// What one iteration measured (for the generators before they moved).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IterationRecord {
    /// 0-based iteration number.
    pub iteration: usize,
    /// The normalised move `D` (module docs).
    pub d: f64,
    /// The energy `F` over every vertex's restricted cell (the free ones
    /// only without [`LloydConfig::full_energy`] and with
    /// [`LloydConfig::lbfgs_memory`] 0: L-BFGS needs the whole F).
    pub energy: f64,
    /// The part of `F` over the free vertices' cells.
    pub energy_free: f64,
    /// Free vertices before the move.
    pub free_vertices: usize,
    /// Live tetrahedra before the move.
    pub tets: usize,
    /// Vertices dropped by this iteration's move.
    pub dropped: DropCounts,
    /// Sub-tetrahedra whose clipping flood fill was cut short.
    pub clip_overflows: usize,
    /// Free cells with no mass (kept in place).
    pub empty_cells: usize,
    /// Seconds spent on cells, centres and boundary decisions.
    pub centroid_seconds: f64,
    /// Seconds spent rebuilding the constrained Delaunay mesh.
    pub rebuild_seconds: f64,
    /// Candidates projected onto the surface next to a movable vertex
    /// (each is also counted in `dropped.near_movable`).
    pub projected: usize,
    /// Boundary vertices moved (by projection/merge or by surface
    /// relaxation).
    pub boundary_moved: usize,
    /// Of those, the ones moved by surface relaxation
    /// ([`LloydConfig::surface_relax`]).
    pub surface_relaxed: usize,
    /// The mesh was updated by relocation ([`LloydConfig::relocate`]), not
    /// rebuilt.
    pub relocated: bool,
    /// Flips the relocation made to restore the Delaunay property.
    pub repair_flips: usize,
    /// Vertices the relocation removed and inserted again (their move
    /// would have inverted a tetrahedron).
    pub reinserted: usize,
    /// Free vertices held at their old points this iteration: their move
    /// could not be made by relocation (a face around it no flip removes)
    /// or the rebuild refused their new point.
    pub held: usize,
    /// Stars the rebuild accepted although not locally Delaunay, or faces
    /// the relocation could not flip next to the surface
    /// ([`LloydConfig::accept_non_delaunay`]); 0: the new mesh is
    /// constrained Delaunay.
    pub non_delaunay_stars: usize,
    /// Projection/merge moves refused (no room in the vertex's star, a
    /// neighbour moved already, the vertex moved already, or the rebuilt
    /// surface failed validation or recovery and the moves were undone).
    pub moves_refused: usize,
    /// Seconds spent moving boundary vertices and re-recovering the
    /// boundary.
    pub boundary_seconds: f64,
    /// This iteration's move was an L-BFGS step
    /// ([`LloydConfig::lbfgs_memory`]), not Lloyd's.
    pub lbfgs_step: bool,
    /// The previous iteration's L-BFGS step raised F and was undone: this
    /// record measures the same generators again (same D and F) and takes
    /// Lloyd's step from them.
    pub lbfgs_rejected: bool,
}

/// The result of [`lloyd`].
#[derive(Clone, Debug)]
pub struct LloydOutcome {
    /// The final mesh (regions and constrained faces as in the boundary mesh).
    pub mesh: TetMesh,
    /// One record per iteration.
    pub records: Vec<IterationRecord>,
    /// Iterations run (moves applied).
    pub iterations: usize,
    /// True when `D < tol` stopped the iteration.
    pub converged: bool,
    /// True when [`LloydConfig::stall_window`] stopped it.
    pub stalled: bool,
    /// Drops over all iterations.
    pub dropped: DropCounts,
    /// Boundary vertex moves over all iterations.
    pub boundary_moved: usize,
    /// The final boundary tetrahedralization (the input one unless
    /// boundary vertices moved); its vertices are the first of `mesh`.
    pub boundary: TetMesh,
    /// After boundary moves: the surface id of every boundary face of
    /// `mesh` (sorted vertex triple). `None`: the boundary faces are those
    /// of the input boundary mesh.
    pub face_refs: Option<HashMap<[VertId; 3], i32>>,
    /// The surface points at the end (moved ones included), when a surface
    /// was given.
    pub surface_points: Option<Vec<DVec3>>,
}

/// What happens to one vertex this iteration.
#[derive(Clone, Copy, Debug)]
enum Fate {
    /// A boundary vertex: energy only.
    Fixed,
    /// Move to the centre.
    Move(DVec3),
    /// Keep in place (empty cell).
    Stay,
    /// Drop, with the cause.
    Drop(u8),
    /// Drop, and move the boundary vertex `b` towards `q` (§4.3).
    Project(VertId, DVec3),
    /// A movable surface vertex whose cell centre is this point
    /// ([`LloydConfig::surface_relax`]).
    Relax(DVec3),
}

const DROP_OUTSIDE: u8 = 0;
const DROP_NEAR_FIXED: u8 = 1;

struct VertexResult {
    moments: Moments,
    overflow: bool,
    /// The vertex's clearance bound after its cell, for the next iteration.
    clearance: KnownClearance,
    fate: Fate,
    /// `|P - P_mc|^2` and `H(P)` for free vertices with a centre.
    moved2: f64,
    h: f64,
}

/// The region of the tetrahedra around a free vertex.
fn vertex_region(mesh: &TetMesh, v: VertId) -> u32 {
    let t = mesh.vert_tet(v);
    if t == TetId::NONE {
        EXTERIOR
    } else {
        mesh.region(t)
    }
}

/// The moments of `v`'s cell in `mesh` about `v` (restricted to `v`'s
/// region for an interior vertex, to the whole domain for a boundary one).
/// Builds the per-iteration dual data and boundary index each call (O(mesh)):
/// for tests and tools, not loops.
pub fn cell_moments_of(mesh: &TetMesh, v: VertId, sizing: &SizingField, cfg: &LloydConfig) -> Moments {
    let duals = tet_duals(mesh, false);
    let sel = if mesh.vert_kind(v) == VertKind::Interior {
        RegionSel::One(vertex_region(mesh, v))
    } else {
        RegionSel::Domain
    };
    let index = BoundaryIndex::new(mesh);
    let mut scratch = CellScratch::default();
    cell_moments(
        mesh,
        &duals,
        &index,
        v,
        sel,
        cfg.restrict,
        sizing,
        cfg.density_exponent,
        &mut KnownClearance::default(),
        &mut scratch,
    )
    .0
}

/// Run the constrained Lloyd iteration from `initial` (the boundary mesh
/// plus interior vertices, boundary vertex ids shared), calling
/// `progress` with each iteration's record and resulting mesh (with
/// [`LloydConfig::lbfgs_memory`], a mesh after an L-BFGS step may be undone
/// by the next iteration, whose record says so). See the module
/// documentation.
pub fn lloyd<'a>(
    boundary: impl Into<Boundary<'a>>,
    initial: &TetMesh,
    sizing: &SizingField,
    cfg: &LloydConfig,
    progress: &mut dyn FnMut(&IterationRecord, &TetMesh),
) -> Result<LloydOutcome, Error> {
    let input: Boundary<'a> = boundary.into();
    if initial.num_points() < input.mesh.num_points() {
        return Err(Error::NotAnExtension {
            boundary: input.mesh.num_points(),
            initial: initial.num_points(),
        });
    }
    let non_negative = |x: f64| x >= 0.0 && x.is_finite();
    if !non_negative(cfg.tol)
        || !cfg.density_exponent.is_finite()
        || !non_negative(cfg.boundary_distance)
        || !non_negative(cfg.move_clearance)
        || !non_negative(cfg.move_separation)
    {
        return Err(Error::Config(
            "tol, boundary_distance and the move margins must be >= 0, the exponent finite",
        ));
    }
    if !(cfg.over_relaxation > 0.0 && cfg.over_relaxation < 2.0) {
        return Err(Error::Config("over_relaxation must be in (0, 2)"));
    }
    if cfg.lbfgs_memory > MAX_LBFGS_MEMORY {
        return Err(Error::Config(
            "lbfgs_memory must be at most MAX_LBFGS_MEMORY (64)",
        ));
    }
    let mut state = match input.surface {
        Some(s) if !cfg.fixed_boundary => {
            let pts = s.surface.points();
            if input.mesh.num_points() < pts.len()
                || pts
                    .iter()
                    .enumerate()
                    .any(|(v, p)| input.mesh.point(VertId(v as u32)) != *p)
            {
                return Err(Error::Config(
                    "the boundary mesh does not start with the surface points",
                ));
            }
            Some(SurfaceState::new(
                s.surface,
                s.options.clone(),
                s.recovery.clone(),
                false,
            ))
        }
        _ => None,
    };
    let mut bmesh = input.mesh.clone();
    // Rebuilds skip the star checks of cavities no constraint cuts short
    // while the boundary mesh is Delaunay across every face.
    let mut full = cvdt_delaunay3d::is_fully_delaunay(&bmesh);
    let mut face_refs = None;
    let mut nb = bmesh.num_points();
    let mut index = BoundaryIndex::new(&bmesh);
    let mut mesh = initial.clone();
    let mut records = Vec::new();
    let mut total = DropCounts::default();
    let mut boundary_moved = 0;
    let mut converged = false;
    let mut stalled = false;
    // The lowest D so far and the iteration it was reached at.
    let mut best_d = (f64::INFINITY, 0usize);
    let mut iterations = 0;
    let mut qn = QuasiNewton::new(cfg.lbfgs_memory);
    // Each vertex's clearance bound from the iterations before, by vertex
    // id (none at first and after the boundary moves).
    let mut known: Vec<KnownClearance> = Vec::new();
    while iterations < cfg.max_iters {
        let t0 = Instant::now();
        // Only free vertices' cells (stars inside their regions) unless
        // the fixed vertices' cells are measured too.
        let fixed_cells = cfg.full_energy || cfg.lbfgs_memory > 0 || cfg.surface_relax;
        let duals = tet_duals(&mesh, !fixed_cells);
        duals.init_rho(&mesh, sizing, cfg.density_exponent);
        let n = mesh.num_points();
        let mut results: Vec<Option<VertexResult>> = {
            let st = state.as_ref();
            let movable = |v: VertId| st.is_some_and(|s| s.mobility(v) != Mobility::Fixed);
            let movable: Option<&(dyn Fn(VertId) -> bool + Sync)> = st.map(|_| &movable as _);
            (0..n as u32)
                .into_par_iter()
                .map_init(CellScratch::default, |scratch, v| {
                    vertex_step(
                        &mesh,
                        &duals,
                        &index,
                        VertId(v),
                        nb,
                        sizing,
                        cfg,
                        movable,
                        known.get(v as usize).copied().unwrap_or_default(),
                        scratch,
                    )
                })
                .collect()
        };
        drop(duals);
        // The bounds are facts about points and regions, whichever vertex
        // holds them next.
        let found: Vec<KnownClearance> = results
            .iter()
            .map(|r| r.as_ref().map(|r| r.clearance).unwrap_or_default())
            .collect();
        // An L-BFGS step that raised the energy is undone.
        let energy: f64 = results.iter().flatten().map(|r| r.moments.energy).sum();
        let lbfgs_rejected = qn.undo_if_worse(energy, &mut mesh, &mut results);
        // Sequential reduction in vertex order.
        let mut rec = IterationRecord {
            iteration: iterations,
            tets: mesh.num_live_tets(),
            lbfgs_rejected,
            ..IterationRecord::default()
        };
        let (mut sum_moved2, mut sum_h, mut n_moved) = (0.0, 0.0, 0usize);
        let mut new_points = Vec::new();
        // The vertex each new point comes from, for relocation.
        let mut new_verts = Vec::new();
        let mut projections = Vec::new();
        for (v, r) in results.iter().enumerate() {
            let Some(r) = r else { continue };
            rec.energy += r.moments.energy;
            rec.clip_overflows += r.overflow as usize;
            if matches!(r.fate, Fate::Fixed | Fate::Relax(_)) {
                continue;
            }
            rec.free_vertices += 1;
            rec.energy_free += r.moments.energy;
            if r.h > 0.0 {
                sum_moved2 += r.moved2;
                sum_h += r.h;
                n_moved += 1;
            }
            match r.fate {
                Fate::Fixed | Fate::Relax(_) => {}
                Fate::Move(p) => {
                    new_points.push(p);
                    new_verts.push(VertId(v as u32));
                }
                Fate::Stay => rec.empty_cells += 1,
                Fate::Drop(DROP_OUTSIDE) => rec.dropped.outside += 1,
                Fate::Drop(_) => rec.dropped.near_fixed += 1,
                Fate::Project(b, q) => {
                    rec.dropped.near_movable += 1;
                    projections.push((b, q));
                }
            }
        }
        // Empty cells stay where they are.
        for (v, r) in results.iter().enumerate() {
            if let Some(VertexResult { fate: Fate::Stay, .. }) = r {
                new_points.push(mesh.point(VertId(v as u32)));
                new_verts.push(VertId(v as u32));
            }
        }
        // Surface relaxation moves (the cell centre projected into the
        // vertex's plane or line) longer than `surface_relax_min · H`,
        // longest first (ties by vertex); they count in D like the free
        // vertices' moves.
        let mut relax: Vec<(f64, VertId, DVec3)> = Vec::new();
        if let Some(st) = state.as_ref() {
            for (v, r) in results.iter().enumerate() {
                if let Some(VertexResult {
                    fate: Fate::Relax(c), ..
                }) = r
                {
                    let b = VertId(v as u32);
                    let p = st.points()[v];
                    let h = sizing.eval(p);
                    let target = st.in_place(b, *c);
                    let len = (target - p).length();
                    if len > cfg.surface_relax_min * h {
                        sum_moved2 += len * len;
                        sum_h += h;
                        n_moved += 1;
                        relax.push((len / h, b, target));
                    }
                }
            }
        }
        relax.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1 .0.cmp(&b.1 .0)));
        if n_moved > 0 {
            let hbar = sum_h / n_moved as f64;
            rec.d = sum_moved2 / (n_moved as f64 * hbar * hbar);
        }
        // Quasi-Newton: replace Lloyd's targets by an L-BFGS step when
        // every free vertex moves and nothing else changes.
        let mut lloyd_points = Vec::new();
        let point_ids = if qn.enabled() {
            let eligible = rec.free_vertices == new_points.len()
                && rec.empty_cells == 0
                && projections.is_empty()
                && relax.is_empty();
            let st = state.as_ref();
            let movable = |v: VertId| st.is_some_and(|s| s.mobility(v) != Mobility::Fixed);
            let movable: Option<&(dyn Fn(VertId) -> bool + Sync)> = st.map(|_| &movable as _);
            let accept = |v: VertId, q: DVec3| {
                let (start, p, region) = (mesh.vert_tet(v), mesh.point(v), vertex_region(&mesh, v));
                let h = sizing.eval(p);
                let cap = || band_cap(&index, p, region, h, cfg);
                (q - p).length() <= h && keeps(&mesh, &index, q, start, region, sizing, cfg, &cap, movable)
            };
            // No trial on the last iteration: its mesh is returned, and
            // a trial is judged only by the next iteration's energy.
            let last = iterations + 1 >= cfg.max_iters || rec.d < cfg.tol;
            match qn.step(eligible, !last, &mesh, results, energy, &accept) {
                Some((targets, ids)) => {
                    if let Some(t) = targets {
                        lloyd_points = std::mem::replace(&mut new_points, t);
                        rec.lbfgs_step = true;
                    }
                    Some(ids)
                }
                None => None,
            }
        } else {
            None
        };
        let t1 = Instant::now();
        rec.centroid_seconds = (t1 - t0).as_secs_f64();
        // §4.3 projection/merge: move boundary vertices, rebuild the boundary.
        rec.projected = projections.len();
        if let Some(st) = state
            .as_mut()
            .filter(|_| !projections.is_empty() || !relax.is_empty())
        {
            let old = st.points().to_vec();
            let mut moved = vec![false; st.num_points()];
            for &(b, q) in &projections {
                if st.try_move(
                    b,
                    q,
                    sizing.eval(q),
                    cfg.move_clearance,
                    cfg.move_separation,
                    &mut moved,
                ) {
                    rec.boundary_moved += 1;
                } else {
                    rec.moves_refused += 1;
                }
            }
            for &(_, b, c) in &relax {
                let p = st.points()[b.idx()];
                if st.try_relax(
                    b,
                    c,
                    sizing.eval(p),
                    cfg.move_clearance,
                    cfg.move_separation,
                    &mut moved,
                ) {
                    rec.boundary_moved += 1;
                    rec.surface_relaxed += 1;
                }
            }
            if rec.boundary_moved > 0 {
                match st.rebuild(&moved) {
                    Some(r) => {
                        bmesh = r.mesh;
                        full = cvdt_delaunay3d::is_fully_delaunay(&bmesh);
                        face_refs = Some(r.face_refs);
                        nb = bmesh.num_points();
                        index = BoundaryIndex::new(&bmesh);
                    }
                    None => {
                        st.revert(&old);
                        rec.moves_refused += rec.boundary_moved;
                        rec.boundary_moved = 0;
                    }
                }
            }
        }
        boundary_moved += rec.boundary_moved;
        let t2 = Instant::now();
        rec.boundary_seconds = (t2 - t1).as_secs_f64();
        // Relocation: when the generators are the same (none dropped) and
        // the boundary did not move, move them in place and restore the
        // constrained Delaunay property by flips; rebuild when a
        // tetrahedron inverts or a face cannot be flipped.
        let relocated = (cfg.relocate && rec.dropped.total() == 0 && rec.boundary_moved == 0)
            .then(|| relocate(&mesh, &new_verts, &new_points, cfg.accept_non_delaunay))
            .flatten();
        // A generator the rebuild cannot insert at its new point is tried
        // at its old one (held, as the relocation holds its vertices).
        let old_points: Vec<DVec3> = new_verts.iter().map(|&v| mesh.point(v)).collect();
        let rebuilt = |points: &[DVec3]| {
            rebuild(
                &bmesh,
                points,
                &old_points,
                cfg.seed,
                cfg.accept_non_delaunay,
                full,
            )
        };
        let mut next = match relocated {
            Some((mesh, stuck, flips, reinserted)) => {
                rec.relocated = true;
                rec.repair_flips = flips;
                rec.reinserted = reinserted;
                let mut origin = vec![u32::MAX; mesh.num_points()];
                for (k, v) in new_verts.iter().enumerate() {
                    origin[v.idx()] = k as u32;
                }
                Rebuilt {
                    mesh,
                    rejected: 0,
                    held: 0,
                    non_delaunay: stuck,
                    origin,
                }
            }
            None => rebuilt(&new_points)?,
        };
        if rec.lbfgs_step && next.rejected + next.held > 0 {
            // The trial lost or held generators, so its energy cannot
            // judge it: take Lloyd's step instead, and forget the memory.
            rec.lbfgs_step = false;
            rec.relocated = false;
            qn.reset();
            next = rebuilt(&lloyd_points)?;
        }
        rec.held = next.held;
        let Rebuilt {
            mesh: next,
            rejected,
            non_delaunay,
            origin,
            ..
        } = next;
        if rec.boundary_moved > 0 || rejected > 0 || rec.held > 0 {
            qn.reset();
        } else if let Some(ids) = point_ids {
            qn.track(&origin, &ids);
        }
        known = if rec.boundary_moved > 0 {
            Vec::new()
        } else {
            origin
                .iter()
                .map(|&k| {
                    new_verts
                        .get(k as usize)
                        .and_then(|w| found.get(w.idx()))
                        .copied()
                        .unwrap_or_default()
                })
                .collect()
        };
        // Before an L-BFGS step the mesh is kept, to undo the step.
        let before = std::mem::replace(&mut mesh, next);
        qn.stash(before);
        rec.dropped.rejected = rejected;
        rec.non_delaunay_stars = non_delaunay;
        rec.rebuild_seconds = t2.elapsed().as_secs_f64();
        total.add(&rec.dropped);
        iterations += 1;
        progress(&rec, &mesh);
        // Relaxation moves are in D; §4.3 moves (which drop a centre)
        // must have stopped.
        let stop = rec.d < cfg.tol && rec.boundary_moved == rec.surface_relaxed;
        if rec.d < best_d.0 {
            best_d = (rec.d, iterations);
        }
        records.push(rec);
        if stop {
            converged = true;
            break;
        }
        if cfg.stall_window > 0 && iterations - best_d.1 >= cfg.stall_window {
            stalled = true;
            break;
        }
    }
    Ok(LloydOutcome {
        mesh,
        records,
        iterations,
        converged,
        stalled,
        dropped: total,
        boundary_moved,
        boundary: bmesh,
        face_refs,
        surface_points: state.map(|s| s.points().to_vec()),
    })
}

/// The largest [`LloydConfig::lbfgs_memory`] accepted (each pair holds two
/// vectors of the free generators' size; a handful is the usual choice).
pub const MAX_LBFGS_MEMORY: usize = 64;

/// The L-BFGS state of [`lloyd`] ([`LloydConfig::lbfgs_memory`]): the
/// memory, the identity of every free generator across rebuilds (vertex
/// ids change with each rebuild), the last accepted iterate, and what is
/// needed to undo a trial step.
struct QuasiNewton {
    lbfgs: Lbfgs,
    /// Generator number of every vertex of the current mesh (`u32::MAX`
    /// for boundary vertices); `None` before the first step and after a
    /// reset.
    ids: Option<Vec<u32>>,
    /// Positions and energy gradients of the last accepted iterate, by
    /// generator number.
    prev: Option<(Vec<DVec3>, Vec<DVec3>)>,
    /// The mesh, results, generator numbers and energy before an L-BFGS
    /// step, until the step is judged.
    trial: Option<Trial>,
}

/// The state before an L-BFGS step: mesh (stored after the rebuild), cell
/// results, generator numbers and energy.
type Trial = (Option<TetMesh>, Vec<Option<VertexResult>>, Vec<u32>, f64);

impl QuasiNewton {
    fn new(memory: usize) -> QuasiNewton {
        QuasiNewton {
            lbfgs: Lbfgs::new(memory),
            ids: None,
            prev: None,
            trial: None,
        }
    }

    fn enabled(&self) -> bool {
        self.lbfgs.memory() > 0
    }

    /// Forget the memory and the generator numbering (the set of free
    /// generators or the boundary changed).
    fn reset(&mut self) {
        self.lbfgs.clear();
        self.ids = None;
        self.prev = None;
        self.trial = None;
    }

    /// Judge a pending trial step: when `energy` (of the mesh it produced)
    /// is above the energy before it, put back the mesh and results from
    /// before the step and forget the memory. Returns whether it undid.
    fn undo_if_worse(
        &mut self,
        energy: f64,
        mesh: &mut TetMesh,
        results: &mut Vec<Option<VertexResult>>,
    ) -> bool {
        let Some((m, r, ids, before)) = self.trial.take() else {
            return false;
        };
        if energy <= before {
            return false;
        }
        let Some(m) = m else {
            return false;
        };
        *mesh = m;
        *results = r;
        self.ids = Some(ids);
        self.lbfgs.clear();
        true
    }

    /// After the Lloyd reduction: record the secant pair, and when
    /// `eligible` (every free vertex moves, nothing else changes) and the
    /// memory holds a pair, the L-BFGS targets in vertex order if `trial`
    /// (not the last iteration), the energy is finite and `accept` takes
    /// every one of them. Returns `None` when not eligible (the
    /// state is reset), else the targets (`None`: Lloyd's) and the
    /// generator number of each new point, in the order of the points.
    fn step(
        &mut self,
        eligible: bool,
        trial: bool,
        mesh: &TetMesh,
        results: Vec<Option<VertexResult>>,
        energy: f64,
        accept: &(dyn Fn(VertId, DVec3) -> bool + Sync),
    ) -> Option<(Option<Vec<DVec3>>, Vec<u32>)> {
        if !eligible {
            self.reset();
            return None;
        }
        // Free vertices in vertex order with their centre and mass.
        let free: Vec<(VertId, DVec3, f64)> = results
            .iter()
            .enumerate()
            .filter_map(|(v, r)| match r {
                Some(VertexResult {
                    fate: Fate::Move(_),
                    moments,
                    ..
                }) => moments.centroid().map(|c| (VertId(v as u32), c, moments.mass)),
                _ => None,
            })
            .collect();
        let n = free.len();
        let ids = match self.ids.take() {
            Some(ids) if ids.len() == mesh.num_points() => ids,
            _ => {
                self.lbfgs.clear();
                self.prev = None;
                let mut ids = vec![u32::MAX; mesh.num_points()];
                for (k, (v, _, _)) in free.iter().enumerate() {
                    ids[v.idx()] = k as u32;
                }
                ids
            }
        };
        let mut x = vec![DVec3::ZERO; n];
        let mut g = vec![DVec3::ZERO; n];
        let mut h0 = vec![0.0; n];
        for &(v, c, m) in &free {
            let k = ids[v.idx()] as usize;
            let z = mesh.point(v);
            x[k] = z;
            g[k] = 2.0 * m * (z - c);
            h0[k] = 0.5 / m;
        }
        if let Some((px, pg)) = self.prev.take() {
            let s = x.iter().zip(&px).map(|(a, b)| *a - *b).collect();
            let y = g.iter().zip(&pg).map(|(a, b)| *a - *b).collect();
            self.lbfgs.push(s, y);
        }
        let point_ids: Vec<u32> = free.iter().map(|(v, _, _)| ids[v.idx()]).collect();
        let mut targets = None;
        if trial && energy.is_finite() && self.lbfgs.len() > 0 {
            let d = self.lbfgs.direction(&g, &h0);
            let q: Vec<DVec3> = free
                .iter()
                .map(|(v, _, _)| mesh.point(*v) + d[ids[v.idx()] as usize])
                .collect();
            let ok = free
                .par_iter()
                .zip(&q)
                .all(|(&(v, _, _), &p)| p.is_finite() && accept(v, p));
            if ok {
                targets = Some(q);
                self.trial = Some((None, results, ids.clone(), energy));
            }
        }
        self.prev = Some((x, g));
        self.ids = Some(ids);
        Some((targets, point_ids))
    }

    /// After the rebuild: keep the mesh from before a pending trial step
    /// (dropped otherwise).
    fn stash(&mut self, before: TetMesh) {
        if let Some(t) = self.trial.as_mut() {
            t.0 = Some(before);
        }
    }

    /// After the rebuild: the generator number of every new vertex, from
    /// the index of the point it was inserted from (`origin`) and the
    /// numbers of the points (`point_ids`).
    fn track(&mut self, origin: &[u32], point_ids: &[u32]) {
        self.ids = Some(
            origin
                .iter()
                .map(|&i| {
                    if i == u32::MAX {
                        u32::MAX
                    } else {
                        point_ids[i as usize]
                    }
                })
                .collect(),
        );
    }
}

/// Step 1–2 for one vertex: its cell, its centre and the §4.3 decision.
#[allow(clippy::too_many_arguments)]
fn vertex_step(
    mesh: &TetMesh,
    duals: &crate::cell::Duals,
    index: &BoundaryIndex,
    v: VertId,
    nb: usize,
    sizing: &SizingField,
    cfg: &LloydConfig,
    movable: Option<&(dyn Fn(VertId) -> bool + Sync)>,
    known: KnownClearance,
    scratch: &mut CellScratch,
) -> Option<VertexResult> {
    let start = mesh.vert_tet(v);
    if start == TetId::NONE {
        return None;
    }
    let free = v.idx() >= nb && mesh.vert_kind(v) == VertKind::Interior;
    let relax = !free && cfg.surface_relax && movable.is_some_and(|m| m(v));
    if !free && !cfg.full_energy && cfg.lbfgs_memory == 0 && !relax {
        return None;
    }
    let region = vertex_region(mesh, v);
    let sel = if free {
        RegionSel::One(region)
    } else {
        RegionSel::Domain
    };
    let mut clearance = known;
    let (moments, overflow) = cell_moments(
        mesh,
        duals,
        index,
        v,
        sel,
        cfg.restrict,
        sizing,
        cfg.density_exponent,
        &mut clearance,
        scratch,
    );
    let mut out = VertexResult {
        moments,
        overflow,
        clearance,
        fate: Fate::Fixed,
        moved2: 0.0,
        h: 0.0,
    };
    if !free {
        if relax {
            if let Some(c) = moments.centroid().filter(|c| c.is_finite()) {
                out.fate = Fate::Relax(c);
            }
        }
        return Some(out);
    }
    let p = mesh.point(v);
    let Some(c) = moments.centroid().filter(|c| c.is_finite()) else {
        out.fate = Fate::Stay;
        return Some(out);
    };
    out.moved2 = (c - p).length_squared();
    out.h = sizing.eval(p);
    // Over-relaxation: the point beyond the centre, when it stays well
    // inside the region; otherwise the centre itself.
    // The band's cap, computed once and only for a centre near the boundary.
    let cap_cell = std::cell::OnceCell::new();
    let cap = || *cap_cell.get_or_init(|| band_cap(index, p, region, out.h, cfg));
    let omega = cfg.over_relaxation;
    if omega != 1.0 {
        let q = p + omega * (c - p);
        if keeps(mesh, index, q, start, region, sizing, cfg, &cap, movable) {
            out.fate = Fate::Move(q);
            return Some(out);
        }
    }
    out.fate = match locate(mesh, c, start) {
        Location::Inside(t) if mesh.region(t) == region => {
            match decide_capped(
                mesh,
                index,
                c,
                sel,
                cfg.boundary_distance * sizing.eval(c),
                &cap,
                movable,
            ) {
                NearBoundary::Keep => Fate::Move(c),
                NearBoundary::Drop => Fate::Drop(DROP_NEAR_FIXED),
                NearBoundary::MoveBoundary { vertex, projection } => Fate::Project(vertex, projection),
            }
        }
        _ => Fate::Drop(DROP_OUTSIDE),
    };
    Some(out)
}

/// The widest §4.3 band for a free vertex at `p` (size `h` there): a
/// quarter of the region's thickness at `p` ([`BoundaryIndex::thickness`]),
/// so that in a part thinner than two bands (a wall of less than
/// `4 boundary_distance · H`) the centres in the middle half of the wall are
/// kept rather than every one dropped. Where the region is thicker than
/// `4 boundary_distance · h` (the thickness is searched up to twice that)
/// the cap is at least the band and leaves it as it is.
fn band_cap(index: &BoundaryIndex, p: DVec3, region: u32, h: f64, cfg: &LloydConfig) -> f64 {
    if cfg.boundary_distance <= 0.0 {
        return f64::INFINITY;
    }
    0.25 * index.thickness(p, RegionSel::One(region), 4.0 * cfg.boundary_distance * h)
}

/// [`decide`] within `min(radius, cap())`, calling `cap` only when the
/// answer within `radius` is not [`NearBoundary::Keep`] (a smaller radius
/// can only keep more).
fn decide_capped(
    mesh: &TetMesh,
    index: &BoundaryIndex,
    c: DVec3,
    sel: RegionSel,
    radius: f64,
    cap: &dyn Fn() -> f64,
    movable: Option<&(dyn Fn(VertId) -> bool + Sync)>,
) -> NearBoundary {
    match decide(mesh, index, c, sel, radius, movable) {
        NearBoundary::Keep => NearBoundary::Keep,
        far => {
            let capped = cap();
            if capped < radius {
                decide(mesh, index, c, sel, capped, movable)
            } else {
                far
            }
        }
    }
}

/// Whether a free vertex of `region` (its star holding `start`) may move to
/// `q`: inside its region and not within the §4.3 distance of the boundary
/// (`boundary_distance · H(q)`, at most `cap()`, see [`band_cap`]).
#[allow(clippy::too_many_arguments)]
fn keeps(
    mesh: &TetMesh,
    index: &BoundaryIndex,
    q: DVec3,
    start: TetId,
    region: u32,
    sizing: &SizingField,
    cfg: &LloydConfig,
    cap: &dyn Fn() -> f64,
    movable: Option<&(dyn Fn(VertId) -> bool + Sync)>,
) -> bool {
    match locate(mesh, q, start) {
        Location::Inside(t) if mesh.region(t) == region => {
            decide_capped(
                mesh,
                index,
                q,
                RegionSel::One(region),
                cfg.boundary_distance * sizing.eval(q),
                cap,
                movable,
            ) == NearBoundary::Keep
        }
        _ => false,
    }
}

/// `mesh` with every vertex `verts[k]` moved to `points[k]` and the
/// constrained Delaunay property restored: the vertices moved in place and
/// the faces flipped ([`cvdt_flips::restore_delaunay`]); a vertex whose
/// move would invert a tetrahedron is removed first
/// ([`cvdt_delaunay3d::remove_vertex`]) and inserted again at its target
/// afterwards, keeping its id. Returns the mesh, the non-Delaunay faces or
/// stars left, the flips made and the vertices reinserted; `None` (the
/// caller rebuilds) when a removal or a reinsertion is refused, a vertex
/// would still invert a tetrahedron after the removals, or a non-Delaunay
/// face cannot be flipped.
///
/// With `accept_non_delaunay`, a face that cannot be flipped is kept when
/// both its tetrahedra have a constrained face: the configurations where
/// the rebuild's constrained insertion accepts a non-Delaunay star (a
/// cavity cut short by the surface next to a surface edge; on paper3 every
/// face left is of this kind), and reinsertion may accept such stars too.
///
/// Cost: one orientation test per tetrahedron around a moved vertex, one
/// in-sphere test per face of those and of the new ones, a constant per
/// flip, and a small kernel run per removed vertex; against reinserting
/// every free vertex, much cheaper once the moves are small.
fn relocate(
    mesh: &TetMesh,
    verts: &[VertId],
    points: &[DVec3],
    accept_non_delaunay: bool,
) -> Option<(TetMesh, usize, usize, usize)> {
    let mut m = mesh.clone();
    let mut target: Vec<Option<DVec3>> = vec![None; m.num_points()];
    for (&v, &p) in verts.iter().zip(points) {
        if m.point(v) != p {
            target[v.idx()] = Some(p);
            m.set_point(v, p);
        }
    }
    let moves = |w: VertId, target: &[Option<DVec3>]| !w.is_infinite() && target[w.idx()].is_some();
    let positive = |m: &TetMesh, t: TetId| {
        let tv = m.tet(t);
        orient3d(m.p(tv[0]), m.p(tv[1]), m.p(tv[2]), m.p(tv[3])) == Sign::Positive
    };
    // The vertices of the tetrahedra the moves invert wait: removed now,
    // inserted at their targets at the end.
    let mut late: Vec<VertId> = Vec::new();
    // The tetrahedra of the moved vertices: the flips' seeds when no
    // vertex waits (the mesh is then the one just tested).
    let mut seeds = Vec::new();
    for t in m.live_tets() {
        if !m.tet(t).iter().any(|&w| moves(w, &target)) {
            continue;
        }
        if m.is_hull(t) {
            return None;
        }
        if !positive(&m, t) {
            late.extend(m.tet(t).into_iter().filter(|&w| moves(w, &target)));
        }
        seeds.push(t);
    }
    late.sort_unstable();
    late.dedup();
    let mut late_targets = Vec::with_capacity(late.len());
    if !late.is_empty() {
        for (&v, _) in verts.iter().zip(points) {
            m.set_point(v, mesh.point(v));
        }
        for &v in &late {
            late_targets.push(target[v.idx()].take().expect("a moved vertex"));
            cvdt_delaunay3d::remove_vertex(&mut m, v).ok()?;
        }
        for (v, p) in target.iter().enumerate() {
            if let Some(p) = p {
                m.set_point(VertId(v as u32), *p);
            }
        }
        // The removals changed the tetrahedra around the waiting vertices:
        // the remaining moves' tetrahedra, tested again.
        seeds.clear();
        for t in m.live_tets() {
            if m.tet(t).iter().any(|&w| moves(w, &target)) {
                if !positive(&m, t) {
                    return None;
                }
                seeds.push(t);
            }
        }
    }
    let repair = cvdt_flips::restore_delaunay(&mut m, seeds);
    let touches_surface = |t: TetId| m.constraint_bits(t) != 0;
    let acceptable = repair.stuck.iter().all(|f| {
        accept_non_delaunay && touches_surface(f.tet()) && touches_surface(m.adj(f.tet(), f.local()).tet())
    });
    if !acceptable {
        return None;
    }
    let (mut left, flips) = (repair.stuck.len(), repair.flips23 + repair.flips32);
    if !late.is_empty() {
        let mut d = Delaunay::from_mesh(m);
        d.set_accept_non_delaunay(accept_non_delaunay);
        for (&v, &p) in late.iter().zip(&late_targets) {
            d.mesh_mut().set_point(v, p);
            match d.reinsert(v, TetId::NONE) {
                Ok(Inserted::New(_)) => {}
                _ => return None,
            }
        }
        left += d.non_delaunay_stars();
        m = d.into_mesh();
    }
    Some((m, left, flips, late.len()))
}

/// What [`rebuild`] made.
struct Rebuilt {
    mesh: TetMesh,
    /// Points inserted neither at their new point nor at their old one.
    rejected: usize,
    /// Points inserted at their old point.
    held: usize,
    /// Non-Delaunay stars accepted.
    non_delaunay: usize,
    /// For every vertex, the index of the point it was inserted from
    /// (`u32::MAX` for the boundary mesh's own).
    origin: Vec<u32>,
}

/// Step 3: the stored boundary tetrahedralization plus `points` inserted in
/// BRIO order by constrained insertion (when the boundary mesh is Delaunay
/// across every face, the points whose cavities a constraint cuts short
/// last, in the same order). A point the kernel rejects is tried at
/// `fallback` (its old point) at the end, in the same order, and counted
/// in [`Rebuilt::held`]; where that fails too, in
/// [`Rebuilt::rejected`]. Non-Delaunay stars are accepted only with
/// `accept_non_delaunay`. `fully_delaunay`: the boundary mesh is Delaunay
/// across every face (`Delaunay::set_fully_delaunay`).
fn rebuild(
    boundary: &TetMesh,
    points: &[DVec3],
    fallback: &[DVec3],
    seed: u64,
    accept_non_delaunay: bool,
    fully_delaunay: bool,
) -> Result<Rebuilt, Error> {
    let mut d = Delaunay::from_mesh(boundary.clone());
    d.set_fully_delaunay(fully_delaunay);
    d.set_accept_non_delaunay(accept_non_delaunay);
    let order = brio_order(points, seed);
    let mut refused = Vec::new();
    let mut origin = vec![u32::MAX; boundary.num_points() + points.len()];
    // With a boundary mesh Delaunay across every face, first the points
    // whose cavities no constraint cuts short (the mesh stays Delaunay and
    // no star needs checking), then the few others.
    let mut deferred = Vec::new();
    for &i in &order {
        let r = if fully_delaunay {
            match d.insert_unless_cut(points[i as usize], VertKind::Interior, TetId::NONE) {
                Ok(None) => {
                    deferred.push(i);
                    continue;
                }
                Ok(Some(r)) => Ok(r),
                Err(e) => Err(e),
            }
        } else {
            d.insert(points[i as usize], VertKind::Interior, TetId::NONE)
        };
        match r {
            Ok(Inserted::New(v)) => origin[v.idx()] = i,
            // A bad coordinate is a bug upstream; any other refusal (the
            // point on a constrained face, or its cavity blocked by one)
            // leaves the mesh unchanged.
            Err(e @ cvdt_delaunay3d::Error::Coordinate(_)) => return Err(e.into()),
            Ok(Inserted::Duplicate(_)) | Err(_) => refused.push(i),
        }
    }
    for &i in &deferred {
        match d.insert(points[i as usize], VertKind::Interior, TetId::NONE) {
            Ok(Inserted::New(v)) => origin[v.idx()] = i,
            Err(e @ cvdt_delaunay3d::Error::Coordinate(_)) => return Err(e.into()),
            Ok(Inserted::Duplicate(_)) | Err(_) => refused.push(i),
        }
    }
    let (mut rejected, mut held) = (0, 0);
    for &i in &refused {
        let p = fallback[i as usize];
        let r = if p == points[i as usize] {
            None
        } else {
            d.insert(p, VertKind::Interior, TetId::NONE).ok()
        };
        match r {
            Some(Inserted::New(v)) => {
                origin[v.idx()] = i;
                held += 1;
            }
            _ => rejected += 1,
        }
    }
    let non_delaunay = d.non_delaunay_stars();
    let mesh = d.into_mesh();
    origin.truncate(mesh.num_points());
    Ok(Rebuilt {
        mesh,
        rejected,
        held,
        non_delaunay,
        origin,
    })
}

#[cfg(test)]
mod relocate_tests {
    //! [`relocate`] on constrained Delaunay meshes that are not Delaunay
    //! (random constrained faces, two regions, a lattice for cospherical
    //! ties), with large random moves (some invert tetrahedra, so vertices
    //! are removed and inserted again): when it returns a mesh without
    //! non-Delaunay faces, that mesh is valid, constrained Delaunay, keeps
    //! the constrained faces and region volumes, has every vertex at its
    //! target, and equals an independent construction (every moved vertex
    //! removed, then inserted again at its target in id order).
    use super::{rebuild, relocate};
    use cvdt_delaunay3d::{remove_vertex, Delaunay, Inserted};
    use cvdt_test_support::{random_points, SplitMix64};
    use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertId, VertKind};
    use glam::DVec3;

    fn constrained_faces(mesh: &TetMesh) -> Vec<[VertId; 3]> {
        let mut out = Vec::new();
        for t in mesh.live_tets() {
            for i in 0..4 {
                if mesh.is_constrained(t, i) {
                    let mut f = mesh.face_verts(t, i);
                    f.sort_unstable();
                    out.push(f);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    fn region_volumes(mesh: &TetMesh) -> [f64; 3] {
        let mut v = [0.0; 3];
        for t in mesh.finite_tets() {
            v[(mesh.region(t) as usize).min(2)] += mesh.volume(t);
        }
        v
    }

    fn sorted_tets(mesh: &TetMesh) -> Vec<([VertId; 4], u32)> {
        let mut v: Vec<([VertId; 4], u32)> = mesh
            .live_tets()
            .map(|t| {
                let mut s = mesh.tet(t);
                s.sort_unstable();
                (s, mesh.region(t))
            })
            .collect();
        v.sort_unstable();
        v
    }

    fn cdt_mesh(seed: u64, rate: f64) -> TetMesh {
        cdt_mesh_of(seed, rate, true)
    }

    fn cdt_mesh_of(seed: u64, rate: f64, lattice: bool) -> TetMesh {
        let mut pts = Vec::new();
        for i in (0..5).filter(|_| lattice) {
            for j in 0..5 {
                for k in 0..5 {
                    pts.push(DVec3::new(i as f64, j as f64, k as f64) / 4.0);
                }
            }
        }
        pts.extend(random_points(60, seed, DVec3::splat(0.01), DVec3::splat(0.99)));
        let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
        let finite: Vec<TetId> = mesh.finite_tets().collect();
        for &t in &finite {
            let c = mesh.tet(t).iter().map(|&w| mesh.point(w)).sum::<DVec3>() / 4.0;
            mesh.set_region(t, if c.x < 0.5 { 1 } else { 2 });
        }
        let mut rng = SplitMix64::new(seed ^ 0xABCD);
        for &t in &finite {
            for i in 0..4 {
                let n = mesh.adj(t, i).tet();
                if mesh.is_hull(n) {
                    // The domain boundary is constrained, as in Lloyd.
                    mesh.set_constrained(t, i, true);
                    continue;
                }
                if mesh.region(n) != mesh.region(t) || rng.range(0.0, 1.0) < rate {
                    mesh.set_constrained(t, i, true);
                }
            }
        }
        let mut d = Delaunay::from_mesh(mesh);
        for p in random_points(300, seed + 1000, DVec3::splat(0.01), DVec3::splat(0.99)) {
            let _ = d.insert(p, VertKind::Interior, TetId::NONE);
        }
        assert_eq!(d.non_delaunay_stars(), 0);
        let mesh = d.into_mesh();
        mesh.check(CheckOptions::delaunay()).unwrap();
        mesh
    }

    /// Vertices in no constrained face (so in no hull tetrahedron either).
    fn free_vertices(mesh: &TetMesh) -> Vec<VertId> {
        let mut on = vec![false; mesh.num_points()];
        for t in mesh.live_tets() {
            for i in 0..4 {
                // Lloyd's free vertices are inside a region.
                if mesh.is_constrained(t, i) || mesh.is_hull(t) || mesh.region(t) == cvdt_tetmesh::EXTERIOR {
                    for w in mesh.face_verts(t, i) {
                        if !w.is_infinite() {
                            on[w.idx()] = true;
                        }
                    }
                }
            }
        }
        (0..mesh.num_points() as u32)
            .map(VertId)
            .filter(|v| !on[v.idx()] && mesh.vert_tet(*v) != TetId::NONE)
            .collect()
    }

    /// Every moved vertex removed, then inserted at its target in id order.
    fn reference(mesh: &TetMesh, verts: &[VertId], points: &[DVec3]) -> Option<TetMesh> {
        let mut m = mesh.clone();
        for &v in verts {
            remove_vertex(&mut m, v).ok()?;
        }
        let mut d = Delaunay::from_mesh(m);
        let mut order: Vec<(VertId, DVec3)> = verts.iter().copied().zip(points.iter().copied()).collect();
        order.sort_by_key(|x| x.0);
        for (v, p) in order {
            d.mesh_mut().set_point(v, p);
            match d.reinsert(v, TetId::NONE) {
                Ok(Inserted::New(_)) => {}
                _ => return None,
            }
        }
        (d.non_delaunay_stars() == 0).then(|| d.into_mesh())
    }

    fn run(seed: u64, rate: f64, step: f64, fraction: f64) -> [usize; 4] {
        let mesh = cdt_mesh(seed, rate);
        let faces = constrained_faces(&mesh);
        let vols = region_volumes(&mesh);
        let mut rng = SplitMix64::new(seed);
        let (mut verts, mut points) = (Vec::new(), Vec::new());
        for v in free_vertices(&mesh) {
            verts.push(v);
            if rng.range(0.0, 1.0) < fraction {
                let d = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * step;
                points.push((mesh.point(v) + d).clamp(DVec3::splat(0.01), DVec3::splat(0.99)));
            } else {
                points.push(mesh.point(v));
            }
        }
        let mut out = [0usize; 4];
        let Some((m, left, _flips, reinserted)) = relocate(&mesh, &verts, &points, false) else {
            out[1] = 1;
            return out;
        };
        out[0] = 1;
        out[2] = reinserted;
        assert_eq!(
            left, 0,
            "seed {seed}: non-Delaunay faces without accept_non_delaunay"
        );
        m.check(CheckOptions::delaunay())
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        for (&v, &p) in verts.iter().zip(&points) {
            assert_eq!(m.point(v), p);
            let t = m.vert_tet(v);
            assert!(
                t != TetId::NONE && m.is_live(t) && m.tet(t).contains(&v),
                "seed {seed}: vert_tet of {}",
                v.0
            );
        }
        assert_eq!(constrained_faces(&m), faces, "seed {seed}");
        let now = region_volumes(&m);
        for r in 0..3 {
            assert!(
                (now[r] - vols[r]).abs() <= 1e-9,
                "seed {seed}: {now:?} vs {vols:?}"
            );
        }
        if let Some(r) = reference(&mesh, &verts, &points) {
            out[3] = 1;
            assert_eq!(
                sorted_tets(&m),
                sorted_tets(&r),
                "seed {seed}: differs from the reference"
            );
        }
        out
    }

    /// Unconstrained faces between finite tetrahedra that are not locally
    /// Delaunay.
    fn non_delaunay_faces(m: &TetMesh) -> usize {
        let mut k = 0;
        for t in m.finite_tets() {
            for i in 0..4 {
                let n = m.adj(t, i);
                let exterior =
                    m.region(t) == cvdt_tetmesh::EXTERIOR || m.region(n.tet()) == cvdt_tetmesh::EXTERIOR;
                if m.is_constrained(t, i) || m.is_hull(n.tet()) || exterior {
                    continue;
                }
                if m.conflict(t, m.tet(n.tet())[n.local()]) == cvdt_predicates::Sign::Positive {
                    k += 1;
                }
            }
        }
        k / 2
    }

    /// With `accept_non_delaunay`, the mesh is valid, keeps its constrained
    /// faces, and is reported non-Delaunay whenever it is.
    #[test]
    fn accepted_non_delaunay_relocations_are_valid_and_reported() {
        let (mut some, mut reported, mut unreported) = (0, 0, 0);
        for seed in 1..=80u64 {
            for (rate, step, fraction) in [
                (0.05, 0.01, 1.0),
                (0.1, 0.02, 0.5),
                (0.2, 0.04, 0.3),
                (0.1, 0.005, 1.0),
            ] {
                let mesh = cdt_mesh_of(seed, rate, seed % 2 == 0);
                let faces = constrained_faces(&mesh);
                let mut rng = SplitMix64::new(seed);
                let (mut verts, mut points) = (Vec::new(), Vec::new());
                for v in free_vertices(&mesh) {
                    verts.push(v);
                    let d =
                        DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * step;
                    let moved = rng.range(0.0, 1.0) < fraction;
                    points.push(if moved {
                        (mesh.point(v) + d).clamp(DVec3::splat(0.01), DVec3::splat(0.99))
                    } else {
                        mesh.point(v)
                    });
                }
                let Some((m, left, _, _)) = relocate(&mesh, &verts, &points, true) else {
                    continue;
                };
                some += 1;
                m.check(CheckOptions::closed())
                    .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
                assert_eq!(constrained_faces(&m), faces, "seed {seed}");
                for (&v, &p) in verts.iter().zip(&points) {
                    assert_eq!(m.point(v), p);
                }
                let bad = non_delaunay_faces(&m);
                if left > 0 {
                    reported += 1;
                }
                if bad > 0 && left == 0 {
                    unreported += 1;
                    eprintln!(
                        "seed {seed} ({rate}, {step}, {fraction}): {bad} non-Delaunay faces, none reported"
                    );
                }
            }
        }
        eprintln!("relocated {some}, reported {reported}, unreported {unreported}");
        assert!(some > 10);
        assert_eq!(unreported, 0);
    }

    /// A point on a constrained face cannot be inserted: the rebuild tries
    /// its old point instead and loses no generator where that one can be
    /// inserted; with no other point (the old point is the new one) it is
    /// rejected. The result is a valid mesh with its constrained faces.
    #[test]
    fn rebuild_tries_a_refused_point_at_its_old_point() {
        let (mut held, mut tried) = (0, 0);
        for seed in 1..=20u64 {
            // Constrained faces between the two regions only.
            let boundary = cdt_mesh(seed, 0.0);
            let faces = constrained_faces(&boundary);
            // A constrained face of lattice points in the plane x = 1/2 and
            // its centroid (exactly in it); the old point just off it.
            let Some(f) = faces
                .iter()
                .find(|f| f.iter().all(|&w| boundary.point(w).x == 0.5))
            else {
                continue;
            };
            tried += 1;
            let on = f.iter().map(|&w| boundary.point(w)).sum::<DVec3>() / 3.0;
            assert_eq!(on.x, 0.5);
            let points = vec![on];
            let old = vec![on + DVec3::new(1e-3, 0.0, 0.0)];
            let full = cvdt_delaunay3d::is_fully_delaunay(&boundary);
            let r = rebuild(&boundary, &points, &old, 1, false, full).unwrap();
            assert_eq!(r.held + r.rejected, 1, "seed {seed}: the point on the face");
            if r.held == 1 {
                held += 1;
                let v = (0..r.mesh.num_points())
                    .find(|&v| r.origin[v] == 0)
                    .expect("inserted");
                assert_eq!(r.mesh.point(VertId(v as u32)), old[0]);
            }
            let kept = r.origin.iter().filter(|&&k| k != u32::MAX).count();
            assert_eq!(kept + r.rejected, points.len(), "seed {seed}");
            r.mesh
                .check(CheckOptions::closed())
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert_eq!(constrained_faces(&r.mesh), faces, "seed {seed}");
            // Without another point to try, the point is rejected.
            let r = rebuild(&boundary, &points, &points, 1, false, full).unwrap();
            assert_eq!((r.held, r.rejected), (0, 1), "seed {seed}");
        }
        eprintln!("faces tried {tried}, held {held}");
        assert!(tried >= 3 && held >= 3, "tried {tried}, held {held}");
    }

    #[test]
    fn relocation_of_a_constrained_mesh_is_its_constrained_delaunay_mesh() {
        let mut total = [0usize; 4];
        for seed in 1..=60u64 {
            for (rate, step, fraction) in [
                (0.0, 0.01, 1.0),
                (0.01, 0.02, 0.5),
                (0.02, 0.04, 0.2),
                (0.0, 0.005, 1.0),
                (0.01, 0.08, 0.05),
            ] {
                let c = run(seed, rate, step, fraction);
                for k in 0..4 {
                    total[k] += c[k];
                }
            }
        }
        eprintln!("relocated / refused / reinserted / compared: {total:?}");
        assert!(total[0] > 20 && total[2] > 0);
    }
}
