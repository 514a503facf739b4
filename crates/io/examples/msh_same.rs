//! Reads `.msh` files (any flavour cvdt-io reads) and checks that each gives the same mesh as
//! the first: the same triangles and tets with the same refs, in order, and the same points, or
//! points within `--tolerance` (relative to the bounding box; Gmsh's ASCII writer prints 16
//! significant digits, which does not always round-trip a double, so its ASCII and binary files
//! of one mesh differ in the last bits). Prints one line per file with the largest coordinate
//! difference, and exits with status 1 when one differs or fails to read. Used by the dev-only
//! `tests/gmsh_msh_check.py`, which has Gmsh write one mesh in every MSH flavour.

use std::path::PathBuf;
use std::process::ExitCode;

use cvdt_io::DVec3;

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut tolerance = 0.0;
    if let Some(k) = args.iter().position(|a| a == "--tolerance") {
        tolerance = args.get(k + 1).and_then(|t| t.parse().ok()).unwrap_or(f64::NAN);
        args.drain(k..(k + 2).min(args.len()));
    }
    let mut first: Option<cvdt_io::VolumeMesh> = None;
    let mut ok = true;
    for f in args.iter().map(PathBuf::from) {
        match cvdt_io::msh::read_msh(&f) {
            Ok(m) => {
                let a = first.get_or_insert_with(|| m.clone());
                let (lo, hi) = a
                    .points
                    .iter()
                    .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), p| {
                        (l.min(*p), h.max(*p))
                    });
                let diagonal = (hi - lo).length().max(f64::MIN_POSITIVE);
                let moved = (a.points.len() == m.points.len()).then(|| {
                    a.points
                        .iter()
                        .zip(&m.points)
                        .map(|(p, q)| (*p - *q).abs().max_element())
                        .fold(0.0, f64::max)
                });
                let same = moved.is_some_and(|d| d <= tolerance * diagonal)
                    && (&a.triangles, &a.tri_refs, &a.tets, &a.tet_refs)
                        == (&m.triangles, &m.tri_refs, &m.tets, &m.tet_refs);
                ok &= same;
                println!(
                    "{} {}: largest coordinate difference {:?}, {} points, {} triangles, {} tets, triangle refs {:?}, tet refs {:?}",
                    if same { "same" } else { "DIFFERS" },
                    f.display(),
                    moved,
                    m.points.len(),
                    m.triangles.len(),
                    m.tets.len(),
                    refs(&m.tri_refs),
                    refs(&m.tet_refs),
                );
            }
            Err(e) => {
                ok = false;
                println!("FAILED {e}");
            }
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// The distinct refs, sorted.
fn refs(r: &[i32]) -> Vec<i32> {
    let mut v = r.to_vec();
    v.sort_unstable();
    v.dedup();
    v
}
