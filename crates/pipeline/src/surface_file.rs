//! Surface files as pipeline [`Input`]: the readers of `cvdt-io`, and for a
//! TetGen `.poly` / `.smesh` piecewise linear complex its facets oriented as
//! cvdt reads surfaces (`cvdt_boundary_recovery::surface::orient_plc`): TetGen
//! ignores the order of a facet's corners and removes the regions holding a
//! volume hole point, where cvdt tells cavities from material by each shell's
//! orientation. So each shell is oriented consistently and outwards, and
//! inwards (a cavity) where a hole point lies directly inside it; without hole
//! points a nested shell whose facets agree keeps the file's orientation. The
//! regions of part 4 are not used (cvdt numbers the regions itself): the
//! notes say so, as they say which hole points remove nothing.

use std::path::Path;

use cvdt_boundary_recovery::surface::orient_plc;

use crate::messages::FileNames;
use crate::Input;

/// Read the surface file `path` as pipeline input, with notes on what of it
/// is not used (for warnings). A hole point on the surface, or one cvdt
/// cannot mesh (see `SurfaceError::HoleInOuterRegion`, `NestedHoles`), is a
/// defect of the file.
pub fn read_surface(path: &Path) -> Result<(Input, Vec<String>), cvdt_io::Error> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let plc = match ext.as_str() {
        "poly" => Some(cvdt_io::poly::read_poly(path)?),
        "smesh" => Some(cvdt_io::poly::read_smesh(path)?),
        _ => None,
    };
    let Some(plc) = plc else {
        let (s, faces) = cvdt_io::read_surface_with_faces(path)?;
        let input = Input {
            points: s.points,
            triangles: s.triangles,
            tri_refs: s.tri_refs,
            point_sizes: None,
            faces,
        };
        return Ok((input, Vec::new()));
    };
    let mut s = plc.surface;
    let faces = plc.faces;
    let report =
        orient_plc(&s.points, &mut s.triangles, &plc.holes).map_err(|e| cvdt_io::Error::WrongFormat {
            path: path.to_path_buf(),
            format: faces.format,
            why: e.describe(&FileNames(&faces)),
        })?;
    let file = path.display();
    let mut notes = Vec::new();
    for &h in &report.holes_outside {
        notes.push(format!(
            "{file}: volume hole {} at {:?} lies outside the surface and removes nothing",
            h + 1,
            plc.holes[h].to_array()
        ));
    }
    for &(_, t) in &report.inward_without_hole {
        notes.push(format!(
            "{file}: the shell of {} is listed inwards and is meshed as a cavity, although the file lists no \
             volume hole (TetGen would fill it): put a hole point in it, or list its facets outwards, to say \
             which",
            faces.name(t)
        ));
    }
    if !plc.regions.is_empty() {
        let n = plc.regions.len();
        let regions = match n {
            1 => "1 region (its attribute and volume bound) is".to_owned(),
            n => format!("{n} regions (their attributes and volume bounds) are"),
        };
        notes.push(format!(
            "{file}: part 4's {regions} ignored: cvdt numbers the regions itself (1 inside the outermost \
             shells, then 2, 3, ... inside each inclusion, in the order of their facets) and sizes elements by \
             the sizing field"
        ));
    }
    let input = Input {
        points: s.points,
        triangles: s.triangles,
        tri_refs: s.tri_refs,
        point_sizes: None,
        faces: Some(faces),
    };
    Ok((input, notes))
}
