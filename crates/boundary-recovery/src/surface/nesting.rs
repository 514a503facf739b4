//! Shell nesting and region classification.
//!
//! Whether a vertex `q` of one shell lies inside another shell is decided by
//! the parity of crossings of a ray from `q` in the symbolically perturbed
//! direction `d = (1, ε, ε²)`: the line crosses triangle `abc` iff the three
//! signs `det[u - q, v - q, d]` over its edges agree, each being the first
//! non-zero of the `x`, `y`, `z` components of `(u - q) × (v - q)` (exact
//! `orient2d` on the yz, zx, xy projections); the crossing is ahead of `q`
//! iff `orient3d(a, b, c, q)` has the opposite sign. A `q` on the line of an
//! edge or in the plane of a crossed triangle is degenerate, and the next
//! vertex of the shell is tried. Shells do not intersect (checked before), so
//! one vertex decides for the whole shell.
//!
//! Orientation decides the regions (DESIGN.md, issue 4 §1): a shell
//! enclosing positive signed volume bounds material on its inside; one
//! enclosing negative volume bounds a cavity.

use super::error::SurfaceError;
use super::exact::orient3d;
use super::exact::proj;
use cvdt_predicates::{orient2d, Sign, P3};
use cvdt_tetmesh::EXTERIOR;
use glam::DVec3;

/// What a shell bounds, on the side its normals point away from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShellKind {
    /// A positively oriented shell inside no other shell: bounds the matrix
    /// (region 1).
    Outer,
    /// A positively oriented shell directly inside material: an inclusion,
    /// its own region.
    Inclusion,
    /// A negatively oriented shell (normals pointing into it) directly
    /// inside material: a hole, no tetrahedra.
    Cavity,
    /// A positively oriented shell directly inside a cavity: a separate body
    /// floating in the hole, its own region.
    Island,
}

/// One shell's place in the nesting.
#[derive(Clone, Debug, PartialEq)]
pub struct ShellInfo {
    /// Signed volume enclosed (positive when the normals point outwards).
    pub volume: f64,
    /// The innermost shell containing this one.
    pub parent: Option<u32>,
    /// Number of shells containing this one.
    pub depth: u32,
    /// What it bounds.
    pub kind: ShellKind,
    /// Region on the inside (behind the triangles' normals);
    /// [`EXTERIOR`] for a cavity.
    pub inside_region: u32,
    /// Region on the outside (in front of the normals); [`EXTERIOR`] for an
    /// outer shell or an island.
    pub outside_region: u32,
}

/// Sign of the perturbed `det[u - q, v - q, d]`.
fn edge_side(q: &P3, u: &P3, v: &P3) -> Sign {
    for axis in 0..3 {
        let s = orient2d(&proj(q, axis), &proj(u, axis), &proj(v, axis));
        if !s.is_zero() {
            return s;
        }
    }
    Sign::Zero
}

/// Does the perturbed ray from `q` cross triangle `abc` ahead of `q`?
/// `None` when degenerate.
fn ray_hits(q: &P3, a: &P3, b: &P3, c: &P3) -> Option<bool> {
    let s0 = edge_side(q, a, b);
    let s1 = edge_side(q, b, c);
    let s2 = edge_side(q, c, a);
    if s0.is_zero() || s1.is_zero() || s2.is_zero() {
        return None;
    }
    if s0 != s1 || s1 != s2 {
        return Some(false);
    }
    match orient3d(a, b, c, q) {
        Sign::Zero => None,
        o => Some(o == s0.flip()),
    }
}

/// Is `q` inside the closed shell given by `tris`? `None` when `q` lies on
/// it ([`point_side`], exact).
fn point_in_shell(points: &[DVec3], triangles: &[[u32; 3]], tris: &[u32], q: &P3) -> Option<bool> {
    match point_side(points, triangles, tris, q) {
        Side::Inside => Some(true),
        Side::Outside => Some(false),
        Side::On(_) => None,
    }
}

/// Signed volume enclosed by a shell (floating point, relative to its first
/// vertex to limit cancellation).
pub(super) fn signed_volume(points: &[DVec3], triangles: &[[u32; 3]], tris: &[u32]) -> f64 {
    let Some(&t0) = tris.first() else { return 0.0 };
    let o = points[triangles[t0 as usize][0] as usize];
    let mut sum = 0.0;
    for &t in tris {
        let [a, b, c] = triangles[t as usize].map(|v| points[v as usize] - o);
        sum += a.dot(b.cross(c));
    }
    sum / 6.0
}

/// Where a point lies with respect to a closed shell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Side {
    Inside,
    Outside,
    /// On the shell: in this closed triangle.
    On(u32),
}

/// The exact side of any point `q` (a vertex of the shell or not) of the
/// closed shell `tris`, by the parity of the perturbed ray's crossings. A
/// crossing [`ray_hits`] cannot decide puts `q` in the plane of that
/// triangle (on the line of one of its edges, or where the ray meets it):
/// as the perturbed ray meets that plane at `q` only, it crosses the
/// triangle exactly when `q` lies in it, on the shell.
pub(super) fn point_side(points: &[DVec3], triangles: &[[u32; 3]], tris: &[u32], q: &P3) -> Side {
    let mut inside = false;
    for &t in tris {
        let [a, b, c] = triangles[t as usize].map(|v| points[v as usize].as_ref());
        let max_x = a[0].max(b[0]).max(c[0]);
        if max_x < q[0] {
            continue;
        }
        let (lo_y, hi_y) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
        let (lo_z, hi_z) = (a[2].min(b[2]).min(c[2]), a[2].max(b[2]).max(c[2]));
        if q[1] < lo_y || q[1] > hi_y || q[2] < lo_z || q[2] > hi_z {
            continue;
        }
        match ray_hits(q, a, b, c) {
            Some(true) => inside = !inside,
            Some(false) => {}
            None if super::exact::point_on_tri(q, a, b, c) => return Side::On(t),
            None => {}
        }
    }
    if inside {
        Side::Inside
    } else {
        Side::Outside
    }
}

/// For each shell, the shells that contain it (decided at its first vertex
/// that is not degenerate with respect to the other shell).
pub(super) fn containers(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    shells: &[Vec<u32>],
) -> Result<Vec<Vec<u32>>, SurfaceError> {
    let n = shells.len();
    let bbox: Vec<[DVec3; 2]> = shells
        .iter()
        .map(|s| {
            s.iter().flat_map(|&t| triangles[t as usize]).fold(
                [DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)],
                |[lo, hi], v| [lo.min(points[v as usize]), hi.max(points[v as usize])],
            )
        })
        .collect();
    // containers[i]: shells containing shell i.
    let mut containers: Vec<Vec<u32>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i == j || !(bbox[j][0].cmple(bbox[i][0]).all() && bbox[i][1].cmple(bbox[j][1]).all()) {
                continue;
            }
            let mut decided = None;
            for &t in &shells[i] {
                let q = points[triangles[t as usize][0] as usize];
                if let Some(inside) = point_in_shell(points, triangles, &shells[j], q.as_ref()) {
                    decided = Some(inside);
                    break;
                }
            }
            match decided {
                Some(true) => containers[i].push(j as u32),
                Some(false) => {}
                None => {
                    return Err(SurfaceError::UndecidedNesting {
                        inner: i as u32,
                        outer: j as u32,
                    })
                }
            }
        }
    }
    Ok(containers)
}

/// Nest the shells and classify the regions they bound.
pub(super) fn classify(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    shells: &[Vec<u32>],
) -> Result<Vec<ShellInfo>, SurfaceError> {
    let n = shells.len();
    let volumes: Vec<f64> = shells
        .iter()
        .map(|s| signed_volume(points, triangles, s))
        .collect();
    let containers = containers(points, triangles, shells)?;
    let depth: Vec<u32> = containers.iter().map(|c| c.len() as u32).collect();
    let parent: Vec<Option<u32>> = containers
        .iter()
        .map(|c| c.iter().copied().max_by_key(|&j| depth[j as usize]))
        .collect();
    // Kinds, outermost first; region ids in shell order afterwards.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| (depth[i], i));
    let mut kind = vec![ShellKind::Outer; n];
    for &i in &order {
        let positive = volumes[i] > 0.0;
        kind[i] = match parent[i] {
            None if positive => ShellKind::Outer,
            None => {
                return Err(SurfaceError::InvertedOuterShell {
                    shell: i as u32,
                    triangle: shells[i][0] as usize,
                    count: shells[i].len() - 1,
                    volume: volumes[i],
                })
            }
            Some(p) => match (kind[p as usize], positive) {
                (ShellKind::Cavity, true) => ShellKind::Island,
                (ShellKind::Cavity, false) => {
                    return Err(SurfaceError::CavityInCavity {
                        shell: i as u32,
                        triangle: shells[i][0] as usize,
                        parent: p,
                    })
                }
                (_, true) => ShellKind::Inclusion,
                (_, false) => ShellKind::Cavity,
            },
        };
    }
    // Every body its own id: the outer shells' 1.. in shell order (the
    // first, the matrix, is 1), then inclusions and islands in shell order
    // (two disjoint parts in one file were both 1, which a user assigning
    // materials cannot tell apart; with one outer shell nothing changes).
    let mut inside = vec![EXTERIOR; n];
    let mut next = 1;
    for outer in [true, false] {
        for i in 0..n {
            if kind[i] != ShellKind::Cavity && (kind[i] == ShellKind::Outer) == outer {
                inside[i] = next;
                next += 1;
            }
        }
    }
    Ok((0..n)
        .map(|i| ShellInfo {
            volume: volumes[i],
            parent: parent[i],
            depth: depth[i],
            kind: kind[i],
            inside_region: inside[i],
            outside_region: parent[i].map_or(EXTERIOR, |p| inside[p as usize]),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_through_an_edge_counts_once() {
        // Two triangles of the square z = 0 seen from below: the perturbed
        // ray (1, ε, ε²) from below... use a square in the plane x = 1
        // split along the diagonal through q's projection.
        let a = [1.0, -1.0, -1.0];
        let b = [1.0, 1.0, -1.0];
        let c = [1.0, 1.0, 1.0];
        let d = [1.0, -1.0, 1.0];
        let q = [0.0, 0.0, 0.0];
        let h1 = ray_hits(&q, &a, &b, &c).expect("decided");
        let h2 = ray_hits(&q, &a, &c, &d).expect("decided");
        assert!(h1 ^ h2, "exactly one of the two triangles is hit");
        // Behind q: no hit.
        let back = [
            [-1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, 1.0, 1.0],
            [-1.0, -1.0, 1.0],
        ];
        assert!(!ray_hits(&q, &back[0], &back[1], &back[2]).expect("decided"));
        assert!(!ray_hits(&q, &back[0], &back[2], &back[3]).expect("decided"));
    }
}
