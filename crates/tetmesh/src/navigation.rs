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
                if !out.contains(&nt) {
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
