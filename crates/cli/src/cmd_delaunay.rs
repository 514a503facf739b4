//! `cvdt delaunay POINTS [-o OUT] [--stats-json FILE]`: the Delaunay
//! tetrahedralization of a point set (TetGen .node or .xyz), with the
//! arguments of DESIGN.md's command-line contract. Duplicates are merged
//! and counted, and OUT holds only the vertices of the tetrahedralization
//! (the input points without their duplicates, in input order); coplanar or
//! collinear input is bad input (exit 1).

use std::path::PathBuf;
use std::time::Instant;

use cvdt_delaunay3d::Delaunay;
use glam::DVec3;

use clap::Args;

use crate::error::{count, CliError};

/// Arguments of `cvdt delaunay`.
#[derive(Debug, Clone, Args)]
pub struct DelaunayArgs {
    /// Point set: .node (TetGen) or .xyz (x y z per line).
    #[arg(value_name = "POINTS")]
    pub points: PathBuf,
    /// Output mesh; its extension picks the format (.mesh .msh .vtu .node;
    /// .node also writes .ele and .face beside it). Without -o nothing is
    /// written, only the counts are printed.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Write { "points", "duplicates", "tets", "seconds" } as JSON
    /// (seconds: the kernel alone, no file I/O).
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
}

/// Run `cvdt delaunay`.
pub fn run(args: &DelaunayArgs) -> Result<(), CliError> {
    crate::cmd_mesh::check_outputs(args.output.as_deref(), args.stats_json.as_deref())?;
    crate::cmd_mesh::check_not_inputs(
        args.output.as_deref(),
        args.stats_json.as_deref(),
        std::slice::from_ref(&args.points),
    )?;
    crate::cmd_mesh::check_destinations(args.output.as_deref(), args.stats_json.as_deref())?;
    let set = cvdt_io::read_points(&args.points)?;
    let t = Instant::now();
    let (mesh, report) =
        Delaunay::from_points(&set.points).map_err(|e| CliError::bad_input(&args.points, e))?;
    let seconds = t.elapsed().as_secs_f64();
    let tets: Vec<[u32; 4]> = mesh.finite_tets().map(|t| mesh.tet(t).map(|v| v.0)).collect();
    // The kernel keeps a merged duplicate as an isolated vertex (no
    // tetrahedron), which OUT used to list as a vertex.
    let (points, tets) = used_vertices(mesh.points(), tets);
    let stats = serde_json::json!({
        "points": report.inserted,
        "duplicates": report.duplicates.len(),
        "tets": tets.len(),
        "seconds": seconds,
    });
    // All or nothing: stage the statistics, write the mesh, then commit.
    let staged = match &args.stats_json {
        Some(path) => {
            let text = serde_json::to_string_pretty(&stats).map_err(|e| CliError::Internal(e.to_string()))?;
            Some(cvdt_io::Staged::bytes(path, text.as_bytes())?)
        }
        None => None,
    };
    if let Some(out) = &args.output {
        let vm = cvdt_io::VolumeMesh {
            point_refs: vec![0; points.len()],
            points,
            tet_refs: vec![1; tets.len()],
            tets: tets.clone(),
            ..Default::default()
        };
        cvdt_io::write_volume(out, &vm, &cvdt_io::Fields::default())?;
    }
    if let Some(s) = staged {
        s.commit()?;
    }
    if let Some(out) = &args.output {
        eprintln!("cvdt: {}", crate::cmd_mesh::wrote_message(out, tets.len()));
    }
    let duplicates = report.duplicates.len();
    crate::error::print(&format!(
        "{} ({} merged), {}, {seconds:.3} s\n",
        count(report.inserted, "point", "points"),
        count(duplicates, "duplicate", "duplicates"),
        count(tets.len(), "tetrahedron", "tetrahedra"),
    ))
}

/// The points some tetrahedron uses, in their order, and the tetrahedra
/// renumbered into them.
fn used_vertices(points: &[DVec3], mut tets: Vec<[u32; 4]>) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let mut used = vec![false; points.len()];
    for &v in tets.iter().flatten() {
        used[v as usize] = true;
    }
    let mut new_id = vec![u32::MAX; points.len()];
    let mut kept = Vec::new();
    for (v, p) in points.iter().enumerate() {
        if used[v] {
            new_id[v] = kept.len() as u32;
            kept.push(*p);
        }
    }
    for v in tets.iter_mut().flatten() {
        *v = new_id[*v as usize];
    }
    (kept, tets)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unused_points_are_dropped_and_tets_renumbered() {
        let p: Vec<DVec3> = (0..6).map(|i| DVec3::splat(i as f64)).collect();
        let (used, tets) = used_vertices(&p, vec![[5, 1, 3, 4], [1, 3, 4, 0]]);
        assert_eq!(used, [p[0], p[1], p[3], p[4], p[5]]);
        assert_eq!(tets, [[4, 1, 2, 3], [1, 2, 3, 0]]);
    }
}
