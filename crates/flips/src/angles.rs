//! Dihedral-angle clean-up: after the quality-driven stages, raise the few
//! tetrahedra whose dihedral angles leave `[min_deg, max_deg]` (by default
//! `[25°, 150°]`), the bounds finite-element users ask for, since both very
//! small and very large dihedral angles spoil stiffness-matrix conditioning
//! and interpolation error (Shewchuk 2002, "What is a good linear element?").
//!
//! The objective is the worst [`Measure::Angles`] score ([`angle_score`](crate::angle_score):
//! the smallest of Q, `θ_min / θ_reg` and `(π - θ_max) / (π - θ_reg)`), so a
//! move or flip that helps an angle never buys it with a worse Q than the
//! worst it removes. Each round:
//! 1. every free vertex (as in the LOCAL baseline: interior, one region, no
//!    constrained face through it) of a tetrahedron out of bounds takes a
//!    compass search: the neighbour average and steps of ±δ along each
//!    axis, δ from a quarter of its mean edge length down by halves; the
//!    best candidate is taken while it strictly raises the worst score of
//!    the vertex's star and keeps every tetrahedron Positive under the exact
//!    `orient3d`;
//! 2. the §5 flips with [`Measure::Angles`] on the tetrahedra scoring below
//!    the bounds' score, under the same conditions on Q.
//!
//! With [`improve_angles_sliding`], the boundary and interface vertices
//! the caller lets slide take step 1 too, within the axis-aligned plane of
//! their constrained faces when these all lie in one (measured with `cvdt
//! mesh`, tetrahedra out of bounds / smallest dihedral angle, before ->
//! after: a 12-triangle unit cube at `--size 0.05` 14 / 19.8° -> 0 /
//! 25.1°, at 0.1 2 -> 0; a 10 x 1 x 0.05 slab at 0.05 158 / 20.0° -> 4 /
//! 23.5°; a 48-sided disc at 0.05 23 / 21.6° -> 0 / 25.0°).
//!
//! Rounds stop when nothing is out of bounds or a round changes nothing.
//! Every accepted change strictly raises the worst score of the
//! tetrahedra it replaces, so the domain's worst score never drops and the
//! process terminates; vertices are visited in id order (deterministic).

use crate::schedule::{optimise, FlipConfig, FlipReport};
use crate::smooth::is_free;
use crate::{angle_score_and_quality, Measure, REGULAR_DIHEDRAL};
use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;
use rayon::prelude::*;

/// Options of [`improve_angles`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AngleConfig {
    /// Smallest dihedral angle wanted, degrees. Default 25.
    pub min_deg: f64,
    /// Largest dihedral angle wanted, degrees. Default 150.
    pub max_deg: f64,
    /// Upper bound on the rounds (moves, then flips). Default 10.
    pub rounds: usize,
    /// Step halvings of the compass search. Default 4 (δ from 1/4 to 1/32
    /// of the mean edge length).
    pub steps: usize,
    /// How much a move or flip may lower the mean Q of the tetrahedra it
    /// changes. Default 0. For a move that bounds the domain's mean too
    /// (the star keeps its size); a 2-3 flip adds a tetrahedron, so the
    /// domain's mean can fall even at 0. Measured with 0.005 (`cvdt mesh
    /// fixtures/NAME.ron`; tetrahedra out of bounds after / mean Q, the
    /// default's in brackets): shell 0 / 0.776 (2 / 0.776), paper2 40 /
    /// 0.717 (45 / 0.717), paper3 531 / 0.630 (591 / 0.634), paper1 and
    /// torus 0 either way: a little mean Q buys the last few angles.
    pub mean_q_loss: f64,
    /// A move or flip may lower the worst Q of the tetrahedra it changes,
    /// but never below this nor below their old worst Q. Default 0.3: with
    /// 0.4 (the paper's well-shaped bound) one tetrahedron of paper1_cube
    /// stays at 24.0°; with 0.3 none is out of bounds and Q_min is 0.405.
    pub q_floor: f64,
}

impl Default for AngleConfig {
    fn default() -> Self {
        AngleConfig {
            min_deg: 25.0,
            max_deg: 150.0,
            rounds: 10,
            steps: 4,
            mean_q_loss: 0.0,
            q_floor: 0.3,
        }
    }
}

impl AngleConfig {
    /// The [`angle_score`](crate::angle_score) at the bounds: a tetrahedron out of bounds
    /// scores below this (one in bounds may too, when its Q is lower, or,
    /// with the default bounds, its largest angle above 141.2°: the larger
    /// of the two bounds' scores is taken).
    pub fn bound_score(&self) -> f64 {
        let lo = self.min_deg.to_radians() / REGULAR_DIHEDRAL;
        let pi = std::f64::consts::PI;
        let hi = (pi - self.max_deg.to_radians()) / (pi - REGULAR_DIHEDRAL);
        lo.max(hi)
    }
}

/// What [`improve_angles`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AngleReport {
    /// Domain tetrahedra with a dihedral angle out of bounds, before.
    pub out_before: usize,
    /// The same, after.
    pub out_after: usize,
    /// Rounds run.
    pub rounds: usize,
    /// Accepted vertex moves.
    pub moves: usize,
    /// Flips over all rounds.
    pub flips: FlipReport,
}

/// True if a dihedral angle of the finite tetrahedron `t` is out of bounds.
fn out_of_bounds(mesh: &TetMesh, t: TetId, lo: f64, hi: f64) -> bool {
    let (a, b) = cvdt_quality::dihedral_range(&mesh.tet(t).map(|v| mesh.point(v)));
    a < lo || b > hi
}

/// Domain tetrahedra out of bounds, in slot order.
fn violators(mesh: &TetMesh, lo: f64, hi: f64) -> Vec<TetId> {
    // In slot order, whatever the number of threads.
    (0..mesh.num_tet_slots() as u32)
        .into_par_iter()
        .map(TetId)
        .filter(|&t| {
            mesh.is_live(t)
                && !mesh.is_hull(t)
                && mesh.region(t) != EXTERIOR
                && out_of_bounds(mesh, t, lo, hi)
        })
        .collect()
}

/// Worst score, worst Q and mean Q of the domain tetrahedra of the star
/// with `v` at its current position, or `None` if a finite tetrahedron is
/// not Positive (exact) or a domain one scores `above` or less (the search
/// gives up on a candidate at its first tetrahedron that cannot beat the
/// best so far; the star is ordered worst first, so that this is usually
/// the first one). Hull tetrahedra (only in the star of a vertex sliding
/// in a flat hull face, whose hull stays the same) are skipped, exterior
/// ones only checked for orientation.
fn star_score(mesh: &TetMesh, star: &[TetId], above: f64) -> Option<(f64, f64, f64)> {
    let mut worst = f64::INFINITY;
    let mut worst_q = f64::INFINITY;
    let mut sum_q = 0.0;
    let mut n = 0usize;
    for &t in star {
        if mesh.is_hull(t) {
            continue;
        }
        let v = mesh.tet(t);
        let domain = mesh.region(t) != EXTERIOR;
        let (score, q) = if domain {
            angle_score_and_quality(&v.map(|w| mesh.point(w)))
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        if score <= above
            || orient3d(mesh.p(v[0]), mesh.p(v[1]), mesh.p(v[2]), mesh.p(v[3])) != Sign::Positive
        {
            return None;
        }
        if domain {
            worst = worst.min(score);
            worst_q = worst_q.min(q);
            sum_q += q;
            n += 1;
        }
    }
    Some((worst, worst_q, sum_q / n as f64))
}

/// How the clean-up may move a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Freedom {
    /// Anywhere (a free vertex: see the module documentation).
    Free,
    /// Within the axis-aligned plane where coordinate `.0` is constant: a
    /// vertex the caller lets slide ([`improve_angles_sliding`]) whose
    /// every constrained face lies in that plane.
    Plane(usize),
}

/// The [`Freedom`] of `v` (its star in `star`), `None` when it stays.
/// `slide[v]` (absent: false) lets a vertex of constrained faces slide
/// when they all lie in one axis-aligned plane through it (bit-equal
/// coordinates): the union of its faces, a polygon in that plane, is then
/// the same after any move that keeps every finite tetrahedron of the star
/// Positive, since each face is a face of a finite tetrahedron on the
/// domain's side.
fn freedom(mesh: &TetMesh, v: VertId, star: &[TetId], slide: &[bool]) -> Option<Freedom> {
    if is_free(mesh, v, star) {
        return Some(Freedom::Free);
    }
    if !slide.get(v.idx()).copied().unwrap_or(false) || mesh.vert_kind(v) == VertKind::Interior {
        return None;
    }
    let z = mesh.point(v);
    // Axes along which every constrained face at `v` keeps z's coordinate.
    let mut axes = [true; 3];
    let mut faces = 0usize;
    for &t in star {
        let verts = mesh.tet(t);
        for (i, &w) in verts.iter().enumerate() {
            if w == v || !mesh.is_constrained(t, i) {
                continue;
            }
            faces += 1;
            for u in mesh.face_verts(t, i) {
                if u.is_infinite() {
                    return None;
                }
                let p = mesh.point(u);
                for a in 0..3 {
                    axes[a] &= p[a].to_bits() == z[a].to_bits();
                }
            }
        }
    }
    if faces == 0 {
        return None;
    }
    (0..3).find(|&a| axes[a]).map(Freedom::Plane)
}

/// Compass search for `v` on the worst score of its star. Returns whether
/// the vertex moved.
fn search_vertex(
    mesh: &mut TetMesh,
    v: VertId,
    cfg: &AngleConfig,
    slide: &[bool],
    star: &mut Vec<TetId>,
) -> bool {
    mesh.tets_around_vertex(v, star);
    let Some(freedom) = freedom(mesh, v, star, slide) else {
        return false;
    };
    // Worst first (ties by slot), for the early exit of `star_score`; the
    // hull and exterior tetrahedra of a sliding vertex last.
    let mut keyed: Vec<(f64, TetId)> = star
        .iter()
        .map(|&t| {
            let key = if mesh.is_hull(t) || mesh.region(t) == EXTERIOR {
                f64::INFINITY
            } else {
                angle_score_and_quality(&mesh.tet(t).map(|w| mesh.point(w))).0
            };
            (key, t)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    star.clear();
    star.extend(keyed.iter().map(|&(_, t)| t));
    let Some((mut best, worst_q, mean_q)) = star_score(mesh, star, f64::NEG_INFINITY) else {
        return false;
    };
    let start = mesh.point(v);
    // The neighbours: for a sliding vertex, those in its plane (of its
    // constrained faces), whose average then lies in the plane too.
    let in_plane = |w: VertId| match freedom {
        Freedom::Free => true,
        Freedom::Plane(a) => mesh.point(w)[a].to_bits() == start[a].to_bits(),
    };
    let mut nbrs: Vec<VertId> = star
        .iter()
        .flat_map(|&t| mesh.tet(t))
        .filter(|&w| w != v && !w.is_infinite() && in_plane(w))
        .collect();
    nbrs.sort_unstable();
    nbrs.dedup();
    if nbrs.is_empty() {
        return false;
    }
    let mut avg = nbrs.iter().map(|&w| mesh.point(w)).sum::<DVec3>() / nbrs.len() as f64;
    let mean_len = nbrs.iter().map(|&w| mesh.point(w).distance(start)).sum::<f64>() / nbrs.len() as f64;
    // The axes a move may follow, and the plane's coordinate kept exact.
    let (axes, fixed): (&[usize], Option<usize>) = match freedom {
        Freedom::Free => (&[0, 1, 2], None),
        Freedom::Plane(0) => (&[1, 2], Some(0)),
        Freedom::Plane(1) => (&[0, 2], Some(1)),
        Freedom::Plane(_) => (&[0, 1], Some(2)),
    };
    if let Some(a) = fixed {
        avg[a] = start[a];
    }
    let mut here = start;
    let mut delta = 0.25 * mean_len;
    let mut level = 0;
    // Bounded: each accepted step strictly raises `best`; the step count
    // caps the work on a plateau of rounding noise.
    let mut budget = 32;
    while level <= cfg.steps && budget > 0 {
        budget -= 1;
        let mut cands = [here; 7];
        cands[0] = avg;
        for (k, &a) in axes.iter().enumerate() {
            let mut step = DVec3::ZERO;
            step[a] = delta;
            cands[1 + 2 * k] = here + step;
            cands[2 + 2 * k] = here - step;
        }
        let mut pick: Option<(DVec3, f64)> = None;
        for &c in &cands {
            if !c.is_finite() || c == here {
                continue;
            }
            mesh.set_point(v, c);
            let above = pick.map_or(best, |(_, b)| b);
            if let Some((s, wq, q)) = star_score(mesh, star, above) {
                let keeps_q = wq >= worst_q.min(cfg.q_floor) && q >= mean_q - cfg.mean_q_loss;
                if keeps_q {
                    pick = Some((c, s));
                }
            }
        }
        match pick {
            Some((c, s)) => {
                here = c;
                best = s;
            }
            None => {
                delta *= 0.5;
                level += 1;
            }
        }
    }
    mesh.set_point(v, here);
    here != start
}

/// Raise the tetrahedra whose dihedral angles leave `[min_deg, max_deg]`
/// (see the module documentation). Never lowers the domain's worst
/// [`angle_score`](crate::angle_score). Its worst Q may fall (Q is traded
/// for angles), but never below the smaller of its old value and
/// [`AngleConfig::q_floor`]: a vertex star or flipped set with no element
/// below the floor gets none. Never inverts a tetrahedron, never moves a
/// surface, constrained, region-boundary or hull vertex, keeps every
/// region's volume, and leaves the mesh valid
/// (`check(CheckOptions::closed())`).
pub fn improve_angles(mesh: &mut TetMesh, cfg: &AngleConfig) -> AngleReport {
    improve_angles_sliding(mesh, cfg, &[])
}

/// [`improve_angles`], where also the boundary and interface vertices with
/// `slide[v]` set (absent: not) take the compass search, in the plane of
/// their constrained faces, when these all lie in one axis-aligned plane
/// through the vertex (bit-equal coordinates, kept exactly). The union of
/// those faces stays the same polygon, so the boundary and interfaces, and
/// every region's volume, stay the same; the faces keep their vertices (a
/// map from faces to surface ids stays right). The caller chooses which
/// vertices may move (an input whose vertices must stay put has none; a
/// vertex between faces of different surface ids in one plane must stay,
/// or the border between them would move).
pub fn improve_angles_sliding(mesh: &mut TetMesh, cfg: &AngleConfig, slide: &[bool]) -> AngleReport {
    let (lo, hi) = (cfg.min_deg.to_radians(), cfg.max_deg.to_radians());
    let mut report = AngleReport::default();
    let mut out = violators(mesh, lo, hi);
    report.out_before = out.len();
    let flips = FlipConfig {
        bad_quality: cfg.bound_score(),
        measure: Measure::Angles,
        min_gain: 0.0,
        mean_q_loss: cfg.mean_q_loss,
        q_floor: cfg.q_floor,
        ..FlipConfig::default()
    };
    let mut star = Vec::new();
    // A vertex whose search found nothing is not searched again, though
    // its star changes when a neighbour moves or a flip passes, which
    // rarely unlocks it (paper3_inclusions, before the early exit of
    // `star_score`: 592 -> 594 tetrahedra left out of bounds, 437 -> 412
    // moves, wall time within the VM's noise).
    let mut stuck = vec![false; mesh.num_points()];
    for round in 0..cfg.rounds {
        if out.is_empty() {
            break;
        }
        report.rounds += 1;
        let mut verts: Vec<VertId> = out
            .iter()
            .flat_map(|&t| mesh.tet(t))
            .filter(|v| !stuck[v.idx()])
            .collect();
        verts.sort_unstable();
        verts.dedup();
        let mut moved = 0;
        for v in verts {
            if search_vertex(mesh, v, cfg, slide, &mut star) {
                moved += 1;
            } else {
                stuck[v.idx()] = true;
            }
        }
        report.moves += moved;
        let f = optimise(mesh, &flips);
        if round == 0 {
            report.flips = f;
        } else {
            report.flips.accumulate(&f);
        }
        out = violators(mesh, lo, hi);
        if moved == 0 && f.flips() == 0 {
            break;
        }
    }
    report.out_after = out.len();
    report
}
