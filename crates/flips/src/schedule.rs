//! The flip schedule of Du–Wang 2003 §5: (1) find the badly shaped elements
//! (Q below a threshold) and their surrounding elements; (2) try face flips
//! (Flip2-3) on their faces; (3) try edge flips (Flip3-2, Flip4-4, after
//! Joe 1995 and Freitag–Ollivier-Gooch 1997) on their edges; (4) repeat
//! until no operation can be performed.
//!
//! A flip is performed only when the worst Q of the new tetrahedra is
//! strictly higher than the worst Q of the old ones, so every flip that can
//! help a bad element involves that element: the candidates of a pass are the
//! faces and edges of the bad elements. One full scan finds the initial bad
//! elements; after that a work queue holds only the bad elements around the
//! vertices of the tetrahedra created in the previous pass, so the cost is
//! proportional to the bad elements and the flips, not to the mesh.
//!
//! Determinism: the queue is a `Vec` in insertion order (initially by
//! tetrahedron id), deduplicated by stamps; no hash-order iteration.
//! Termination: each flip raises the sorted vector of qualities
//! lexicographically, so no configuration repeats; `max_passes` bounds the
//! passes anyway.

use crate::flip::{apply, plan_edge_flip, plan_flip23, FlipKind, FlipPlan, TET_EDGES};
use crate::{tet_measure, Measure};
use cvdt_tetmesh::{TetFace, TetId, TetMesh, VertId, EXTERIOR};
use rayon::prelude::*;

/// Options of [`optimise`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlipConfig {
    /// Elements with Q below this are "bad" and get their faces and edges
    /// tried. Default 0.4: the paper's well-shaped bound (§6), so the flips
    /// work on both the bad bin (Q < 0.1, the paper's criterion) and the
    /// 0.1–0.4 bin, which the paper's CCVDT + Local column also shrinks.
    pub bad_quality: f64,
    /// A flip is performed only when the new worst Q exceeds the old worst Q
    /// by more than this. Default 0.0 (strictly higher).
    pub min_gain: f64,
    /// Upper bound on the passes (steps 1–4). Default 100.
    pub max_passes: usize,
    /// Try the face flips (Flip2-3). Default true.
    pub face_flips: bool,
    /// Try the edge flips (Flip3-2, Flip4-4). Default true.
    pub edge_flips: bool,
    /// The measure whose worst value a flip must raise, and which
    /// `bad_quality` thresholds. Default [`Measure::Quality`] (the paper's
    /// Q); [`Measure::Angles`] for the dihedral-angle clean-up.
    pub measure: Measure,
    /// With a measure other than Q: how much a flip may lower the mean Q
    /// of the tetrahedra it replaces. Default 0. The domain's mean Q can
    /// still fall: a 2-3 flip adds a tetrahedron, and one whose new mean is
    /// below the domain's lowers it.
    pub mean_q_loss: f64,
    /// With a measure other than Q: a flip may lower the worst Q of the
    /// tetrahedra it replaces, but never below this nor below their old
    /// worst. Default 0.3.
    pub q_floor: f64,
}

impl Default for FlipConfig {
    fn default() -> Self {
        FlipConfig {
            bad_quality: 0.4,
            min_gain: 0.0,
            max_passes: 100,
            face_flips: true,
            edge_flips: true,
            measure: Measure::Quality,
            mean_q_loss: 0.0,
            q_floor: 0.3,
        }
    }
}

/// What [`optimise`] did. Time is measured by the caller.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlipReport {
    /// Flip2-3 performed.
    pub flips23: usize,
    /// Flip3-2 performed.
    pub flips32: usize,
    /// Flip4-4 performed.
    pub flips44: usize,
    /// Passes of the schedule (each: face flips then edge flips).
    pub passes: usize,
    /// Flip plans evaluated (legal or not).
    pub candidates: usize,
    /// Domain elements with Q below [`FlipConfig::bad_quality`] before.
    pub bad_before: usize,
    /// Domain elements with Q below [`FlipConfig::bad_quality`] after.
    pub bad_after: usize,
    /// Worst Q over domain elements before (1 for an empty domain).
    pub min_q_before: f64,
    /// Worst Q over domain elements after (1 for an empty domain).
    pub min_q_after: f64,
}

impl FlipReport {
    /// Total flips of every kind.
    pub fn flips(&self) -> usize {
        self.flips23 + self.flips32 + self.flips44
    }

    /// Add the counts of another run (passes and candidates add up; the
    /// before figures are kept, the after figures taken from `other`).
    pub fn accumulate(&mut self, other: &FlipReport) {
        self.flips23 += other.flips23;
        self.flips32 += other.flips32;
        self.flips44 += other.flips44;
        self.passes += other.passes;
        self.candidates += other.candidates;
        self.bad_after = other.bad_after;
        self.min_q_after = other.min_q_after;
    }
}

/// A finite domain tetrahedron's measure, or `None` for deleted, hull and
/// exterior slots.
fn domain_q(mesh: &TetMesh, t: TetId, m: Measure) -> Option<f64> {
    if !mesh.is_live(t) || mesh.is_hull(t) || mesh.region(t) == EXTERIOR {
        return None;
    }
    Some(tet_measure(mesh, &mesh.tet(t), m))
}

/// Count of domain elements below `bad` and the worst measure.
fn scan(mesh: &TetMesh, bad: f64, m: Measure) -> (usize, f64) {
    let mut n = 0;
    let mut q_min: f64 = 1.0;
    for t in mesh.live_tets() {
        if let Some(q) = domain_q(mesh, t, m) {
            q_min = q_min.min(q);
            if q < bad {
                n += 1;
            }
        }
    }
    (n, q_min)
}

/// The work queue: stamps for deduplication, a cache of Q per slot (NaN:
/// not a domain tetrahedron or not known), and a stamped vertex-star search.
struct Queue {
    stamp: Vec<u32>,
    current: u32,
    items: Vec<TetId>,
    q: Vec<f64>,
    seen: Vec<u32>,
    seen_stamp: u32,
    star: Vec<TetId>,
}

impl Queue {
    fn grow(&mut self, n: usize) {
        if n > self.stamp.len() {
            self.stamp.resize(n, 0);
            self.seen.resize(n, 0);
            self.q.resize(n, f64::NAN);
        }
    }

    fn push(&mut self, t: TetId) {
        let i = t.idx();
        if self.stamp[i] != self.current {
            self.stamp[i] = self.current;
            self.items.push(t);
        }
    }

    /// Record the measure of new tetrahedra.
    fn created(&mut self, mesh: &TetMesh, tets: &[TetId], m: Measure) {
        self.grow(mesh.num_tet_slots());
        for &t in tets {
            self.q[t.idx()] = domain_q(mesh, t, m).unwrap_or(f64::NAN);
        }
    }

    /// True if `t` is a live domain tetrahedron with Q below `bad` (cached).
    fn is_bad(&self, mesh: &TetMesh, t: TetId, bad: f64) -> bool {
        mesh.is_live(t) && self.q[t.idx()] < bad
    }

    /// Queue the bad domain elements around the vertices of `tets`.
    fn push_around(&mut self, mesh: &TetMesh, tets: &[TetId], bad: f64) {
        self.seen_stamp += 1;
        let mark = self.seen_stamp;
        self.star.clear();
        for &t in tets {
            self.seen[t.idx()] = mark;
            self.star.push(t);
        }
        let mut vs = [VertId::INFINITE; 8];
        let mut nv = 0;
        for &t in tets {
            for v in mesh.tet(t) {
                if !v.is_infinite() && !vs[..nv].contains(&v) {
                    vs[nv] = v;
                    nv += 1;
                }
            }
        }
        // Breadth-first across faces that hold one of these vertices: the
        // union of their vertex stars (each star is face-connected).
        let mut k = 0;
        while k < self.star.len() {
            let t = self.star[k];
            k += 1;
            let inside = mesh.tet(t).map(|x| vs[..nv].contains(&x));
            for i in 0..4 {
                if !(0..4).any(|j| j != i && inside[j]) {
                    continue;
                }
                let n = mesh.adj(t, i);
                if n == TetFace::NONE || self.seen[n.tet().idx()] == mark {
                    continue;
                }
                self.seen[n.tet().idx()] = mark;
                self.star.push(n.tet());
            }
        }
        for k in 0..self.star.len() {
            let s = self.star[k];
            if self.is_bad(mesh, s, bad) {
                self.push(s);
            }
        }
    }
}

/// Keep `plan` in `best` if it raises the worst measure by more than
/// `min_gain` and more than the best so far. With [`Measure::Quality`] the
/// plan's own worst Q before and after decide; otherwise the measure of the
/// tetrahedra it removes and creates.
fn keep_best(mesh: &TetMesh, best: &mut Option<(FlipPlan, f64)>, plan: FlipPlan, cfg: &FlipConfig) {
    // With Q, exactly the test of `FlipPlan::improves` (as before `Measure`).
    let (improves, new) = match cfg.measure {
        Measure::Quality => (plan.improves(cfg.min_gain), plan.new_min_q()),
        m => {
            // Worst measure and mean Q; the worst Q may not fall below
            // `q_floor` (nor below the old worst), the mean Q not by more
            // than `mean_q_loss`.
            if plan.new_min_q() < plan.old_min_q().min(cfg.q_floor) {
                return;
            }
            let eval = |tets: &mut dyn Iterator<Item = [VertId; 4]>| {
                let (mut worst, mut sum, mut n) = (f64::INFINITY, 0.0, 0.0);
                for t in tets {
                    worst = worst.min(tet_measure(mesh, &t, m));
                    sum += tet_measure(mesh, &t, Measure::Quality);
                    n += 1.0;
                }
                (worst, sum / n)
            };
            let (old, old_q) = eval(&mut plan.old_tets().iter().map(|&t| mesh.tet(t)));
            let (new, new_q) = eval(&mut plan.new_tets().iter().copied());
            if new_q < old_q - cfg.mean_q_loss {
                return;
            }
            (new > old + cfg.min_gain, new)
        }
    };
    if !improves {
        return;
    }
    if best.as_ref().is_none_or(|b| new > b.1) {
        *best = Some((plan, new));
    }
}

/// Improve the mesh by quality-driven flips, following the schedule of
/// Du–Wang 2003 §5 (see the module documentation).
///
/// Only finite tetrahedra of one non-exterior region are flipped together;
/// constrained faces and surface edges are never removed. The mesh stays
/// valid (`check(CheckOptions::closed())`), region volumes and boundaries
/// are unchanged, and the domain's worst measure never drops: its worst Q
/// with [`Measure::Quality`]; with [`Measure::Angles`] its worst
/// [`angle_score`](crate::angle_score), while its worst Q may fall to
/// `min(old worst Q, q_floor)`.
///
/// Cost: one O(tets) scan, then O(candidates + flips × star size).
pub fn optimise(mesh: &mut TetMesh, cfg: &FlipConfig) -> FlipReport {
    let mut report = FlipReport::default();
    let n = mesh.num_tet_slots();
    let mut queue = Queue {
        stamp: vec![0; n],
        current: 1,
        items: Vec::new(),
        // Each value depends on its tetrahedron alone: the same array
        // for any number of threads.
        q: (0..n as u32)
            .into_par_iter()
            .map(|t| domain_q(mesh, TetId(t), cfg.measure).unwrap_or(f64::NAN))
            .collect(),
        seen: vec![0; n],
        seen_stamp: 0,
        star: Vec::new(),
    };
    let mut work: Vec<TetId> = (0..n as u32)
        .map(TetId)
        .filter(|&t| queue.q[t.idx()] < cfg.bad_quality)
        .collect();
    let (bad, q_min) = (
        work.len(),
        queue
            .q
            .iter()
            .copied()
            .filter(|q| !q.is_nan())
            .fold(1.0, f64::min),
    );
    report.bad_before = bad;
    report.min_q_before = q_min;

    while !work.is_empty() && report.passes < cfg.max_passes {
        report.passes += 1;
        queue.current += 1;
        queue.items.clear();
        let mut flipped = false;
        let phases = [(cfg.face_flips, true), (cfg.edge_flips, false)];
        for (enabled, faces) in phases {
            if !enabled {
                continue;
            }
            for &t in &work {
                if !queue.is_bad(mesh, t, cfg.bad_quality) {
                    continue;
                }
                let mut best = None;
                if faces {
                    for i in 0..4 {
                        report.candidates += 1;
                        if let Ok(plan) = plan_flip23(mesh, TetFace::new(t, i)) {
                            keep_best(mesh, &mut best, plan, cfg);
                        }
                    }
                } else {
                    let v = mesh.tet(t);
                    for [i, j] in TET_EDGES {
                        report.candidates += 1;
                        if let Ok(plan) = plan_edge_flip(mesh, t, v[i], v[j]) {
                            keep_best(mesh, &mut best, plan, cfg);
                        }
                    }
                }
                let Some((plan, _)) = best else { continue };
                match plan.kind() {
                    FlipKind::TwoThree => report.flips23 += 1,
                    FlipKind::ThreeTwo => report.flips32 += 1,
                    FlipKind::FourFour => report.flips44 += 1,
                }
                let made = apply(mesh, &plan);
                queue.created(mesh, made.as_slice(), cfg.measure);
                queue.push_around(mesh, made.as_slice(), cfg.bad_quality);
                flipped = true;
            }
        }
        if !flipped {
            break;
        }
        std::mem::swap(&mut work, &mut queue.items);
    }
    // The cached measures are those of the live tetrahedra: every
    // tetrahedron made was measured, and no vertex moves here.
    debug_assert_eq!(
        cached_scan(mesh, &queue.q, cfg.bad_quality),
        scan(mesh, cfg.bad_quality, cfg.measure)
    );
    let (bad, q_min) = cached_scan(mesh, &queue.q, cfg.bad_quality);
    report.bad_after = bad;
    report.min_q_after = q_min;
    report
}

/// [`scan`] from the measures cached per slot (NaN: not a domain
/// tetrahedron).
fn cached_scan(mesh: &TetMesh, q: &[f64], bad: f64) -> (usize, f64) {
    let mut n = 0;
    let mut q_min: f64 = 1.0;
    for t in mesh.live_tets() {
        let q = q[t.idx()];
        if !q.is_nan() {
            q_min = q_min.min(q);
            n += usize::from(q < bad);
        }
    }
    (n, q_min)
}
