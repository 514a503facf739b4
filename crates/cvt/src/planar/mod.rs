//! The planar centroidal Voronoi–Delaunay triangulation (CVDT) by Lloyd's
//! iteration (Du–Wang 2003 §3.2–3.4, Figure 1; Du, Faber & Gunzburger 1999;
//! Du & Gunzburger 2002), the 2D check of the machinery the 3D stage uses.
//!
//! Each iteration builds the Delaunay triangulation of the generators with
//! spade, the Voronoi cell of every generator intersected exactly with the
//! convex domain ([`cell`]: bisector half-planes of its Delaunay neighbours
//! clipped against the domain polygon), its mass centre under the density ρ by
//! a degree-5 quadrature over the cell's triangles, and moves the generator
//! there. Boundary handling follows §3.4 ([`BoundaryMode`]).
//!
//! # Stopping criterion
//!
//! With `z_i` the generators allowed to move and `z_i*` their new positions
//! (the mass centre, or its projection onto the boundary for a generator
//! constrained to it), the paper's `D = Σ |z_i - z_i*|²` (§4, step 3) is
//! reported normalised as `D / (n h²)`, with `n` the number of movable
//! generators and `h = (area / N)^(1/2)` the mean spacing of all `N`
//! generators: the mean squared move in units of the spacing squared, so one
//! tolerance fits any domain size and generator count. The iteration stops as
//! soon as it falls below [`LloydConfig::tol`].
//!
//! # Energy
//!
//! Every iteration records `F = Σ_i ∫_{V_i} ρ |x - z_i|²` (§3.1) of the
//! configuration it started from, integrated with the same quadrature as the
//! mass centres, so the mass-centre step is the exact minimiser of the
//! quadrature energy of each cell and F decreases monotonically (§3.2) up to
//! round-off, except on an iteration that puts a new generator on the boundary
//! (approach 2 enlarges the constrained set there).

mod cell;
mod domain;
mod measure;
mod rng;

pub use domain::Domain;
pub use measure::{equidistribution, interior_quality, Equidistribution, InteriorQuality};
pub use rng::{random_generators, SplitMix64};

use glam::DVec2;
use spade::{DelaunayTriangulation, Point2, Triangulation};

/// A density `ρ(x, y) > 0` on the domain. Any `Fn(DVec2) -> f64` is one.
pub trait Density {
    /// The density at `p`; must be finite and positive on the domain.
    fn rho(&self, p: DVec2) -> f64;
}

impl<F: Fn(DVec2) -> f64> Density for F {
    fn rho(&self, p: DVec2) -> f64 {
        self(p)
    }
}

/// The constant density 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Uniform;

impl Density for Uniform {
    fn rho(&self, _: DVec2) -> f64 {
        1.0
    }
}

/// Errors of the planar CVDT.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum Error {
    /// The domain polygon is unusable.
    #[error("bad domain: {0}")]
    BadDomain(&'static str),
    /// Fewer than three generators.
    #[error("at least 3 generators are needed, got {0}")]
    TooFewGenerators(usize),
    /// A generator is not finite or lies outside the domain ([`Domain::admits`]).
    #[error("generator {index} at ({x}, {y}) is not finite or outside the domain")]
    GeneratorOutside { index: usize, x: f64, y: f64 },
    /// Two generators coincide (the Delaunay triangulation merged them).
    #[error("{0} generators coincide with others")]
    Duplicates(usize),
    /// A fixed-generator index is out of range.
    #[error("fixed generator index {0} is out of range")]
    BadFixedIndex(usize),
    /// The density is not finite and positive at a point of the domain.
    #[error("density is not finite and positive at ({x}, {y})")]
    BadDensity { x: f64, y: f64 },
    /// spade refused the points (its coordinate range check).
    #[error("Delaunay triangulation failed: {0:?}")]
    Triangulation(spade::InsertionError),
}

/// How generators meet the boundary (Du–Wang 2003 §3.4).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub enum BoundaryMode {
    /// Approach 2, "from the interior to the boundary" (the one behind
    /// Figure 1): unconstrained Lloyd, and every generator whose Voronoi cell
    /// reaches the boundary (has a boundary edge longer than `1e-9 h`) is moved
    /// to the boundary point nearest its mass centre. The domain corners are
    /// generators that never move: a generator lying exactly on a corner is
    /// pinned there and missing corners are appended after the given
    /// generators.
    #[default]
    Project,
    /// Approach 1, "from the boundary to the interior": the generators with
    /// these indices (for example those from [`Domain::boundary_points`],
    /// which include the corners) never move; all others follow plain Lloyd.
    Fixed {
        /// Indices into the generator list.
        fixed: Vec<usize>,
    },
}

/// Options of [`lloyd`].
#[derive(Clone, Debug, PartialEq)]
pub struct LloydConfig {
    /// Maximum number of Lloyd moves. Default 500.
    pub max_iters: usize,
    /// Stop when the normalised `D / (n h²)` falls below this. Default `1e-6`
    /// (a root-mean-square move of `1e-3 h`; Lloyd converges linearly and
    /// slowly, a few hundred generators in the square reach `~5e-7` after 400
    /// moves).
    pub tol: f64,
    /// Boundary handling. Default [`BoundaryMode::Project`].
    pub boundary: BoundaryMode,
}

impl Default for LloydConfig {
    fn default() -> Self {
        LloydConfig {
            max_iters: 500,
            tol: 1e-6,
            boundary: BoundaryMode::Project,
        }
    }
}

/// One Lloyd iteration's figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationRecord {
    /// `F = Σ ∫_{V_i} ρ |x - z_i|²` of the configuration the iteration started from.
    pub energy: f64,
    /// The normalised `D / (n h²)` of the move to the new positions.
    pub displacement: f64,
    /// Generators on the boundary after the move (approach 2), or fixed ones.
    pub boundary_generators: usize,
}

/// The result of [`lloyd`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarCvt {
    generators: Vec<DVec2>,
    movable: Vec<bool>,
    triangles: Vec<[u32; 3]>,
    records: Vec<IterationRecord>,
    converged: bool,
}

impl PlanarCvt {
    /// Final generator positions; the input order, then any appended corners.
    pub fn generators(&self) -> &[DVec2] {
        &self.generators
    }

    /// Whether each generator was allowed to move (corners and fixed ones not).
    pub fn movable(&self) -> &[bool] {
        &self.movable
    }

    /// The Delaunay triangles of the final generators, counter-clockwise,
    /// without the zero-area slivers that round-off can leave between three
    /// generators on one domain edge.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Records of the configurations visited: entry `k` has F of configuration
    /// `k` (0 = the input) and D of the move from it. The last entry's move is
    /// the residual one that was not made (it met the tolerance or the
    /// iteration budget ran out), so `records().len() = moves + 1`.
    pub fn records(&self) -> &[IterationRecord] {
        &self.records
    }

    /// Lloyd moves made.
    pub fn iterations(&self) -> usize {
        self.records.len() - 1
    }

    /// Whether the last D met the tolerance.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// The undirected Delaunay edges, each once with the smaller index first, sorted.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut e: Vec<[u32; 2]> = self
            .triangles
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }
}

fn triangulate(z: &[DVec2]) -> Result<DelaunayTriangulation<Point2<f64>>, Error> {
    let pts: Vec<Point2<f64>> = z.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let tri = DelaunayTriangulation::<Point2<f64>>::bulk_load_stable(pts).map_err(Error::Triangulation)?;
    if tri.num_vertices() < z.len() {
        return Err(Error::Duplicates(z.len() - tri.num_vertices()));
    }
    Ok(tri)
}

/// The Voronoi cells of `generators` intersected with `domain`, each a convex
/// counter-clockwise polygon (for drawing and inspection).
pub fn voronoi_cells(generators: &[DVec2], domain: &Domain) -> Result<Vec<Vec<DVec2>>, Error> {
    let tri = triangulate(generators)?;
    let (mut cell, mut scratch) = (Vec::new(), Vec::new());
    let mut out = Vec::with_capacity(generators.len());
    for v in tri.vertices() {
        let z = generators[v.fix().index()];
        let nb = v.out_edges().map(|e| generators[e.to().fix().index()]);
        cell::restricted_cell(domain.vertices(), z, nb, &mut cell, &mut scratch);
        out.push(cell.iter().map(|c| c.0).collect());
    }
    Ok(out)
}

/// Runs Lloyd's iteration for the CVDT of `generators` in `domain` under
/// `density` (Du–Wang 2003 §3.2) and returns the final generators, their
/// Delaunay triangles and the per-iteration records.
///
/// Deterministic: the same input gives bit-identical output. Errors on fewer
/// than three generators, generators outside the domain or coinciding, bad
/// fixed indices, or a density that is not finite and positive.
pub fn lloyd<D: Density + ?Sized>(
    generators: &[DVec2],
    domain: &Domain,
    density: &D,
    config: &LloydConfig,
) -> Result<PlanarCvt, Error> {
    if generators.len() < 3 {
        return Err(Error::TooFewGenerators(generators.len()));
    }
    for (index, p) in generators.iter().enumerate() {
        if !domain.admits(*p) {
            return Err(Error::GeneratorOutside {
                index,
                x: p.x,
                y: p.y,
            });
        }
    }
    let mut z = generators.to_vec();
    let mut movable = vec![true; z.len()];
    let project = match &config.boundary {
        BoundaryMode::Project => {
            for &c in domain.vertices() {
                match z.iter().position(|&p| p == c) {
                    Some(i) => movable[i] = false,
                    None => {
                        z.push(c);
                        movable.push(false);
                    }
                }
            }
            true
        }
        BoundaryMode::Fixed { fixed } => {
            for &i in fixed {
                *movable.get_mut(i).ok_or(Error::BadFixedIndex(i))? = false;
            }
            false
        }
    };
    let n_movable = movable.iter().filter(|&&m| m).count().max(1);
    let h2 = domain.area() / z.len() as f64;
    let min_boundary_edge = 1e-9 * h2.sqrt();
    let mut records = Vec::new();
    let (mut cell, mut scratch) = (Vec::new(), Vec::new());
    let mut next = z.clone();
    loop {
        let tri = triangulate(&z)?;
        let mut energy = 0.0;
        let mut d = 0.0;
        let mut on_boundary = 0;
        for v in tri.vertices() {
            let i = v.fix().index();
            let nb = v.out_edges().map(|e| z[e.to().fix().index()]);
            cell::restricted_cell(domain.vertices(), z[i], nb, &mut cell, &mut scratch);
            let m = cell::moments(&cell, z[i], density)?;
            energy += m.energy;
            if !movable[i] {
                next[i] = z[i];
                on_boundary += 1;
                continue;
            }
            // A cell of positive area always has positive mass; keep the
            // generator if round-off left it none.
            let centre = if m.mass > 0.0 { m.first / m.mass } else { z[i] };
            let target = if project && cell::reaches_boundary(&cell, min_boundary_edge) {
                on_boundary += 1;
                domain.project_to_boundary(centre)
            } else {
                centre
            };
            d += z[i].distance_squared(target);
            next[i] = target;
        }
        let displacement = d / (n_movable as f64 * h2);
        records.push(IterationRecord {
            energy,
            displacement,
            boundary_generators: on_boundary,
        });
        let converged = displacement < config.tol;
        if converged || records.len() > config.max_iters {
            // Boundary generators projected onto a slanted edge are collinear
            // only up to round-off; the Delaunay triangulation may join three
            // of them in a zero-area sliver, which is not part of the mesh.
            let triangles = tri
                .inner_faces()
                .map(|f| f.vertices().map(|v| v.fix().index() as u32))
                .filter(|t| !domain.along_one_edge(t.map(|v| z[v as usize]), min_boundary_edge))
                .collect();
            return Ok(PlanarCvt {
                generators: z,
                movable,
                triangles,
                records,
                converged,
            });
        }
        std::mem::swap(&mut z, &mut next);
    }
}
