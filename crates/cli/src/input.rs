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
}

/// Read a tetrahedral mesh (Medit `.mesh`, or TetGen `.node` with its
/// `.ele`). A file without tetrahedra (a surface mesh) is bad input.
pub fn read_tets(path: &Path) -> Result<Tets, CliError> {
    let mesh: VolumeMesh = cvdt_io::read_volume(path)?;
    mesh.validate()
        .map_err(|defect| CliError::bad_input(path, defect))?;
    if mesh.tets.is_empty() {
        return Err(CliError::bad_input(
            path,
            "no tetrahedra (a surface mesh?): expected a Tetrahedra section with at least one element",
        ));
    }
    Ok(Tets {
        points: mesh.points,
        tets: mesh.tets,
    })
}
