//! The mesh validity checker (in the spirit of Geogram's
//! `check_combinatorics` and spade's `sanity_check`): combinatorics, exact
//! orientation, hull closure, and optionally the (constrained) Delaunay
//! property, decided with the exact predicates of `cvdt-predicates`.

use crate::{TetFace, TetId, TetMesh, VertId, FACE_VERTS};
use cvdt_predicates::filter::{hull_conflict_sos, insphere_sos};
use cvdt_predicates::{orient3d, Indexed, Sign};
use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};

/// What [`TetMesh::check`] verifies beyond combinatorics and orientation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CheckOptions {
    /// Require every face to have a neighbour (the hull closed by the vertex
    /// at infinity). Off for meshes read from files.
    pub closed: bool,
    /// Check the local Delaunay property (exact `insphere` with symbolic
    /// perturbation) across every face that is not constrained, including
    /// convexity of the hull. Local Delaunay everywhere implies global.
    pub delaunay: bool,
}

impl CheckOptions {
    /// Combinatorics, orientation and hull closure.
    pub fn closed() -> Self {
        CheckOptions {
            closed: true,
            delaunay: false,
        }
    }

    /// Everything, including the (constrained) Delaunay property.
    pub fn delaunay() -> Self {
        CheckOptions {
            closed: true,
            delaunay: true,
        }
    }
}

/// A violated mesh invariant, naming the first place found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InvariantError {
    /// A vertex id that is neither a point nor infinity.
    #[error("tetrahedron {tet} references vertex {vert}, but the mesh has {points} points")]
    DanglingVertex {
        /// The tetrahedron.
        tet: u32,
        /// The bad vertex id.
        vert: u32,
        /// Number of points.
        points: usize,
    },
    /// A vertex repeated within one tetrahedron, or infinity twice.
    #[error("tetrahedron {tet} has a repeated vertex: {verts:?}")]
    RepeatedVertex {
        /// The tetrahedron.
        tet: u32,
        /// Its vertices.
        verts: [u32; 4],
    },
    /// A finite tetrahedron that is not positively oriented.
    #[error("tetrahedron {tet} {verts:?} is {sign}ly oriented (must be positive)")]
    Orientation {
        /// The tetrahedron.
        tet: u32,
        /// Its vertices.
        verts: [u32; 4],
        /// The exact orientation found.
        sign: Sign,
    },
    /// A face with no neighbour in a mesh that should be closed.
    #[error("face {face} of tetrahedron {tet} has no neighbour")]
    OpenFace {
        /// The tetrahedron.
        tet: u32,
        /// Local face index.
        face: usize,
    },
    /// A neighbour that is deleted or out of range.
    #[error("face {face} of tetrahedron {tet} points to tetrahedron {other}, which is not live")]
    DanglingNeighbour {
        /// The tetrahedron.
        tet: u32,
        /// Local face index.
        face: usize,
        /// The bad neighbour.
        other: u32,
    },
    /// `adj(t, i) = (n, j)` but `adj(n, j) != (t, i)`, or the faces differ.
    #[error("face {face} of tetrahedron {tet} and its neighbour {other} (face {other_face}) disagree")]
    Asymmetric {
        /// The tetrahedron.
        tet: u32,
        /// Local face index.
        face: usize,
        /// The neighbour.
        other: u32,
        /// Its local face index.
        other_face: usize,
    },
    /// Two tetrahedra sharing a face see it with the same orientation: they
    /// lie on the same side of it (a fold), or one is inverted.
    #[error("tetrahedra {tet} and {other} share face {face} of {tet} with the same orientation (a fold)")]
    Fold {
        /// The tetrahedron.
        tet: u32,
        /// Local face index.
        face: usize,
        /// The neighbour.
        other: u32,
    },
    /// A constrained mark present on one side of a face only.
    #[error("face {face} of tetrahedron {tet} is constrained on one side only")]
    ConstraintAsymmetric {
        /// The tetrahedron.
        tet: u32,
        /// Local face index.
        face: usize,
    },
    /// The recorded incident tetrahedron of a vertex does not hold it.
    #[error("vertex {vert} records tetrahedron {tet}, which does not hold it")]
    VertTet {
        /// The vertex.
        vert: u32,
        /// The recorded tetrahedron.
        tet: u32,
    },
    /// A hull face with a finite vertex beyond it (the hull is not convex).
    #[error("hull tetrahedron {tet}: vertex {vert} lies beyond its hull face")]
    NotConvex {
        /// The hull tetrahedron.
        tet: u32,
        /// The offending vertex.
        vert: u32,
    },
    /// A non-constrained face whose opposite vertex is inside the circumsphere.
    #[error(
        "face {face} of tetrahedron {tet} is not locally Delaunay: vertex {vert} is inside its circumsphere"
    )]
    NotDelaunay {
        /// The tetrahedron.
        tet: u32,
        /// Local face index.
        face: usize,
        /// The vertex across the face.
        vert: u32,
    },
}

impl TetMesh {
    /// Verify the mesh invariants; returns the first violation.
    ///
    /// Cost: O(tets) exact predicates (one orientation per finite
    /// tetrahedron, one in-sphere per face with `delaunay`).
    pub fn check(&self, opts: CheckOptions) -> Result<(), InvariantError> {
        let npts = self.num_points();
        for t in self.live_tets() {
            let v = self.tet(t);
            let mut infinite = 0;
            for &w in &v {
                if w.is_infinite() {
                    infinite += 1;
                } else if w.idx() >= npts {
                    return Err(InvariantError::DanglingVertex {
                        tet: t.0,
                        vert: w.0,
                        points: npts,
                    });
                }
            }
            let distinct =
                v[0] != v[1] && v[0] != v[2] && v[0] != v[3] && v[1] != v[2] && v[1] != v[3] && v[2] != v[3];
            if !distinct || infinite > 1 {
                return Err(InvariantError::RepeatedVertex {
                    tet: t.0,
                    verts: v.map(|w| w.0),
                });
            }
            if infinite == 0 {
                let sign = orient3d(self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3]));
                if sign != Sign::Positive {
                    return Err(InvariantError::Orientation {
                        tet: t.0,
                        verts: v.map(|w| w.0),
                        sign,
                    });
                }
            }
            for i in 0..4 {
                let n = self.adj(t, i);
                if n == TetFace::NONE {
                    if opts.closed {
                        return Err(InvariantError::OpenFace { tet: t.0, face: i });
                    }
                    continue;
                }
                let nt = n.tet();
                if nt.idx() >= self.num_tet_slots() || !self.is_live(nt) {
                    return Err(InvariantError::DanglingNeighbour {
                        tet: t.0,
                        face: i,
                        other: nt.0,
                    });
                }
                let asym = InvariantError::Asymmetric {
                    tet: t.0,
                    face: i,
                    other: nt.0,
                    other_face: n.local(),
                };
                if self.adj(nt, n.local()) != TetFace::new(t, i) {
                    return Err(asym);
                }
                // The shared face must be seen in opposite orientations from
                // its two sides (reverse cyclic order); a fold, where both
                // tetrahedra lie on the same side, sees it the same way.
                let a = self.face_verts(t, i);
                let b = self.face_verts(nt, n.local());
                let reversed = [[b[0], b[2], b[1]], [b[2], b[1], b[0]], [b[1], b[0], b[2]]];
                if !reversed.contains(&a) {
                    let (mut sa, mut sb) = (a, b);
                    sa.sort_unstable();
                    sb.sort_unstable();
                    return Err(if sa == sb {
                        InvariantError::Fold {
                            tet: t.0,
                            face: i,
                            other: nt.0,
                        }
                    } else {
                        asym
                    });
                }
                if self.is_constrained(t, i) != self.is_constrained(nt, n.local()) {
                    return Err(InvariantError::ConstraintAsymmetric { tet: t.0, face: i });
                }
            }
        }
        for v in 0..npts {
            let t = self.vert_tet(VertId(v as u32));
            if t != TetId::NONE
                && (t.idx() >= self.num_tet_slots()
                    || !self.is_live(t)
                    || !self.tet(t).contains(&VertId(v as u32)))
            {
                return Err(InvariantError::VertTet {
                    vert: v as u32,
                    tet: t.0,
                });
            }
        }
        if opts.delaunay {
            self.check_delaunay()?;
        }
        Ok(())
    }

    fn check_delaunay(&self) -> Result<(), InvariantError> {
        for t in self.live_tets() {
            for i in 0..4 {
                if self.is_constrained(t, i) {
                    continue;
                }
                let n = self.adj(t, i);
                if n == TetFace::NONE {
                    continue;
                }
                let w = self.tet(n.tet())[n.local()];
                if w.is_infinite() {
                    continue;
                }
                if self.conflict(t, w) == Sign::Positive {
                    let v = self.tet(t);
                    return Err(if v.contains(&VertId::INFINITE) {
                        InvariantError::NotConvex { tet: t.0, vert: w.0 }
                    } else {
                        InvariantError::NotDelaunay {
                            tet: t.0,
                            face: i,
                            vert: w.0,
                        }
                    });
                }
            }
        }
        Ok(())
    }

    /// The exact, symbolically perturbed conflict test of vertex `w` with
    /// tetrahedron `t`: Positive when `w` is inside the circumsphere of a
    /// finite `t`, or beyond the hull face of a hull `t` (with in-plane ties
    /// decided by the circumcircle and the perturbation). Never Zero for
    /// distinct vertices.
    pub fn conflict(&self, t: TetId, w: VertId) -> Sign {
        self.conflict_point(t, self.p(w), w.0 as u64)
    }

    /// The conflict region of point `p` (with perturbation index `index`):
    /// the tetrahedra in conflict with it reachable from `start` (a
    /// tetrahedron in conflict, e.g. one containing `p`) without crossing a
    /// constrained face, collected in `out` (cleared first). Returns true
    /// when a tetrahedron across a constrained face of the region is also in
    /// conflict, i.e. the unconstrained Delaunay cavity would cross the
    /// surface. Exact, with the same perturbed predicate as the kernel.
    /// Cost: O(region) (membership through a hash set of the region).
    pub fn conflict_region(&self, p: &[f64; 3], index: u64, start: TetId, out: &mut Vec<TetId>) -> bool {
        out.clear();
        out.push(start);
        let mut member: HashSet<u32, BuildHasherDefault<SlotHasher>> = HashSet::default();
        member.insert(start.0);
        let mut crosses = false;
        let mut k = 0;
        while k < out.len() {
            let t = out[k];
            k += 1;
            for i in 0..4 {
                let n = self.adj(t, i);
                if n == TetFace::NONE {
                    continue;
                }
                if self.is_constrained(t, i) {
                    if !crosses && self.conflict_point(n.tet(), p, index) == Sign::Positive {
                        crosses = true;
                    }
                    continue;
                }
                if !member.contains(&n.tet().0) && self.conflict_point(n.tet(), p, index) == Sign::Positive {
                    member.insert(n.tet().0);
                    out.push(n.tet());
                }
            }
        }
        crosses
    }

    /// True when the Delaunay conflict region of `p` reaches across a
    /// constrained face (see [`TetMesh::conflict_region`]): inserting `p`
    /// would need a constrained cavity. `seen` is scratch space.
    pub fn conflict_crosses_constraint(
        &self,
        p: &[f64; 3],
        index: u64,
        start: TetId,
        seen: &mut Vec<TetId>,
    ) -> bool {
        self.conflict_region(p, index, start, seen)
    }

    /// [`TetMesh::conflict`] for a point not (yet) in the mesh, perturbed with
    /// index `index` (use the id it will get).
    pub fn conflict_point(&self, t: TetId, p: &[f64; 3], index: u64) -> Sign {
        let v = self.tet(t);
        let e = Indexed::new(p, index);
        if let Some(k) = v.iter().position(|w| w.is_infinite()) {
            let f = FACE_VERTS[k];
            let ix = |j: usize| Indexed::new(self.p(v[f[j]]), v[f[j]].0 as u64);
            hull_conflict_sos(ix(0), ix(1), ix(2), e)
        } else {
            let ix = |j: usize| Indexed::new(self.p(v[j]), v[j].0 as u64);
            insphere_sos(ix(0), ix(1), ix(2), ix(3), e)
        }
    }
}

/// A hasher for tetrahedron slot numbers in [`TetMesh::conflict_region`]:
/// one multiplication (Fibonacci hashing), where the default hasher's
/// SipHash costs more than the set saves on small regions.
#[derive(Debug, Default)]
struct SlotHasher(u64);

impl Hasher for SlotHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }

    fn write_u32(&mut self, x: u32) {
        self.0 = u64::from(x).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}
