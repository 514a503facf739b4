//! Test support: generators of closed triangulated surfaces (torus, nested spheres, boxes with cavities, thin plates with holes, thin-walled boxes, slivery surfaces) and random point sets with fixed seeds.
//!
//! Every generator returns a [`TriSurface`]: points and 0-based triangles,
//! closed, consistently oriented with normals `(b - a) × (c - a)` pointing
//! out of the material (so an outward shell encloses positive signed volume
//! and a cavity shell negative), and free of self-intersections. Planar faces
//! use coordinates exactly on their planes, so coplanarity is exact.

mod random;
mod shapes;

pub use random::{cospherical_integer_points, random_points, SplitMix64};
pub use shapes::{
    box_mesh, box_with_cavity, hollow_box, icosphere, merge, nested_spheres, plate_with_holes, reversed,
    signed_volume, slivery_box, thin_walled_box, torus, uv_sphere,
};

use glam::DVec3;

/// Points and 0-based triangles of a closed surface.
pub type TriSurface = (Vec<DVec3>, Vec<[u32; 3]>);
