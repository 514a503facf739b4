//! Conforming boundary tetrahedralization (Du–Wang 2003 §2.1): the Delaunay
//! tetrahedralization of the surface points, then recovery of every missing
//! surface edge and triangle by Steiner points on the surface, until each
//! input triangle is exactly a union of mesh faces.
//!
//! The method is conforming Delaunay refinement of the surface (edge and
//! face splitting, the paper's refs [12, 13]; see also Murphy–Mount–Gable
//! 2001 and Cohen-Steiner–Colin de Verdière–Yvinec 2002):
//! 1. a subsegment (piece of an input edge) that is not a mesh edge is split
//!    at its midpoint;
//! 2. once every subsegment of an input triangle is present, the points on the
//!    triangle are triangulated in its plane (2D constrained Delaunay, spade);
//!    a 2D triangle that is not a mesh face gets its circumcentre inserted,
//!    unless that point encroaches a subsegment of the triangle (lies in its
//!    diametral circle) or falls outside the triangle, in which case that
//!    subsegment is split instead.
//!
//! The mesh stays exactly Delaunay throughout (every insertion is a
//! Bowyer–Watson insertion), so the result passes the Delaunay check and its
//! surface faces are Delaunay faces. Flips are not used: with Delaunay
//! faces the constrained marks need no non-Delaunay faces.
//!
//! # Why there is no flip stage (measured)
//!
//! The paper recovers by flips first (§2.1, refs [10, 11]). A flip that
//! recovers an edge which is not Delaunay leaves unconstrained faces that
//! are not locally Delaunay, and `cvdt-delaunay3d` fills a cavity that
//! touches no constrained face without any star check (sound only if every
//! unconstrained face is locally Delaunay). So a flip stage is sound only if
//! it ends in a constrained Delaunay tetrahedralization (CDT). A prototype
//! did exactly that (branch `recover-flips-prototype`, not merged):
//! - on a copy of the mesh, 2-3 flips (or 3-2 flips of one of its edges) of
//!   the face that a missing subsegment crosses next to one of its ends,
//!   each cutting the number of faces the subsegment crosses; then 3-2 and
//!   4-4 flips of edges that cross a missing subface, and 2-3 flips that
//!   shorten their rings, all planned by `cvdt-flips` with exact `orient3d`;
//!   recovered faces marked constrained and required edges never removed;
//! - then a constrained Delaunay pass: 2-3 / 3-2 flips of unconstrained
//!   faces that fail the kernel's perturbed in-sphere test (each one lowers
//!   the lifted triangulation, so the pass ends), plus 4-4 flips to a
//!   locally Delaunay octahedron;
//! - the copy was accepted only if every required face was present and it
//!   passed `check(CheckOptions::delaunay())`; otherwise Steiner points went
//!   on the failures in the Delaunay mesh, as here, and a new trial ran.
//!
//! The flips recover almost everything, but the Delaunay pass then gets
//! stuck on every fixture that has something missing. Per round, missing
//! subsegments / subfaces of the Delaunay mesh, and the faces left not
//! locally Delaunay with no legal flip:
//! - `paper3_inclusions`: 11 / 21 (two edges not recoverable by flips),
//!   then 9 / 17 all recovered by 14 flips, 10 faces stuck; then 5 / 10 by 6
//!   flips, 5 stuck; Steiner points 17 with or without the stage;
//! - `shell`: 5 / 10 (one edge not recoverable), then 4 / 8 by 4 flips,
//!   4 stuck; 8 Steiner points either way;
//! - test-support `torus(1, 0.35, 48, 16)`: 42 edges recovered by flips, 45
//!   faces stuck; 54 either way. `uv_sphere(16, 32)`: 9, 7, then 1 stuck;
//!   18 either way. `box_with_cavity`, `plate_with_holes`, `slivery_box`:
//!   most missing edges not recoverable by flips; 512, 61, 5976 either way;
//! - `thin_walled_box(8)`: the third trial succeeds (95 recovery flips, 5
//!   Delaunay flips, exact checks pass): 1097 → 949 Steiner points;
//! - `paper1_cube`, `paper2_cylinders`, fixture `torus`, `nested_spheres`,
//!   `icosphere`: nothing is missing, 0 either way.
//!
//! Every stuck face has an edge on a recovered input triangle (all of them,
//! on every input); on `paper3_inclusions` and `shell` its other edges have
//! four tetrahedra around them: the 2-3 flip is not convex, no 3-2 exists,
//! no 4-4 gives a locally Delaunay octahedron, and the constrained edge may
//! not be removed. The recovered edges (e.g. the reflex edges of the nearly
//! cospherical sphere meshes of `paper3_inclusions`) are not constrained
//! Delaunay with the surface points alone; a Steiner point on them is what
//! makes them Delaunay. Meanwhile the trials doubled the recovery time of
//! `paper3_inclusions` (214 → 476 ms, release, shared 2-core machine,
//! `cargo run --release -p cvdt-boundary-recovery --example probe --
//! fixtures/paper3_inclusions.mesh`), against the 0.5 s budget for
//! the whole initial mesh, and a mesh recovered by flips is no longer
//! Delaunay across its constrained faces, so refinement and Lloyd's rebuilds
//! lose the kernel's fully-Delaunay fast path. Possible ways on: flip
//! sequences that are not lowering (no termination argument; a budget), or
//! a kernel mode that checks every star so that a valid, non-Delaunay
//! boundary mesh may be used (a `cvdt-delaunay3d` change).

use crate::surface::Surface;
use cvdt_delaunay3d::{Delaunay, Inserted};
use cvdt_tetmesh::{TetFace, TetId, TetMesh, VertId, VertKind};
use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::HashMap;

/// Where a mesh vertex lies on the input surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnSurface {
    /// An input vertex.
    Vertex,
    /// A Steiner point inside input edge `edge` (index into [`Recovered::edges`]).
    Edge(u32),
    /// A Steiner point inside input triangle `tri`.
    Triangle(u32),
}

/// Options of the recovery.
#[derive(Clone, Debug, PartialEq)]
pub struct RecoveryOptions {
    /// Give up after this many rounds of splitting.
    pub max_rounds: usize,
    /// Give up after this many Steiner points per input vertex.
    pub max_steiner_ratio: f64,
}

impl Default for RecoveryOptions {
    fn default() -> Self {
        RecoveryOptions {
            max_rounds: 200,
            max_steiner_ratio: 50.0,
        }
    }
}

/// Why the recovery failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RecoveryError {
    /// The surface points do not span 3D (or other kernel errors).
    #[error("Delaunay tetrahedralization of the surface points failed: {0}")]
    Delaunay(#[from] cvdt_delaunay3d::Error),
    /// Splitting did not converge (typically very sharp input angles).
    #[error("boundary recovery did not converge after {rounds} rounds and {steiner} Steiner points; input triangle {triangle} (vertices {verts:?}) is still missing")]
    NotConverged {
        /// Rounds done.
        rounds: usize,
        /// Steiner points inserted.
        steiner: usize,
        /// A triangle still missing.
        triangle: u32,
        /// Its vertices.
        verts: [u32; 3],
    },
    /// A Steiner point coincided with an existing vertex (features closer
    /// than the floating-point resolution).
    #[error("a Steiner point at {point:?} on input triangle {triangle} coincides with vertex {vertex}")]
    Coincident {
        /// The point.
        point: [f64; 3],
        /// The triangle.
        triangle: u32,
        /// The vertex it equals.
        vertex: u32,
    },
}

/// The conforming boundary tetrahedralization.
#[derive(Clone, Debug)]
pub struct Recovered {
    /// The Delaunay kernel holding the mesh: vertices `0..n` are the
    /// surface points, then Steiner points. Constrained faces are marked.
    pub delaunay: Delaunay,
    /// Input edges (sorted vertex pairs).
    pub edges: Vec<[u32; 2]>,
    /// For every mesh vertex, where it lies on the surface.
    pub on_surface: Vec<OnSurface>,
    /// For every input triangle, the mesh faces that tile it, oriented like
    /// the input triangle.
    pub subfaces: Vec<Vec<[VertId; 3]>>,
    /// Steiner points inserted on edges and inside triangles.
    pub steiner_edge: usize,
    /// Steiner points inserted inside triangles.
    pub steiner_face: usize,
    /// Rounds of splitting needed.
    pub rounds: usize,
}

struct State<'a> {
    surface: &'a Surface,
    d: Delaunay,
    edges: Vec<[u32; 2]>,
    tri_edges: Vec<[u32; 3]>,
    edge_tris: Vec<Vec<u32>>,
    /// Steiner vertices inside each input edge.
    edge_points: Vec<Vec<VertId>>,
    /// Steiner vertices inside each input triangle.
    tri_points: Vec<Vec<VertId>>,
    on_surface: Vec<OnSurface>,
    scratch: Vec<TetId>,
    steiner_edge: usize,
    steiner_face: usize,
    /// Give up beyond this many Steiner points.
    limit: usize,
}

/// Recover every triangle of `surface` in the Delaunay tetrahedralization of
/// its points (plus Steiner points). Every vertex gets kind `kinds[v]` if
/// given (Steiner points get the kind of their edge or triangle's patch,
/// [`VertKind::Fixed`] by default).
pub fn recover(surface: &Surface, opts: &RecoveryOptions) -> Result<Recovered, RecoveryError> {
    let points = surface.points();
    let tris = surface.triangles();
    let (mesh, _report) = Delaunay::from_points(points)?;
    let mut mesh = mesh;
    for v in 0..points.len() {
        mesh.set_vert_kind(VertId(v as u32), VertKind::Fixed);
    }
    // Input edges.
    let mut edge_id: HashMap<[u32; 2], u32> = HashMap::new();
    let mut edges = Vec::new();
    let mut edge_tris: Vec<Vec<u32>> = Vec::new();
    let mut tri_edges = Vec::with_capacity(tris.len());
    for (t, tri) in tris.iter().enumerate() {
        let mut te = [0u32; 3];
        for k in 0..3 {
            let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
            let key = [a.min(b), a.max(b)];
            let id = *edge_id.entry(key).or_insert_with(|| {
                edges.push(key);
                edge_tris.push(Vec::new());
                (edges.len() - 1) as u32
            });
            edge_tris[id as usize].push(t as u32);
            // te[k]: the edge opposite corner k.
            te[k] = id;
        }
        tri_edges.push(te);
    }
    let n_edges = edges.len();
    let mut st = State {
        surface,
        d: Delaunay::from_mesh(mesh),
        edges,
        tri_edges,
        edge_tris,
        edge_points: vec![Vec::new(); n_edges],
        tri_points: vec![Vec::new(); tris.len()],
        on_surface: vec![OnSurface::Vertex; points.len()],
        scratch: Vec::new(),
        steiner_edge: 0,
        steiner_face: 0,
        limit: (opts.max_steiner_ratio * points.len() as f64) as usize + 100,
    };
    let limit = st.limit;
    let mut rounds = 0;
    let mut subfaces: Vec<Vec<[VertId; 3]>> = vec![Vec::new(); tris.len()];
    loop {
        rounds += 1;
        let mut changed = st.recover_edges()?;
        let mut missing_tri = None;
        for t in 0..tris.len() as u32 {
            match st.recover_triangle(t)? {
                Some(faces) => subfaces[t as usize] = faces,
                None => {
                    changed = true;
                    missing_tri.get_or_insert(t);
                }
            }
        }
        if !changed {
            break;
        }
        if rounds >= opts.max_rounds || st.steiner_edge + st.steiner_face > limit {
            let t = missing_tri.unwrap_or(0);
            return Err(RecoveryError::NotConverged {
                rounds,
                steiner: st.steiner_edge + st.steiner_face,
                triangle: t,
                verts: tris[t as usize],
            });
        }
    }
    // Mark the constrained faces.
    for faces in &subfaces {
        for f in faces {
            let tf = st.find_face(*f).expect("recovered face exists");
            st.d.mesh_mut().set_constrained(tf.tet(), tf.local(), true);
        }
    }
    Ok(Recovered {
        delaunay: st.d,
        edges: st.edges,
        on_surface: st.on_surface,
        subfaces,
        steiner_edge: st.steiner_edge,
        steiner_face: st.steiner_face,
        rounds,
    })
}

impl State<'_> {
    fn mesh(&self) -> &TetMesh {
        self.d.mesh()
    }

    /// True if the mesh has the edge `(a, b)`.
    fn has_edge(&mut self, a: VertId, b: VertId) -> bool {
        let mut scratch = std::mem::take(&mut self.scratch);
        self.d.mesh().tets_around_vertex(a, &mut scratch);
        let found = scratch.iter().any(|&t| self.d.mesh().tet(t).contains(&b));
        self.scratch = scratch;
        found
    }

    /// The face `(a, b, c)` (any order) as seen from some tetrahedron.
    fn find_face(&mut self, f: [VertId; 3]) -> Option<TetFace> {
        let mut scratch = std::mem::take(&mut self.scratch);
        self.d.mesh().tets_around_vertex(f[0], &mut scratch);
        let mesh = self.d.mesh();
        let mut out = None;
        for &t in &scratch {
            let v = mesh.tet(t);
            if v.contains(&f[1]) && v.contains(&f[2]) {
                let i = (0..4).find(|&i| !f.contains(&v[i])).expect("a fourth vertex");
                out = Some(TetFace::new(t, i));
                break;
            }
        }
        self.scratch = scratch;
        out
    }

    /// The vertices along input edge `e`, from its first to its second
    /// endpoint.
    fn edge_chain(&self, e: u32) -> Vec<VertId> {
        let [a, b] = self.edges[e as usize];
        let pa = self.mesh().point(VertId(a));
        let pb = self.mesh().point(VertId(b));
        let dir = pb - pa;
        let mut inner: Vec<(f64, VertId)> = self.edge_points[e as usize]
            .iter()
            .map(|&v| ((self.mesh().point(v) - pa).dot(dir), v))
            .collect();
        inner.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut chain = vec![VertId(a)];
        chain.extend(inner.into_iter().map(|(_, v)| v));
        chain.push(VertId(b));
        chain
    }

    /// Split every missing subsegment at its midpoint; returns true if any
    /// split happened. Repeats until every subsegment is a mesh edge.
    fn recover_edges(&mut self) -> Result<bool, RecoveryError> {
        let mut any = false;
        loop {
            let mut splits = Vec::new();
            for e in 0..self.edges.len() as u32 {
                let chain = self.edge_chain(e);
                for w in chain.windows(2) {
                    if !self.has_edge(w[0], w[1]) {
                        splits.push((e, w[0], w[1]));
                    }
                }
            }
            if splits.is_empty() {
                return Ok(any);
            }
            any = true;
            for (e, a, b) in splits {
                let m = self.split_point(e, a, b);
                self.insert_on_edge(e, m)?;
            }
            if self.steiner_edge + self.steiner_face > self.limit {
                return Ok(true);
            }
        }
    }

    /// Where to split the subsegment `(a, b)` of input edge `e`: its
    /// midpoint, except next to an endpoint of the input edge, where the
    /// split is at a power-of-two distance from that endpoint (Ruppert's
    /// and Shewchuk's concentric shells): subsegments of edges meeting at a
    /// small angle then have equal lengths around the shared vertex and stop
    /// encroaching on each other, so splitting terminates.
    fn split_point(&self, e: u32, a: VertId, b: VertId) -> DVec3 {
        let [u, w] = self.edges[e as usize];
        let (pa, pb) = (self.mesh().point(a), self.mesh().point(b));
        let a_end = a.0 == u || a.0 == w;
        let b_end = b.0 == u || b.0 == w;
        let (apex, other) = match (a_end, b_end) {
            (true, false) => (pa, pb),
            (false, true) => (pb, pa),
            _ => return (pa + pb) * 0.5,
        };
        let len = (other - apex).length();
        let shell = (len * 0.5).log2().round().exp2();
        let t = (shell / len).clamp(0.25, 0.75);
        apex + (other - apex) * t
    }

    fn insert_on_edge(&mut self, e: u32, p: DVec3) -> Result<(), RecoveryError> {
        let hint = self.mesh().vert_tet(VertId(self.edges[e as usize][0]));
        match self.d.insert(p, VertKind::Fixed, hint)? {
            Inserted::New(v) => {
                self.edge_points[e as usize].push(v);
                self.on_surface.push(OnSurface::Edge(e));
                self.steiner_edge += 1;
                Ok(())
            }
            Inserted::Duplicate(v) => Err(RecoveryError::Coincident {
                point: p.to_array(),
                triangle: self.edge_tris[e as usize][0],
                vertex: v.0,
            }),
        }
    }

    /// Check input triangle `t`; if it is tiled by mesh faces, return them.
    /// Otherwise insert a Steiner point and return None.
    fn recover_triangle(&mut self, t: u32) -> Result<Option<Vec<[VertId; 3]>>, RecoveryError> {
        let tri = self.surface.triangles()[t as usize];
        if self.edge_points_of(t).is_empty() && self.tri_points[t as usize].is_empty() {
            let f = tri.map(VertId);
            if self.find_face(f).is_some() {
                return Ok(Some(vec![f]));
            }
        }
        let frame = Frame::new(tri.map(|v| self.mesh().point(VertId(v))));
        // The boundary polygon of the triangle, corner by corner.
        let mut boundary: Vec<VertId> = Vec::new();
        for k in 0..3 {
            // Edge from corner k to corner k+1 is opposite corner k+2.
            let e = self.tri_edges[t as usize][(k + 2) % 3];
            let mut chain = self.edge_chain(e);
            if chain[0] != VertId(tri[k]) {
                chain.reverse();
            }
            boundary.extend_from_slice(&chain[..chain.len() - 1]);
        }
        let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
        let mut ids: Vec<VertId> = Vec::new();
        let mut handles = Vec::new();
        let add = |cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
                   ids: &mut Vec<VertId>,
                   v: VertId,
                   p: DVec3| {
            let q = frame.to_2d(p);
            let h = cdt.insert(Point2::new(q.x, q.y)).ok()?;
            if h.index() >= ids.len() {
                ids.resize(h.index() + 1, VertId::INFINITE);
            }
            ids[h.index()] = v;
            Some(h)
        };
        for &v in &boundary {
            let p = self.mesh().point(v);
            handles.push(add(&mut cdt, &mut ids, v, p));
        }
        for &v in &self.tri_points[t as usize] {
            let p = self.mesh().point(v);
            add(&mut cdt, &mut ids, v, p);
        }
        for k in 0..handles.len() {
            if let (Some(a), Some(b)) = (handles[k], handles[(k + 1) % handles.len()]) {
                cdt.add_constraint(a, b);
            }
        }
        // Triangles inside the boundary polygon: those whose centroid is
        // inside the input triangle in the plane, and not flat slivers of
        // three points of one input edge (rounding may put an edge's Steiner
        // point a hair outside the 2D boundary).
        let chains: Vec<Vec<VertId>> = (0..3)
            .map(|k| self.edge_chain(self.tri_edges[t as usize][k]))
            .collect();
        let mut faces = Vec::new();
        for f in cdt.inner_faces() {
            let vs = f.vertices();
            let c = vs
                .iter()
                .fold(DVec2::ZERO, |s, v| s + DVec2::new(v.position().x, v.position().y))
                / 3.0;
            if !frame.inside(c) {
                continue;
            }
            let f = vs.map(|v| ids[v.fix().index()]);
            if chains.iter().any(|ch| f.iter().all(|v| ch.contains(v))) {
                continue;
            }
            faces.push(f);
        }
        // Which are missing?
        let mut missing = None;
        for f in &faces {
            if self.find_face(*f).is_none() {
                missing = Some(*f);
                break;
            }
        }
        let Some(f) = missing else {
            return Ok(Some(faces));
        };
        // Insert the circumcentre of the missing face, or split the
        // subsegment it encroaches.
        let [a, b, c] = f.map(|v| frame.to_2d(self.mesh().point(v)));
        let cc = circumcentre_2d(a, b, c)
            .filter(|&p| frame.inside_strict(p))
            .unwrap_or((a + b + c) / 3.0);
        for k in 0..3 {
            let e = self.tri_edges[t as usize][(k + 2) % 3];
            let chain = self.edge_chain(e);
            for w in chain.windows(2) {
                let pa = frame.to_2d(self.mesh().point(w[0]));
                let pb = frame.to_2d(self.mesh().point(w[1]));
                let mid = (pa + pb) * 0.5;
                if (cc - mid).length_squared() < (pb - pa).length_squared() * 0.25 {
                    let m = self.split_point(e, w[0], w[1]);
                    self.insert_on_edge(e, m)?;
                    return Ok(None);
                }
            }
        }
        let p = frame.to_3d(cc);
        let hint = self.mesh().vert_tet(VertId(tri[0]));
        match self.d.insert(p, VertKind::Fixed, hint)? {
            Inserted::New(v) => {
                self.tri_points[t as usize].push(v);
                self.on_surface.push(OnSurface::Triangle(t));
                self.steiner_face += 1;
                Ok(None)
            }
            Inserted::Duplicate(v) => Err(RecoveryError::Coincident {
                point: p.to_array(),
                triangle: t,
                vertex: v.0,
            }),
        }
    }

    fn edge_points_of(&self, t: u32) -> Vec<VertId> {
        self.tri_edges[t as usize]
            .iter()
            .flat_map(|&e| self.edge_points[e as usize].iter().copied())
            .collect()
    }
}

/// An orthonormal frame in the plane of an input triangle: `u` along its
/// first edge, `v` in-plane, so counter-clockwise in 2D matches the
/// triangle's orientation.
struct Frame {
    o: DVec3,
    u: DVec3,
    v: DVec3,
    corners: [DVec2; 3],
}

impl Frame {
    fn new(p: [DVec3; 3]) -> Frame {
        let u = (p[1] - p[0]).normalize();
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let v = n.cross(u);
        let mut f = Frame {
            o: p[0],
            u,
            v,
            corners: [DVec2::ZERO; 3],
        };
        f.corners = p.map(|q| f.to_2d(q));
        f
    }

    fn to_2d(&self, p: DVec3) -> DVec2 {
        let d = p - self.o;
        DVec2::new(d.dot(self.u), d.dot(self.v))
    }

    fn to_3d(&self, q: DVec2) -> DVec3 {
        self.o + self.u * q.x + self.v * q.y
    }

    fn barycentric(&self, p: DVec2) -> [f64; 3] {
        let [a, b, c] = self.corners;
        let area = (b - a).perp_dot(c - a);
        [
            (b - p).perp_dot(c - p) / area,
            (c - p).perp_dot(a - p) / area,
            (a - p).perp_dot(b - p) / area,
        ]
    }

    /// Inside or within a relative 1e-9 of the boundary.
    fn inside(&self, p: DVec2) -> bool {
        self.barycentric(p).iter().all(|&l| l > -1e-9)
    }

    /// Inside with a margin of 1e-3 in barycentric terms.
    fn inside_strict(&self, p: DVec2) -> bool {
        self.barycentric(p).iter().all(|&l| l > 1e-3)
    }
}

fn circumcentre_2d(a: DVec2, b: DVec2, c: DVec2) -> Option<DVec2> {
    let (ab, ac) = (b - a, c - a);
    let d = 2.0 * ab.perp_dot(ac);
    if d == 0.0 {
        return None;
    }
    let (lb, lc) = (ab.length_squared(), ac.length_squared());
    let x = (ac.y * lb - ab.y * lc) / d;
    let y = (ab.x * lc - ac.x * lb) / d;
    let p = a + DVec2::new(x, y);
    p.is_finite().then_some(p)
}
