//! Tetrahedron quality (Q = 2√6 ρ/h_max, dihedral angles) and per-stage statistics in the layout of Du–Wang 2003 Tables I–III.
//!
//! - [`tet`]: measures of one tetrahedron from four points ([`quality`],
//!   [`dihedral_angles`], [`signed_volume`], [`radius_ratio`], [`measure`]).
//! - [`stats`]: [`Stats`] with the paper's rows and the `--stats-json`
//!   schema of DESIGN.md, built from raw arrays ([`tets_stats`]), a
//!   [`cvdt_tetmesh::TetMesh`] ([`mesh_stats`]) or one tet at a time
//!   ([`StatsBuilder`]); a stage's named extras are [`Extra`] counts (JSON
//!   integers) or measurements (floats).
//! - [`render`]: the paper's table layout as markdown or plain text
//!   ([`Table`], [`render_markdown`], [`render_text`]).
//! - [`paper`]: the reference figures of Tables I–III.

pub mod paper;
pub mod render;
pub mod stats;
pub mod tet;

pub use render::{render_markdown, render_text, Table};
pub use stats::{
    bin_index, measure_tet, mesh_stats, tets_qualities, tets_stats, Bins, Extra, QualityError, Stats,
    StatsBuilder,
};
pub use tet::{
    circumradius, dihedral_angles, dihedral_range, inradius, longest_edge, measure, quality,
    quality_and_dihedral_range, radius_ratio, signed_volume, TetMeasures,
};
