//! Reading input files for the subcommands: the one place the CLI touches
//! `cvdt-io`, so handlers get plain arrays and `CliError`s that name the
//! file, the defect and where.

use std::path::Path;

use cvdt_io::{DVec3, VolumeMesh};

use crate::error::CliError;

/// Tetrahedra as raw arrays: 0-based indices into `points`, any orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct Tets {
    /// Vertex coordinates.
    pub points: Vec<DVec3>,
    /// Four vertex indices per tetrahedron.
    pub tets: Vec<[u32; 4]>,
    /// The file's triangles (boundary and interface faces), if any.
    pub triangles: Vec<[u32; 3]>,
}

/// Read a tetrahedral mesh (Medit `.mesh`, or TetGen `.node` with its
/// `.ele`). A file without tetrahedra (a surface mesh) is bad input.
pub fn read_tets(path: &Path) -> Result<Tets, CliError> {
    let mesh: VolumeMesh = cvdt_io::read_volume(path)?;
    mesh.validate()
        .map_err(|defect| CliError::bad_input(path, defect))?;
    if mesh.tets.is_empty() {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let ele = path.with_extension("ele");
        let why = match ext.as_str() {
            "node" if !ele.exists() => format!(
                "no tetrahedra: TetGen keeps them in a .ele file beside the .node, and {} does not exist",
                ele.display()
            ),
            "node" => format!("no tetrahedra: {} lists none", ele.display()),
            "msh" => "no tetrahedra (a surface mesh?): expected elements of type 4 in $Elements".to_owned(),
            _ => "no tetrahedra (a surface mesh?): expected a Tetrahedra section with at least one element"
                .to_owned(),
        };
        return Err(CliError::bad_input(path, why));
    }
    check_orientation(path, &mesh.points, &mesh.tets)?;
    Ok(Tets {
        points: mesh.points,
        tets: mesh.tets,
        triangles: mesh.triangles,
    })
}

/// A mesh from another tool may be oriented either way, but consistently:
/// a degenerate element (exactly flat, or with a repeated vertex) or one
/// oriented against the first element is bad input (an inverted or
/// overlapping element). Decided with the exact orientation predicate.
fn check_orientation(path: &Path, points: &[DVec3], tets: &[[u32; 4]]) -> Result<(), CliError> {
    use cvdt_predicates::{orient3d, Sign};
    let mut first = None;
    for (k, t) in tets.iter().enumerate() {
        let [a, b, c, d] = t.map(|v| points[v as usize].to_array());
        let s = orient3d(&a, &b, &c, &d);
        let place = || format!("tetrahedron {} (vertices {:?}, 1-based)", k + 1, t.map(|v| v + 1));
        if s == Sign::Zero {
            return Err(CliError::bad_input(
                path,
                format!("{} is degenerate (zero volume)", place()),
            ));
        }
        match first {
            None => first = Some(s),
            Some(f) if f != s => {
                return Err(CliError::bad_input(
                    path,
                    format!(
                        "{} is inverted: its orientation differs from tetrahedron 1's",
                        place()
                    ),
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}
