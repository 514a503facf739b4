//! Flat tetrahedra that the flips and the smoothing leave, split by a new
//! interior vertex.
//!
//! A tetrahedron whose four vertices are on the surface and nearly coplanar
//! cannot be fixed by moving interior vertices (it has none), and flips
//! cannot remove it when every flip around it is blocked by the surface.
//! The new-user trial's 10 x 1 x 0.05 slab at `--size 0.05` (one element
//! through the thickness) ended with one of volume 6.6e-20: two vertices
//! on the top face and two on the bottom one, in a vertical plane. A vertex
//! at its centroid, in the middle of the thickness, sees the faces around
//! it (the conflict region is filled only when its star is valid:
//! [`Delaunay::from_valid_mesh`]), and the smoothing then moves it.
//!
//! Each try is kept only when the new vertex's star is better than the
//! tetrahedron it replaces; otherwise the mesh is restored.

use cvdt_delaunay3d::{Delaunay, Inserted};
use cvdt_predicates::{orient3d, Sign};
use cvdt_quality::quality;
use cvdt_tetmesh::{edge_key, TetFace, TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;

/// The tetrahedra of a region with `Q` below this are tried.
pub const FLAT_Q: f64 = 0.1;

/// And those of four surface vertices with a dihedral angle below this
/// (degrees). The new-user trial's L-bracket at `--size 0.1` kept one of
/// 7.9° (Q 0.125) across a convex edge: split, 17.8° and Q_min 0.370.
pub const SLIVER_DEG: f64 = 10.0;

/// At most this many tries (each costs a copy of the mesh).
const MAX_TRIES: usize = 200;

fn points(mesh: &TetMesh, t: TetId) -> [DVec3; 4] {
    mesh.tet(t).map(|v| mesh.point(v))
}

/// Split the domain tetrahedra with `Q` under [`FLAT_Q`] or four surface
/// vertices and an angle under [`SLIVER_DEG`], worst first, by a
/// vertex at their centroid, where the new vertex's star is valid and its
/// worst `Q` is above the tetrahedron's. Returns the vertices added.
pub fn split_flat(mesh: &mut TetMesh) -> usize {
    let mut bad: Vec<(f64, TetId)> = mesh
        .finite_tets()
        .filter(|&t| mesh.region(t) != EXTERIOR)
        .map(|t| (quality(&points(mesh, t)), t))
        .filter(|&(q, t)| q < FLAT_Q || surface_sliver(mesh, t))
        .collect();
    if bad.is_empty() {
        return 0;
    }
    bad.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1 .0.cmp(&b.1 .0)));
    // The tetrahedra by their vertices: the ids change as points go in.
    let wanted: Vec<[VertId; 4]> = bad.iter().take(MAX_TRIES).map(|&(_, t)| mesh.tet(t)).collect();
    let mut d = Delaunay::from_valid_mesh(std::mem::take(mesh));
    let mut added = 0;
    for verts in wanted {
        let Some(t) = find_around(d.mesh(), verts) else {
            continue;
        };
        let p = points(d.mesh(), t);
        let q = quality(&p);
        let c = (p[0] + p[1] + p[2] + p[3]) / 4.0;
        let before = d.mesh().clone();
        let kept = match d.insert(c, VertKind::Interior, t) {
            Ok(Inserted::New(v)) => star_quality(d.mesh(), v) > q,
            _ => false,
        };
        if kept {
            added += 1;
        } else {
            d = Delaunay::from_valid_mesh(before);
        }
    }
    *mesh = d.into_mesh();
    added
}

/// The worst `Q` of the tetrahedra around `v`.
fn star_quality(mesh: &TetMesh, v: VertId) -> f64 {
    let mut star = Vec::new();
    mesh.tets_around_vertex(v, &mut star);
    star.iter()
        .map(|&t| quality(&points(mesh, t)))
        .fold(f64::INFINITY, f64::min)
}

/// All four vertices on the surface and a dihedral angle under
/// [`SLIVER_DEG`]: no interior vertex moves it (what `cvdt mesh` warns
/// about).
fn surface_sliver(mesh: &TetMesh, t: TetId) -> bool {
    let v = mesh.tet(t);
    if v.iter()
        .any(|&w| w.is_infinite() || mesh.vert_kind(w) == VertKind::Interior)
    {
        return false;
    }
    cvdt_quality::dihedral_range(&points(mesh, t)).0.to_degrees() < SLIVER_DEG
}

/// Tetrahedra under this `Q` are poor for [`split_poor`], whatever their
/// angles: the paper's well-shaped bound (§6).
pub const POOR_Q: f64 = 0.4;

/// The share of a mesh's vertex count one [`split_poor`] adds at most, so
/// that a mesh much coarser than its surface (where most tetrahedra are
/// poor) is not refined far past the size asked for: the snapshot tests'
/// paper3 at a constant size of 0.2 (ten times its spheres' surface edges,
/// three Lloyd iterations) went from 3114 to 6385 vertices in two rounds
/// without it (mean Q 0.259 -> 0.542), to 3767 with it (0.356); the paper
/// cases' first rounds add 9.7% (paper3) and under 1% (paper2).
pub const POOR_SHARE: f64 = 0.1;

/// The poor tetrahedra: `Q` under [`POOR_Q`] or a dihedral angle outside
/// `[bounds.min_deg, bounds.max_deg]`, worst angle score first, each given
/// the best of a few candidate vertices: its centroid, its circumcentre,
/// the midpoint of each edge with an interior end, and the apex of the
/// regular tetrahedron over each face, on the tetrahedron's side. A
/// candidate's cavity is local ([`local_cavity`]), not its conflict region:
/// in a region bounded by a sphere's mesh the tetrahedra of four surface
/// vertices all have about that sphere for circumsphere, and the conflict
/// region of a point inside is most of the region. A candidate counts when
/// its cavity holds the tetrahedron and its star scores
/// ([`cvdt_flips::angle_score`]) above the cavity's worst, with a worst Q of
/// at least the smaller of the cavity's and `bounds.q_floor`; the best
/// counting one is inserted. So every insertion strictly raises the worst
/// score of the tetrahedra it replaces, the mesh stays valid, the
/// constrained faces and every region's volume are kept. At most
/// [`POOR_SHARE`] of the mesh's vertex count is added (the worst
/// tetrahedra first). Returns the vertices added (new interior vertices,
/// in insertion order).
pub fn split_poor(mesh: &mut TetMesh, bounds: &cvdt_flips::AngleConfig) -> Vec<VertId> {
    let max_new = ((mesh.num_points() as f64 * POOR_SHARE) as usize).max(1);
    let (lo, hi) = (bounds.min_deg.to_radians(), bounds.max_deg.to_radians());
    let mut poor: Vec<(f64, TetId)> = mesh
        .finite_tets()
        .filter(|&t| mesh.region(t) != EXTERIOR)
        .filter_map(|t| {
            let p = points(mesh, t);
            let (q, a, b) = cvdt_quality::quality_and_dihedral_range(&p);
            (q < POOR_Q || a < lo || b > hi).then(|| (cvdt_flips::angle_score(&p), t))
        })
        .collect();
    poor.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1 .0.cmp(&b.1 .0)));
    let wanted: Vec<[VertId; 4]> = poor.iter().map(|&(_, t)| mesh.tet(t)).collect();
    let mut added = Vec::new();
    let mut scratch = StarScratch::default();
    for verts in wanted {
        if added.len() >= max_new {
            break;
        }
        // The tetrahedron may be gone: a cavity took it.
        let Some(t) = find_around(mesh, verts) else {
            continue;
        };
        let p = points(mesh, t);
        let v = mesh.tet(t);
        let mut cands = vec![(p[0] + p[1] + p[2] + p[3]) / 4.0];
        cands.extend(cvdt_quality::tet::circumcentre(&p));
        // The midpoint of an edge between two surface vertices may be on
        // the surface (its star is then refused); tried, they gave paper2
        // 23.3 deg instead of 20.9 but Q_min 0.377 instead of 0.402.
        for [i, j] in cvdt_flips::TET_EDGES {
            if mesh.vert_kind(v[i]) == VertKind::Interior || mesh.vert_kind(v[j]) == VertKind::Interior {
                cands.push((p[i] + p[j]) / 2.0);
            }
        }
        for i in 0..4 {
            let f = mesh.face_verts(t, i).map(|v| mesh.point(v));
            let n = (f[1] - f[0]).cross(f[2] - f[0]).normalize();
            let len = ((f[1] - f[0]).length() + (f[2] - f[1]).length() + (f[0] - f[2]).length()) / 3.0;
            // Face i turns counter-clockwise seen from vertex i, so n
            // points into the tetrahedron's side.
            cands.push((f[0] + f[1] + f[2]) / 3.0 + n * len * (2.0f64 / 3.0).sqrt());
        }
        let mut best: Option<(f64, usize, Vec<TetId>)> = None;
        for (k, &c) in cands.iter().enumerate() {
            if !c.is_finite() {
                continue;
            }
            let Some((cavity, star)) = local_cavity(mesh, t, c, &mut scratch) else {
                continue;
            };
            let (s_min, q_min) = (star.score, star.q);
            // Not better than the best so far: the cavity's scores need
            // not be measured.
            if best.as_ref().is_some_and(|b| !beats(s_min, b.0)) {
                continue;
            }
            let (old_s, old_q) = cavity
                .iter()
                .map(|&x| cvdt_flips::angle_score_and_quality(&points(mesh, x)))
                .fold((f64::INFINITY, f64::INFINITY), |a, b| {
                    (a.0.min(b.0), a.1.min(b.1))
                });
            if s_min > old_s
                && q_min >= old_q.min(bounds.q_floor)
                && best.as_ref().is_none_or(|b| s_min > b.0)
            {
                best = Some((s_min, k, cavity));
            }
        }
        if let Some((_, k, cavity)) = best {
            added.push(fill_star(mesh, &cavity, cands[k]));
        }
    }
    added
}

/// The live tetrahedron with these vertices, found around its first vertex.
fn find_around(mesh: &TetMesh, verts: [VertId; 4]) -> Option<TetId> {
    let mut star = Vec::new();
    mesh.tets_around_vertex(verts[0], &mut star);
    let mut key = verts;
    key.sort_unstable();
    star.into_iter().find(|&t| {
        let mut k = mesh.tet(t);
        k.sort_unstable();
        k == key
    })
}

/// Largest cavity [`local_cavity`] builds.
const MAX_CAVITY: usize = 32;

/// The star of a point over a cavity's boundary faces.
#[derive(Clone, Copy)]
struct Star {
    /// Worst angle score of the new tetrahedra.
    score: f64,
    /// Their worst Q.
    q: f64,
    /// The cavity face under the worst one (cavity tetrahedron, local face).
    worst: (TetId, usize),
}

/// A cavity for a new vertex at `c` that removes `t`, with its star: the
/// tetrahedron holding `c` and `t`, grown across each boundary face `c`
/// does not see strictly (exact `orient3d`) until the star is valid, then,
/// while that raises the star's worst angle score, across the face under
/// its worst new tetrahedron. Only unconstrained faces between tetrahedra
/// of `t`'s region are crossed. `None` when `c` is outside the region or
/// the star cannot be made valid within [`MAX_CAVITY`] tetrahedra.
fn local_cavity(mesh: &TetMesh, t: TetId, c: DVec3, scratch: &mut StarScratch) -> Option<(Vec<TetId>, Star)> {
    let region = mesh.region(t);
    let start = match cvdt_delaunay3d::locate(mesh, c, t) {
        cvdt_delaunay3d::Location::Inside(x) if mesh.region(x) == region => x,
        _ => return None,
    };
    let cp = c.to_array();
    let open = |x: TetId, i: usize| {
        let n = mesh.adj(x, i).tet();
        (!mesh.is_constrained(x, i) && n != TetId::NONE && !mesh.is_hull(n) && mesh.region(n) == region)
            .then_some(n)
    };
    // Grow `tets` until every boundary face is strictly visible from c
    // (tetrahedra are only appended), checking from `tets[k]` on: a face
    // seen strictly stays seen and a face inside stays inside, so the
    // tetrahedra before `k`, checked already, need no second look.
    let repair = |tets: &mut Vec<TetId>, mut k: usize| -> Option<()> {
        while k < tets.len() {
            let x = tets[k];
            let hidden = (0..4).find(|&i| {
                if tets.contains(&mesh.adj(x, i).tet()) {
                    return false;
                }
                let f = mesh.face_verts(x, i);
                orient3d(mesh.p(f[0]), mesh.p(f[1]), mesh.p(f[2]), &cp) != Sign::Positive
            });
            match hidden {
                None => k += 1,
                Some(i) => {
                    let n = open(x, i)?;
                    if tets.len() >= MAX_CAVITY {
                        return None;
                    }
                    // `x` again: it may have another hidden face.
                    tets.push(n);
                }
            }
        }
        Some(())
    };
    let mut tets = vec![start];
    if t != start {
        tets.push(t);
    }
    repair(&mut tets, 0)?;
    // The score and Q of the new tetrahedron over each cavity face met so
    // far: the growth steps share most faces.
    scratch.scores.clear();
    let mut star = star_eval(mesh, &tets, c, scratch, None)?;
    loop {
        let (x, i) = star.worst;
        let Some(n) = open(x, i) else { break };
        let len = tets.len();
        tets.push(n);
        // A grown star counts only when valid and better.
        let grown =
            repair(&mut tets, len).and_then(|()| star_eval(mesh, &tets, c, scratch, Some(star.score)));
        match grown {
            Some(g) => star = g,
            None => {
                tets.truncate(len);
                break;
            }
        }
    }
    Some((tets, star))
}

/// The star of `c` over the boundary faces of `cavity`, or `None` when it
/// would not be a valid star: a face inside the cavity is constrained, a
/// cavity vertex is on no boundary face, or a boundary edge is not on
/// exactly two boundary faces. (Strict visibility of every boundary face is
/// [`local_cavity`]'s part.)
/// `scratch.scores` keeps the score and Q of the new tetrahedron over each
/// face (cavity tetrahedron, local face) for the next calls with the same
/// `c`. With `above`, also `None` when the star's worst score is not above it
/// (then its validity, the sorts below, is not checked).
fn star_eval(
    mesh: &TetMesh,
    cavity: &[TetId],
    c: DVec3,
    scratch: &mut StarScratch,
    above: Option<f64>,
) -> Option<Star> {
    let StarScratch {
        scores,
        edges,
        on_boundary,
        all,
    } = scratch;
    edges.clear();
    on_boundary.clear();
    all.clear();
    let mut star = Star {
        score: f64::INFINITY,
        q: f64::INFINITY,
        worst: (TetId::NONE, 0),
    };
    for &x in cavity {
        all.extend(mesh.tet(x));
        for i in 0..4 {
            if cavity.contains(&mesh.adj(x, i).tet()) {
                if mesh.is_constrained(x, i) {
                    return None;
                }
                continue;
            }
            let f = mesh.face_verts(x, i);
            for j in 0..3 {
                let (a, b) = (f[j], f[(j + 1) % 3]);
                // One key: a single comparison in the sort.
                edges.push(edge_key(a, b));
            }
            on_boundary.extend(f);
            let (s, q) = match scores.iter().find(|e| e.0 == x && e.1 == i) {
                Some(e) => (e.2, e.3),
                None => {
                    let p = [mesh.point(f[0]), mesh.point(f[1]), mesh.point(f[2]), c];
                    let (s, q) = cvdt_flips::angle_score_and_quality(&p);
                    scores.push((x, i, s, q));
                    (s, q)
                }
            };
            if s < star.score {
                star.score = s;
                star.worst = (x, i);
            }
            star.q = star.q.min(q);
        }
    }
    if above.is_some_and(|a| !beats(star.score, a)) {
        return None;
    }
    edges.sort_unstable();
    on_boundary.sort_unstable();
    all.sort_unstable();
    // Every boundary edge exactly twice.
    let paired = edges.chunks(2).all(|e| e.len() == 2 && e[0] == e[1])
        && edges.windows(3).all(|w| !(w[0] == w[1] && w[1] == w[2]));
    on_boundary.dedup();
    all.dedup();
    (paired && on_boundary == all).then_some(star)
}

/// `a > b`: false when either is NaN, as the acceptance tests compare.
fn beats(a: f64, b: f64) -> bool {
    a > b
}

/// Buffers of [`local_cavity`] and [`star_eval`], reused across candidates.
#[derive(Default)]
struct StarScratch {
    /// Per candidate: (cavity tetrahedron, local face, score, Q) of the new
    /// tetrahedron over each face met.
    scores: Vec<(TetId, usize, f64, f64)>,
    /// Boundary edges, as sorted vertex pairs packed in one key.
    edges: Vec<u64>,
    on_boundary: Vec<VertId>,
    all: Vec<VertId>,
}

/// Replace `cavity` (checked by [`local_cavity`] and [`star_eval`]) by the
/// star of a new interior vertex at `c`.
fn fill_star(mesh: &mut TetMesh, cavity: &[TetId], c: DVec3) -> VertId {
    let region = mesh.region(cavity[0]);
    let mut faces = Vec::new();
    for &x in cavity {
        for i in 0..4 {
            let n = mesh.adj(x, i);
            if !cavity.contains(&n.tet()) {
                faces.push((mesh.face_verts(x, i), n, mesh.is_constrained(x, i)));
            }
        }
    }
    for &x in cavity {
        mesh.free_tet(x);
    }
    let v = mesh.push_point(c, VertKind::Interior);
    let mut open: std::collections::BTreeMap<(VertId, VertId), TetFace> = Default::default();
    for (f, outside, constrained) in faces {
        let t = mesh.alloc_tet([f[0], f[1], f[2], v]);
        mesh.set_region(t, region);
        // Face 3 of [a, b, c, v] is (a, b, c), the cavity's boundary face.
        if outside == TetFace::NONE {
            mesh.set_adj_one(t, 3, TetFace::NONE);
        } else {
            mesh.link(TetFace::new(t, 3), outside);
        }
        mesh.set_constraint_bits(t, u8::from(constrained) << 3);
        // Face i < 3 holds v and the edge of (a, b, c) without vertex i.
        for i in 0..3 {
            let (a, b) = (f[(i + 1) % 3], f[(i + 2) % 3]);
            let key = (a.min(b), a.max(b));
            match open.remove(&key) {
                Some(other) => mesh.link(TetFace::new(t, i), other),
                None => {
                    open.insert(key, TetFace::new(t, i));
                }
            }
        }
        for w in [f[0], f[1], f[2], v] {
            mesh.set_vert_tet(w, t);
        }
    }
    debug_assert!(open.is_empty());
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{local_after_ccvdt, run, Config, Input, SizingSpec, Stage};
    use cvdt_tetmesh::CheckOptions;

    /// Tetrahedra out of [25°, 150°], the worst angle score and Q, the
    /// volume of each region, and the constrained faces (sorted).
    fn measure(m: &TetMesh) -> (usize, f64, f64, Vec<f64>, Vec<[VertId; 3]>) {
        let (mut out, mut score, mut q) = (0, f64::INFINITY, f64::INFINITY);
        let mut volumes = Vec::new();
        let mut faces = Vec::new();
        for t in m.domain_tets() {
            let p = points(m, t);
            let (s, qt) = cvdt_flips::angle_score_and_quality(&p);
            let (lo, hi) = cvdt_quality::dihedral_range(&p);
            out += usize::from(lo < 25f64.to_radians() || hi > 150f64.to_radians());
            score = score.min(s);
            q = q.min(qt);
            let r = m.region(t) as usize;
            if volumes.len() <= r {
                volumes.resize(r + 1, 0.0);
            }
            volumes[r] += m.volume(t);
            for i in 0..4 {
                if m.is_constrained(t, i) {
                    let mut f = m.face_verts(t, i);
                    f.sort_unstable();
                    faces.push(f);
                }
            }
        }
        faces.sort_unstable();
        faces.dedup();
        (out, score, q, volumes, faces)
    }

    /// A ball with a ball inclusion, its surface kept at about half the
    /// size asked for: the inclusion gets few interior vertices, and the
    /// local stage leaves tetrahedra out of the angle bounds between them
    /// and its surface. The insertion rounds leave fewer, raise the worst
    /// angle score, keep Q_min (above the floor), the mesh valid, every
    /// region's volume and the constrained faces.
    #[test]
    fn insertion_rounds_bring_tetrahedra_into_the_angle_bounds() {
        let (points, triangles) = cvdt_test_support::nested_spheres(3);
        let input = Input {
            tri_refs: vec![1; triangles.len()],
            points,
            triangles,
            point_sizes: None,
            faces: None,
        };
        let config = Config {
            sizing: Some(SizingSpec::Constant(0.2)),
            surface_refine: None,
            until: Stage::Ccvdt,
            ..Config::default()
        };
        let outcome = run(&input, &config, &mut |_| {}).unwrap();
        let ccvdt = &outcome.stages.last().unwrap().1.mesh;
        let mut without = ccvdt.clone();
        let none = local_after_ccvdt(
            &mut without,
            &outcome.face_refs,
            &Config {
                split_poor: 0,
                ..config.clone()
            },
        );
        assert_eq!(none.poor_split, 0);
        let mut with = ccvdt.clone();
        let done = local_after_ccvdt(&mut with, &outcome.face_refs, &config);
        with.check(CheckOptions::closed()).unwrap();
        let (out0, score0, q0, vol0, faces0) = measure(&without);
        let (out1, score1, q1, vol1, faces1) = measure(&with);
        assert!(done.poor_split > 0, "nothing inserted");
        assert_eq!(with.num_points(), without.num_points() + done.poor_split);
        assert!(out1 < out0, "{out0} -> {out1} out of bounds");
        assert!(score1 > score0, "worst angle score {score0} -> {score1}");
        assert!(q1 >= q0.min(0.3), "Q_min {q0} -> {q1}");
        assert_eq!(vol0.len(), vol1.len());
        for (a, b) in vol0.iter().zip(&vol1) {
            assert!(
                (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                "region volume {a} -> {b}"
            );
        }
        assert_eq!(faces0, faces1, "the constrained faces changed");
        let angles = done.angles.unwrap();
        assert_eq!(angles.out_after, out1);
    }

    /// Random points in a cube, two regions split by the plane x = 0.5
    /// (their shared faces constrained, as recovered surfaces are): every
    /// insertion keeps the mesh valid, each region's volume, the
    /// constrained faces, and never lowers the worst angle score of the
    /// domain nor its worst Q below the floor (a Delaunay mesh of random
    /// points is full of slivers: 1105 tetrahedra out of bounds for seed 3).
    #[test]
    fn random_insertions_keep_every_invariant() {
        for seed in [3, 11] {
            let pts = cvdt_test_support::random_points(400, seed, DVec3::ZERO, DVec3::ONE);
            let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
            let finite: Vec<TetId> = mesh.finite_tets().collect();
            for &t in &finite {
                let c = points(&mesh, t).iter().sum::<DVec3>() / 4.0;
                mesh.set_region(t, if c.x < 0.5 { 1 } else { 2 });
            }
            for &t in &finite {
                for i in 0..4 {
                    let n = mesh.adj(t, i).tet();
                    if !mesh.is_hull(n) && mesh.region(n) != mesh.region(t) {
                        mesh.set_constrained(t, i, true);
                    }
                }
            }
            mesh.check(CheckOptions::closed()).unwrap();
            let bounds = cvdt_flips::AngleConfig::default();
            let (out0, score0, q0, vol0, faces0) = measure(&mesh);
            let n0 = mesh.num_points();
            let added = split_poor(&mut mesh, &bounds);
            mesh.check(CheckOptions::closed()).unwrap();
            let (out1, score1, q1, vol1, faces1) = measure(&mesh);
            assert!(
                !added.is_empty(),
                "seed {seed}: nothing inserted ({out0} out of bounds)"
            );
            assert!(added.len() <= (n0 as f64 * POOR_SHARE) as usize);
            assert_eq!(mesh.num_points(), n0 + added.len());
            assert!(added.iter().all(|&v| mesh.vert_kind(v) == VertKind::Interior));
            assert!(score1 >= score0, "seed {seed}: worst score {score0} -> {score1}");
            assert!(q1 >= q0.min(0.3), "seed {seed}: Q_min {q0} -> {q1}");
            for (a, b) in vol0.iter().zip(&vol1) {
                assert!(
                    (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                    "seed {seed}: volume {a} -> {b}"
                );
            }
            assert_eq!(faces0, faces1, "seed {seed}: constrained faces changed");
            // Not an invariant: a star better than the worst tetrahedron
            // it replaces can hold more than one out of bounds.
            let _ = (out0, out1);
        }
    }
}
