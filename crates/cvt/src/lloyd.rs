//! The constrained Lloyd iteration of Du–Wang 2003 §4 (steps 1–4).
//!
//! Each iteration: (1) the mass centre of every free vertex's restricted
//! Voronoi cell under `rho = H^-exponent` ([`crate::cell`]), with the energy
//! `F = Σ_i ∫_{V_i} rho |x - z_i|^2` of the current generators — every
//! vertex of the mesh, fixed ones included, since the constrained CVT
//! functional (Definition 3.2) sums over all generators (only the free
//! ones without [`LloydConfig::full_energy`]); (2) §4.3: a centre
//! outside its vertex's region or near a fixed boundary vertex is dropped
//! ([`crate::boundary`]); (3) the paper's "reinsertion into the stored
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
use crate::cell::{cell_moments, tet_duals, CellScratch, RegionSel};
use crate::quad::Moments;
use crate::{Error, Restriction};
use cvdt_delaunay3d::{locate, sort::brio_order, Delaunay, Inserted, Location};
use cvdt_sizing::SizingField;
use cvdt_tetmesh::{TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Options of [`lloyd`].
#[derive(Clone, Debug, PartialEq)]
pub struct LloydConfig {
    /// Maximum number of iterations. Default 200.
    pub max_iters: usize,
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
    /// boundary is treated by §4.3 (dropped next to a fixed vertex).
    /// Default 0.25; 0 disables the test.
    pub boundary_distance: f64,
    /// Seed of the BRIO insertion order. Default `0x5EED`.
    pub seed: u64,
    /// Also integrate the cells of the fixed (boundary) vertices, so that
    /// [`IterationRecord::energy`] is the whole CCVT functional, which
    /// Lloyd's iteration never increases. Off: `energy` holds only the
    /// free cells' part and the iteration is faster. Default true.
    pub full_energy: bool,
}

impl Default for LloydConfig {
    fn default() -> Self {
        LloydConfig {
            max_iters: 200,
            tol: 1e-5,
            density_exponent: cvdt_sizing::DEFAULT_DENSITY_EXPONENT,
            restrict: Restriction::Clip,
            boundary_distance: 0.25,
            seed: 0x5EED,
            full_energy: true,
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
    /// The mass centre lay near a movable boundary vertex; the §4.3
    /// projection/merge move is not implemented, so it was dropped too.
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
    /// only without [`LloydConfig::full_energy`]).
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
    /// Drops over all iterations.
    pub dropped: DropCounts,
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
}

const DROP_OUTSIDE: u8 = 0;
const DROP_NEAR_FIXED: u8 = 1;
const DROP_NEAR_MOVABLE: u8 = 2;

struct VertexResult {
    moments: Moments,
    overflow: bool,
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
    let duals = tet_duals(mesh);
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
        &mut scratch,
    )
    .0
}

/// Run the constrained Lloyd iteration from `initial` (the boundary mesh
/// `boundary` plus interior vertices, boundary vertex ids shared), calling
/// `progress` after every iteration. See the module documentation.
pub fn lloyd(
    boundary: &TetMesh,
    initial: &TetMesh,
    sizing: &SizingField,
    cfg: &LloydConfig,
    progress: &mut dyn FnMut(&IterationRecord),
) -> Result<LloydOutcome, Error> {
    if initial.num_points() < boundary.num_points() {
        return Err(Error::NotAnExtension {
            boundary: boundary.num_points(),
            initial: initial.num_points(),
        });
    }
    let non_negative = |x: f64| x >= 0.0 && x.is_finite();
    if !non_negative(cfg.tol) || !cfg.density_exponent.is_finite() || !non_negative(cfg.boundary_distance) {
        return Err(Error::Config(
            "tol and boundary_distance must be >= 0, the exponent finite",
        ));
    }
    let nb = boundary.num_points();
    let index = BoundaryIndex::new(boundary);
    let mut mesh = initial.clone();
    let mut records = Vec::new();
    let mut total = DropCounts::default();
    let mut converged = false;
    let mut iterations = 0;
    while iterations < cfg.max_iters {
        let t0 = Instant::now();
        let duals = tet_duals(&mesh);
        let n = mesh.num_points();
        let results: Vec<Option<VertexResult>> = (0..n as u32)
            .into_par_iter()
            .map_init(CellScratch::default, |scratch, v| {
                vertex_step(&mesh, &duals, &index, VertId(v), nb, sizing, cfg, scratch)
            })
            .collect();
        // Sequential reduction in vertex order.
        let mut rec = IterationRecord {
            iteration: iterations,
            tets: mesh.num_live_tets(),
            ..IterationRecord::default()
        };
        let (mut sum_moved2, mut sum_h, mut n_moved) = (0.0, 0.0, 0usize);
        let mut new_points = Vec::new();
        for r in results.iter().flatten() {
            rec.energy += r.moments.energy;
            rec.clip_overflows += r.overflow as usize;
            if matches!(r.fate, Fate::Fixed) {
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
                Fate::Fixed => {}
                Fate::Move(p) => new_points.push(p),
                Fate::Stay => rec.empty_cells += 1,
                Fate::Drop(DROP_OUTSIDE) => rec.dropped.outside += 1,
                Fate::Drop(DROP_NEAR_FIXED) => rec.dropped.near_fixed += 1,
                Fate::Drop(_) => rec.dropped.near_movable += 1,
            }
        }
        // Empty cells stay where they are.
        for (v, r) in results.iter().enumerate() {
            if let Some(VertexResult { fate: Fate::Stay, .. }) = r {
                new_points.push(mesh.point(VertId(v as u32)));
            }
        }
        if n_moved > 0 {
            let hbar = sum_h / n_moved as f64;
            rec.d = sum_moved2 / (n_moved as f64 * hbar * hbar);
        }
        let t1 = Instant::now();
        rec.centroid_seconds = (t1 - t0).as_secs_f64();
        let (next, rejected) = rebuild(boundary, &new_points, cfg.seed)?;
        mesh = next;
        rec.dropped.rejected = rejected;
        rec.rebuild_seconds = t1.elapsed().as_secs_f64();
        total.add(&rec.dropped);
        iterations += 1;
        progress(&rec);
        let stop = rec.d < cfg.tol;
        records.push(rec);
        if stop {
            converged = true;
            break;
        }
    }
    Ok(LloydOutcome {
        mesh,
        records,
        iterations,
        converged,
        dropped: total,
    })
}

/// Step 1–2 for one vertex: its cell, its centre and the §4.3 decision.
fn vertex_step(
    mesh: &TetMesh,
    duals: &crate::cell::Duals,
    index: &BoundaryIndex,
    v: VertId,
    nb: usize,
    sizing: &SizingField,
    cfg: &LloydConfig,
    scratch: &mut CellScratch,
) -> Option<VertexResult> {
    let start = mesh.vert_tet(v);
    if start == TetId::NONE {
        return None;
    }
    let free = v.idx() >= nb && mesh.vert_kind(v) == VertKind::Interior;
    if !free && !cfg.full_energy {
        return None;
    }
    let region = vertex_region(mesh, v);
    let sel = if free {
        RegionSel::One(region)
    } else {
        RegionSel::Domain
    };
    let (moments, overflow) = cell_moments(
        mesh,
        duals,
        index,
        v,
        sel,
        cfg.restrict,
        sizing,
        cfg.density_exponent,
        scratch,
    );
    let mut out = VertexResult {
        moments,
        overflow,
        fate: Fate::Fixed,
        moved2: 0.0,
        h: 0.0,
    };
    if !free {
        return Some(out);
    }
    let p = mesh.point(v);
    let Some(c) = moments.centroid().filter(|c| c.is_finite()) else {
        out.fate = Fate::Stay;
        return Some(out);
    };
    out.moved2 = (c - p).length_squared();
    out.h = sizing.eval(p);
    out.fate = match locate(mesh, c, start) {
        Location::Inside(t) if mesh.region(t) == region => {
            match decide(mesh, index, c, sel, cfg.boundary_distance * sizing.eval(c)) {
                NearBoundary::Keep => Fate::Move(c),
                NearBoundary::Drop => Fate::Drop(DROP_NEAR_FIXED),
                NearBoundary::MoveBoundary { .. } => Fate::Drop(DROP_NEAR_MOVABLE),
            }
        }
        _ => Fate::Drop(DROP_OUTSIDE),
    };
    Some(out)
}

/// Step 3: the stored boundary tetrahedralization plus `points` inserted in
/// BRIO order by constrained insertion. Returns the mesh and the number of
/// points the kernel rejected.
fn rebuild(boundary: &TetMesh, points: &[DVec3], seed: u64) -> Result<(TetMesh, usize), Error> {
    let mut d = Delaunay::from_mesh(boundary.clone());
    let order = brio_order(points, seed);
    let mut rejected = 0;
    for &i in &order {
        match d.insert(points[i as usize], VertKind::Interior, TetId::NONE) {
            Ok(Inserted::New(_)) => {}
            // A bad coordinate is a bug upstream; any other refusal (the
            // point on a constrained face, or its cavity blocked by one)
            // leaves the mesh unchanged and drops the point.
            Err(e @ cvdt_delaunay3d::Error::Coordinate(_)) => return Err(e.into()),
            Ok(Inserted::Duplicate(_)) | Err(_) => rejected += 1,
        }
    }
    Ok((d.into_mesh(), rejected))
}
