//! Tests of the control space (Du–Wang 2003 §2.1): linear reproduction on a
//! hand-built cube mesh and on Delaunay meshes, the outside clamp, hints,
//! thread safety and input errors.

use super::*;
use cvdt_delaunay3d::Delaunay;
use cvdt_tetmesh::{CheckOptions, EXTERIOR};

struct Rng(u64);

impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self, lo: f64, hi: f64) -> DVec3 {
        DVec3::new(self.f(), self.f(), self.f()) * (hi - lo) + DVec3::splat(lo)
    }
}

/// The unit cube split into the six Kuhn tetrahedra around the diagonal
/// 0–7 (vertex `i` at `(i & 1, i >> 1 & 1, i >> 2 & 1)`), closed by hull
/// tetrahedra on its twelve boundary triangles.
fn kuhn_cube() -> TetMesh {
    let pts: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64))
        .collect();
    let mut tets = Vec::new();
    for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
        let v1 = 1u32 << perm[0];
        let v2 = v1 | 1 << perm[1];
        let mut t = [VertId(0), VertId(v1), VertId(v2), VertId(7)];
        let [a, b, c, d] = t.map(|v| pts[v.idx()]);
        if (b - a).cross(c - a).dot(d - a) < 0.0 {
            t.swap(1, 2);
        }
        tets.push(t);
    }
    // Boundary faces: those met once; the hull tet reverses the face.
    let mut faces: Vec<([VertId; 3], [VertId; 3])> = Vec::new();
    for t in &tets {
        for f in FACE_VERTS {
            let face = f.map(|k| t[k]);
            let mut key = face;
            key.sort_unstable();
            faces.push((key, face));
        }
    }
    let mut hull = Vec::new();
    for (key, face) in &faces {
        if faces.iter().filter(|(k, _)| k == key).count() == 1 {
            hull.push([face[0], face[2], face[1], VertId::INFINITE]);
        }
    }
    assert_eq!(hull.len(), 12);
    let regions: Vec<u32> = (0..tets.len())
        .map(|_| 1)
        .chain(hull.iter().map(|_| EXTERIOR))
        .collect();
    tets.extend(hull);
    let mesh = TetMesh::from_tets(pts, &tets, &regions);
    mesh.check(CheckOptions::closed()).unwrap();
    mesh
}

fn linear(p: DVec3) -> f64 {
    0.5 + 0.3 * p.x - 0.2 * p.y + 0.1 * p.z
}

const GRAD: DVec3 = DVec3::new(0.3, -0.2, 0.1);

/// `check`: the control space built from `linear` reproduces it at random
/// points of `[lo, hi]^3` (inside the mesh), with its gradient.
fn check_reproduces_linear(mesh: TetMesh, lo: f64, hi: f64, seed: u64) {
    let cs = ControlSpace::sample(mesh, linear).unwrap();
    let mut rng = Rng(seed);
    let mut hint = TetId::NONE;
    for _ in 0..2000 {
        let p = rng.point(lo, hi);
        let (h, g) = cs.eval_with_gradient(p, &mut hint);
        assert!((h - linear(p)).abs() < 1e-12, "at {p}: {h} vs {}", linear(p));
        assert!((g - GRAD).length() < 1e-9, "gradient at {p}: {g}");
        assert!(!cs.mesh().is_hull(hint));
        assert!((cs.eval(p) - h).abs() < 1e-12);
    }
    // Exactly at the vertices.
    for (i, &p) in cs.mesh().points().iter().enumerate() {
        assert!((cs.eval(p) - cs.values()[i]).abs() < 1e-14);
    }
}

#[test]
fn kuhn_cube_reproduces_linear_functions() {
    check_reproduces_linear(kuhn_cube(), 0.0, 1.0, 1);
}

fn cube_cloud(n: usize, seed: u64) -> Vec<DVec3> {
    let mut pts: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64))
        .collect();
    let mut rng = Rng(seed);
    pts.extend((0..n).map(|_| rng.point(0.05, 0.95)));
    pts
}

#[test]
fn delaunay_mesh_reproduces_linear_functions() {
    let (mesh, _) = Delaunay::from_points(&cube_cloud(300, 5)).unwrap();
    mesh.check(CheckOptions::closed()).unwrap();
    check_reproduces_linear(mesh, 0.0, 1.0, 2);
}

#[test]
fn lattice_mesh_reproduces_linear_functions() {
    // A degenerate (cospherical) input: a 5^3 lattice.
    let mut pts = Vec::new();
    for k in 0..5 {
        for j in 0..5 {
            for i in 0..5 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64) * 0.25);
            }
        }
    }
    let (mesh, _) = Delaunay::from_points(&pts).unwrap();
    check_reproduces_linear(mesh, 0.0, 1.0, 3);
}

#[test]
fn outside_clamps_to_the_nearest_hull_point() {
    for mesh in [kuhn_cube(), Delaunay::from_points(&cube_cloud(200, 9)).unwrap().0] {
        let cs = ControlSpace::sample(mesh, linear).unwrap();
        let mut rng = Rng(4);
        let mut hint = TetId::NONE;
        for _ in 0..1000 {
            let p = rng.point(-1.0, 2.0);
            let q = p.clamp(DVec3::ZERO, DVec3::ONE);
            let h = cs.eval_hinted(p, &mut hint);
            assert!((h - linear(q)).abs() < 1e-12, "at {p}: {h} vs {}", linear(q));
            let mut fresh = TetId::NONE;
            let (h2, g) = cs.eval_with_gradient(p, &mut fresh);
            assert!((h2 - h).abs() < 1e-12);
            if p != q {
                // Outside, the gradient is the tangential part of GRAD.
                let mut want = GRAD;
                for k in 0..3 {
                    if p[k] != q[k] {
                        want[k] = 0.0;
                    }
                }
                assert!((g - want).length() < 1e-9, "at {p}: {g} vs {want}");
            }
        }
    }
}

#[test]
fn hints_do_not_change_values() {
    let (mesh, _) = Delaunay::from_points(&cube_cloud(300, 6)).unwrap();
    let n = mesh.num_tet_slots() as u32;
    let cs = ControlSpace::sample(mesh, |p| 0.1 + p.length_squared()).unwrap();
    let mut rng = Rng(8);
    for k in 0..300 {
        let p = rng.point(-0.2, 1.2);
        let base = cs.eval(p);
        for h0 in [TetId::NONE, TetId(0), TetId(k % n), TetId(n + 5)] {
            let mut hint = h0;
            let h = cs.eval_hinted(p, &mut hint);
            assert!((h - base).abs() < 1e-12, "hint {h0:?} at {p}");
            assert!(cs.mesh().is_live(hint));
        }
    }
}

#[test]
fn interpolation_stays_within_vertex_range() {
    let (mesh, _) = Delaunay::from_points(&cube_cloud(200, 7)).unwrap();
    let mut rng = Rng(11);
    let values: Vec<f64> = (0..mesh.num_points()).map(|_| 0.01 + rng.f()).collect();
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let cs = ControlSpace::new(mesh, values).unwrap();
    for _ in 0..1000 {
        let h = cs.eval(rng.point(-0.5, 1.5));
        assert!(h >= lo && h <= hi);
    }
}

#[test]
fn evaluation_is_thread_safe_and_deterministic() {
    fn assert_sync<T: Sync + Send>() {}
    assert_sync::<ControlSpace>();
    assert_sync::<crate::SizingField>();
    let (mesh, _) = Delaunay::from_points(&cube_cloud(300, 12)).unwrap();
    let cs = ControlSpace::sample(mesh, |p| 0.2 + p.x * p.y).unwrap();
    let pts: Vec<DVec3> = {
        let mut rng = Rng(13);
        (0..4000).map(|_| rng.point(0.0, 1.0)).collect()
    };
    let serial: Vec<f64> = pts.iter().map(|&p| cs.eval(p)).collect();
    let parallel: Vec<f64> = std::thread::scope(|s| {
        let handles: Vec<_> = pts
            .chunks(1000)
            .map(|chunk| {
                let cs = &cs;
                s.spawn(move || {
                    let mut hint = TetId::NONE;
                    chunk
                        .iter()
                        .map(|&p| cs.eval_hinted(p, &mut hint))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    for (a, b) in serial.iter().zip(&parallel) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn bad_input_is_an_error() {
    let mesh = kuhn_cube();
    assert_eq!(
        ControlSpace::new(mesh.clone(), vec![1.0; 7]).unwrap_err(),
        SizingError::ValueCount { expected: 8, got: 7 }
    );
    let mut values = vec![1.0; 8];
    values[3] = 0.0;
    assert_eq!(
        ControlSpace::new(mesh.clone(), values).unwrap_err(),
        SizingError::BadValue {
            vertex: 3,
            value: 0.0
        }
    );
    assert_eq!(
        ControlSpace::new(TetMesh::with_points(vec![DVec3::ZERO]), vec![1.0]).unwrap_err(),
        SizingError::NoTetrahedra
    );
    // An open mesh (no hull tets).
    let finite: Vec<[VertId; 4]> = mesh.finite_tets().map(|t| mesh.tet(t)).collect();
    let open = TetMesh::from_tets(mesh.points().to_vec(), &finite, &[]);
    assert!(matches!(
        ControlSpace::new(open, vec![1.0; 8]),
        Err(SizingError::NotClosed { .. })
    ));
    // Non-finite query points give NaN rather than walking forever.
    let cs = ControlSpace::new(mesh, vec![1.0; 8]).unwrap();
    assert!(cs.eval(DVec3::new(f64::NAN, 0.0, 0.0)).is_nan());
}
