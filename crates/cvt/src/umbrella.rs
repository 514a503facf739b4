//! The domain near a boundary vertex, for the restricted Voronoi cells of
//! the fixed vertices ([`crate::Restriction::Clip`], Du–Wang 2003 §4.2).
//!
//! The faces of the domain's boundary through a vertex `z` (its umbrella)
//! bound a polyhedral cone `C` at `z`, the union of the cones at `z` of the
//! domain tetrahedra around `z`. Let `S` be a sub-tetrahedron of `z`'s cell
//! (apex `z`) whose interior meets no boundary face other than the
//! umbrella's. Then `S ∩ R = S ∩ C` for the domain `R`: the interior of `S`
//! contains no point of an umbrella face's far edge (that edge belongs to a
//! face not through `z`), so it meets each umbrella face where it meets the
//! face's cone; the parts of the interior of `S` inside and outside `C` are
//! star-shaped from `z`, hold no boundary point, and near `z` lie in and
//! outside `R`. Every `S` closer to `z` than the nearest face not through
//! `z` qualifies; farther ones are tested against the faces not through `z`
//! ([`crate::boundary::BoundaryIndex::meets_interior`]).
//!
//! This is what makes a fixed vertex's cell as cheap as a free one's near
//! the boundary: every sub-tetrahedron of `z` touches the boundary faces at
//! `z`, so wherever the surface is curved the generic tests (one boundary
//! plane, [`crate::boundary::BoundaryIndex::crossing`]) fail and the
//! sub-tetrahedron was clipped against the mesh.
//!
//! `C` is classified once per boundary (exact `orient3d` on the input
//! points): when the umbrella is one closed fan and every vertex of it lies
//! on the inner closed side of every umbrella face, `C` is the intersection
//! of the faces' inner half-spaces ([`Shape::Convex`]); when every vertex
//! lies on the outer closed side, the outside of `C` is such an
//! intersection ([`Shape::Concave`]); otherwise (a saddle, or a
//! non-manifold vertex) `C` is taken as the union of the domain
//! tetrahedra's cones ([`Shape::Saddle`]). `S ∩ C` is computed by clipping
//! `S` by those planes, each through `z`: exact up to the rounding of the
//! clipping, like [`crate::clip`].

use crate::cell::RegionSel;
use crate::clip::{clip_soup, split, RhoTet};
use crate::quad::{Integrand, Moments};
use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{TetId, TetMesh, VertId, FACE_VERTS};
use glam::DVec3;

/// The shape of the domain near a boundary vertex (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Shape {
    /// The intersection of the planes' inner half-spaces.
    Convex,
    /// The union of the planes' inner half-spaces (the outside is convex).
    Concave,
    /// Neither: the union of the cones of the domain tetrahedra at `z`.
    Saddle,
}

/// The umbrella of one boundary vertex: its shape, its distinct planes
/// (inner normals, each plane through the vertex; none when not one closed
/// fan), and
/// `far`: no boundary face but the umbrella's lies closer to the vertex.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Umbrella<'a> {
    pub shape: Shape,
    pub normals: &'a [DVec3],
    pub far: f64,
}

/// The umbrellas of every vertex of a set of boundary triangles, for
/// [`RegionSel::Domain`] (faces between the domain and the exterior).
#[derive(Clone, Debug, Default)]
pub(crate) struct Umbrellas {
    /// Per vertex id: `start[v]..start[v + 1]` in `normals` (empty when
    /// not one closed fan).
    start: Vec<u32>,
    normals: Vec<DVec3>,
    /// `None` for a vertex on no face between the domain and the exterior.
    shape: Vec<Option<Shape>>,
    far: Vec<f64>,
}

impl Umbrellas {
    /// Classify the umbrella of every vertex of the triangles `tris`
    /// (vertex ids `verts`, regions on the two sides `sides`: the first is
    /// on the positive `orient3d` side); `far_of(v, z, reach)` is the
    /// distance from `z` to the nearest face not through `v`, at most
    /// `reach`.
    pub(crate) fn new(
        tris: &[[DVec3; 3]],
        verts: &[[VertId; 3]],
        sides: &[(u32, u32)],
        far_of: impl Fn(VertId, DVec3, f64) -> f64,
    ) -> Umbrellas {
        let sel = RegionSel::Domain;
        // The domain faces through each vertex (CSR by vertex id).
        let faces: Vec<usize> = (0..tris.len())
            .filter(|&k| sel.holds(sides[k].0) != sel.holds(sides[k].1))
            .collect();
        let nv = faces
            .iter()
            .flat_map(|&k| verts[k])
            .map(|v| v.idx() + 1)
            .max()
            .unwrap_or(0);
        let mut fstart = vec![0u32; nv + 1];
        for &k in &faces {
            for v in verts[k] {
                fstart[v.idx() + 1] += 1;
            }
        }
        for i in 0..nv {
            fstart[i + 1] += fstart[i];
        }
        let mut fill = fstart.clone();
        let mut by_vert = vec![0usize; fstart[nv] as usize];
        for &k in &faces {
            for v in verts[k] {
                by_vert[fill[v.idx()] as usize] = k;
                fill[v.idx()] += 1;
            }
        }
        let mut out = Umbrellas {
            start: vec![0; nv + 1],
            normals: Vec::new(),
            shape: vec![None; nv],
            far: vec![0.0; nv],
        };
        let mut oriented: Vec<[DVec3; 3]> = Vec::new();
        for v in 0..nv {
            let ks = &by_vert[fstart[v] as usize..fstart[v + 1] as usize];
            if !ks.is_empty() {
                let vid = VertId(v as u32);
                // Each face with the domain on its positive side, rotated
                // to start at the vertex (orientation kept).
                oriented.clear();
                for &k in ks {
                    let (mut ids, mut t) = (verts[k], tris[k]);
                    if !sel.holds(sides[k].0) {
                        ids.swap(1, 2);
                        t.swap(1, 2);
                    }
                    let at = (0..3).find(|&i| ids[i] == vid).unwrap_or(0);
                    t.rotate_left(at);
                    oriented.push(t);
                }
                let (shape, first) = classify(&oriented, ks, verts, vid);
                out.shape[v] = Some(shape);
                for (i, t) in oriented.iter().enumerate() {
                    if first[i] {
                        out.normals.push((t[1] - t[0]).cross(t[2] - t[0]));
                    }
                }
                let z = oriented[0][0];
                let edge = oriented
                    .iter()
                    .flat_map(|t| [t[1], t[2]])
                    .map(|p| (p - z).length())
                    .fold(0.0, f64::max);
                // A sub-tetrahedron reaching farther is tested against the
                // faces not through the vertex (the cell code).
                out.far[v] = far_of(vid, z, 2.0 * edge) * (1.0 - 1e-9);
            }
            out.start[v + 1] = out.normals.len() as u32;
        }
        out
    }

    /// The umbrella of `v`, if `v` lies on a face between the domain and
    /// the exterior.
    pub(crate) fn get(&self, v: VertId) -> Option<Umbrella<'_>> {
        let i = v.idx();
        let shape = (*self.shape.get(i)?)?;
        Some(Umbrella {
            shape,
            normals: &self.normals[self.start[i] as usize..self.start[i + 1] as usize],
            far: self.far[i],
        })
    }
}

/// The shape of the cone bounded by the faces `t` (domain on the positive
/// side, each starting at the vertex `v`; `ks` their triangle numbers in
/// `verts`), and which faces start a new plane (the first of each exactly
/// coplanar set).
fn classify(t: &[[DVec3; 3]], ks: &[usize], verts: &[[VertId; 3]], v: VertId) -> (Shape, Vec<bool>) {
    let n = t.len();
    let mut first = vec![true; n];
    let (mut convex, mut concave) = (true, true);
    for f in 0..n {
        let [a, b, c] = t[f].map(|p| p.to_array());
        for g in 0..n {
            if g == f {
                continue;
            }
            let s1 = orient3d(&a, &b, &c, &t[g][1].to_array());
            let s2 = orient3d(&a, &b, &c, &t[g][2].to_array());
            for s in [s1, s2] {
                convex &= s != Sign::Negative;
                concave &= s != Sign::Positive;
            }
            if g < f && s1 == Sign::Zero && s2 == Sign::Zero {
                first[f] = false;
            }
        }
    }
    if !one_closed_fan(ks, verts, v) {
        // No planes: the quick tests of a saddle need a closed fan.
        first.fill(false);
        return (Shape::Saddle, first);
    }
    let shape = if convex {
        Shape::Convex
    } else if concave {
        Shape::Concave
    } else {
        Shape::Saddle
    };
    (shape, first)
}

/// Whether the faces `ks` around `v` form one closed fan: every other
/// vertex in exactly two of them, the faces one cycle.
fn one_closed_fan(ks: &[usize], verts: &[[VertId; 3]], v: VertId) -> bool {
    let link: Vec<[VertId; 2]> = ks
        .iter()
        .map(|&k| {
            let mut o = verts[k].into_iter().filter(|&w| w != v);
            [o.next().unwrap_or(v), o.next().unwrap_or(v)]
        })
        .collect();
    let count = |w: VertId| link.iter().filter(|e| e.contains(&w)).count();
    if link.len() < 3 || link.iter().flatten().any(|&w| w == v || count(w) != 2) {
        return false;
    }
    // Walk the cycle from the first face.
    let (mut at, mut w) = (0, link[0][1]);
    for _ in 1..link.len() {
        let Some(next) = (0..link.len()).find(|&j| j != at && link[j].contains(&w)) else {
            return false;
        };
        w = if link[next][0] == w {
            link[next][1]
        } else {
            link[next][0]
        };
        at = next;
    }
    w == link[0][0]
}

/// Reusable buffers for [`integrate_in_cone`].
#[derive(Debug, Default)]
pub(crate) struct ConeScratch {
    soup: Vec<RhoTet>,
    next: Vec<RhoTet>,
    rest: Vec<RhoTet>,
}

/// The cones at `v` of the domain tetrahedra around it (the three inner
/// normals of each one's faces through `v`), for [`Shape::Saddle`].
pub(crate) fn star_cones(
    mesh: &TetMesh,
    v: VertId,
    star: &[TetId],
    sel: RegionSel,
    out: &mut Vec<[DVec3; 3]>,
) {
    out.clear();
    let z = mesh.point(v);
    for &t in star {
        if mesh.is_hull(t) || !sel.holds(mesh.region(t)) {
            continue;
        }
        let Some(i) = mesh.local_index(t, v) else {
            continue;
        };
        let tv = mesh.tet(t);
        let mut normals = [DVec3::ZERO; 3];
        for (m, j) in (0..4).filter(|&j| j != i).enumerate() {
            // Face j holds `v` and has vertex j on its positive side;
            // rotated to start at `v`.
            let fv = FACE_VERTS[j].map(|k| tv[k]);
            let at = (0..3).find(|&k| fv[k] == v).unwrap_or(0);
            let (b, c) = (mesh.point(fv[(at + 1) % 3]), mesh.point(fv[(at + 2) % 3]));
            normals[m] = (b - z).cross(c - z);
        }
        out.push(normals);
    }
}

/// Add `sign` times the integrals over `s ∩ C`, `C` the domain near `z`
/// (the first vertex of `s`) described by `u`, and for [`Shape::Saddle`]
/// by `cones` ([`star_cones`]); the interior of `s` meets no boundary face
/// but the umbrella's.
pub(crate) fn integrate_in_cone(
    u: &Umbrella<'_>,
    cones: &[[DVec3; 3]],
    s: RhoTet,
    sign: f64,
    f: &Integrand<'_>,
    acc: &mut Moments,
    scratch: &mut ConeScratch,
) {
    let z = s[0].truncate();
    let q = [1, 2, 3].map(|k| s[k].truncate());
    // The signed distances as `clip_soup` computes them (zero at `z`).
    let dist = |n: DVec3| {
        let off = -n.dot(z);
        q.map(|x| n.dot(x) + off)
    };
    let add_pieces = |soup: &[RhoTet], acc: &mut Moments| {
        for piece in soup {
            let (p, r) = split(piece);
            f.add_linear(p, r, sign, acc);
        }
    };
    let add_whole = |acc: &mut Moments| {
        let (p, r) = split(&s);
        f.add_linear(p, r, sign, acc);
    };
    match u.shape {
        Shape::Convex => {
            // Clip by every plane that cuts `s`.
            let (mut cut, mut soup_started) = (false, false);
            for &n in u.normals {
                let d = dist(n);
                if d.iter().all(|&x| x >= 0.0) {
                    continue;
                }
                if d.iter().all(|&x| x <= 0.0) {
                    return;
                }
                if !soup_started {
                    scratch.soup.clear();
                    scratch.soup.push(s);
                    soup_started = true;
                }
                clip_soup(&scratch.soup, n, -n.dot(z), &mut scratch.next);
                std::mem::swap(&mut scratch.soup, &mut scratch.next);
                cut = true;
                if scratch.soup.is_empty() {
                    return;
                }
            }
            if cut {
                add_pieces(&scratch.soup, acc);
            } else {
                add_whole(acc);
            }
        }
        Shape::Concave => {
            // `s` minus the convex outside: the part beyond the first
            // plane, then beyond the second of the rest, and so on.
            let mut out = true;
            for &n in u.normals {
                let d = dist(n);
                if d.iter().all(|&x| x >= 0.0) {
                    add_whole(acc);
                    return;
                }
                out &= d.iter().all(|&x| x <= 0.0);
            }
            if out {
                return;
            }
            scratch.rest.clear();
            scratch.rest.push(s);
            for &n in u.normals {
                if dist(n).iter().all(|&x| x <= 0.0) {
                    continue;
                }
                let off = -n.dot(z);
                clip_soup(&scratch.rest, n, off, &mut scratch.soup);
                add_pieces(&scratch.soup, acc);
                clip_soup(&scratch.rest, -n, -off, &mut scratch.next);
                std::mem::swap(&mut scratch.rest, &mut scratch.next);
                if scratch.rest.is_empty() {
                    return;
                }
            }
        }
        Shape::Saddle => {
            // Inside every face's inner half-space, `s` lies in `C`; outside
            // every one, outside `C` (a closed fan: a path from a point
            // outside `C` into it first enters through a face, whose plane
            // it crosses there only). Without planes (not one fan) neither.
            if !u.normals.is_empty() {
                let (mut inside, mut outside) = (true, true);
                for &n in u.normals {
                    let d = dist(n);
                    inside &= d.iter().all(|&x| x >= 0.0);
                    outside &= d.iter().all(|&x| x <= 0.0);
                }
                if inside {
                    add_whole(acc);
                    return;
                }
                if outside {
                    return;
                }
            }
            // The cone of each domain tetrahedron at `z`: the half-spaces
            // of its three faces through `z`.
            for normals in cones {
                let ds = normals.map(dist);
                if ds.iter().any(|d| d.iter().all(|&x| x <= 0.0)) {
                    continue;
                }
                if ds.iter().all(|d| d.iter().all(|&x| x >= 0.0)) {
                    // `s` lies in this cone, which no other one overlaps.
                    add_whole(acc);
                    return;
                }
                scratch.soup.clear();
                scratch.soup.push(s);
                for (n, d) in normals.iter().zip(&ds) {
                    if d.iter().all(|&x| x >= 0.0) {
                        continue;
                    }
                    clip_soup(&scratch.soup, *n, -n.dot(z), &mut scratch.next);
                    std::mem::swap(&mut scratch.soup, &mut scratch.next);
                }
                add_pieces(&scratch.soup, acc);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::BoundaryIndex;
    use crate::cell::{
        brute_force_cell_moments, cell_moments, tet_circumcentre, tet_duals, tri_circumcentre, CellScratch,
        KnownClearance,
    };
    use crate::Restriction;
    use cvdt_boundary_recovery::surface::{validate_surface, SurfaceOptions};
    use cvdt_boundary_recovery::{classify_regions, recover, RecoveryOptions};
    use cvdt_delaunay3d::{locate, Location};
    use cvdt_sizing::SizingField;
    use cvdt_test_support::{icosphere, merge, random_points, reversed, torus, TriSurface};
    use cvdt_tetmesh::{VertKind, EXTERIOR};

    /// The recovered boundary mesh of `surface` plus `interior` random
    /// points inside the domain, and the number of boundary vertices.
    fn mesh_of(surface: TriSurface, interior: usize) -> (TetMesh, usize) {
        let (lo, hi) = surface.0.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(a, b), &p| (a.min(p), b.max(p)),
        );
        mesh_with(surface, random_points(interior, 3, lo, hi))
    }

    /// The recovered boundary mesh of `surface` plus the points of
    /// `interior` inside the domain, and the number of boundary vertices.
    fn mesh_with((points, tris): TriSurface, interior: Vec<DVec3>) -> (TetMesh, usize) {
        let refs = vec![1; tris.len()];
        let surface = validate_surface(&points, &tris, &refs, &SurfaceOptions::default()).unwrap();
        let mut rec = recover(&surface, &RecoveryOptions::default()).unwrap();
        classify_regions(&mut rec, &surface);
        let nb = rec.delaunay.mesh().num_points();
        let mut d = rec.delaunay;
        for p in interior {
            if matches!(locate(d.mesh(), p, TetId::NONE), Location::Inside(t) if d.mesh().region(t) != EXTERIOR)
            {
                // A point the constrained insertion refuses is left out.
                let _ = d.insert(p, VertKind::Interior, TetId::NONE);
            }
        }
        (d.into_mesh(), nb)
    }

    /// Every boundary vertex's cell restricted to the domain equals the
    /// cell with every sub-tetrahedron clipped against every domain
    /// tetrahedron, to 1e-9. Cells with a sub-tetrahedron left to the flood
    /// fill of [`crate::clip::integrate_clipped`] are checked to 1e-4 only
    /// (that fill can miss a sliver of a sub-tetrahedron: 2e-8 of a 7e-3
    /// cell on the exact torus) and counted as left out, with the cells of
    /// flat tetrahedra. Returns how many umbrellas of each shape (convex,
    /// concave, saddle) were checked to 1e-9, and how many cells were not.
    fn check(surface: TriSurface, interior: usize) -> ([usize; 3], usize) {
        let (mesh, nb) = mesh_of(surface, interior);
        let duals = tet_duals(&mesh, false);
        let index = BoundaryIndex::new(&mesh);
        // A graded density, so that the interpolated density matters.
        let sizing = SizingField::from(cvdt_sizing::Field::Linear {
            at: [0.0; 3],
            value: 0.3,
            gradient: [0.05, 0.02, -0.03],
        });
        let mut scratch = CellScratch::default();
        let (mut shapes, mut left_out, mut star) = ([0; 3], 0, Vec::new());
        for v in (0..nb as u32).map(VertId) {
            let Some(u) = index.umbrella(v) else {
                continue;
            };
            // Flat tetrahedra (the torus's cocircular rings) put dual points
            // 1e15 away; clipping such a sub-tetrahedron is rounding noise,
            // by any method.
            mesh.tets_around_vertex(v, &mut star);
            let z = mesh.point(v);
            let far = star.iter().filter(|&&t| !mesh.is_hull(t)).any(|&t| {
                let p = mesh.tet(t).map(|w| mesh.point(w));
                let cc = tet_circumcentre(p[0], p[1], p[2], p[3]);
                let fcc = FACE_VERTS.map(|f| tri_circumcentre(p[f[0]], p[f[1]], p[f[2]]));
                let near = fcc.iter().chain([&cc]).all(|c| (*c - z).length() < 100.0);
                !near
            });
            scratch.floods = 0;
            let (fast, overflow) = cell_moments(
                &mesh,
                &duals,
                &index,
                v,
                RegionSel::Domain,
                Restriction::Clip,
                &sizing,
                5.0,
                &mut KnownClearance::default(),
                &mut scratch,
            );
            assert!(!overflow);
            if far {
                left_out += 1;
                continue;
            }
            let slow = brute_force_cell_moments(&mesh, &duals, v, RegionSel::Domain, &sizing, 5.0);
            if scratch.floods > 0 {
                let err = (fast.volume - slow.volume).abs() / slow.volume.abs().max(1e-3);
                assert!(err < 1e-4, "vertex {v:?} (flood fill): {fast:?} vs {slow:?}");
                left_out += 1;
                continue;
            }
            shapes[u.shape as usize] += 1;
            let scale = slow.volume.abs().max(1e-3);
            let close = |a: f64, b: f64, unit: f64| (a - b).abs() <= 1e-9 * unit;
            let (m, e) = (slow.mass.abs().max(1e-3), slow.energy.abs().max(1e-6));
            assert!(
                close(fast.volume, slow.volume, scale)
                    && close(fast.mass, slow.mass, m)
                    && close(fast.energy, slow.energy, e)
                    && (fast.first - slow.first).length() <= 1e-9 * m * (1.0 + z.length()),
                "vertex {v:?} ({:?}): {fast:?} vs {slow:?}",
                u.shape
            );
        }
        (shapes, left_out)
    }

    /// Every interior vertex's cell restricted to its region equals the
    /// brute-force clipped cell, to 1e-9, in a spherical shell: cells whose
    /// clearance comes from the star alone ([`crate::cell`]) and cells that
    /// search the boundary index are both checked (cells left to the flood
    /// fill, or with far dual points, as in `check`, are left out).
    #[test]
    fn interior_cells_equal_the_clipped_cells() {
        let shell = merge(
            icosphere(DVec3::ZERO, 1.0, 2, true),
            reversed(icosphere(DVec3::ZERO, 0.6, 2, true)),
        );
        // Random points (slivers: stars too thin for the bound) and a
        // body-centred cubic lattice (well-shaped stars), jittered.
        let h = 0.08;
        let jitter = random_points(2000, 8, DVec3::splat(-1e-3 * h), DVec3::splat(1e-3 * h));
        let mut points: Vec<DVec3> = (-13..=13)
            .flat_map(|i| (-13..=13).flat_map(move |j| (-13..=13).map(move |k| [i, j, k])))
            .flat_map(|[i, j, k]| {
                let c = DVec3::new(i as f64, j as f64, k as f64) * h;
                [c, c + DVec3::splat(0.5 * h)]
            })
            .filter(|p| (0.7..0.9).contains(&p.length()) && p.x > 0.5)
            .zip(jitter.iter().cycle())
            .map(|(p, d)| p + *d)
            .collect();
        points.extend(random_points(60, 3, DVec3::splat(-1.0), DVec3::ONE));
        let (mesh, nb) = mesh_with(shell, points);
        let duals = tet_duals(&mesh, false);
        let index = BoundaryIndex::new(&mesh);
        let sizing = SizingField::from(cvdt_sizing::Field::Linear {
            at: [0.0; 3],
            value: 0.3,
            gradient: [0.05, 0.02, -0.03],
        });
        let mut scratch = CellScratch::default();
        let (mut star, mut checked) = (Vec::new(), 0);
        let mut by_path = [0; 2];
        // Every fourth vertex: the brute force is slow.
        for v in (nb as u32..mesh.num_points() as u32).step_by(4).map(VertId) {
            mesh.tets_around_vertex(v, &mut star);
            let Some(&t) = star.iter().find(|&&t| !mesh.is_hull(t)) else {
                continue;
            };
            let sel = RegionSel::One(mesh.region(t));
            let z = mesh.point(v);
            let far = star.iter().filter(|&&t| !mesh.is_hull(t)).any(|&t| {
                let p = mesh.tet(t).map(|w| mesh.point(w));
                (tet_circumcentre(p[0], p[1], p[2], p[3]) - z).length() > 100.0
            });
            let (floods, before) = (scratch.floods, scratch.stats);
            let (fast, overflow) = cell_moments(
                &mesh,
                &duals,
                &index,
                v,
                sel,
                Restriction::Clip,
                &sizing,
                5.0,
                &mut KnownClearance::default(),
                &mut scratch,
            );
            assert!(!overflow);
            if far || scratch.floods > floods {
                continue;
            }
            let slow = brute_force_cell_moments(&mesh, &duals, v, sel, &sizing, 5.0);
            let (m, e) = (slow.mass.abs().max(1e-3), slow.energy.abs().max(1e-6));
            let close = |a: f64, b: f64, unit: f64| (a - b).abs() <= 1e-9 * unit;
            assert!(
                close(fast.volume, slow.volume, slow.volume.abs().max(1e-3))
                    && close(fast.mass, slow.mass, m)
                    && close(fast.energy, slow.energy, e)
                    && (fast.first - slow.first).length() <= 1e-9 * m * (1.0 + z.length()),
                "vertex {v:?}: {fast:?} vs {slow:?}"
            );
            by_path[0] += scratch.stats.star_bound - before.star_bound;
            by_path[1] += scratch.stats.searches - before.searches;
            checked += 1;
        }
        assert!(
            checked > 100 && by_path[0] > 20 && by_path[1] > 20,
            "{checked} {by_path:?}"
        );
    }

    /// A torus: convex outside, saddles inside, exterior tetrahedra in its
    /// hole.
    #[test]
    fn torus_cells_equal_the_clipped_cells() {
        // Jittered: the exact torus's cocircular rings make flat tetrahedra.
        let (mut points, tris) = torus(1.0, 0.4, 24, 10);
        let jitter = random_points(points.len(), 5, DVec3::splat(-0.01), DVec3::splat(0.01));
        for (p, d) in points.iter_mut().zip(jitter) {
            *p += d;
        }
        let ([convex, _, saddle], left_out) = check((points, tris), 150);
        assert!(convex > 5 && saddle > 20, "{convex} {saddle} {left_out}");
    }

    /// A spherical shell: convex outside, concave inside, its cavity filled
    /// with exterior tetrahedra.
    #[test]
    fn shell_cells_equal_the_clipped_cells() {
        let shell = merge(
            icosphere(DVec3::ZERO, 1.0, 2, true),
            reversed(icosphere(DVec3::ZERO, 0.6, 2, true)),
        );
        let ([convex, concave, _], left_out) = check(shell, 150);
        assert!(convex > 20 && concave > 20, "{convex} {concave} {left_out}");
    }
}
