//! The LOCAL baseline of Du–Wang 2003 §6: constrained Laplacian smoothing
//! alternated with the §5 flips (smart Laplacian smoothing in the sense of
//! Freitag–Ollivier-Gooch 1997: a move is kept only if it does not lower the
//! local worst quality).
//!
//! Each free vertex ([`VertKind::Interior`], with every incident tetrahedron
//! finite, in one non-exterior region, and no constrained face through it)
//! is moved towards the average of its edge neighbours. The move is accepted
//! only if every incident tetrahedron stays Positive under the exact
//! `orient3d` and the worst Q of the incident tetrahedra does not drop;
//! otherwise the step is halved up to [`LocalConfig::backtracks`] times, and
//! the vertex stays put if none is accepted. Vertices are visited in id
//! order (deterministic, Gauss–Seidel).

use crate::schedule::{optimise, FlipConfig, FlipReport};
use crate::tet_quality;
use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;

/// Options of [`local_baseline`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalConfig {
    /// Rounds of (one smoothing sweep, then [`optimise`]). Default 10; the
    /// loop stops earlier when a round neither moves a vertex nor flips.
    pub rounds: usize,
    /// Fraction of the way to the neighbour average tried first. Default 1.0.
    pub relaxation: f64,
    /// How many times a rejected step is halved and retried. Default 3.
    pub backtracks: usize,
    /// A round whose accepted moves are all shorter than this fraction of
    /// the moved vertex's mean edge length (and that flips nothing) counts
    /// as converged and ends the loop. Default 1e-4.
    pub converged_fraction: f64,
    /// The flips alternated with smoothing.
    pub flips: FlipConfig,
}

impl Default for LocalConfig {
    fn default() -> Self {
        LocalConfig {
            rounds: 10,
            relaxation: 1.0,
            backtracks: 3,
            converged_fraction: 1e-4,
            flips: FlipConfig::default(),
        }
    }
}

/// What [`local_baseline`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LocalReport {
    /// Rounds run.
    pub rounds: usize,
    /// Accepted vertex moves, over all rounds.
    pub moves: usize,
    /// Free vertices whose every trial step was rejected, over all rounds.
    pub rejected: usize,
    /// Flips over all rounds (before figures from the first round).
    pub flips: FlipReport,
}

/// Reusable buffers for smoothing.
#[derive(Debug, Default)]
struct Scratch {
    star: Vec<TetId>,
    nbrs: Vec<VertId>,
    /// Q of each tetrahedron slot at the current points, NaN where not
    /// known: valid for one sweep (the flips between sweeps change the
    /// tetrahedra), kept right by every accepted move (whose test measured
    /// the star at the new point). Each tetrahedron's Q would otherwise be
    /// measured again for the floor of each of its vertices.
    q: Vec<f64>,
    /// The star's Q at a trial point, in star order.
    trial: Vec<f64>,
}

impl Scratch {
    /// Forget every cached Q, for a mesh of `slots` tetrahedron slots.
    fn start_sweep(&mut self, slots: usize) {
        self.q.clear();
        self.q.resize(slots, f64::NAN);
    }
}

/// True if `v` may move: interior kind, star finite, one region, not
/// exterior, no constrained face through `v`.
pub(crate) fn is_free(mesh: &TetMesh, v: VertId, star: &[TetId]) -> bool {
    if mesh.vert_kind(v) != VertKind::Interior || star.is_empty() {
        return false;
    }
    let region = mesh.region(star[0]);
    star.iter().all(|&t| {
        if mesh.is_hull(t) || mesh.region(t) != region || region == EXTERIOR {
            return false;
        }
        let verts = mesh.tet(t);
        (0..4).all(|j| verts[j] == v || !mesh.is_constrained(t, j))
    })
}

/// Every tetrahedron of `star` Positive (exact) with Q at least `floor`;
/// their Q in `trial` (complete when true).
fn star_ok(mesh: &TetMesh, star: &[TetId], floor: f64, trial: &mut Vec<f64>) -> bool {
    trial.clear();
    star.iter().all(|&t| {
        let v = mesh.tet(t);
        orient3d(mesh.p(v[0]), mesh.p(v[1]), mesh.p(v[2]), mesh.p(v[3])) == Sign::Positive && {
            let q = tet_quality(mesh, &v);
            trial.push(q);
            q >= floor
        }
    })
}

/// The worst Q of `star`, from the cache `q` where known (and filled).
fn star_min_q(mesh: &TetMesh, star: &[TetId], q: &mut [f64]) -> f64 {
    star.iter()
        .map(|&t| {
            let c = &mut q[t.idx()];
            if c.is_nan() {
                *c = tet_quality(mesh, &mesh.tet(t));
            }
            *c
        })
        .fold(f64::INFINITY, f64::min)
}

/// Outcome of one vertex move.
enum Moved {
    No,
    Rejected,
    Yes { fraction: f64 },
}

fn smooth_vertex(mesh: &mut TetMesh, v: VertId, cfg: &LocalConfig, s: &mut Scratch) -> Moved {
    mesh.tets_around_vertex(v, &mut s.star);
    if !is_free(mesh, v, &s.star) {
        return Moved::No;
    }
    s.nbrs.clear();
    for &t in &s.star {
        s.nbrs.extend(mesh.tet(t).into_iter().filter(|&w| w != v));
    }
    s.nbrs.sort_unstable();
    s.nbrs.dedup();
    let sum: DVec3 = s.nbrs.iter().map(|&w| mesh.point(w)).sum();
    let avg = sum / s.nbrs.len() as f64;
    let old = mesh.point(v);
    if avg == old {
        return Moved::No;
    }
    let mean_len = s.nbrs.iter().map(|&w| mesh.point(w).distance(old)).sum::<f64>() / s.nbrs.len() as f64;
    let floor = star_min_q(mesh, &s.star, &mut s.q);
    let mut step = cfg.relaxation;
    for _ in 0..=cfg.backtracks {
        let cand = old + (avg - old) * step;
        if cand.is_finite() && cand != old {
            mesh.set_point(v, cand);
            if star_ok(mesh, &s.star, floor, &mut s.trial) {
                for (&t, &q) in s.star.iter().zip(&s.trial) {
                    s.q[t.idx()] = q;
                }
                return Moved::Yes {
                    fraction: (cand - old).length() / mean_len,
                };
            }
        }
        step *= 0.5;
    }
    mesh.set_point(v, old);
    Moved::Rejected
}

/// The LOCAL baseline (Du–Wang 2003 §6): rounds of constrained Laplacian
/// smoothing of the free vertices, each followed by the §5 flips
/// ([`optimise`] with [`LocalConfig::flips`]), until a round changes nothing
/// or [`LocalConfig::rounds`] is reached.
///
/// Never moves a vertex that is not [`VertKind::Interior`] (nor one on the
/// hull, on a region boundary or on a constrained face), never inverts a
/// tetrahedron, never lowers the worst Q of the domain, and leaves the mesh
/// valid (`check(CheckOptions::closed())`).
pub fn local_baseline(mesh: &mut TetMesh, cfg: &LocalConfig) -> LocalReport {
    smooth_and_flip(mesh, cfg, None)
}

/// [`local_baseline`] smoothing only the vertices within `rings` edges of
/// `seeds` (e.g. a few new vertices in a smoothed mesh); the flips are the
/// same as there (their queue starts from every bad element of the mesh).
/// Same guarantees as [`local_baseline`].
pub fn local_baseline_near(
    mesh: &mut TetMesh,
    cfg: &LocalConfig,
    seeds: &[VertId],
    rings: usize,
) -> LocalReport {
    let mut near = vec![false; mesh.num_points()];
    let mut front: Vec<VertId> = seeds.to_vec();
    for &v in seeds {
        near[v.idx()] = true;
    }
    let (mut scratch, mut nbrs) = (Vec::new(), Vec::new());
    for _ in 0..rings {
        let mut next = Vec::new();
        for &v in &front {
            mesh.vertex_neighbours(v, &mut scratch, &mut nbrs);
            for &w in &nbrs {
                if !near[w.idx()] {
                    near[w.idx()] = true;
                    next.push(w);
                }
            }
        }
        front = next;
    }
    smooth_and_flip(mesh, cfg, Some(&near))
}

fn smooth_and_flip(mesh: &mut TetMesh, cfg: &LocalConfig, only: Option<&[bool]>) -> LocalReport {
    let mut report = LocalReport::default();
    let mut s = Scratch::default();
    for round in 0..cfg.rounds {
        report.rounds += 1;
        let mut significant = 0;
        s.start_sweep(mesh.num_tet_slots());
        for v in 0..mesh.num_points() as u32 {
            if only.is_some_and(|m| !m.get(v as usize).copied().unwrap_or(false)) {
                continue;
            }
            match smooth_vertex(mesh, VertId(v), cfg, &mut s) {
                Moved::No => {}
                Moved::Rejected => report.rejected += 1,
                Moved::Yes { fraction } => {
                    report.moves += 1;
                    if fraction >= cfg.converged_fraction {
                        significant += 1;
                    }
                }
            }
        }
        let f = optimise(mesh, &cfg.flips);
        if round == 0 {
            report.flips = f;
        } else {
            report.flips.accumulate(&f);
        }
        if significant == 0 && f.flips() == 0 {
            break;
        }
    }
    report
}
