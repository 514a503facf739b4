//! End-to-end tests of the Delaunay kernel: exact local Delaunay property
//! through `TetMesh::check`, hull and Euler relations, uniqueness against a
//! brute-force oracle, the degenerate classes of the issue, determinism.

use cvdt_delaunay3d::{Delaunay, Error};
use cvdt_predicates::{insphere, orient3d, Sign};
use cvdt_tetmesh::{CheckOptions, TetMesh, VertId};
use glam::DVec3;
use proptest::prelude::*;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self) -> DVec3 {
        DVec3::new(self.next(), self.next(), self.next())
    }
}

/// Build, check exactly, and verify hull/Euler relations; returns the mesh.
fn build_and_check(points: &[DVec3]) -> TetMesh {
    let (mesh, report) = Delaunay::from_points(points).expect("tetrahedralization");
    mesh.check(CheckOptions::delaunay()).expect("valid Delaunay mesh");
    let n = report.inserted;
    assert_eq!(n + report.duplicates.len(), points.len());
    // Every inserted vertex is in a tetrahedron; duplicates in none.
    let used = (0..points.len() as u32).filter(|&v| mesh.vert_tet(VertId(v)) != cvdt_tetmesh::TetId::NONE);
    assert_eq!(used.count(), n);
    // Euler relation of the closed 3-sphere triangulation (with infinity):
    // V - E + F - T = 0, with F = 2T; count edges combinatorially.
    let t = mesh.num_live_tets();
    let mut edges = std::collections::HashSet::new();
    for tt in mesh.live_tets() {
        let v = mesh.tet(tt);
        for a in 0..4 {
            for b in a + 1..4 {
                edges.insert((v[a].min(v[b]), v[a].max(v[b])));
            }
        }
    }
    let vcount = n + 1;
    assert_eq!(
        vcount as i64 - edges.len() as i64 + 2 * t as i64 - t as i64,
        0,
        "Euler"
    );
    // Hull faces (finite faces of hull tets) are exactly those with all
    // other points on their inner side.
    for tt in mesh.live_tets().filter(|&tt| mesh.is_hull(tt)) {
        let k = mesh.local_index(tt, VertId::INFINITE).unwrap();
        let f = mesh.face_verts(tt, k);
        for w in 0..points.len() as u32 {
            if mesh.vert_tet(VertId(w)) == cvdt_tetmesh::TetId::NONE {
                continue;
            }
            let s = orient3d(mesh.p(f[0]), mesh.p(f[1]), mesh.p(f[2]), mesh.p(VertId(w)));
            assert_ne!(s, Sign::Positive, "point beyond a hull face");
        }
    }
    mesh
}

fn sorted_tets(mesh: &TetMesh) -> Vec<[u32; 4]> {
    let mut out: Vec<[u32; 4]> = mesh
        .finite_tets()
        .map(|t| {
            let mut v = mesh.tet(t).map(|w| w.0);
            v.sort_unstable();
            v
        })
        .collect();
    out.sort_unstable();
    out
}

/// Brute force: every quadruple whose circumsphere is empty.
fn brute_force(points: &[DVec3]) -> Vec<[u32; 4]> {
    let n = points.len();
    let p = |i: usize| points[i].to_array();
    let mut out = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    let o = orient3d(&p(a), &p(b), &p(c), &p(d));
                    if o == Sign::Zero {
                        continue;
                    }
                    let empty = (0..n).filter(|&e| e != a && e != b && e != c && e != d).all(|e| {
                        insphere(&p(a), &p(b), &p(c), &p(d), &p(e)).flip_if(o == Sign::Negative)
                            == Sign::Negative
                    });
                    if empty {
                        out.push([a as u32, b as u32, c as u32, d as u32]);
                    }
                }
            }
        }
    }
    out
}

#[test]
fn random_points_match_brute_force() {
    for seed in 1..20u64 {
        let mut rng = Rng(seed * 7919);
        let pts: Vec<DVec3> = (0..25).map(|_| rng.point()).collect();
        let mesh = build_and_check(&pts);
        assert_eq!(sorted_tets(&mesh), brute_force(&pts), "seed {seed}");
    }
}

#[test]
fn uniform_random_cube() {
    let mut rng = Rng(42);
    let pts: Vec<DVec3> = (0..20_000).map(|_| rng.point()).collect();
    let mesh = build_and_check(&pts);
    // The finite tets fill the convex hull: volumes are positive and sum to
    // the hull volume (close to 1 for many uniform points).
    let vol: f64 = mesh.finite_tets().map(|t| mesh.volume(t)).sum();
    assert!(vol > 0.99 && vol <= 1.0, "volume {vol}");
}

#[test]
fn lattice_is_massively_cospherical() {
    let n = 12;
    let mut pts = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                pts.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    let mesh = build_and_check(&pts);
    // Six times the volume is an exact integer per tet on a lattice.
    let vol6: f64 = mesh
        .finite_tets()
        .map(|t| mesh.volume(t) * 6.0)
        .map(f64::round)
        .sum();
    assert_eq!(vol6, 6.0 * ((n - 1) * (n - 1) * (n - 1)) as f64);
}

#[test]
fn points_exactly_on_a_sphere() {
    // Integer points with x^2 + y^2 + z^2 = 7^2 * 9 = 441 are exactly cospherical.
    let r2 = 441i64;
    let mut pts = Vec::new();
    for x in -21i64..=21 {
        for y in -21i64..=21 {
            let z2 = r2 - x * x - y * y;
            if z2 < 0 {
                continue;
            }
            let z = (z2 as f64).sqrt() as i64;
            if z * z == z2 {
                pts.push(DVec3::new(x as f64, y as f64, z as f64));
                if z != 0 {
                    pts.push(DVec3::new(x as f64, y as f64, -z as f64));
                }
            }
        }
    }
    assert!(pts.len() > 100);
    build_and_check(&pts);
}

#[test]
fn duplicates_are_merged_and_reported() {
    let mut rng = Rng(3);
    let mut pts: Vec<DVec3> = (0..200).map(|_| rng.point()).collect();
    pts.push(pts[10]);
    pts.push(pts[77]);
    pts.push(pts[10]);
    let (mesh, report) = Delaunay::from_points(&pts).unwrap();
    mesh.check(CheckOptions::delaunay()).unwrap();
    assert_eq!(report.inserted, 200);
    assert_eq!(
        report.duplicates,
        vec![(200, VertId(10)), (201, VertId(77)), (202, VertId(10))]
    );
}

#[test]
fn many_coplanar_points_and_clusters() {
    let mut rng = Rng(5);
    let mut pts = Vec::new();
    // A plane of 400 grid points plus points above and below.
    for i in 0..20 {
        for j in 0..20 {
            pts.push(DVec3::new(i as f64 * 0.05, j as f64 * 0.05, 0.5));
        }
    }
    for _ in 0..50 {
        pts.push(rng.point());
    }
    // A tight cluster.
    for _ in 0..200 {
        pts.push(DVec3::splat(0.3) + rng.point() * 1e-6);
    }
    build_and_check(&pts);
}

#[test]
fn coordinates_spanning_twelve_orders_of_magnitude() {
    let mut rng = Rng(11);
    let mut pts = Vec::new();
    for _ in 0..300 {
        pts.push(rng.point() * 1e-6);
    }
    for _ in 0..300 {
        pts.push(rng.point() * 1e6);
    }
    build_and_check(&pts);
}

#[test]
fn degenerate_input_gives_typed_errors() {
    let flat: Vec<DVec3> = (0..30)
        .map(|i| DVec3::new(i as f64, (i * i % 7) as f64, 0.0))
        .collect();
    assert_eq!(Delaunay::from_points(&flat).unwrap_err(), Error::Coplanar);
    let line: Vec<DVec3> = (0..30).map(|i| DVec3::splat(i as f64)).collect();
    assert_eq!(Delaunay::from_points(&line).unwrap_err(), Error::Collinear);
    let few = vec![DVec3::ZERO, DVec3::X, DVec3::X];
    assert_eq!(
        Delaunay::from_points(&few).unwrap_err(),
        Error::TooFewPoints { distinct: 2 }
    );
    let nan = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(f64::NAN, 0.0, 1.0)];
    assert!(matches!(Delaunay::from_points(&nan), Err(Error::Coordinate(_))));
}

#[test]
fn deterministic_tet_list() {
    let mut rng = Rng(9);
    let pts: Vec<DVec3> = (0..5000).map(|_| rng.point()).collect();
    let (a, _) = Delaunay::from_points(&pts).unwrap();
    let (b, _) = Delaunay::from_points(&pts).unwrap();
    assert_eq!(a.tet_records(), b.tet_records());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn small_integer_sets_are_delaunay(pts in proptest::collection::vec((0i32..6, 0i32..6, 0i32..6), 5..60)) {
        let pts: Vec<DVec3> = pts.iter().map(|&(x, y, z)| DVec3::new(x as f64, y as f64, z as f64)).collect();
        match Delaunay::from_points(&pts) {
            Ok((mesh, _)) => { mesh.check(CheckOptions::delaunay()).unwrap(); }
            Err(Error::Coplanar | Error::Collinear | Error::TooFewPoints { .. }) => {}
            Err(e) => panic!("{e}"),
        }
    }
}

/// `from_points` builds over internally permuted points and relabels; the
/// result must be the mesh that direct insertion in the caller's numbering
/// gives, also on degenerate input where the perturbation keys decide.
fn same_as_direct_insertion(points: &[DVec3]) {
    let (mesh, _) = Delaunay::from_points(points).unwrap();
    mesh.check(CheckOptions::delaunay()).expect("valid Delaunay mesh");
    let mut d = Delaunay::from_mesh(TetMesh::with_points(points.to_vec()));
    d.insert_existing(&cvdt_delaunay3d::sort::brio_order(points, 0xC0FFEE))
        .unwrap();
    assert_eq!(sorted_tets(&mesh), sorted_tets(d.mesh()));
    for v in 0..points.len() as u32 {
        let t = mesh.vert_tet(VertId(v));
        assert!(mesh.tet(t).contains(&VertId(v)), "vert_tet of {v}");
    }
}

#[test]
fn relabelled_build_equals_direct_insertion_on_random_points() {
    let mut rng = Rng(4242);
    let pts: Vec<DVec3> = (0..3000).map(|_| rng.point()).collect();
    same_as_direct_insertion(&pts);
}

#[test]
fn relabelled_build_equals_direct_insertion_on_a_lattice() {
    let mut pts = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            for k in 0..9 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    // A scrambled order, so that the internal numbering differs.
    let mut rng = Rng(99);
    for i in (1..pts.len()).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize;
        pts.swap(i, j.min(i));
    }
    same_as_direct_insertion(&pts);
}

/// Constrained insertion keeps every constrained face and leaves a valid
/// constrained Delaunay mesh (locally Delaunay across every unconstrained
/// face), refusing (not shrinking) cavities that have no valid or no
/// Delaunay star.
/// Regression: shrinking a cavity could pinch its boundary and link the
/// star wrongly (an inverted tetrahedron).
#[test]
fn constrained_faces_survive_insertion() {
    use cvdt_tetmesh::VertKind;
    let mut rng = Rng(777);
    let pts: Vec<DVec3> = (0..400).map(|_| rng.point()).collect();
    let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
    // Constrain every face of a few finite tetrahedra.
    let chosen: Vec<_> = mesh.finite_tets().step_by(97).take(8).collect();
    let mut faces = Vec::new();
    for &t in &chosen {
        for i in 0..4 {
            mesh.set_constrained(t, i, true);
            let mut f = mesh.face_verts(t, i);
            f.sort_unstable();
            faces.push(f);
        }
    }
    let mut d = Delaunay::from_mesh(mesh);
    let (mut new, mut refused) = (0, 0);
    for _ in 0..600 {
        match d.insert(rng.point(), VertKind::Interior, cvdt_tetmesh::TetId::NONE) {
            Ok(_) => new += 1,
            Err(Error::Blocked { .. }) => refused += 1,
            Err(e) => panic!("unexpected {e}"),
        }
    }
    assert!(new > 500, "inserted {new}, refused {refused}");
    let mesh = d.into_mesh();
    mesh.check(CheckOptions::delaunay())
        .expect("constrained Delaunay");
    let mut kept = Vec::new();
    for t in mesh.live_tets() {
        for i in 0..4 {
            if mesh.is_constrained(t, i) {
                let mut f = mesh.face_verts(t, i);
                f.sort_unstable();
                kept.push(f);
            }
        }
    }
    for f in &faces {
        assert!(kept.contains(f), "constrained face {f:?} lost");
    }
}

/// Points whose conflict region stays off the constrained faces are
/// inserted with exactly the Delaunay cavity: the mesh stays Delaunay.
#[test]
fn non_encroaching_points_keep_the_mesh_delaunay() {
    use cvdt_tetmesh::VertKind;
    let mut rng = Rng(4242);
    let pts: Vec<DVec3> = (0..300).map(|_| rng.point()).collect();
    let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
    let chosen: Vec<_> = mesh.finite_tets().step_by(53).take(10).collect();
    for &t in &chosen {
        for i in 0..4 {
            mesh.set_constrained(t, i, true);
        }
    }
    let mut d = Delaunay::from_mesh(mesh);
    let mut seen = Vec::new();
    let (mut inserted, mut skipped) = (0, 0);
    for _ in 0..500 {
        let p = rng.point();
        let loc = d.locate(p, cvdt_tetmesh::TetId::NONE);
        let index = d.mesh().num_points() as u64;
        if d.mesh()
            .conflict_crosses_constraint(&p.to_array(), index, loc.tet(), &mut seen)
        {
            skipped += 1;
            continue;
        }
        d.insert(p, VertKind::Interior, loc.tet())
            .expect("a non-encroaching point inserts");
        inserted += 1;
    }
    assert!(
        inserted > 100 && skipped > 0,
        "{inserted} inserted, {skipped} skipped"
    );
    d.mesh()
        .check(CheckOptions::delaunay())
        .expect("still exactly Delaunay");
}

/// The mesh of `n` random points with every face of a few tetrahedra
/// constrained: Delaunay across every face, constrained ones included.
fn constrained_delaunay(seed: u64, n: usize) -> (TetMesh, Rng) {
    let mut rng = Rng(seed);
    let pts: Vec<DVec3> = (0..n).map(|_| rng.point()).collect();
    let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
    let chosen: Vec<_> = mesh.finite_tets().step_by(61).take(10).collect();
    for &t in &chosen {
        for i in 0..4 {
            mesh.set_constrained(t, i, true);
        }
    }
    (mesh, rng)
}

/// `set_fully_delaunay` only skips work: the same points inserted with and
/// without the promise give the same tetrahedra, adjacency and refusals;
/// the first cavity a constraint cuts short ends the promise.
#[test]
fn the_fully_delaunay_promise_gives_the_same_mesh() {
    use cvdt_tetmesh::{TetId, VertKind};
    let (mesh, mut rng) = constrained_delaunay(99, 300);
    assert!(cvdt_delaunay3d::is_fully_delaunay(&mesh));
    let points: Vec<DVec3> = (0..500).map(|_| rng.point()).collect();
    let run = |promise: bool| {
        let mut d = Delaunay::from_mesh(mesh.clone());
        d.set_fully_delaunay(promise);
        let refused: Vec<bool> = points
            .iter()
            .map(|&p| d.insert(p, VertKind::Interior, TetId::NONE).is_err())
            .collect();
        let known = d.is_known_fully_delaunay();
        let m = d.into_mesh();
        (m.tet_records().to_vec(), refused, known)
    };
    let (with, without) = (run(true), run(false));
    assert_eq!((&with.0, &with.1), (&without.0, &without.1));
    assert!(with.1.iter().filter(|&&r| !r).count() > 300);
    // 500 points among 40 constrained faces: some cavity is cut short.
    assert!(!with.2, "the promise should have ended");
}

/// `insert_unless_cut` leaves out exactly the points whose conflict region
/// crosses a constraint, keeping the mesh Delaunay across every face.
#[test]
fn insert_unless_cut_defers_the_points_a_constraint_cuts() {
    use cvdt_tetmesh::{TetId, VertKind};
    let (mesh, mut rng) = constrained_delaunay(5, 300);
    let mut d = Delaunay::from_mesh(mesh);
    d.set_fully_delaunay(true);
    let (mut inserted, mut deferred, mut touched) = (0, 0, 0);
    let mut seen = Vec::new();
    for _ in 0..400 {
        let p = rng.point();
        let loc = d.locate(p, TetId::NONE);
        let index = d.mesh().num_points() as u64;
        let crosses = d
            .mesh()
            .conflict_crosses_constraint(&p.to_array(), index, loc.tet(), &mut seen);
        // The fast path proper: an inserted point whose cavity touches a
        // constrained face (no star check runs for it).
        let touches = seen.iter().any(|&t| d.mesh().constraint_bits(t) != 0);
        let before = d.mesh().num_live_tets();
        match d.insert_unless_cut(p, VertKind::Interior, TetId::NONE).unwrap() {
            Some(cvdt_delaunay3d::Inserted::New(_)) => {
                assert!(!crosses, "a point whose cavity is cut was inserted");
                inserted += 1;
                touched += usize::from(touches);
            }
            None => {
                assert!(crosses, "a point whose cavity is not cut was deferred");
                assert_eq!(
                    d.mesh().num_live_tets(),
                    before,
                    "a deferred point changed the mesh"
                );
                deferred += 1;
            }
            Some(other) => panic!("unexpected {other:?}"),
        }
    }
    assert!(
        inserted > 100 && deferred > 0,
        "{inserted} inserted, {deferred} deferred"
    );
    assert!(touched > 0, "no inserted cavity touched a constrained face");
    assert!(d.is_known_fully_delaunay());
    assert!(cvdt_delaunay3d::is_fully_delaunay(d.mesh()));
    d.mesh().check(CheckOptions::delaunay()).unwrap();
}

/// `insert_unless` shows `reject` exactly the conflict region (the
/// tetrahedra in conflict reachable without crossing a constraint,
/// independently computed by `TetMesh::conflict_region`); a refused point
/// leaves the mesh as it was (records, points), and an accepted one is
/// inserted as `insert` would: the same points, refused or taken alike,
/// give the same mesh as `insert` on the accepted ones alone.
#[test]
fn insert_unless_shows_the_conflict_region_and_a_refusal_changes_nothing() {
    use cvdt_tetmesh::{TetId, VertKind};
    let (mesh, mut rng) = constrained_delaunay(17, 300);
    let mut d = Delaunay::from_mesh(mesh.clone());
    let mut plain = Delaunay::from_mesh(mesh);
    let (mut taken, mut refused) = (0, 0);
    let mut region = Vec::new();
    for k in 0..400 {
        let p = rng.point();
        let loc = d.locate(p, TetId::NONE);
        let index = d.mesh().num_points() as u64;
        d.mesh()
            .conflict_region(&p.to_array(), index, loc.tet(), &mut region);
        region.sort_unstable();
        let shown = std::cell::RefCell::new(Vec::new());
        let refuse = k % 3 == 0;
        let before = (d.mesh().tet_records().to_vec(), d.mesh().num_points());
        let r = d.insert_unless(p, VertKind::Interior, loc.tet(), &|_, cavity| {
            shown.borrow_mut().extend_from_slice(cavity);
            refuse
        });
        let mut shown = shown.into_inner();
        shown.sort_unstable();
        assert_eq!(
            shown, region,
            "point {k}: the cavity shown is not the conflict region"
        );
        if refuse {
            assert!(matches!(r, Ok(None)), "point {k}: {r:?}");
            assert_eq!(
                (d.mesh().tet_records().to_vec(), d.mesh().num_points()),
                before,
                "a refused point changed the mesh"
            );
            refused += 1;
        } else {
            // Inserted, or blocked by a constraint, as `insert` has it.
            let theirs = plain.insert(p, VertKind::Interior, TetId::NONE);
            match (r, theirs) {
                (Ok(Some(a)), Ok(b)) => assert_eq!(a, b, "point {k}"),
                (Err(_), Err(_)) => {}
                (a, b) => panic!("point {k}: {a:?} against {b:?}"),
            }
            taken += 1;
        }
    }
    assert!(taken > 200 && refused > 100, "{taken} taken, {refused} refused");
    assert_eq!(d.mesh().tet_records(), plain.mesh().tet_records());
    d.mesh().check(CheckOptions::delaunay()).unwrap();
}

/// `locate`'s answer holds under the exact predicates: `Inside(t)`, no face
/// of the finite `t` has `p` strictly beyond it; `Outside(t)`, `p` is
/// strictly beyond the finite face of the hull tetrahedron `t`.
fn assert_location_is_exact(mesh: &TetMesh, p: DVec3, loc: cvdt_delaunay3d::Location) {
    use cvdt_tetmesh::FACE_VERTS;
    let pa = p.to_array();
    let v = mesh.tet(loc.tet());
    match loc {
        cvdt_delaunay3d::Location::Inside(t) => {
            assert!(!mesh.is_hull(t), "{p:?}");
            for f in FACE_VERTS {
                let s = orient3d(mesh.p(v[f[0]]), mesh.p(v[f[1]]), mesh.p(v[f[2]]), &pa);
                assert_ne!(s, Sign::Negative, "{p:?} beyond a face of {t:?}");
            }
        }
        cvdt_delaunay3d::Location::Outside(t) => {
            let k = mesh.local_index(t, VertId::INFINITE).expect("a hull tetrahedron");
            let f = FACE_VERTS[k];
            let s = orient3d(mesh.p(v[f[0]]), mesh.p(v[f[1]]), mesh.p(v[f[2]]), &pa);
            assert_eq!(
                s,
                Sign::Positive,
                "{p:?} not strictly beyond the hull face of {t:?}"
            );
        }
    }
}

/// Points far outside the box of the mesh's points (which the static
/// orientation bound of `locate` must be widened to), exactly on the plane
/// of a face: hull faces, from their hull tetrahedron (where a certified
/// Positive of that zero orientation would answer Outside) and from
/// anywhere; and faces of finite tetrahedra. Coordinates of about 2^40
/// against a box 2^10 across, so that the orientations are rounded far
/// beyond the bound of the mesh's box alone.
#[test]
fn locate_far_points_on_face_planes_is_exact() {
    let mut r = cvdt_test_support::SplitMix64::new(61);
    let mut g = |b: u64| (r.next_u64() % (2 * b + 1)) as i64 - b as i64;
    let ints: Vec<[i64; 3]> = (0..80).map(|_| [g(512), g(512), g(512)]).collect();
    let pts: Vec<DVec3> = ints
        .iter()
        .map(|q| DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64))
        .collect();
    let (mesh, _) = Delaunay::from_points(&pts).expect("mesh");
    let faces: Vec<(cvdt_tetmesh::TetId, [VertId; 3])> = mesh
        .live_tets()
        .map(|t| {
            let v = mesh.tet(t);
            let k = v.iter().position(|w| w.is_infinite()).unwrap_or(0);
            (t, mesh.face_verts(t, k))
        })
        .filter(|(_, f)| f.iter().all(|w| !w.is_infinite()))
        .collect();
    let mut hull_tries = 0;
    for (t, f) in faces {
        let [a, b, c] = f.map(|w| ints[w.idx()]);
        for _ in 0..4 {
            let (s, u) = (g(1 << 30), g(1 << 30));
            let q: [i64; 3] = std::array::from_fn(|i| a[i] + s * (b[i] - a[i]) + u * (c[i] - a[i]));
            let p = DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64);
            assert_eq!(
                orient3d(
                    &a.map(|x| x as f64),
                    &b.map(|x| x as f64),
                    &c.map(|x| x as f64),
                    &p.to_array()
                ),
                Sign::Zero
            );
            hull_tries += usize::from(mesh.is_hull(t));
            for hint in [t, cvdt_tetmesh::TetId::NONE] {
                assert_location_is_exact(&mesh, p, cvdt_delaunay3d::locate(&mesh, p, hint));
            }
        }
    }
    assert!(hull_tries > 100, "{hull_tries}");
}

/// Exactly cospherical points with generic coordinates of up to 49 bits
/// (every conflict test among them exactly zero, left to the perturbation,
/// while the floating-point determinants are rounded), at power-of-two
/// scales from the smallest coordinates the predicates take to the largest:
/// an exactly Delaunay mesh every time (a conflict test certified by a
/// filter with the wrong sign breaks the perturbed Delaunay property that
/// `check` verifies). All of them with the centre, and many sets of eight,
/// whose tetrahedra span the box of the mesh, so that the rounding errors
/// come nearest to the static bound of that box.
#[test]
fn exactly_cospherical_points_with_long_coordinates_at_every_scale() {
    let mut r = cvdt_test_support::SplitMix64::new(62);
    for bits in [4, 12, 20] {
        let ints = cvdt_test_support::cospherical_integer_points(&mut r, bits);
        let top = ints.iter().flatten().map(|x| x.unsigned_abs()).max().unwrap();
        let top = 64 - top.leading_zeros() as i32;
        let at = |q: &[i64; 3], k: i32| DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) * 2f64.powi(k);
        for k in [-131, -64, 0, 131 - top] {
            let mut pts: Vec<DVec3> = ints.iter().map(|q| at(q, k)).collect();
            pts.push(DVec3::ZERO);
            build_and_check(&pts);
        }
        for j in 0..300 {
            let mut pick: Vec<usize> = Vec::new();
            while pick.len() < 8 {
                let i = (r.next_u64() % ints.len() as u64) as usize;
                if !pick.contains(&i) {
                    pick.push(i);
                }
            }
            let k = [-131, -64, 0, 131 - top][j % 4];
            let pts: Vec<DVec3> = pick.iter().map(|&i| at(&ints[i], k)).collect();
            build_and_check(&pts);
        }
    }
}
