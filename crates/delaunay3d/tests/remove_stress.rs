//! Stress tests of vertex removal on meshes that are only constrained
//! Delaunay (points inserted after random faces were marked, so cavities
//! were cut short), with a lattice (cospherical ties) and two regions:
//! after removals the mesh passes the exact checker (constrained
//! Delaunay), keeps its constrained faces and region volumes, `vert_tet`
//! is right; removing and inserting again at the same point gives back the
//! same tetrahedra.

use cvdt_delaunay3d::{remove_vertex, Delaunay, Inserted, RemoveError};
use cvdt_test_support::{random_points, SplitMix64};
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertId, VertKind};
use glam::DVec3;

fn constrained_faces(mesh: &TetMesh) -> Vec<[VertId; 3]> {
    let mut out = Vec::new();
    for t in mesh.live_tets() {
        for i in 0..4 {
            if mesh.is_constrained(t, i) {
                let mut f = mesh.face_verts(t, i);
                f.sort_unstable();
                out.push(f);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn region_volumes(mesh: &TetMesh) -> [f64; 3] {
    let mut v = [0.0; 3];
    for t in mesh.finite_tets() {
        let r = mesh.region(t) as usize;
        v[r.min(2)] += mesh.volume(t);
    }
    v
}

fn sorted_tets(mesh: &TetMesh) -> Vec<([VertId; 4], u32, u8)> {
    let mut v: Vec<([VertId; 4], u32, u8)> = mesh
        .live_tets()
        .map(|t| {
            // Constraint bits by sorted face, so they compare across slots.
            let verts = mesh.tet(t);
            let mut faces: Vec<([VertId; 3], bool)> = (0..4)
                .map(|i| {
                    let mut f = mesh.face_verts(t, i);
                    f.sort_unstable();
                    (f, mesh.is_constrained(t, i))
                })
                .collect();
            faces.sort_unstable();
            let bits = faces
                .iter()
                .enumerate()
                .fold(0u8, |b, (k, f)| b | (u8::from(f.1) << k));
            let mut s = verts;
            s.sort_unstable();
            (s, mesh.region(t), bits)
        })
        .collect();
    v.sort_unstable();
    v
}

fn check_vert_tets(mesh: &TetMesh, removed: &[bool]) {
    let mut seen = vec![false; mesh.num_points()];
    for t in mesh.live_tets() {
        for w in mesh.tet(t) {
            if !w.is_infinite() {
                seen[w.idx()] = true;
            }
        }
    }
    for v in 0..mesh.num_points() {
        let t = mesh.vert_tet(VertId(v as u32));
        assert_eq!(
            seen[v], !removed[v],
            "vertex {v} in a tetrahedron after its removal or lost"
        );
        if seen[v] {
            assert!(t != TetId::NONE && mesh.is_live(t) && mesh.tet(t).contains(&VertId(v as u32)));
        } else {
            assert_eq!(t, TetId::NONE);
        }
    }
}

/// A constrained Delaunay mesh that is not Delaunay: lattice plus random
/// points, two regions split at x = 0.5 (their interface constrained),
/// random faces marked, then more points inserted with constrained
/// insertion.
fn cdt_mesh(seed: u64) -> TetMesh {
    let mut pts = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64) / 4.0);
            }
        }
    }
    pts.extend(random_points(100, seed, DVec3::splat(0.01), DVec3::splat(0.99)));
    let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
    let finite: Vec<TetId> = mesh.finite_tets().collect();
    for &t in &finite {
        let c = mesh.tet(t).iter().map(|&w| mesh.point(w)).sum::<DVec3>() / 4.0;
        mesh.set_region(t, if c.x < 0.5 { 1 } else { 2 });
    }
    let mut rng = SplitMix64::new(seed ^ 0xABCD);
    for &t in &finite {
        for i in 0..4 {
            let n = mesh.adj(t, i).tet();
            if mesh.is_hull(n) {
                continue;
            }
            if mesh.region(n) != mesh.region(t) || rng.range(0.0, 1.0) < 0.01 {
                mesh.set_constrained(t, i, true);
            }
        }
    }
    let mut d = Delaunay::from_mesh(mesh);
    let extra = random_points(300, seed + 1000, DVec3::splat(0.01), DVec3::splat(0.99));
    let mut inserted = 0;
    for p in extra {
        match d.insert(p, VertKind::Interior, TetId::NONE) {
            Ok(Inserted::New(_)) => inserted += 1,
            Ok(Inserted::Duplicate(_)) | Err(_) => {}
        }
    }
    assert!(inserted > 60, "only {inserted} inserted");
    assert_eq!(d.non_delaunay_stars(), 0);
    let mesh = d.into_mesh();
    mesh.check(CheckOptions::delaunay())
        .expect("constrained Delaunay start");
    mesh
}

#[test]
fn removal_from_a_constrained_delaunay_mesh_stays_constrained_delaunay() {
    let mut counts = [0usize; 4];
    for seed in 1..=6u64 {
        let mut mesh = cdt_mesh(seed);
        let faces = constrained_faces(&mesh);
        let vols = region_volumes(&mesh);
        let mut removed = vec![false; mesh.num_points()];
        let mut rng = SplitMix64::new(seed);
        let mut order: Vec<u32> = (0..mesh.num_points() as u32).collect();
        for k in (1..order.len()).rev() {
            let j = (rng.next_u64() % (k as u64 + 1)) as usize;
            order.swap(k, j);
        }
        for (n, &v) in order.iter().enumerate() {
            match remove_vertex(&mut mesh, VertId(v)) {
                Ok(new) => {
                    counts[0] += 1;
                    removed[v as usize] = true;
                    assert!(new.iter().all(|&t| mesh.is_live(t)));
                }
                Err(RemoveError::Constrained(_)) => counts[1] += 1,
                Err(RemoveError::OnHull(_)) => counts[2] += 1,
                Err(RemoveError::NoFilling(_)) => counts[3] += 1,
                Err(e) => panic!("seed {seed}, vertex {v}: {e}"),
            }
            if n % 25 == 0 || n + 1 == order.len() {
                mesh.check(CheckOptions::delaunay())
                    .unwrap_or_else(|e| panic!("seed {seed} after {n} removals: {e}"));
                check_vert_tets(&mesh, &removed);
                assert_eq!(constrained_faces(&mesh), faces);
                let now = region_volumes(&mesh);
                for r in 0..3 {
                    assert!((now[r] - vols[r]).abs() <= 1e-9, "seed {seed}: region {r} volume");
                }
            }
        }
    }
    eprintln!("removed / constrained / hull / no filling: {counts:?}");
    assert!(counts[0] > 300);
}

#[test]
fn remove_and_reinsert_at_the_same_point_gives_the_same_mesh() {
    for seed in 10..=13u64 {
        let mesh = cdt_mesh(seed);
        let before = sorted_tets(&mesh);
        let mut d = Delaunay::from_mesh(mesh);
        let mut done = 0;
        for v in 0..d.mesh().num_points() as u32 {
            let v = VertId(v);
            if d.remove(v).is_err() {
                continue;
            }
            assert_eq!(
                d.reinsert(v, TetId::NONE),
                Ok(Inserted::New(v)),
                "seed {seed}, vertex {}",
                v.0
            );
            done += 1;
            assert_eq!(sorted_tets(d.mesh()), before, "seed {seed}, vertex {}", v.0);
        }
        assert!(done > 50);
    }
}

#[test]
fn remove_move_reinsert_in_a_constrained_mesh() {
    for seed in 20..=23u64 {
        let mesh = cdt_mesh(seed);
        let faces = constrained_faces(&mesh);
        let vols = region_volumes(&mesh);
        let mut d = Delaunay::from_mesh(mesh);
        let mut rng = SplitMix64::new(seed);
        let mut moved = 0;
        for v in 0..d.mesh().num_points() as u32 {
            let v = VertId(v);
            let old = d.mesh().point(v);
            if d.remove(v).is_err() {
                continue;
            }
            let p = old + DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * 0.03;
            d.mesh_mut()
                .set_point(v, p.clamp(DVec3::splat(0.005), DVec3::splat(0.995)));
            match d.reinsert(v, TetId::NONE) {
                Ok(Inserted::New(_)) => moved += 1,
                _ => {
                    // Put it back where it was.
                    d.mesh_mut().set_point(v, old);
                    assert_eq!(d.reinsert(v, TetId::NONE), Ok(Inserted::New(v)));
                }
            }
        }
        assert!(moved > 50);
        let mesh = d.into_mesh();
        mesh.check(CheckOptions::delaunay()).unwrap();
        check_vert_tets(&mesh, &vec![false; mesh.num_points()]);
        assert_eq!(constrained_faces(&mesh), faces);
        let now = region_volumes(&mesh);
        for r in 0..3 {
            assert!(
                (now[r] - vols[r]).abs() <= 1e-9,
                "seed {seed}: {now:?} vs {vols:?}"
            );
        }
    }
}
