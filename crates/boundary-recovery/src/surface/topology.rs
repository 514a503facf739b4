//! Combinatorial checks of a triangle soup: duplicate triangles, edges with
//! exactly two oppositely directed triangles (closed, oriented 2-manifold),
//! one fan per vertex, then the edge adjacency and the shells (connected
//! components through edges). Coordinates enter only in error messages.

use super::error::{SurfaceError, Xyz};
use glam::DVec3;

/// Edge adjacency and shells of a checked surface.
#[derive(Clone, Debug)]
pub(super) struct Topology {
    /// `neighbours[t][i]`: the triangle across edge `i` = (`v[i]`, `v[i+1]`).
    pub neighbours: Vec<[u32; 3]>,
    /// Shell of each triangle.
    pub tri_shell: Vec<u32>,
    /// Triangles of each shell, in increasing order; shells ordered by their
    /// smallest triangle.
    pub shells: Vec<Vec<u32>>,
}

fn xyz(points: &[DVec3], v: u32) -> Xyz {
    points[v as usize].to_array()
}

/// Run the combinatorial checks and build the adjacency.
pub(super) fn build(points: &[DVec3], triangles: &[[u32; 3]]) -> Result<Topology, SurfaceError> {
    check_duplicates(triangles)?;
    let neighbours = edge_adjacency(points, triangles)?;
    check_vertex_fans(points, triangles, &neighbours)?;
    let (tri_shell, shells) = components(&neighbours);
    Ok(Topology {
        neighbours,
        tri_shell,
        shells,
    })
}

fn check_duplicates(triangles: &[[u32; 3]]) -> Result<(), SurfaceError> {
    let mut keys: Vec<([u32; 3], u32)> = triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut k = *tri;
            k.sort_unstable();
            (k, t as u32)
        })
        .collect();
    keys.sort_unstable();
    let first_dup = keys
        .windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .min_by_key(|w| w[1].1);
    if let Some(w) = first_dup {
        return Err(SurfaceError::DuplicateTriangle {
            first: w[0].1 as usize,
            second: w[1].1 as usize,
            verts: w[0].0,
        });
    }
    Ok(())
}

fn edge_adjacency(points: &[DVec3], triangles: &[[u32; 3]]) -> Result<Vec<[u32; 3]>, SurfaceError> {
    // (lo, hi, triangle, local edge)
    let mut half: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(triangles.len() * 3);
    for (t, tri) in triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            half.push((a.min(b), a.max(b), t as u32, i as u8));
        }
    }
    half.sort_unstable();
    let mut neighbours = vec![[u32::MAX; 3]; triangles.len()];
    let mut start = 0;
    while start < half.len() {
        let (lo, hi) = (half[start].0, half[start].1);
        let mut end = start + 1;
        while end < half.len() && half[end].0 == lo && half[end].1 == hi {
            end += 1;
        }
        let group = &half[start..end];
        let coords = [xyz(points, lo), xyz(points, hi)];
        match group.len() {
            1 => {
                return Err(SurfaceError::OpenEdge {
                    edge: [lo, hi],
                    coords,
                    triangle: group[0].2 as usize,
                })
            }
            2 => {
                let (t0, i0) = (group[0].2, group[0].3 as usize);
                let (t1, i1) = (group[1].2, group[1].3 as usize);
                let from0 = triangles[t0 as usize][i0];
                let from1 = triangles[t1 as usize][i1];
                if from0 == from1 {
                    let to = if from0 == lo { hi } else { lo };
                    return Err(SurfaceError::InconsistentOrientation {
                        edge: [from0, to],
                        coords: [xyz(points, from0), xyz(points, to)],
                        first: t0 as usize,
                        second: t1 as usize,
                    });
                }
                neighbours[t0 as usize][i0] = t1;
                neighbours[t1 as usize][i1] = t0;
            }
            _ => {
                return Err(SurfaceError::NonManifoldEdge {
                    edge: [lo, hi],
                    coords,
                    triangles: group.iter().map(|h| h.2 as usize).collect(),
                })
            }
        }
        start = end;
    }
    Ok(neighbours)
}

/// Local index of `v` in `tri`.
#[inline]
pub(super) fn local(tri: &[u32; 3], v: u32) -> usize {
    tri.iter().position(|&w| w == v).expect("vertex of triangle")
}

fn check_vertex_fans(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    neighbours: &[[u32; 3]],
) -> Result<(), SurfaceError> {
    // Incidence counts and one incident triangle per vertex.
    let mut count = vec![0u32; points.len()];
    let mut first = vec![u32::MAX; points.len()];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            count[v as usize] += 1;
            if first[v as usize] == u32::MAX {
                first[v as usize] = t as u32;
            }
        }
    }
    // Fan sizes by walking around each vertex from its first triangle.
    let mut fan = vec![0u32; points.len()];
    let mut bad: Option<u32> = None;
    for v in 0..points.len() as u32 {
        let start = first[v as usize];
        if start == u32::MAX {
            continue;
        }
        let mut t = start;
        let mut n = 0u32;
        loop {
            n += 1;
            let i = local(&triangles[t as usize], v);
            t = neighbours[t as usize][i];
            if t == start || n > count[v as usize] {
                break;
            }
        }
        fan[v as usize] = n;
        if n != count[v as usize] {
            bad = Some(v);
            break;
        }
    }
    let Some(v) = bad else { return Ok(()) };
    // Name a triangle outside the first fan, and count the fans.
    let incident: Vec<u32> = (0..triangles.len() as u32)
        .filter(|&t| triangles[t as usize].contains(&v))
        .collect();
    let mut seen = vec![false; incident.len()];
    let mut fans = 0;
    let mut other = None;
    for k in 0..incident.len() {
        if seen[k] {
            continue;
        }
        fans += 1;
        if fans == 2 {
            other = Some(incident[k]);
        }
        let start = incident[k];
        let mut t = start;
        loop {
            if let Ok(p) = incident.binary_search(&t) {
                seen[p] = true;
            }
            let i = local(&triangles[t as usize], v);
            t = neighbours[t as usize][i];
            if t == start {
                break;
            }
        }
    }
    Err(SurfaceError::NonManifoldVertex {
        vertex: v,
        coord: xyz(points, v),
        fans,
        triangle: other.unwrap_or(incident[0]) as usize,
    })
}

fn components(neighbours: &[[u32; 3]]) -> (Vec<u32>, Vec<Vec<u32>>) {
    let mut tri_shell = vec![u32::MAX; neighbours.len()];
    let mut shells = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..neighbours.len() {
        if tri_shell[seed] != u32::MAX {
            continue;
        }
        let s = shells.len() as u32;
        let mut members = Vec::new();
        tri_shell[seed] = s;
        stack.push(seed as u32);
        while let Some(t) = stack.pop() {
            members.push(t);
            for &n in &neighbours[t as usize] {
                if tri_shell[n as usize] == u32::MAX {
                    tri_shell[n as usize] = s;
                    stack.push(n);
                }
            }
        }
        members.sort_unstable();
        shells.push(members);
    }
    (tri_shell, shells)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tet(off: u32) -> Vec<[u32; 3]> {
        [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
            .map(|t| t.map(|v| v + off))
            .to_vec()
    }

    #[test]
    fn adjacency_is_symmetric_and_shells_are_ordered() {
        let points = vec![DVec3::ZERO; 8];
        // Second tetrahedron listed first, interleaved.
        let mut tris = tet(4);
        tris.splice(1..1, tet(0));
        let topo = build(&points, &tris).expect("valid");
        for (t, nb) in topo.neighbours.iter().enumerate() {
            for (i, &n) in nb.iter().enumerate() {
                let (a, b) = (tris[t][i], tris[t][(i + 1) % 3]);
                let j = local(&tris[n as usize], b);
                assert_eq!(
                    tris[n as usize][(j + 1) % 3],
                    a,
                    "neighbour traverses the edge backwards"
                );
                assert_eq!(topo.neighbours[n as usize][j], t as u32);
            }
        }
        assert_eq!(topo.shells, vec![vec![0, 5, 6, 7], vec![1, 2, 3, 4]]);
        assert_eq!(topo.tri_shell, vec![0, 1, 1, 1, 1, 0, 0, 0]);
    }

    #[test]
    fn first_duplicate_is_reported() {
        let mut tris = tet(0);
        tris.push([3, 2, 1]);
        tris.push([2, 0, 1]);
        let e = check_duplicates(&tris).unwrap_err();
        assert!(
            matches!(
                e,
                SurfaceError::DuplicateTriangle {
                    first: 3,
                    second: 4,
                    verts: [1, 2, 3]
                }
            ),
            "{e}"
        );
    }
}
