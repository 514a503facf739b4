//! Local optimisation (Du–Wang 2003 §5): 2-3, 3-2 and 4-4 flips that raise the worst quality, and constrained Laplacian smoothing for the LOCAL baseline.
//!
//! - [`flip`]: the flips themselves (Joe 1995; Freitag–Ollivier-Gooch 1997),
//!   planned with exact `orient3d` tests and applied keeping every
//!   [`cvdt_tetmesh::TetMesh`] invariant.
//! - [`schedule`]: the paper's schedule, [`optimise`]: bad elements and their
//!   neighbours, face flips (2-3) then edge flips (3-2, 4-4), repeated until
//!   nothing changes, driven by a work queue.
//! - [`smooth`]: the LOCAL baseline of §6, [`local_baseline`]: constrained
//!   Laplacian smoothing of free vertices alternated with the same flips.
//!
//! **Invariants:** a flip never crosses or removes a constrained face, never
//! removes a surface edge, never touches hull or exterior tetrahedra, never
//! mixes regions, and leaves a mesh that passes
//! `check(CheckOptions::closed())`. Under [`optimise`] every flip strictly
//! raises the worst [`Measure`] of the tetrahedra it replaces: their worst
//! Q with [`Measure::Quality`] (the default); with [`Measure::Angles`]
//! their worst [`angle_score`], while their worst Q may fall, but never
//! below the smaller of its old value and [`FlipConfig::q_floor`].

pub mod angles;
pub mod delaunay;
pub mod flip;
pub mod schedule;
pub mod smooth;

pub use angles::{improve_angles, improve_angles_sliding, AngleConfig, AngleReport};
pub use delaunay::{restore_delaunay, DelaunayRepair};
pub use flip::{
    apply, flip23, flip32, flip44, plan_edge_flip, plan_flip23, plan_flip32, plan_flip44,
    plan_flip44_diagonal, FlipError, FlipKind, FlipPlan, NewTets, TET_EDGES,
};
pub use schedule::{optimise, FlipConfig, FlipReport};
pub use smooth::{local_baseline, local_baseline_near, LocalConfig, LocalReport};

use cvdt_tetmesh::{TetMesh, VertId};

/// Du–Wang quality Q = 2√6 ρ / h_max of the finite tetrahedron `t`
/// (`cvdt_quality::quality`); 0 for a flat one.
#[inline]
pub fn tet_quality(mesh: &TetMesh, t: &[VertId; 4]) -> f64 {
    cvdt_quality::quality(&t.map(|v| mesh.point(v)))
}

/// What the flips and the smoothing maximise: the worst value of a
/// per-tetrahedron measure, 1 for the regular tetrahedron.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Measure {
    /// The Du–Wang quality Q (the paper's, the default).
    #[default]
    Quality,
    /// Q and the dihedral angles together ([`angle_score`]): the smallest
    /// of Q, `θ_min / θ_reg` and `(π - θ_max) / (π - θ_reg)`, `θ_reg` =
    /// arccos(1/3) ≈ 70.53° the regular tetrahedron's dihedral angle.
    Angles,
}

/// The regular tetrahedron's dihedral angle, arccos(1/3), in radians.
pub const REGULAR_DIHEDRAL: f64 = 1.230_959_417_340_774_6;

/// [`Measure::Angles`] of four corner points: `min(Q, θ_min / θ_reg,
/// (π - θ_max) / (π - θ_reg))`, in [0, 1], 1 only for the regular
/// tetrahedron. A dihedral angle of 25° scores 0.354, one of 150° 0.274.
pub fn angle_score(p: &[glam::DVec3; 4]) -> f64 {
    angle_score_and_quality(p).0
}

/// [`angle_score`] and Q of four corner points, computed together.
pub fn angle_score_and_quality(p: &[glam::DVec3; 4]) -> (f64, f64) {
    let (q, lo, hi) = cvdt_quality::quality_and_dihedral_range(p);
    let pi = std::f64::consts::PI;
    let score = q
        .min(lo / REGULAR_DIHEDRAL)
        .min((pi - hi) / (pi - REGULAR_DIHEDRAL))
        .max(0.0);
    (score, q)
}

/// The measure `m` of the finite tetrahedron `t`.
#[inline]
pub fn tet_measure(mesh: &TetMesh, t: &[VertId; 4], m: Measure) -> f64 {
    match m {
        Measure::Quality => tet_quality(mesh, t),
        Measure::Angles => angle_score(&t.map(|v| mesh.point(v))),
    }
}
