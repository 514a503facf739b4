//! Constrained centroidal Voronoi–Delaunay triangulation by Lloyd iteration (Du–Wang 2003 §3–4), and the planar CVDT (§3.3).
pub mod planar;
