//! How closely a mesh follows its sizing field: the length of each edge
//! over the size H at its midpoint.
//!
//! A mesh that honours H has this ratio near 1 everywhere. The figure is
//! split in two because the two kinds of edges come from different places:
//! surface edges (on a boundary or interface face) are the input surface's
//! own, while volume edges are placed by refinement and Lloyd. When the
//! volume ratio is well above the surface ratio, the interior is coarser
//! than the surface, and the tetrahedra touching the surface are stretched
//! away from it (their quality is then bounded whatever the optimisation).

use cvdt_sizing::SizingField;
use cvdt_tetmesh::{TetMesh, VertKind};
use glam::DVec3;
use rayon::prelude::*;

/// Mean edge length over H, for the volume and the surface edges of a
/// mesh's domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conformity {
    /// Mean of `|e| / H(midpoint)` over edges not on a constrained face.
    pub volume: f64,
    /// Number of such edges.
    pub volume_edges: usize,
    /// Mean of `|e| / H(midpoint)` over edges of constrained faces
    /// (boundary and interfaces).
    pub surface: f64,
    /// Number of such edges.
    pub surface_edges: usize,
    /// The sizing field's growth between neighbouring vertices: the largest
    /// `|H(p) - H(q)| / |p - q|` over every edge `pq` (0 without edges). A
    /// size that grows by more than about half itself per its own length
    /// (growth above 0.5) stretches the tetrahedra across the growth,
    /// whatever the optimisation; `--gradation` limits it.
    pub growth: f64,
}

/// The [`Conformity`] of the domain tetrahedra of `mesh` (regions other
/// than the exterior); surface edges are those of its constrained faces.
/// Edges are visited in sorted order, so the result is bit-identical for
/// the same mesh. A mean over no edges is NaN.
///
/// Cost: one sizing evaluation per distinct edge, plus a sort of the
/// `6 · tets` edge slots.
pub fn sizing_conformity(mesh: &TetMesh, sizing: &SizingField) -> Conformity {
    let mut tets = Vec::with_capacity(mesh.num_live_tets());
    let mut surface = Vec::new();
    for t in mesh.domain_tets() {
        let v = mesh.tet(t);
        if v.iter().any(|w| w.is_infinite()) {
            continue;
        }
        tets.push(v.map(|w| w.0));
        for i in 0..4 {
            if mesh.is_constrained(t, i) {
                let f: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| v[k].0).collect();
                surface.push([f[0], f[1], f[2]]);
            }
        }
    }
    conformity(mesh.points(), &tets, &surface, sizing)
}

/// The [`Conformity`] of a mesh given as arrays (e.g. read from another
/// mesher's file): `tets` and the boundary or interface `triangles`, both
/// indexing `points` (every index must be in range, as the `cvdt-io`
/// readers guarantee; an index out of range panics).
pub fn conformity(
    points: &[DVec3],
    tets: &[[u32; 4]],
    triangles: &[[u32; 3]],
    sizing: &SizingField,
) -> Conformity {
    let mut edges = Vec::with_capacity(tets.len() * 6);
    for v in tets {
        for a in 0..4 {
            for b in a + 1..4 {
                edges.push(sorted(v[a], v[b]));
            }
        }
    }
    let mut surface: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|f| [sorted(f[0], f[1]), sorted(f[0], f[2]), sorted(f[1], f[2])])
        .collect();
    edges.sort_unstable();
    edges.dedup();
    surface.sort_unstable();
    surface.dedup();
    let (mut vol_sum, mut vol_n, mut surf_sum, mut surf_n) = (0.0, 0usize, 0.0, 0usize);
    // H at the vertices of the edges, each evaluated once; then per edge its
    // growth term (NaN for a zero length), its length over H at its middle
    // and whether it is a surface edge. All in parallel, each value from
    // its own points, and summed in edge order below: the same sums for
    // any number of threads.
    let mut used = vec![false; points.len()];
    for e in &edges {
        used[e[0] as usize] = true;
        used[e[1] as usize] = true;
    }
    let at_vertex: Vec<f64> = (0..points.len())
        .into_par_iter()
        .map(|v| if used[v] { sizing.eval(points[v]) } else { f64::NAN })
        .collect();
    let per_edge: Vec<(f64, f64, bool)> = edges
        .par_iter()
        .map(|e| {
            let (p, q) = (points[e[0] as usize], points[e[1] as usize]);
            let len = (q - p).length();
            let grow = if len > 0.0 {
                (at_vertex[e[0] as usize] - at_vertex[e[1] as usize]).abs() / len
            } else {
                f64::NAN
            };
            (
                grow,
                len / sizing.eval(0.5 * (p + q)),
                surface.binary_search(e).is_ok(),
            )
        })
        .collect();
    let mut growth: f64 = 0.0;
    for &(grow, ratio, on_surface) in &per_edge {
        // `max` skips a NaN (a zero length, or a size undefined at a vertex).
        growth = growth.max(grow);
        if on_surface {
            surf_sum += ratio;
            surf_n += 1;
        } else {
            vol_sum += ratio;
            vol_n += 1;
        }
    }
    Conformity {
        volume: vol_sum / vol_n as f64,
        volume_edges: vol_n,
        surface: surf_sum / surf_n as f64,
        surface_edges: surf_n,
        growth,
    }
}

/// The domain tetrahedra whose four vertices are all on the surface (no
/// [`VertKind::Interior`] vertex) and whose smallest dihedral angle is
/// under `max_deg` degrees: how many, and the smallest angle among them
/// (infinite when none). No interior vertex moves such a tetrahedron, and
/// the flips never change the surface.
pub fn surface_slivers(mesh: &TetMesh, max_deg: f64) -> (usize, f64) {
    let (mut n, mut smallest) = (0usize, f64::INFINITY);
    for t in mesh.domain_tets() {
        let v = mesh.tet(t);
        if v.iter()
            .any(|&w| w.is_infinite() || mesh.vert_kind(w) == VertKind::Interior)
        {
            continue;
        }
        let deg = cvdt_quality::dihedral_range(&v.map(|w| mesh.point(w)))
            .0
            .to_degrees();
        if deg < max_deg {
            n += 1;
            smallest = smallest.min(deg);
        }
    }
    (n, smallest)
}

/// Whether `surface` bends by a small angle somewhere: an edge between
/// two triangles whose normals differ by 1° to 30°, as on a tessellated
/// sphere, torus or cylinder, not on a part of flat faces meeting at
/// sharper edges (an L-bracket, a plate).
pub fn has_curved_parts(surface: &cvdt_boundary_recovery::surface::Surface) -> bool {
    let (pts, tris, nbrs) = (surface.points(), surface.triangles(), surface.neighbours());
    let normal = |t: usize| {
        let [a, b, c] = tris[t].map(|v| pts[v as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    };
    let (lo, hi) = (1f64.to_radians().cos(), 30f64.to_radians().cos());
    (0..tris.len()).any(|t| {
        nbrs[t].iter().any(|&n| {
            let n = n as usize;
            n > t && {
                let c = normal(t).dot(normal(n));
                c < lo && c > hi
            }
        })
    })
}

fn sorted(a: u32, b: u32) -> [u32; 2] {
    [a.min(b), a.max(b)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use cvdt_sizing::Field;

    /// Tessellated round shapes bend by small angles; a box of flat faces
    /// (split into many triangles) and a hollow box do not.
    #[test]
    fn curved_parts_are_small_bends() {
        use cvdt_test_support as shapes;
        let curved = |s: shapes::TriSurface| {
            let refs = vec![1; s.1.len()];
            let v = cvdt_boundary_recovery::surface::validate_surface(&s.0, &s.1, &refs, &Default::default())
                .unwrap();
            has_curved_parts(&v)
        };
        assert!(curved(shapes::icosphere(DVec3::ZERO, 1.0, 2, true)));
        assert!(curved(shapes::torus(1.0, 0.3, 24, 12)));
        assert!(!curved(shapes::box_mesh(
            DVec3::ZERO,
            DVec3::new(3.0, 1.0, 0.2),
            4
        )));
        assert!(!curved(shapes::hollow_box(DVec3::ZERO, DVec3::ONE, 0.1, 3)));
        // A coarse icosahedron bends by 41.8°: not a small bend.
        assert!(!curved(shapes::icosphere(DVec3::ZERO, 1.0, 0, true)));
    }

    /// The growth is the largest size change per unit length along an
    /// edge: the gradient's length for a linear field, reached on the edge
    /// along the gradient and not exceeded on the others; zero for a
    /// constant field.
    /// Only tetrahedra with four surface vertices and an angle under the
    /// bound count: a sliver of surface vertices does, the same sliver
    /// with one interior vertex and a regular tetrahedron of surface
    /// vertices do not.
    #[test]
    fn surface_slivers_are_flat_tetrahedra_of_surface_vertices() {
        use cvdt_tetmesh::VertId;
        let regular = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(-1.0, 1.0, -1.0),
            DVec3::new(-1.0, -1.0, 1.0),
        ];
        // A square lifted at two opposite corners by 0.01: a sliver.
        let sliver = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.01),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.01),
        ];
        let mut points = regular.to_vec();
        points.extend(sliver.iter().map(|p| *p + DVec3::X * 5.0));
        points.extend(sliver.iter().map(|p| *p + DVec3::X * 9.0));
        let mut m = TetMesh::with_points(points.clone());
        let positive = |v: [u32; 4]| {
            let p = v.map(|i| points[i as usize]);
            if (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) > 0.0 {
                v
            } else {
                [v[1], v[0], v[2], v[3]]
            }
        };
        for v in [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]] {
            let t = m.alloc_tet(positive(v).map(VertId));
            m.set_region(t, 1);
        }
        for v in 0..12 {
            m.set_vert_kind(
                VertId(v),
                if v == 8 {
                    VertKind::Interior
                } else {
                    VertKind::Fixed
                },
            );
        }
        let (n, smallest) = surface_slivers(&m, 10.0);
        assert_eq!(n, 1);
        let want = cvdt_quality::dihedral_range(&sliver).0.to_degrees();
        assert!(
            smallest < 10.0 && (smallest - want).abs() < 1e-9,
            "{smallest} against {want}"
        );
        assert_eq!(surface_slivers(&m, want * 0.5).0, 0);
    }

    #[test]
    fn growth_is_the_steepest_size_change_along_an_edge() {
        let points = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            DVec3::new(0.3, 0.8, 0.6),
        ];
        let tets = [[0, 1, 2, 3], [1, 2, 3, 4]];
        let linear = SizingField::from(Field::Linear {
            at: [0.0; 3],
            value: 0.1,
            gradient: [0.3, 0.0, 0.0],
        });
        let c = conformity(&points, &tets, &[], &linear);
        assert!((c.growth - 0.3).abs() < 1e-12, "{}", c.growth);
        let tilted = SizingField::from(Field::Linear {
            at: [0.0; 3],
            value: 0.1,
            gradient: [0.0, 0.2, 0.2],
        });
        // No edge along (0, 1, 1): below the gradient's length, and the
        // steepest edge's own rate.
        let c = conformity(&points, &tets, &[], &tilted);
        let steepest = [
            (0, 1),
            (0, 2),
            (0, 3),
            (1, 2),
            (1, 3),
            (2, 3),
            (1, 4),
            (2, 4),
            (3, 4),
        ]
        .iter()
        .map(|&(a, b): &(usize, usize)| {
            let d = points[b] - points[a];
            (0.2 * d.y + 0.2 * d.z).abs() / d.length()
        })
        .fold(0.0, f64::max);
        assert!(
            c.growth < 0.2 * 2f64.sqrt() && (c.growth - steepest).abs() < 1e-12,
            "{}",
            c.growth
        );
        let constant = SizingField::Constant(0.1);
        assert_eq!(conformity(&points, &tets, &[], &constant).growth, 0.0);
    }
}
