//! Reading input files for the subcommands: the one place the CLI touches
//! `cvdt-io`, so handlers get plain arrays and `CliError`s that name the
//! file, the defect and where.

use std::path::Path;

use cvdt_io::{DVec3, TetLines, VolumeMesh};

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
    let (mesh, at): (VolumeMesh, TetLines) = cvdt_io::read_volume_located(path)?;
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
    check_orientation(path, &at, &mesh.points, &mesh.tets)?;
    Ok(Tets {
        points: mesh.points,
        tets: mesh.tets,
        triangles: mesh.triangles,
    })
}

/// How many of the minority's tetrahedra a message lists.
const LISTED: usize = 5;

/// A mesh from another tool may be oriented either way, but consistently:
/// a degenerate element (exactly flat, or with a repeated vertex) is bad
/// input, and so are the elements oriented against the majority (inverted
/// or overlapping elements), named with their lines. Decided with the exact
/// orientation predicate.
fn check_orientation(
    path: &Path,
    at: &TetLines,
    points: &[DVec3],
    tets: &[[u32; 4]],
) -> Result<(), CliError> {
    use cvdt_predicates::{orient3d, Sign};
    // "tetrahedron 7 (line 30, vertices [..], 1-based)", the line in the
    // .ele beside a .node named as such.
    let place = |k: usize| {
        let line = match at.lines.get(k) {
            Some(l) if at.file.as_path() == path => format!("line {l}, "),
            Some(l) => format!("line {l} of {}, ", at.file.display()),
            None => String::new(),
        };
        format!(
            "tetrahedron {} ({line}vertices {:?}, 1-based)",
            k + 1,
            tets[k].map(|v| v + 1)
        )
    };
    let mut by_sign: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
    for (k, t) in tets.iter().enumerate() {
        let [a, b, c, d] = t.map(|v| points[v as usize].to_array());
        match orient3d(&a, &b, &c, &d) {
            Sign::Zero => {
                return Err(CliError::bad_input(
                    path,
                    format!("{} is degenerate (zero volume)", place(k)),
                ))
            }
            Sign::Positive => by_sign[0].push(k),
            Sign::Negative => by_sign[1].push(k),
        }
    }
    let [pos, neg] = &by_sign;
    if pos.is_empty() || neg.is_empty() {
        return Ok(());
    }
    let (minority, majority) = if neg.len() <= pos.len() {
        (neg, pos)
    } else {
        (pos, neg)
    };
    let listed: Vec<String> = minority.iter().take(LISTED).map(|&k| place(k)).collect();
    let more = match minority.len().saturating_sub(LISTED) {
        0 => String::new(),
        n => format!(" and {n} more"),
    };
    let defect = if minority.len() == majority.len() {
        format!(
            "as many tetrahedra are oriented one way as the other ({} each), so some are inverted or overlap; \
             oriented against tetrahedron {}: {}{more}",
            minority.len(),
            majority[0] + 1,
            listed.join(", ")
        )
    } else {
        format!(
            "{} {} inverted: oriented against the other {} (an inverted or overlapping element): {}{more}",
            crate::error::count(minority.len(), "tetrahedron", "tetrahedra"),
            if minority.len() == 1 { "is" } else { "are" },
            crate::error::count(majority.len(), "tetrahedron", "tetrahedra"),
            listed.join(", ")
        )
    };
    Err(CliError::bad_input(path, defect))
}
