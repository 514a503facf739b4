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
//! raises the worst Q of the tetrahedra it replaces.

pub mod flip;
pub mod schedule;
pub mod smooth;

pub use flip::{
    apply, flip23, flip32, flip44, plan_edge_flip, plan_flip23, plan_flip32, plan_flip44,
    plan_flip44_diagonal, FlipError, FlipKind, FlipPlan, NewTets, TET_EDGES,
};
pub use schedule::{optimise, FlipConfig, FlipReport};
pub use smooth::{local_baseline, LocalConfig, LocalReport};

use cvdt_tetmesh::{TetMesh, VertId};

/// Du–Wang quality Q = 2√6 ρ / h_max of the finite tetrahedron `t`
/// (`cvdt_quality::quality`); 0 for a flat one.
#[inline]
pub fn tet_quality(mesh: &TetMesh, t: &[VertId; 4]) -> f64 {
    cvdt_quality::quality(&t.map(|v| mesh.point(v)))
}
