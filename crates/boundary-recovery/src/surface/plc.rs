//! Orientation of a TetGen piecewise linear complex (`.poly`, `.smesh`) for
//! [`super::validate_surface`], which tells material from cavities by the
//! orientation of each shell (positive volume: material inside; negative: a
//! cavity). TetGen instead ignores the order of facet corners and removes
//! the regions holding a volume hole point. [`orient_plc`] turns the one
//! convention into the other, exactly:
//!
//! 1. each shell (edge-connected component) of a closed 2-manifold triangle
//!    set is made consistently oriented by a walk across its edges (each
//!    triangle turned against its neighbour across every edge), then
//!    outwards (positive signed volume);
//! 2. shells are nested by exact ray parity (as in [`super::nesting`]) and
//!    each hole point is located in the innermost shell holding it (exact:
//!    a point on a facet is an error);
//! 3. the shells holding a hole point directly (inside them and in none of
//!    the shells within them) are turned inwards: cavities. When the file
//!    lists no hole point, a nested shell whose facets agreed already keeps
//!    the file's orientation (an inward one stays a cavity, as cvdt reads
//!    other formats; TetGen would fill it, which the report notes).
//!
//! Anything else (an open or non-manifold set, a degenerate triangle) is
//! left as it is for [`super::validate_surface`] to report.

use std::collections::HashMap;

use glam::DVec3;

use super::error::SurfaceError;
use super::nesting::{containers, point_side, signed_volume, Side};

/// What [`orient_plc`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlcOrientation {
    /// Triangles reversed.
    pub flipped: usize,
    /// Shells whose facets disagreed in the file (made consistent).
    pub mixed_shells: usize,
    /// Shells made cavities by a hole point: (shell, the first hole point
    /// in it, 0-based).
    pub cavities: Vec<(u32, usize)>,
    /// Hole points in no shell (outside the surface: nothing to remove).
    pub holes_outside: Vec<usize>,
    /// Hole points in a cavity already made by another one.
    pub holes_repeated: Vec<usize>,
    /// Nested shells left inward as the file has them, without a hole point
    /// (cavities in cvdt, material in TetGen): (shell, its first triangle).
    pub inward_without_hole: Vec<(u32, usize)>,
    /// Number of shells.
    pub shells: usize,
}

/// Orient `triangles` (of `points`) as cvdt reads surfaces from the facets
/// of a TetGen PLC and its volume `holes` (see the module documentation).
/// Errors: a hole point on the surface ([`SurfaceError::HoleOnSurface`]),
/// in the region bounded by an outermost shell only
/// ([`SurfaceError::HoleInOuterRegion`]), or in a region directly inside
/// another hole's ([`SurfaceError::NestedHoles`]).
pub fn orient_plc(
    points: &[DVec3],
    triangles: &mut [[u32; 3]],
    holes: &[DVec3],
) -> Result<PlcOrientation, SurfaceError> {
    let mut report = PlcOrientation::default();
    // Only a closed 2-manifold set of proper triangles can be oriented.
    let n = points.len();
    let raw = |v: u32| points[v as usize].to_array();
    if triangles.iter().any(|t| {
        t.iter().any(|&v| v as usize >= n)
            || t[0] == t[1]
            || t[1] == t[2]
            || t[2] == t[0]
            || super::collinear(&raw(t[0]), &raw(t[1]), &raw(t[2]))
    }) || cvdt_predicates::validate_points(&points.iter().map(|p| p.to_array()).collect::<Vec<_>>())
        .is_err()
    {
        return Ok(report);
    }
    let mut edges: HashMap<[u32; 2], Vec<(u32, bool)>> = HashMap::new();
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            edges
                .entry([a.min(b), a.max(b)])
                .or_default()
                .push((t as u32, a < b));
        }
    }
    if edges.values().any(|e| e.len() != 2) {
        return Ok(report);
    }
    // 1. Walk each shell from its smallest triangle: `flip[t]` makes t turn
    // against its neighbours.
    let nt = triangles.len();
    let mut shell_of = vec![u32::MAX; nt];
    let mut flip = vec![false; nt];
    let mut shells: Vec<Vec<u32>> = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..nt {
        if shell_of[seed] != u32::MAX {
            continue;
        }
        let s = shells.len() as u32;
        shell_of[seed] = s;
        let mut members = vec![seed as u32];
        stack.push(seed as u32);
        while let Some(t) = stack.pop() {
            let tri = triangles[t as usize];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = [a.min(b), a.max(b)];
                for &(u, forward) in &edges[&key] {
                    if u == t {
                        continue;
                    }
                    // t runs the edge a -> b (as oriented, after its flip);
                    // u must run it b -> a.
                    let t_forward = (a < b) != flip[t as usize];
                    let u_flip = forward == t_forward;
                    if shell_of[u as usize] == u32::MAX {
                        shell_of[u as usize] = s;
                        flip[u as usize] = u_flip;
                        members.push(u);
                        stack.push(u);
                    } else if flip[u as usize] != u_flip {
                        // Not orientable (it will not validate either).
                        return Ok(PlcOrientation::default());
                    }
                }
            }
        }
        members.sort_unstable();
        shells.push(members);
    }
    report.shells = shells.len();
    let mut consistent_in_file = Vec::with_capacity(shells.len());
    for members in &shells {
        let mixed = members.iter().any(|&t| flip[t as usize]) && members.iter().any(|&t| !flip[t as usize]);
        consistent_in_file.push(!mixed);
        report.mixed_shells += usize::from(mixed);
    }
    let oriented = |flip: &[bool], t: u32| {
        let mut tri = triangles[t as usize];
        if flip[t as usize] {
            tri.swap(1, 2);
        }
        tri
    };
    // Outwards: positive volume; `file_inward[s]` when the file's own
    // (consistent) orientation was inward.
    // (The walk keeps each shell's first triangle, so a shell whose facets
    // agreed is walked as the file has it.)
    let mut file_inward = vec![false; shells.len()];
    for (s, members) in shells.iter().enumerate() {
        let tris: Vec<[u32; 3]> = members.iter().map(|&t| oriented(&flip, t)).collect();
        let idx: Vec<u32> = (0..tris.len() as u32).collect();
        if signed_volume(points, &tris, &idx) < 0.0 {
            file_inward[s] = consistent_in_file[s];
            for &t in members {
                flip[t as usize] = !flip[t as usize];
            }
        }
    }
    // 2. Nesting (orientation plays no part in it) and the hole points.
    let within = containers(points, triangles, &shells)?;
    let depth: Vec<usize> = within.iter().map(Vec::len).collect();
    let parent: Vec<Option<u32>> = within
        .iter()
        .map(|c| c.iter().copied().max_by_key(|&j| depth[j as usize]))
        .collect();
    let mut cavity: Vec<Option<usize>> = vec![None; shells.len()];
    for (h, q) in holes.iter().enumerate() {
        let q = q.to_array();
        let mut innermost: Option<u32> = None;
        for (s, members) in shells.iter().enumerate() {
            match point_side(points, triangles, members, &q) {
                Side::On(t) => {
                    return Err(SurfaceError::HoleOnSurface {
                        hole: h,
                        at: q,
                        triangle: t as usize,
                    })
                }
                Side::Inside if innermost.is_none_or(|i| depth[s] > depth[i as usize]) => {
                    innermost = Some(s as u32);
                }
                _ => {}
            }
        }
        match innermost {
            None => report.holes_outside.push(h),
            Some(s) if parent[s as usize].is_none() => {
                return Err(SurfaceError::HoleInOuterRegion {
                    hole: h,
                    at: q,
                    shell: s,
                    triangle: shells[s as usize][0] as usize,
                })
            }
            Some(s) if cavity[s as usize].is_some() => report.holes_repeated.push(h),
            Some(s) => cavity[s as usize] = Some(h),
        }
    }
    // 3. Cavities inwards; without hole points, nested shells as the file
    // has them when their facets agreed.
    for s in 0..shells.len() {
        if let (Some(h), Some(p)) = (cavity[s], parent[s]) {
            if let Some(outer) = cavity[p as usize] {
                return Err(SurfaceError::NestedHoles {
                    hole: h,
                    outer_hole: outer,
                    shell: s as u32,
                    parent: p,
                    triangle: shells[s][0] as usize,
                    parent_triangle: shells[p as usize][0] as usize,
                });
            }
        }
        let inward = match cavity[s] {
            Some(h) => {
                report.cavities.push((s as u32, h));
                true
            }
            None if holes.is_empty() && parent[s].is_some() && file_inward[s] => {
                report.inward_without_hole.push((s as u32, shells[s][0] as usize));
                true
            }
            None => false,
        };
        if inward {
            for &t in &shells[s] {
                flip[t as usize] = !flip[t as usize];
            }
        }
    }
    for (t, tri) in triangles.iter_mut().enumerate() {
        if flip[t] {
            tri.swap(1, 2);
            report.flipped += 1;
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::{validate_surface, ShellKind, SurfaceOptions};
    use cvdt_test_support::{box_mesh, merge, reversed, TriSurface};

    /// The unit cube holding the cube [0.25, 0.75]³, both outward.
    fn nested() -> TriSurface {
        merge(
            box_mesh(DVec3::ZERO, DVec3::ONE, 1),
            box_mesh(DVec3::splat(0.25), DVec3::splat(0.75), 1),
        )
    }

    /// Orient, validate, and give the kinds of the shells (in shell order).
    fn kinds(s: &mut TriSurface, holes: &[DVec3]) -> (PlcOrientation, Vec<ShellKind>) {
        let report = orient_plc(&s.0, &mut s.1, holes).unwrap();
        let v = validate_surface(&s.0, &s.1, &vec![1; s.1.len()], &SurfaceOptions::default()).unwrap();
        (report, v.shells().iter().map(|sh| sh.kind).collect())
    }

    #[test]
    fn a_hole_point_makes_its_shell_a_cavity() {
        let centre = DVec3::splat(0.5);
        let mut s = nested();
        let (r, k) = kinds(&mut s, &[centre]);
        assert_eq!(k, [ShellKind::Outer, ShellKind::Cavity]);
        assert_eq!((r.flipped, r.cavities.clone()), (12, vec![(1, 0)]));
        // Without it the inner cube is an inclusion, as in TetGen (material).
        let mut s = nested();
        let (r, k) = kinds(&mut s, &[]);
        assert_eq!(k, [ShellKind::Outer, ShellKind::Inclusion]);
        assert_eq!(r.flipped, 0);
        // The outer shell listed inwards: turned outwards.
        let (p, t) = nested();
        let mut s = (p, reversed((vec![], t)).1);
        let (r, k) = kinds(&mut s, &[centre]);
        assert_eq!(k, [ShellKind::Outer, ShellKind::Cavity]);
        assert_eq!(r.flipped, 12);
    }

    /// Facets in any order, as TetGen accepts them: each shell made
    /// consistent, outward, the hole's inward.
    #[test]
    fn disagreeing_facets_are_oriented() {
        for holes in [vec![], vec![DVec3::splat(0.5)]] {
            let mut s = nested();
            for t in [0, 3, 4, 7, 12, 13, 20] {
                s.1[t].swap(0, 1);
            }
            let (r, k) = kinds(&mut s, &holes);
            assert_eq!(r.mixed_shells, 2);
            let inner = if holes.is_empty() {
                ShellKind::Inclusion
            } else {
                ShellKind::Cavity
            };
            assert_eq!(k, [ShellKind::Outer, inner]);
        }
    }

    /// Without hole points an inward nested shell whose facets agree stays
    /// a cavity (cvdt's reading of every format), and is reported.
    #[test]
    fn without_holes_a_consistent_inward_shell_is_kept() {
        let inner = reversed(box_mesh(DVec3::splat(0.25), DVec3::splat(0.75), 1));
        let mut s = merge(box_mesh(DVec3::ZERO, DVec3::ONE, 1), inner);
        let (r, k) = kinds(&mut s, &[]);
        assert_eq!(k, [ShellKind::Outer, ShellKind::Cavity]);
        assert_eq!((r.flipped, r.inward_without_hole.clone()), (0, vec![(1, 12)]));
        // With a hole point elsewhere (outside), hole points decide: material.
        let mut s = merge(
            box_mesh(DVec3::ZERO, DVec3::ONE, 1),
            reversed(box_mesh(DVec3::splat(0.25), DVec3::splat(0.75), 1)),
        );
        let (r, k) = kinds(&mut s, &[DVec3::splat(5.0)]);
        assert_eq!(k, [ShellKind::Outer, ShellKind::Inclusion]);
        assert_eq!(r.holes_outside, [0]);
    }

    /// Hole points on the surface (in a facet, on an edge) are errors; one
    /// on the line of an edge but off the surface is decided exactly.
    #[test]
    fn hole_points_are_located_exactly() {
        for (q, on) in [
            (DVec3::new(0.5, 0.5, 0.25), true),
            (DVec3::new(0.5, 0.25, 0.25), true),
            (DVec3::new(0.75, 0.75, 0.75), true),
        ] {
            let mut s = nested();
            let e = orient_plc(&s.0, &mut s.1, &[q]).unwrap_err();
            assert_eq!(
                matches!(e, SurfaceError::HoleOnSurface { hole: 0, .. }),
                on,
                "{q}: {e}"
            );
        }
        // On the line of an inner edge, between the shells: the outer
        // region, which a hole cannot remove.
        let mut s = nested();
        let e = orient_plc(&s.0, &mut s.1, &[DVec3::new(0.1, 0.25, 0.25)]).unwrap_err();
        assert!(
            matches!(
                e,
                SurfaceError::HoleInOuterRegion {
                    hole: 0,
                    shell: 0,
                    ..
                }
            ),
            "{e}"
        );
        // A second hole point in the same cavity changes nothing.
        let mut s = nested();
        let r = orient_plc(
            &s.0,
            &mut s.1,
            &[DVec3::new(0.5, 0.5, 0.5), DVec3::new(0.3, 0.3, 0.3)],
        )
        .unwrap();
        assert_eq!((r.cavities, r.holes_repeated), (vec![(1, 0)], vec![1]));
    }

    /// A hole inside a hole with only a shell between them is refused.
    #[test]
    fn nested_holes_are_refused() {
        let mut s = merge(nested(), box_mesh(DVec3::splat(0.4), DVec3::splat(0.6), 1));
        let e = orient_plc(&s.0, &mut s.1, &[DVec3::splat(0.3), DVec3::splat(0.5)]).unwrap_err();
        assert!(
            matches!(
                e,
                SurfaceError::NestedHoles {
                    hole: 1,
                    outer_hole: 0,
                    shell: 2,
                    parent: 1,
                    ..
                }
            ),
            "{e}"
        );
    }

    /// An open set is left for validation to report.
    #[test]
    fn open_sets_are_left_as_they_are() {
        let mut s = nested();
        s.1.pop();
        let before = s.1.clone();
        let r = orient_plc(&s.0, &mut s.1, &[DVec3::splat(0.5)]).unwrap();
        assert_eq!((r, s.1), (PlcOrientation::default(), before));
    }
}
