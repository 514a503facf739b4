//! Writes a small two-region cube mesh in every output format of cvdt-io into a folder (first
//! argument, default `target/io-samples`), for external checks such as `tests/meshio_check.py`.

use std::collections::HashMap;
use std::path::PathBuf;

use cvdt_io::{DVec3, Field, Fields, Values, VolumeMesh};

/// Unit cube as 6 tets around the diagonal 0-6 (Kuhn split); x < y tets are region 2.
fn cube() -> VolumeMesh {
    let points: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64 * 1.5))
        .collect();
    let paths = [[1, 3], [1, 5], [2, 3], [2, 6], [4, 5], [4, 6]];
    let tets: Vec<[u32; 4]> = paths
        .iter()
        .map(|&[a, b]| {
            let t = [0u32, a, b, 7];
            let p = t.map(|v| points[v as usize]);
            let vol = (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0]));
            if vol > 0.0 {
                t
            } else {
                [t[0], t[2], t[1], t[3]]
            }
        })
        .collect();
    let tet_refs: Vec<i32> = paths.iter().map(|&[a, _]| if a == 1 { 1 } else { 2 }).collect();
    let mut faces: HashMap<[u32; 3], ([u32; 3], usize)> = HashMap::new();
    for t in &tets {
        for f in [
            [t[1], t[2], t[3]],
            [t[0], t[3], t[2]],
            [t[0], t[1], t[3]],
            [t[0], t[2], t[1]],
        ] {
            let mut k = f;
            k.sort();
            faces.entry(k).or_insert((f, 0)).1 += 1;
        }
    }
    let mut triangles: Vec<[u32; 3]> = faces.values().filter(|(_, n)| *n == 1).map(|(f, _)| *f).collect();
    triangles.sort();
    let tri_refs = triangles
        .iter()
        .map(|t| {
            let c = t.iter().map(|&v| points[v as usize]).sum::<DVec3>() / 3.0;
            if c.z == 0.0 || c.z == 1.5 {
                1
            } else {
                3
            }
        })
        .collect();
    VolumeMesh {
        point_refs: vec![0; 8],
        points,
        tets,
        tet_refs,
        triangles,
        tri_refs,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/io-samples".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let mesh = cube();
    let quality: Vec<f64> = (0..mesh.tets.len()).map(|i| 0.5 + i as f64 / 100.0).collect();
    let h: Vec<f64> = mesh.points.iter().map(|p| 0.1 + p.x).collect();
    let cells = [Field {
        name: "quality",
        values: Values::F64(&quality),
    }];
    let points = [Field {
        name: "H",
        values: Values::F64(&h),
    }];
    let fields = Fields {
        cells: &cells,
        points: &points,
    };
    for ext in ["mesh", "msh", "vtu", "node"] {
        cvdt_io::write_volume(&dir.join(format!("cube.{ext}")), &mesh, &fields)?;
    }
    cvdt_io::write_surface(&dir.join("cube.stl"), &mesh.surface())?;
    cvdt_io::sol::write_sol(&dir.join("cube.sol"), &h)?;
    println!(
        "{{\"dir\": \"{}\", \"points\": {}, \"tets\": {}, \"triangles\": {}}}",
        dir.display(),
        mesh.points.len(),
        mesh.tets.len(),
        mesh.triangles.len()
    );
    Ok(())
}
