//! Probe: recover the boundary of a Medit surface and print statistics.
use cvdt_boundary_recovery::{classify_regions, recover, surface, RecoveryOptions};
use cvdt_tetmesh::CheckOptions;
fn main() {
    for path in std::env::args().skip(1) {
        let s = read(&path);
        let t0 = std::time::Instant::now();
        let surf =
            surface::validate_surface(&s.points, &s.triangles, &s.tri_refs, &Default::default()).unwrap();
        let t1 = t0.elapsed();
        let mut rec = recover(&surf, &RecoveryOptions::default()).unwrap();
        let t2 = t0.elapsed();
        let rep = classify_regions(&mut rec, &surf);
        let t3 = t0.elapsed();
        rec.delaunay.mesh().check(CheckOptions::delaunay()).unwrap();
        println!("{path}: validate {:?} recover {:?} regions {:?}; steiner edge {} face {} rounds {}; regions {:?}", t1, t2 - t1, t3 - t2, rec.steiner_edge, rec.steiner_face, rec.rounds, rep.regions);
    }
}

struct S {
    points: Vec<glam::DVec3>,
    triangles: Vec<[u32; 3]>,
    tri_refs: Vec<i32>,
}
/// Minimal Medit surface reader for this probe only.
fn read(path: &str) -> S {
    let text = std::fs::read_to_string(path).unwrap();
    let mut w = text.split_whitespace();
    let mut s = S {
        points: vec![],
        triangles: vec![],
        tri_refs: vec![],
    };
    while let Some(tok) = w.next() {
        match tok {
            "Vertices" => {
                let n: usize = w.next().unwrap().parse().unwrap();
                for _ in 0..n {
                    let v: Vec<f64> = (0..4).map(|_| w.next().unwrap().parse().unwrap()).collect();
                    s.points.push(glam::DVec3::new(v[0], v[1], v[2]));
                }
            }
            "Triangles" => {
                let n: usize = w.next().unwrap().parse().unwrap();
                for _ in 0..n {
                    let v: Vec<i64> = (0..4).map(|_| w.next().unwrap().parse().unwrap()).collect();
                    s.triangles
                        .push([v[0] as u32 - 1, v[1] as u32 - 1, v[2] as u32 - 1]);
                    s.tri_refs.push(v[3] as i32);
                }
            }
            _ => {}
        }
    }
    s
}
