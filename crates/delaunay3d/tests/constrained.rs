//! Constrained insertion under constraint sets the pipeline never makes:
//! constrained hull faces with points inserted outside the hull, and dense
//! random sets of constrained interior faces. After every insertion the mesh
//! passes the exact checker (constrained Delaunay, or valid once a
//! non-Delaunay star was accepted), keeps exactly its constrained faces and
//! covers the convex hull of its vertices (volume against an independent
//! unconstrained build); a refused point leaves the mesh exactly as it was;
//! the fully-Delaunay promise only skips work.

use cvdt_delaunay3d::{Delaunay, Error, Inserted};
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, TetRecord, VertId, VertKind};
use glam::DVec3;
use std::collections::BTreeSet;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self, lo: f64, hi: f64) -> DVec3 {
        DVec3::new(self.next(), self.next(), self.next()) * (hi - lo) + DVec3::splat(lo)
    }
}

/// The constrained faces as sorted vertex triples.
fn constrained_faces(mesh: &TetMesh) -> BTreeSet<[VertId; 3]> {
    let mut out = BTreeSet::new();
    for t in mesh.live_tets() {
        for i in 0..4 {
            if mesh.is_constrained(t, i) {
                let mut f = mesh.face_verts(t, i);
                f.sort_unstable();
                out.insert(f);
            }
        }
    }
    out
}

/// Volume covered by the finite tetrahedra.
fn finite_volume(mesh: &TetMesh) -> f64 {
    mesh.finite_tets().map(|t| mesh.volume(t)).sum()
}

/// Insert `p` and check what the API promises: a new vertex leaves a valid
/// (constrained Delaunay, unless a non-Delaunay star was accepted) mesh
/// with the same constrained faces, covering the convex hull of the
/// vertices; a refusal or a duplicate leaves the mesh as it was. Returns
/// whether `p` was inserted.
fn insert_checked(d: &mut Delaunay, p: DVec3, what: &str) -> bool {
    let before = d.mesh().clone();
    let faces = constrained_faces(&before);
    match d.insert(p, VertKind::Interior, TetId::NONE) {
        Ok(Inserted::New(v)) => {
            let mesh = d.mesh();
            let opts = if d.non_delaunay_stars() == 0 {
                CheckOptions::delaunay()
            } else {
                CheckOptions::closed()
            };
            if let Err(e) = mesh.check(opts) {
                panic!("{what}: inserting {p:?} gave an invalid mesh: {e}");
            }
            let t = mesh.vert_tet(v);
            assert!(
                t != TetId::NONE && mesh.tet(t).contains(&v),
                "{what}: the new vertex has no tetrahedron"
            );
            assert_eq!(
                constrained_faces(mesh),
                faces,
                "{what}: constrained faces changed"
            );
            let pts: Vec<DVec3> = mesh.points().to_vec();
            let (hull, _) = Delaunay::from_points(&pts).expect("tetrahedralization");
            let (a, b) = (finite_volume(mesh), finite_volume(&hull));
            assert!(
                (a - b).abs() <= 1e-9 * b.abs(),
                "{what}: the tetrahedra cover volume {a}, the convex hull {b}"
            );
            true
        }
        Ok(Inserted::Duplicate(_)) => {
            assert!(*d.mesh() == before, "{what}: a duplicate changed the mesh");
            false
        }
        Err(Error::Blocked { .. }) => {
            assert!(*d.mesh() == before, "{what}: a refused point changed the mesh");
            false
        }
        Err(e) => panic!("{what}: unexpected error {e}"),
    }
}

/// Kernel options of a run.
#[derive(Clone, Copy, Debug)]
struct Modes {
    fully_delaunay: bool,
    accept_non_delaunay: bool,
}

const MODES: [Modes; 3] = [
    Modes {
        fully_delaunay: false,
        accept_non_delaunay: false,
    },
    Modes {
        fully_delaunay: true,
        accept_non_delaunay: false,
    },
    Modes {
        fully_delaunay: false,
        accept_non_delaunay: true,
    },
];

/// A marked mesh and a stream of points to insert into it.
#[derive(Clone, Copy, Debug)]
struct Case {
    seed: u64,
    /// Random points of the unit cube in the mesh.
    n: usize,
    /// With the corners of `[-0.1, 1.1]^3`, so that every inserted point
    /// of the unit cube is inside the hull.
    corners: bool,
    /// Probability that a hull face, an interior face, and a face between
    /// two hull tetrahedra (through infinity) is constrained.
    probs: [f64; 3],
    /// Points inserted, uniform in `[lo, hi]^3`.
    m: usize,
    lo: f64,
    hi: f64,
}

/// The Delaunay mesh of the case's points, finite tetrahedra in region 1,
/// faces constrained at random.
fn marked_mesh(case: &Case, rng: &mut Rng) -> TetMesh {
    let [hull_prob, inner_prob, infinite_prob] = case.probs;
    let mut pts: Vec<DVec3> = (0..case.n).map(|_| rng.point(0.0, 1.0)).collect();
    if case.corners {
        pts.extend(
            (0..8).map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64) * 1.2 - 0.1),
        );
    }
    let (mut mesh, _) = Delaunay::from_points(&pts).expect("tetrahedralization");
    let tets: Vec<TetId> = mesh.live_tets().collect();
    for &t in &tets {
        if mesh.is_hull(t) {
            // Faces between two hull tetrahedra, each once.
            let k = mesh.local_index(t, VertId::INFINITE).expect("hull");
            for i in (0..4).filter(|&i| i != k) {
                if mesh.adj(t, i).tet().0 > t.0 && rng.next() < infinite_prob {
                    mesh.set_constrained(t, i, true);
                }
            }
            continue;
        }
        mesh.set_region(t, 1);
        for i in 0..4 {
            let n = mesh.adj(t, i).tet();
            let prob = if mesh.is_hull(n) {
                hull_prob
            } else if n.0 < t.0 {
                // Each interior face once, from its lower-numbered side.
                continue;
            } else {
                inner_prob
            };
            if rng.next() < prob {
                mesh.set_constrained(t, i, true);
            }
        }
    }
    mesh
}

/// What a run built: tetrahedra, adjacency, which points went in.
#[derive(Debug, PartialEq)]
struct Run {
    tets: Vec<TetRecord>,
    inserted: Vec<bool>,
}

/// Insert the case's points under `modes`, checking every insertion.
fn run(case: &Case, mesh: &TetMesh, modes: Modes) -> Run {
    let mut d = Delaunay::from_mesh(mesh.clone());
    d.set_fully_delaunay(modes.fully_delaunay);
    d.set_accept_non_delaunay(modes.accept_non_delaunay);
    let mut rng = Rng(case.seed ^ 0x5eed);
    let inserted = (0..case.m)
        .map(|k| {
            let p = rng.point(case.lo, case.hi);
            insert_checked(&mut d, p, &format!("{case:?} {modes:?} point {k}"))
        })
        .collect();
    let m = d.into_mesh();
    Run {
        tets: m.tet_records().to_vec(),
        inserted,
    }
}

/// Every mode on the case; the fully-Delaunay promise must give the mesh
/// built without it. Returns how many points strict mode inserted.
fn check(case: Case) -> usize {
    let mesh = marked_mesh(&case, &mut Rng(case.seed));
    let runs: Vec<Run> = MODES.iter().map(|&modes| run(&case, &mesh, modes)).collect();
    assert_eq!(
        runs[0], runs[1],
        "{case:?}: the fully-Delaunay promise changed the mesh"
    );
    runs[0].inserted.iter().filter(|&&i| i).count()
}

/// `check` on seeds `1..=seeds` (probabilities cycling through `probs`);
/// both insertions and refusals must occur.
fn check_seeds(seeds: u64, probs: &[[f64; 3]], case: Case) {
    let (mut inserted, mut total) = (0, 0);
    for (seed, &probs) in (1..=seeds).zip(probs.iter().cycle()) {
        inserted += check(Case { seed, probs, ..case });
        total += case.m;
    }
    assert!(
        50 * inserted >= total && inserted < total,
        "{inserted} of {total} points inserted"
    );
}

const OUTSIDE: Case = Case {
    seed: 0,
    n: 40,
    corners: false,
    probs: [0.0; 3],
    m: 60,
    lo: -1.0,
    hi: 2.0,
};

const INSIDE: Case = Case {
    seed: 0,
    n: 60,
    corners: true,
    probs: [0.0; 3],
    m: 80,
    lo: 0.0,
    hi: 1.0,
};

/// Every hull face constrained; points inside, on and beyond the hull.
#[test]
fn constrained_hull_faces_and_points_outside() {
    check_seeds(40, &[[1.0, 0.0, 0.0]], OUTSIDE);
}

/// Some hull faces constrained: cavities reach the outside both through
/// free hull faces and around constrained ones.
#[test]
fn partly_constrained_hull_and_points_outside() {
    check_seeds(
        40,
        &[[0.5, 0.1, 0.0]],
        Case {
            lo: -0.5,
            hi: 1.5,
            ..OUTSIDE
        },
    );
}

/// Dense random interior constraints, every point inside the hull.
#[test]
fn dense_random_constraints_and_points_inside() {
    check_seeds(24, &[[0.0, 0.1, 0.0], [0.0, 0.3, 0.0], [0.0, 0.6, 0.0]], INSIDE);
}

/// Dense random constraints everywhere, points inside and outside.
#[test]
fn dense_random_constraints_and_points_outside() {
    let probs = [[0.2, 0.2, 0.0], [0.5, 0.5, 0.0], [0.8, 0.8, 0.0], [0.0, 0.3, 0.0]];
    check_seeds(
        24,
        &probs,
        Case {
            n: 60,
            m: 80,
            lo: -0.5,
            hi: 1.5,
            ..OUTSIDE
        },
    );
}

/// Faces through the vertex at infinity constrained too.
#[test]
fn constrained_faces_through_infinity() {
    let probs = [[0.0, 0.0, 0.2], [0.0, 0.0, 0.5], [0.5, 0.0, 1.0]];
    check_seeds(24, &probs, OUTSIDE);
}

// Regressions: the first failure of each kind before the fix.

/// A cavity touching no constraint, in a mesh only constrained Delaunay: a
/// vertex of the cavity lay in the sphere of an outer tetrahedron, hidden
/// from it by a constraint, and the star was filled unchecked (not locally
/// Delaunay). Points inside the hull.
#[test]
fn hidden_vertex_inside_the_hull() {
    check(Case {
        seed: 17,
        n: 100,
        probs: [0.0, 0.2, 0.0],
        m: 160,
        ..INSIDE
    });
}

/// The same beside hull tetrahedra: a point beyond the hull.
#[test]
fn hidden_vertex_beyond_the_hull() {
    check(Case {
        seed: 2,
        n: 60,
        probs: [0.0, 0.3, 0.0],
        m: 80,
        lo: 0.0,
        hi: 1.0,
        ..OUTSIDE
    });
}

/// The same behind constrained hull faces: points beyond the hull.
#[test]
fn hidden_vertex_behind_constrained_hull_faces() {
    check(Case {
        seed: 101,
        probs: [1.0, 0.0, 0.0],
        ..OUTSIDE
    });
}

/// A constrained face through infinity stopped the cavity short of a hull
/// tetrahedron in conflict; the new hull was not convex.
#[test]
fn constrained_face_through_infinity_before_a_visible_hull_face() {
    check(Case {
        seed: 1,
        probs: [0.0, 0.0, 0.2],
        ..OUTSIDE
    });
}

/// [`Delaunay::from_valid_mesh`] on meshes that are valid but not Delaunay
/// (the vertices of a constrained mesh moved at random, each move kept
/// only where no tetrahedron inverts): every insertion leaves a valid mesh
/// with the same constrained faces and the volume of the finite
/// tetrahedra, or is refused and leaves the mesh exactly as it was. Plain
/// Bowyer–Watson there can make inverted stars, which the checks refuse.
#[test]
fn insertion_into_a_valid_non_delaunay_mesh_is_valid_or_refused() {
    let (mut inserted, mut refused, mut non_delaunay) = (0, 0, 0);
    for seed in 1..=40u64 {
        let mut rng = Rng(seed * 0x9E37_79B9 + 1);
        let case = Case {
            seed,
            n: 60,
            corners: true,
            probs: [1.0, 0.05, 0.0],
            m: 0,
            lo: 0.0,
            hi: 1.0,
        };
        let mut mesh = marked_mesh(&case, &mut rng);
        // Move the points (not the box corners) by up to 0.05, keeping every
        // tetrahedron positive.
        for v in 0..case.n as u32 {
            let v = VertId(v);
            let old = mesh.point(v);
            let p = old + (rng.point(-1.0, 1.0)) * 0.05;
            mesh.set_point(v, p);
            let positive = mesh.finite_tets().filter(|&t| mesh.tet(t).contains(&v)).all(|t| {
                let q = mesh.tet(t).map(|w| mesh.point(w));
                cvdt_predicates::orient3d(
                    &q[0].to_array(),
                    &q[1].to_array(),
                    &q[2].to_array(),
                    &q[3].to_array(),
                ) == cvdt_predicates::Sign::Positive
            });
            if !positive {
                mesh.set_point(v, old);
            }
        }
        mesh.check(CheckOptions::closed()).unwrap();
        if mesh.check(CheckOptions::delaunay()).is_err() {
            non_delaunay += 1;
        }
        let faces = constrained_faces(&mesh);
        let volume = finite_volume(&mesh);
        let mut d = Delaunay::from_valid_mesh(mesh);
        for _ in 0..30 {
            let before = d.mesh().clone();
            match d.insert(rng.point(0.05, 0.95), VertKind::Interior, TetId::NONE) {
                Ok(Inserted::New(_)) => {
                    inserted += 1;
                    d.mesh()
                        .check(CheckOptions::closed())
                        .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
                    assert_eq!(constrained_faces(d.mesh()), faces, "seed {seed}");
                    let now = finite_volume(d.mesh());
                    assert!((now - volume).abs() <= 1e-12, "seed {seed}: {now} vs {volume}");
                }
                Ok(Inserted::Duplicate(_)) => unreachable!("random points"),
                Err(Error::Blocked { .. }) => {
                    refused += 1;
                    assert_eq!(d.mesh(), &before, "seed {seed}: a refusal changed the mesh");
                }
                Err(e) => panic!("seed {seed}: {e}"),
            }
        }
    }
    eprintln!("non-Delaunay meshes {non_delaunay}, inserted {inserted}, refused {refused}");
    assert!(non_delaunay >= 30, "{non_delaunay}");
    assert!(
        inserted > 300 && refused > 0,
        "inserted {inserted}, refused {refused}"
    );
}
