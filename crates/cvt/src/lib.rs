//! Constrained centroidal Voronoi–Delaunay triangulation by Lloyd iteration
//! (Du–Wang 2003 §3–4), and the planar CVDT (§3.3).
//!
//! * [`lloyd`]: the 3D constrained Lloyd iteration of §4 (steps 1–4) on a
//!   stored boundary tetrahedralization, with Voronoi cell mass centres
//!   computed by the §4.2 (Figure 2) decomposition under `rho = H^-5`,
//!   restricted to the vertex's region ([`Restriction`]), and the §4.3
//!   boundary treatment: candidates outside or near a fixed boundary
//!   vertex are dropped; near a movable one (given the input surface,
//!   [`Boundary::surface`]) the boundary vertex moves by projection/merge
//!   within its planar patch or along its straight feature line and the
//!   boundary tetrahedralization is re-recovered ([`Mobility`]).
//! * [`cell_moments_of`]: one vertex's cell moments, for tests and tools.
//! * [`planar`]: the 2D CVDT.

mod boundary;
mod cell;
mod clip;
mod lbfgs;
mod lloyd;
pub mod planar;
mod quad;
mod surface_move;
mod umbrella;

pub use boundary::NearBoundary;
pub use lloyd::{
    cell_moments_of, lloyd, Boundary, DropCounts, IterationRecord, LloydConfig, LloydOutcome, SurfaceInput,
    MAX_LBFGS_MEMORY,
};
pub use quad::Moments;
pub use surface_move::Mobility;

/// How a Voronoi cell that reaches past its region is restricted to it
/// (§4.2). The cell of a vertex is the signed sum of the Figure 2
/// sub-tetrahedra `(z, edge midpoint, face circumcentre, tetrahedron
/// circumcentre)`; a sub-tetrahedron lying in the region (decided by exact
/// or conservative tests) is always kept whole.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Restriction {
    /// The paper's rule: a sub-tetrahedron is dropped whole when its face
    /// circumcentre or its tetrahedron circumcentre lies outside the
    /// vertex's region (located in the current mesh; outside the hull
    /// counts as outside), kept whole otherwise. A heuristic: the cells
    /// neither tile the domain nor stay inside it.
    PaperRule,
    /// The exact restricted Voronoi cell `V ∩ R`: sub-tetrahedra crossing
    /// the region's boundary are clipped (by the one boundary plane they
    /// cross, or against every region tetrahedron they meet). Exact up to
    /// the rounding of the constructions; the cells of all vertices tile
    /// the domain when the mesh is Delaunay.
    #[default]
    Clip,
    /// No restriction (the plain dual cell, possibly reaching outside).
    Unrestricted,
}

/// Why the Lloyd iteration could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// The initial mesh does not extend the boundary mesh.
    #[error("initial mesh has {initial} points, fewer than the boundary mesh's {boundary}")]
    NotAnExtension {
        /// Points of the boundary mesh.
        boundary: usize,
        /// Points of the initial mesh.
        initial: usize,
    },
    /// A configuration value out of range.
    #[error("invalid Lloyd configuration: {0}")]
    Config(&'static str),
    /// The Delaunay kernel failed for a reason other than a rejected point.
    #[error(transparent)]
    Delaunay(#[from] cvdt_delaunay3d::Error),
}
