//! Navigation: the tetrahedra around a vertex, the ordered ring around an
//! edge, boundary faces and region boundaries. Purely combinatorial.

use crate::{TetFace, TetId, TetMesh, VertId, EXTERIOR, FACE_VERTS};

impl TetMesh {
    /// Every live tetrahedron holding `v`, found by a search across faces
    /// that contain `v`, starting from [`TetMesh::vert_tet`]. Appends to
    /// `out` (cleared first). Cost: O(tets around `v`).
    pub fn tets_around_vertex(&self, v: VertId, out: &mut Vec<TetId>) {
        out.clear();
        let start = self.vert_tet(v);
        if start == TetId::NONE {
            return;
        }
        // The tetrahedra found so far, also in a small open-addressing set
        // on the stack (a linear search of `out` for each of the three
        // faces through `v` made this search quadratic in the star's size:
        // 6% of `cvdt mesh fixtures/paper3_inclusions.ron`); past half the
        // set's size, the rest of a huge star is checked against `out`.
        let mut seen = StarSet::new();
        seen.insert(start);
        out.push(start);
        let mut k = 0;
        while k < out.len() {
            let t = out[k];
            k += 1;
            let verts = self.tet(t);
            for (i, &w) in verts.iter().enumerate() {
                if w == v {
                    continue;
                }
                // Face i contains v since v is not vertex i.
                let n = self.adj(t, i);
                if n == TetFace::NONE {
                    continue;
                }
                let nt = n.tet();
                let new = match seen.insert(nt) {
                    Some(new) => new,
                    None => !out.contains(&nt),
                };
                if new {
                    out.push(nt);
                }
            }
        }
    }

    /// The vertices adjacent to `v` by an edge (finite ones only), sorted.
    pub fn vertex_neighbours(&self, v: VertId, scratch: &mut Vec<TetId>, out: &mut Vec<VertId>) {
        self.tets_around_vertex(v, scratch);
        out.clear();
        for &t in scratch.iter() {
            for w in self.tet(t) {
                if w != v && !w.is_infinite() {
                    out.push(w);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The tetrahedra around the edge `(a, b)`, in rotation order, starting
    /// at `start` (which must hold both). Returns false if the ring is open
    /// (a face without neighbour was met), in which case `out` holds the
    /// tetrahedra reached going one way. Cost: O(ring size).
    pub fn edge_ring(&self, start: TetId, a: VertId, b: VertId, out: &mut Vec<TetId>) -> bool {
        out.clear();
        let verts = self.tet(start);
        debug_assert!(verts.contains(&a) && verts.contains(&b));
        let Some(&first) = verts.iter().find(|&&w| w != a && w != b) else {
            return false;
        };
        // Cross the face opposite `across` (it holds a, b and the fourth
        // vertex `keep`); in the next tetrahedron `keep` is the vertex to
        // cross away from, which keeps the direction of rotation.
        let mut t = start;
        let mut across = first;
        loop {
            out.push(t);
            let v = self.tet(t);
            let Some(k) = v.iter().position(|&w| w == across) else {
                return false;
            };
            let Some(&keep) = v.iter().find(|&&w| w != a && w != b && w != across) else {
                return false;
            };
            let n = self.adj(t, k);
            if n == TetFace::NONE {
                return false;
            }
            t = n.tet();
            if t == start {
                return true;
            }
            if out.len() > self.num_tet_slots() {
                return false;
            }
            across = keep;
        }
    }

    /// True when face `i` of `t` lies on the domain boundary: it is
    /// constrained, or it separates a domain tetrahedron from an exterior one.
    pub fn is_boundary_face(&self, t: TetId, i: usize) -> bool {
        if self.is_constrained(t, i) {
            return true;
        }
        let n = self.adj(t, i);
        let r = self.region(t);
        let rn = if n == TetFace::NONE {
            EXTERIOR
        } else {
            self.region(n.tet())
        };
        r != rn
    }

    /// Faces of region `region`'s boundary, as (tetrahedron in the region,
    /// local face), each once, oriented by [`FACE_VERTS`] (counter-clockwise
    /// seen from inside, so the outward normal is reversed).
    pub fn region_boundary_faces(&self, region: u32) -> Vec<TetFace> {
        let mut out = Vec::new();
        for t in self.live_tets() {
            if self.region(t) != region {
                continue;
            }
            for i in 0..4 {
                let n = self.adj(t, i);
                let rn = if n == TetFace::NONE {
                    EXTERIOR
                } else {
                    self.region(n.tet())
                };
                if rn != region {
                    out.push(TetFace::new(t, i));
                }
            }
        }
        out
    }

    /// Every face between two different regions or between a domain
    /// tetrahedron and the exterior, once, seen from the domain side with the
    /// smaller region id.
    pub fn boundary_faces(&self) -> Vec<TetFace> {
        let mut out = Vec::new();
        for t in self.live_tets() {
            let r = self.region(t);
            if r == EXTERIOR {
                continue;
            }
            for i in 0..4 {
                let n = self.adj(t, i);
                let rn = if n == TetFace::NONE {
                    EXTERIOR
                } else {
                    self.region(n.tet())
                };
                if rn == r {
                    continue;
                }
                if rn == EXTERIOR || r < rn {
                    out.push(TetFace::new(t, i));
                }
            }
        }
        out
    }

    /// The vertices of face `f` (see [`TetMesh::face_verts`]).
    #[inline]
    pub fn face(&self, f: TetFace) -> [VertId; 3] {
        let v = &self.tets[f.tet().idx()].verts;
        let l = &FACE_VERTS[f.local()];
        [v[l[0]], v[l[1]], v[l[2]]]
    }
}

/// A set of tetrahedron ids for [`TetMesh::tets_around_vertex`]: open
/// addressing over a fixed table, no allocation, holding at most half its
/// size (beyond that it declines to answer).
struct StarSet {
    slots: [u32; StarSet::SIZE],
    len: usize,
}

impl StarSet {
    const SIZE: usize = 256;
    const EMPTY: u32 = u32::MAX;

    fn new() -> StarSet {
        StarSet {
            slots: [StarSet::EMPTY; StarSet::SIZE],
            len: 0,
        }
    }

    /// Add `t`: `Some(true)` when it was not in the set, `Some(false)` when
    /// it was, `None` when the set is full and `t` is not in it.
    #[inline]
    fn insert(&mut self, t: TetId) -> Option<bool> {
        let mut h = (t.0.wrapping_mul(0x9E37_79B1) >> 24) as usize;
        loop {
            let s = self.slots[h];
            if s == t.0 {
                return Some(false);
            }
            if s == StarSet::EMPTY {
                if 2 * self.len >= StarSet::SIZE {
                    return None;
                }
                self.slots[h] = t.0;
                self.len += 1;
                return Some(true);
            }
            h = (h + 1) % StarSet::SIZE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// The star of a vertex of `n` tetrahedra fanned around an axis
    /// through it (a closed ring of `n` tetrahedra around the segment from
    /// the apex down to `v`, capped by the apex's own fan): every tetrahedron
    /// holding `v`, each once, in the order of the search.
    fn fan(n: usize) -> (TetMesh, VertId) {
        let mut pts = vec![DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0)];
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            pts.push(DVec3::new(a.cos(), a.sin(), 0.5));
        }
        let tets: Vec<[VertId; 4]> = (0..n)
            .map(|k| {
                [
                    VertId(0),
                    VertId(1),
                    VertId(2 + k as u32),
                    VertId(2 + ((k + 1) % n) as u32),
                ]
            })
            .collect();
        let regions = vec![1; tets.len()];
        (TetMesh::from_tets(pts, &tets, &regions), VertId(0))
    }

    #[test]
    fn stars_past_the_set_are_found_whole_in_search_order() {
        // Small and huge stars: past 128 tetrahedra the set declines and
        // the search falls back to `out`.
        for n in [3, 7, 40, 127, 128, 129, 300] {
            let (mesh, v) = fan(n);
            let mut star = Vec::new();
            mesh.tets_around_vertex(v, &mut star);
            let mut got: Vec<u32> = star.iter().map(|t| t.0).collect();
            got.sort_unstable();
            let mut want: Vec<u32> = mesh
                .live_tets()
                .filter(|&t| mesh.tet(t).contains(&v))
                .map(|t| t.0)
                .collect();
            want.sort_unstable();
            assert_eq!(got, want, "star of {n}");
            // Breadth first across the faces through `v`: each tetrahedron
            // is adjacent to one found before it.
            for (k, &t) in star.iter().enumerate().skip(1) {
                assert!(
                    star[..k]
                        .iter()
                        .any(|&s| (0..4).any(|i| mesh.adj(s, i).tet() == t)),
                    "tet {k} of {n} reached from none before it"
                );
            }
        }
    }

    #[test]
    fn the_set_answers_until_half_full() {
        let mut s = StarSet::new();
        for t in 0..128u32 {
            assert_eq!(s.insert(TetId(t * 7919)), Some(true));
            assert_eq!(s.insert(TetId(t * 7919)), Some(false));
        }
        assert_eq!(s.insert(TetId(5)), None);
        assert_eq!(s.insert(TetId(7919)), Some(false));
    }
}
