//! Moving boundary vertices by projection and merging (Du–Wang 2003 §4.3,
//! Figure 3) without changing the geometry.
//!
//! A candidate mass centre `P_m` near the boundary is projected onto the
//! input surface (`P_N`: the nearest point on the faces of the conforming
//! boundary tetrahedralization, which tile the input triangles exactly);
//! `B` is the vertex of that face nearest to `P_N`. If `B` may move, it goes
//! to `P_w`, the projection of the midpoint of `B P_N` onto `B`'s own planar
//! patch or straight feature line, and `P_m` is deleted.
//!
//! Mobility ([`Mobility`], computed once from the input [`Surface`]):
//! * a corner, a Steiner point, or any vertex in the fixed-boundary mode
//!   never moves;
//! * a smooth-surface vertex whose triangles all lie in one planar patch
//!   (`Surface::tri_planar_patch`: exactly coplanar input triangles) whose
//!   plane is axis-aligned moves in that plane, its constant coordinate
//!   kept bit-identical, so it stays exactly on the input surface;
//! * a feature-edge vertex on an axis-aligned straight feature line (both
//!   feature neighbours share two coordinates with it bit for bit) with
//!   triangles in exactly two planar patches slides along the line, the
//!   two constant coordinates kept;
//! * everything else (curved parts, tilted planes, where floating point
//!   cannot keep a moved point exactly on the plane) stays put.
//!
//! A move is shrunk (halved, at most four times) until every triangle
//! around `B` keeps its orientation with a height of at least
//! `clearance · h` and `B` stays `separation · h` away from its link
//! vertices, `h = min(H(P_w), mean link edge length)`; otherwise it is
//! refused. Each vertex moves at most once per iteration and never next to
//! a vertex that already moved in the same iteration, so every check is
//! against fixed neighbours. After the moves, each touched planar patch is
//! retriangulated as the 2D constrained Delaunay triangulation (spade) of
//! its current vertices with its boundary edges as constraints, and the
//! boundary tetrahedralization is rebuilt from the new surface by
//! `cvdt_boundary_recovery::recover` and `classify_regions`.

use cvdt_boundary_recovery::surface::{validate_surface, Surface, SurfaceOptions};
use cvdt_boundary_recovery::{classify_regions, recover, RecoveryOptions};
use cvdt_tetmesh::{TetMesh, VertId, VertKind};
use glam::DVec3;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::{HashMap, VecDeque};

/// How one input vertex may move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mobility {
    /// Never moves.
    Fixed,
    /// Moves in an axis-aligned plane; coordinate `axis` is constant.
    Plane {
        /// The constant coordinate.
        axis: u8,
    },
    /// Slides along an axis-aligned line; only coordinate `axis` changes.
    Line {
        /// The free coordinate.
        axis: u8,
    },
}

/// The input surface, as it currently is, with the data needed to move its
/// vertices and rebuild the boundary tetrahedralization.
#[derive(Clone, Debug)]
pub(crate) struct SurfaceState {
    points: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    tri_refs: Vec<i32>,
    /// Planar patch of each current triangle (the input's numbering).
    tri_patch: Vec<u32>,
    mobility: Vec<Mobility>,
    /// Triangles around each vertex (rebuilt after every change).
    vert_tris: Vec<Vec<u32>>,
    options: SurfaceOptions,
    recovery: RecoveryOptions,
}

/// A boundary tetrahedralization rebuilt from the moved surface.
pub(crate) struct Rebuilt {
    pub mesh: TetMesh,
    /// Surface id of every boundary face (sorted vertex triple).
    pub face_refs: HashMap<[VertId; 3], i32>,
}

impl SurfaceState {
    pub(crate) fn new(
        surface: &Surface,
        options: SurfaceOptions,
        recovery: RecoveryOptions,
        fixed: bool,
    ) -> SurfaceState {
        let points = surface.points().to_vec();
        let triangles = surface.triangles().to_vec();
        let tri_patch = surface.tri_planar_patch().to_vec();
        let vert_tris = vertex_triangles(points.len(), &triangles);
        let mut mobility = vec![Mobility::Fixed; points.len()];
        if !fixed {
            // Axis of constant coordinate of each planar patch, if any.
            let np = surface.num_planar_patches() as usize;
            let mut reference: Vec<Option<DVec3>> = vec![None; np];
            let mut ok = vec![[true; 3]; np];
            for (t, tri) in triangles.iter().enumerate() {
                let p = tri_patch[t] as usize;
                let r = *reference[p].get_or_insert(points[tri[0] as usize]);
                for &v in tri {
                    for a in 0..3 {
                        if points[v as usize][a].to_bits() != r[a].to_bits() {
                            ok[p][a] = false;
                        }
                    }
                }
            }
            let axis_of: Vec<Option<u8>> = ok.iter().map(|o| (0..3u8).find(|&a| o[a as usize])).collect();
            let mut feat_nb: Vec<Vec<u32>> = vec![Vec::new(); points.len()];
            for e in surface.feature_edges() {
                feat_nb[e[0] as usize].push(e[1]);
                feat_nb[e[1] as usize].push(e[0]);
            }
            for v in 0..points.len() {
                let mut patches: Vec<u32> = vert_tris[v].iter().map(|&t| tri_patch[t as usize]).collect();
                patches.sort_unstable();
                patches.dedup();
                mobility[v] = match surface.vert_kinds()[v] {
                    VertKind::Surface(_) if patches.len() == 1 => match axis_of[patches[0] as usize] {
                        Some(axis) => Mobility::Plane { axis },
                        None => Mobility::Fixed,
                    },
                    VertKind::FeatureEdge if patches.len() == 2 && feat_nb[v].len() == 2 => {
                        let (p, a, b) = (
                            points[v],
                            points[feat_nb[v][0] as usize],
                            points[feat_nb[v][1] as usize],
                        );
                        let same = |x: f64, y: f64| x.to_bits() == y.to_bits();
                        let free: Vec<u8> = (0..3u8)
                            .filter(|&k| {
                                let k = k as usize;
                                !(same(p[k], a[k]) && same(p[k], b[k]))
                            })
                            .collect();
                        match free.as_slice() {
                            [axis] => Mobility::Line { axis: *axis },
                            _ => Mobility::Fixed,
                        }
                    }
                    _ => Mobility::Fixed,
                };
            }
        }
        SurfaceState {
            points,
            triangles,
            tri_refs: surface.tri_refs().to_vec(),
            tri_patch,
            mobility,
            vert_tris,
            options,
            recovery,
        }
    }

    /// Number of input vertices (the first vertices of every boundary mesh).
    pub(crate) fn num_points(&self) -> usize {
        self.points.len()
    }

    /// The current input points.
    pub(crate) fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// Mobility of boundary-mesh vertex `v` (Steiner points are fixed).
    pub(crate) fn mobility(&self, v: VertId) -> Mobility {
        self.mobility.get(v.idx()).copied().unwrap_or(Mobility::Fixed)
    }

    /// The vertices sharing a triangle with `v`.
    fn link(&self, v: u32) -> Vec<u32> {
        let mut out: Vec<u32> = self.vert_tris[v as usize]
            .iter()
            .flat_map(|&t| self.triangles[t as usize])
            .filter(|&w| w != v)
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// §4.3: the target `P_w` of vertex `b` for the projection `q`, checked
    /// and shrunk as in the module docs; `h` is `H` near `q`. `moved`
    /// marks vertices already moved this iteration. Applies the move and
    /// returns true, or returns false (nothing changed).
    pub(crate) fn try_move(
        &mut self,
        b: VertId,
        q: DVec3,
        h: f64,
        clearance: f64,
        separation: f64,
        moved: &mut [bool],
    ) -> bool {
        // P_w is the midpoint of B and the projection, moved like a
        // relaxation target.
        let p0 = self.points[b.idx()];
        self.try_relax(b, 0.5 * (p0 + q), h, clearance, separation, moved)
    }

    /// `c` moved into `b`'s plane or line (`b` itself when it is fixed):
    /// the constant coordinates are `b`'s, bit for bit.
    pub(crate) fn in_place(&self, b: VertId, c: DVec3) -> DVec3 {
        let p0 = self.points[b.idx()];
        match self.mobility(b) {
            Mobility::Plane { axis } => {
                let mut t = c;
                t[axis as usize] = p0[axis as usize];
                t
            }
            Mobility::Line { axis } => {
                let mut t = p0;
                t[axis as usize] = c[axis as usize];
                t
            }
            Mobility::Fixed => p0,
        }
    }

    /// Surface relaxation: move `b` towards `c` (the centre of its
    /// restricted Voronoi cell), projected into its plane or line, checked
    /// and shrunk as [`SurfaceState::try_move`] does. Returns true when it
    /// moved.
    pub(crate) fn try_relax(
        &mut self,
        b: VertId,
        c: DVec3,
        h: f64,
        clearance: f64,
        separation: f64,
        moved: &mut [bool],
    ) -> bool {
        let v = b.0;
        if self.mobility(b) == Mobility::Fixed || moved[v as usize] {
            return false;
        }
        let link = self.link(v);
        if link.iter().any(|&w| moved[w as usize]) {
            return false;
        }
        self.place(b, c, h, clearance, separation, &link, moved)
    }

    /// `target`, in `b`'s plane or line, else halved towards `b` at most
    /// four times, when the star stays valid (see the module docs).
    #[allow(clippy::too_many_arguments)]
    fn place(
        &mut self,
        b: VertId,
        target: DVec3,
        h: f64,
        clearance: f64,
        separation: f64,
        link: &[u32],
        moved: &mut [bool],
    ) -> bool {
        let v = b.0;
        let mob = self.mobility(b);
        let p0 = self.points[v as usize];
        let mean_link = link
            .iter()
            .map(|&w| (self.points[w as usize] - p0).length())
            .sum::<f64>()
            / link.len().max(1) as f64;
        let h = if h.is_finite() && h > 0.0 {
            h.min(mean_link)
        } else {
            mean_link
        };
        let raw = target;
        let mut target = p0;
        match mob {
            Mobility::Plane { axis } => {
                target = raw;
                target[axis as usize] = p0[axis as usize];
            }
            Mobility::Line { axis } => target[axis as usize] = raw[axis as usize],
            Mobility::Fixed => {}
        }
        for _ in 0..5 {
            if target == p0 || !target.is_finite() {
                return false;
            }
            if self.star_ok(v, target, clearance * h, separation * h, link) {
                self.points[v as usize] = target;
                moved[v as usize] = true;
                return true;
            }
            // Halve the move, keeping the constant coordinates exact.
            let half = 0.5 * (p0 + target);
            match mob {
                Mobility::Plane { axis } => {
                    target = half;
                    target[axis as usize] = p0[axis as usize];
                }
                Mobility::Line { axis } => target[axis as usize] = half[axis as usize],
                Mobility::Fixed => {}
            }
        }
        false
    }

    /// Does moving `v` to `p` keep every triangle around it oriented as now,
    /// with height at least `min_height`, and `p` at least `min_dist` from
    /// every link vertex?
    fn star_ok(&self, v: u32, p: DVec3, min_height: f64, min_dist: f64, link: &[u32]) -> bool {
        if link
            .iter()
            .any(|&w| (self.points[w as usize] - p).length() < min_dist)
        {
            return false;
        }
        let p0 = self.points[v as usize];
        self.vert_tris[v as usize].iter().all(|&t| {
            let tri = self.triangles[t as usize];
            let k = tri.iter().position(|&w| w == v).expect("vertex in its triangle");
            let (x, y) = (
                self.points[tri[(k + 1) % 3] as usize],
                self.points[tri[(k + 2) % 3] as usize],
            );
            let n_old = (x - p0).cross(y - p0);
            let n_new = (x - p).cross(y - p);
            let len = (y - x).length();
            let nn = n_old.length();
            nn > 0.0 && len > 0.0 && n_new.dot(n_old) / nn / len >= min_height
        })
    }

    /// Retriangulate the planar patches touched by `moved` (2D constrained
    /// Delaunay), validate the new surface and rebuild the conforming
    /// boundary tetrahedralization. On any failure the state is left as
    /// given and `None` returned: the caller reverts the points.
    pub(crate) fn rebuild(&mut self, moved: &[bool]) -> Option<Rebuilt> {
        let mut touched: Vec<u32> = Vec::new();
        for (v, &m) in moved.iter().enumerate() {
            if m {
                touched.extend(self.vert_tris[v].iter().map(|&t| self.tri_patch[t as usize]));
            }
        }
        touched.sort_unstable();
        touched.dedup();
        let mut triangles = Vec::with_capacity(self.triangles.len());
        let mut refs = Vec::with_capacity(self.triangles.len());
        let mut patches = Vec::with_capacity(self.triangles.len());
        for (t, tri) in self.triangles.iter().enumerate() {
            if touched.binary_search(&self.tri_patch[t]).is_err() {
                triangles.push(*tri);
                refs.push(self.tri_refs[t]);
                patches.push(self.tri_patch[t]);
            }
        }
        for &patch in &touched {
            let tris: Vec<usize> = (0..self.triangles.len())
                .filter(|&t| self.tri_patch[t] == patch)
                .collect();
            let r = self.tri_refs[tris[0]];
            let new = self.retriangulate(&tris)?;
            for f in new {
                triangles.push(f);
                refs.push(r);
                patches.push(patch);
            }
        }
        let surface = validate_surface(&self.points, &triangles, &refs, &self.options).ok()?;
        let mut rec = recover(&surface, &self.recovery).ok()?;
        classify_regions(&mut rec, &surface);
        let mut face_refs = HashMap::new();
        for (t, faces) in rec.subfaces.iter().enumerate() {
            for f in faces {
                let mut k = *f;
                k.sort_unstable();
                face_refs.insert(k, refs[t]);
            }
        }
        self.vert_tris = vertex_triangles(self.points.len(), &triangles);
        self.triangles = triangles;
        self.tri_refs = refs;
        self.tri_patch = patches;
        Some(Rebuilt {
            mesh: rec.delaunay.into_mesh(),
            face_refs,
        })
    }

    /// The constrained Delaunay triangulation of the vertices of the planar
    /// triangles `tris` (current positions), constrained by their boundary
    /// edges, keeping the faces inside (odd constraint-crossing parity from
    /// the outer face), oriented like the input.
    fn retriangulate(&self, tris: &[usize]) -> Option<Vec<[u32; 3]>> {
        let p = |v: u32| self.points[v as usize];
        let mut normal = DVec3::ZERO;
        let mut edges: HashMap<[u32; 2], u32> = HashMap::new();
        for &t in tris {
            let [a, b, c] = self.triangles[t];
            normal += (p(b) - p(a)).cross(p(c) - p(a));
            for (x, y) in [(a, b), (b, c), (c, a)] {
                *edges.entry([x.min(y), x.max(y)]).or_default() += 1;
            }
        }
        // Drop the dominant normal axis: exact 2D coordinates.
        let k = (0..3).max_by(|&i, &j| normal[i].abs().total_cmp(&normal[j].abs()))?;
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let flip = normal[k] < 0.0;
        let mut verts: Vec<u32> = tris.iter().flat_map(|&t| self.triangles[t]).collect();
        verts.sort_unstable();
        verts.dedup();
        let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
        let mut handle = HashMap::new();
        let mut ids: Vec<u32> = Vec::new();
        for &v in &verts {
            let q = p(v);
            let h = cdt.insert(Point2::new(q[i], q[j])).ok()?;
            if h.index() < ids.len() {
                return None; // coincident in the plane
            }
            ids.push(v);
            handle.insert(v, h);
        }
        let mut boundary: Vec<[u32; 2]> = edges.iter().filter(|(_, &n)| n == 1).map(|(e, _)| *e).collect();
        boundary.sort_unstable();
        for e in &boundary {
            cdt.add_constraint(handle[&e[0]], handle[&e[1]]);
        }
        // 0-1 BFS over faces: depth = constraint edges crossed from outside.
        let nf = cdt.num_all_faces();
        let mut nbrs: Vec<Vec<(usize, u32)>> = vec![Vec::new(); nf];
        for e in cdt.directed_edges() {
            let w = u32::from(cdt.is_constraint_edge(e.as_undirected().fix()));
            nbrs[e.face().fix().index()].push((e.rev().face().fix().index(), w));
        }
        let mut depth = vec![u32::MAX; nf];
        let outer = cdt.outer_face().fix().index();
        depth[outer] = 0;
        let mut queue = VecDeque::from([outer]);
        while let Some(f) = queue.pop_front() {
            let d = depth[f];
            for &(n, w) in &nbrs[f] {
                if d + w < depth[n] {
                    depth[n] = d + w;
                    if w == 0 {
                        queue.push_front(n);
                    } else {
                        queue.push_back(n);
                    }
                }
            }
        }
        let mut out = Vec::new();
        for f in cdt.inner_faces() {
            if depth[f.fix().index()] % 2 == 1 {
                let [a, b, c] = f.vertices().map(|v| ids[v.fix().index()]);
                out.push(if flip { [a, c, b] } else { [a, b, c] });
            }
        }
        // The area must be unchanged (the patch polygon is the same).
        let area = |t: &[u32; 3]| (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).length();
        let before: f64 = tris.iter().map(|&t| area(&self.triangles[t])).sum();
        let after: f64 = out.iter().map(area).sum();
        ((after - before).abs() <= 1e-9 * before).then_some(out)
    }

    /// Undo moves: restore the points of `moved` vertices from `old`.
    pub(crate) fn revert(&mut self, old: &[DVec3]) {
        self.points.copy_from_slice(old);
    }
}

fn vertex_triangles(n: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut out = vec![Vec::new(); n];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            out[v as usize].push(t as u32);
        }
    }
    out
}
