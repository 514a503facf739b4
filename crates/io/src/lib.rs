//! Mesh readers and writers for cvdt: Medit `.mesh`/`.sol`, STL, VTK `.vtu`, TetGen
//! `.node`/`.ele`/`.face` and (read only) `.poly`/`.smesh`, plain `.xyz`, Gmsh `.msh` (4.1
//! ASCII written; 4.1 and 2.2, ASCII or binary, read), OFF and OBJ.
//!
//! The data types are plain arrays (0-based `u32` indices, `glam::DVec3` points), independent of
//! the mesher's `TetMesh`. Readers never panic on malformed input: every defect is an
//! [`Error`] naming the file, the line (or byte offset) and what was expected. Writers stage
//! their output in a temporary file beside the destination and rename it on success, so a failed
//! run leaves no partial file. Floats are written in Rust's shortest round-trip form, so a text
//! round trip is exact.

mod atomic;
mod error;
pub mod medit;
pub mod msh;
pub mod obj;
pub mod off;
pub mod poly;
mod polygon;
pub mod sol;
pub mod stl;
pub mod tetgen;
mod text;
pub mod vtu;
pub mod xyz;

use std::path::Path;

pub use atomic::{check_input_file, check_output_path, Staged};
pub use error::{Error, Location, Result};
pub use glam::DVec3;

/// A triangulated surface: points, 0-based triangles and one surface id per triangle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMesh {
    pub points: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    pub tri_refs: Vec<i32>,
}

/// Where the triangles of a surface read from a polygon format (OBJ, OFF, TetGen `.poly` /
/// `.smesh`) or a Medit `.mesh` are in its file, so that messages name them as the file does: the face each triangle comes
/// from (faces of more than 3 corners are split into triangles, see `polygon.rs`; in Medit each
/// triangle is its own), the line of each face, and the number the format gives its first
/// vertex.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FaceMap {
    /// The format, as messages name it ("OBJ", "OFF", "Medit", "TetGen .poly").
    pub format: &'static str,
    /// What the format calls an entry, as messages name it ("face", "triangle", "facet").
    pub element: &'static str,
    /// The number of the file's first vertex: 1 in OBJ, 0 in OFF.
    pub vertex_base: u32,
    /// The face of each triangle: 0-based, in file order.
    pub tri_face: Vec<u32>,
    /// The line each face starts on (1-based).
    pub face_line: Vec<usize>,
    /// Faces from this one on (0-based) are of another kind, named so and counted from 1 among
    /// themselves: a Medit file's quadrilaterals after its triangles.
    pub second_kind: Option<(u32, &'static str)>,
}

impl FaceMap {
    /// Triangle `t` as the file has it, e.g. `face 7 (line 15)`: its face counted from 1 in file
    /// order, and that face's line (`triangle t` for a triangle the map does not know).
    pub fn name(&self, t: usize) -> String {
        let face = self.tri_face.get(t).map(|&f| f as usize);
        match face.and_then(|f| Some((f, *self.face_line.get(f)?))) {
            Some((f, line)) => match self.second_kind {
                Some((first, kind)) if f >= first as usize => {
                    format!("{kind} {} (line {line})", f - first as usize + 1)
                }
                _ => format!("{} {} (line {line})", self.element, f + 1),
            },
            None => format!("triangle {t}"),
        }
    }

    /// Vertex `v` (0-based, in file order) as the file numbers it.
    pub fn vertex(&self, v: u32) -> u64 {
        u64::from(v) + u64::from(self.vertex_base)
    }

    /// How [`FaceMap::name`] and [`FaceMap::vertex`] count, for messages.
    pub fn convention(&self) -> String {
        let elements = match self.second_kind {
            Some((_, kind)) => format!("{}s and {kind}s", self.element),
            None => format!("{}s", self.element),
        };
        format!(
            "{elements} count from 1 in file order, vertices from {} as {} numbers them",
            self.vertex_base, self.format
        )
    }

    /// Records the `triangles` triangles of the next face, which starts on `line`.
    pub(crate) fn push_face(&mut self, line: usize, triangles: usize) {
        let f = self.face_line.len() as u32;
        self.face_line.push(line);
        self.tri_face.extend(std::iter::repeat_n(f, triangles));
    }
}

/// A tetrahedral mesh: points with references, tets with region ids, and boundary triangles
/// with surface ids (all indices 0-based). A surface mesh is a `VolumeMesh` without tets.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VolumeMesh {
    pub points: Vec<DVec3>,
    pub point_refs: Vec<i32>,
    pub tets: Vec<[u32; 4]>,
    pub tet_refs: Vec<i32>,
    pub triangles: Vec<[u32; 3]>,
    pub tri_refs: Vec<i32>,
}

/// A point set (input of `cvdt delaunay`) with optional TetGen attributes and markers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointSet {
    pub points: Vec<DVec3>,
    /// Attributes per point (may be 0).
    pub num_attributes: usize,
    /// `points.len() * num_attributes` values, point-major.
    pub attributes: Vec<f64>,
    /// One boundary marker per point, when the file has them.
    pub markers: Option<Vec<i32>>,
}

/// Values of one named data array, one per cell (or point).
#[derive(Debug, Clone, Copy)]
pub enum Values<'a> {
    F64(&'a [f64]),
    I32(&'a [i32]),
}

impl Values<'_> {
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named data array.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    pub name: &'a str,
    pub values: Values<'a>,
}

/// Optional data arrays for writers that store them (`.vtu`): per cell (tet, or triangle for a
/// mesh without tets) and per point. Other formats ignore them.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fields<'a> {
    pub cells: &'a [Field<'a>],
    pub points: &'a [Field<'a>],
}

impl SurfaceMesh {
    /// Checks array lengths, index ranges and finite coordinates.
    pub fn validate(&self) -> Result<(), String> {
        check_points(&self.points)?;
        check_cells("triangle", &self.triangles, &self.tri_refs, self.points.len())
    }
}

impl VolumeMesh {
    /// Checks array lengths, index ranges and finite coordinates.
    pub fn validate(&self) -> Result<(), String> {
        check_points(&self.points)?;
        if self.point_refs.len() != self.points.len() {
            return Err(format!(
                "{} point refs for {} points",
                self.point_refs.len(),
                self.points.len()
            ));
        }
        check_cells("tetrahedron", &self.tets, &self.tet_refs, self.points.len())?;
        check_cells("triangle", &self.triangles, &self.tri_refs, self.points.len())
    }

    /// The boundary triangles as a surface (all points kept).
    pub fn surface(&self) -> SurfaceMesh {
        SurfaceMesh {
            points: self.points.clone(),
            triangles: self.triangles.clone(),
            tri_refs: self.tri_refs.clone(),
        }
    }
}

impl From<SurfaceMesh> for VolumeMesh {
    fn from(s: SurfaceMesh) -> Self {
        VolumeMesh {
            point_refs: vec![0; s.points.len()],
            points: s.points,
            triangles: s.triangles,
            tri_refs: s.tri_refs,
            ..Default::default()
        }
    }
}

fn check_points(points: &[DVec3]) -> Result<(), String> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(i) => Err(format!("point {i} is not finite: {}", points[i])),
        None => Ok(()),
    }
}

fn check_cells<const N: usize>(what: &str, cells: &[[u32; N]], refs: &[i32], n: usize) -> Result<(), String> {
    if refs.len() != cells.len() {
        return Err(format!("{} refs for {} {what}s", refs.len(), cells.len()));
    }
    for (i, c) in cells.iter().enumerate() {
        if let Some(v) = c.iter().find(|&&v| v as usize >= n) {
            return Err(format!("{what} {i} uses vertex {v} of {n}"));
        }
    }
    Ok(())
}

pub(crate) fn check_fields(path: &Path, fields: &[Field<'_>], n: usize, what: &str) -> Result<()> {
    for f in fields {
        if f.values.len() != n {
            return Err(Error::InvalidData {
                path: path.to_path_buf(),
                what: format!(
                    "{what} field `{}` has {} values for {n} {what}s",
                    f.name,
                    f.values.len()
                ),
            });
        }
    }
    Ok(())
}

pub(crate) fn invalid(path: &Path, r: Result<(), String>) -> Result<()> {
    r.map_err(|what| Error::InvalidData {
        path: path.to_path_buf(),
        what,
    })
}

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// Writes a volume mesh in the format named by the extension: `.mesh` (Medit), `.msh` (Gmsh 4.1),
/// `.vtu` (VTK, with `fields`), `.node` (TetGen `.node` + `.ele` + `.face` beside it).
pub fn write_volume(path: &Path, mesh: &VolumeMesh, fields: &Fields<'_>) -> Result<()> {
    match extension(path).as_str() {
        "mesh" => medit::write_mesh(path, mesh),
        "msh" => msh::write_msh(path, mesh),
        "vtu" => vtu::write_vtu(path, mesh, fields),
        "node" => tetgen::write_tetgen(path, mesh),
        _ => Err(Error::UnsupportedExtension {
            path: path.to_path_buf(),
            supported: ".mesh .msh .vtu .node",
        }),
    }
}

/// Checks, without writing anything, that [`write_volume`] could create `path` (and for
/// `.node` its `.ele` and `.face` siblings): see [`check_output_path`].
pub fn check_volume_output(path: &Path) -> Result<()> {
    check_output_path(path)?;
    if extension(path) == "node" {
        for ext in ["ele", "face"] {
            check_output_path(&path.with_extension(ext))?;
        }
    }
    Ok(())
}

/// Reads a volume mesh: `.mesh` (Medit), `.node` (TetGen, with `.ele`/`.face` beside it) or
/// `.msh` (Gmsh MSH 4.1 or 2.2, ASCII or binary).
pub fn read_volume(path: &Path) -> Result<VolumeMesh> {
    check_input_file(path)?;
    match extension(path).as_str() {
        "mesh" => medit::read_mesh(path),
        "node" => tetgen::read_tetgen(path),
        "msh" => msh::read_msh(path),
        _ => Err(Error::UnsupportedExtension {
            path: path.to_path_buf(),
            supported: ".mesh .node .msh",
        }),
    }
}

/// Where the tetrahedra of a volume mesh read by [`read_volume_located`] are: the file that lists
/// them (the `.ele` beside a `.node`, else the file itself) and the line each starts on.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TetLines {
    pub file: std::path::PathBuf,
    /// The line of each tetrahedron, in order (1-based).
    pub lines: Vec<usize>,
}

/// [`read_volume`], and where each tetrahedron is in its file, for messages.
pub fn read_volume_located(path: &Path) -> Result<(VolumeMesh, TetLines)> {
    check_input_file(path)?;
    let (mesh, file, lines) = match extension(path).as_str() {
        "mesh" => {
            let p = medit::parse_located(&atomic::read_all(path)?, path)?;
            (p.mesh, path.to_path_buf(), p.tet_lines)
        }
        "node" => {
            let (m, lines) = tetgen::read_tetgen_located(path)?;
            (m, path.with_extension("ele"), lines)
        }
        "msh" => {
            let (m, lines) = msh::parse_msh_located(&atomic::read_all(path)?, path)?;
            (m, path.to_path_buf(), lines)
        }
        _ => return read_volume(path).map(|m| (m, TetLines::default())),
    };
    Ok((mesh, TetLines { file, lines }))
}

/// Reads a triangulated surface: `.stl`, `.mesh` / `.msh` (their triangles), `.off`, `.obj`, or a
/// TetGen `.poly` / `.smesh` piecewise linear complex (its facets triangulated, boundary markers as
/// triangle refs, facets as the file orders them; [`poly::read_poly`] also gives its volume holes
/// and regions).
pub fn read_surface(path: &Path) -> Result<SurfaceMesh> {
    check_input_file(path)?;
    match extension(path).as_str() {
        "stl" => stl::read_stl(path),
        "mesh" => medit::read_mesh(path).map(|m| m.surface()),
        "msh" => msh::read_msh(path).map(|m| m.surface()),
        "off" => off::read_off(path),
        "obj" => obj::read_obj(path),
        "poly" => poly::read_poly(path).map(|p| p.surface),
        "smesh" => poly::read_smesh(path).map(|p| p.surface),
        _ => Err(Error::UnsupportedExtension {
            path: path.to_path_buf(),
            supported: ".stl .mesh .msh .off .obj .poly .smesh",
        }),
    }
}

/// [`read_surface`], and for OBJ, OFF, Medit and TetGen `.poly`/`.smesh` where each triangle is in
/// the file (`None` for the other formats, whose triangles are the file's own, in order).
pub fn read_surface_with_faces(path: &Path) -> Result<(SurfaceMesh, Option<FaceMap>)> {
    check_input_file(path)?;
    match extension(path).as_str() {
        "off" => off::read_off_with_faces(path).map(|(m, f)| (m, Some(f))),
        "obj" => obj::read_obj_with_faces(path).map(|(m, f)| (m, Some(f))),
        "mesh" => medit::read_surface_with_faces(path).map(|(m, f)| (m, Some(f))),
        "poly" => poly::read_poly(path).map(|p| (p.surface, Some(p.faces))),
        "smesh" => poly::read_smesh(path).map(|p| (p.surface, Some(p.faces))),
        _ => read_surface(path).map(|m| (m, None)),
    }
}

/// Writes a triangulated surface: `.stl` (binary), `.mesh`, `.off`, `.obj`.
pub fn write_surface(path: &Path, mesh: &SurfaceMesh) -> Result<()> {
    match extension(path).as_str() {
        "stl" => stl::write_stl(path, mesh),
        "mesh" => medit::write_mesh(path, &VolumeMesh::from(mesh.clone())),
        "off" => off::write_off(path, mesh),
        "obj" => obj::write_obj(path, mesh),
        _ => Err(Error::UnsupportedExtension {
            path: path.to_path_buf(),
            supported: ".stl .mesh .off .obj",
        }),
    }
}

/// Reads a point set: `.node` (TetGen) or `.xyz`.
pub fn read_points(path: &Path) -> Result<PointSet> {
    check_input_file(path)?;
    match extension(path).as_str() {
        "node" => tetgen::read_node(path),
        "xyz" => xyz::read_xyz(path),
        _ => Err(Error::UnsupportedExtension {
            path: path.to_path_buf(),
            supported: ".node .xyz",
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_volume_dispatches_by_extension() {
        let m = medit::tests::sample();
        let dir = tempfile::tempdir().unwrap();
        for ext in ["mesh", "MSH", "vtu", "node"] {
            write_volume(&dir.path().join(format!("m.{ext}")), &m, &Fields::default()).unwrap();
        }
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["m.MSH", "m.ele", "m.face", "m.mesh", "m.node", "m.vtu"]);
        assert_eq!(read_volume(&dir.path().join("m.mesh")).unwrap(), m);
        assert_eq!(read_volume(&dir.path().join("m.node")).unwrap(), m);
        // .msh groups elements by entity: same points, same element counts.
        let msh = read_volume(&dir.path().join("m.MSH")).unwrap();
        assert_eq!(
            (msh.points.len(), msh.tets.len(), msh.triangles.len()),
            (m.points.len(), m.tets.len(), m.triangles.len())
        );
        assert_eq!(read_surface(&dir.path().join("m.mesh")).unwrap(), m.surface());
    }

    /// Each format's tetrahedra are located on their own lines: the entry's line of a `.mesh`
    /// and of the `.ele` beside a `.node` (which names that file), the element's line of a
    /// `.msh`.
    #[test]
    fn volume_tetrahedra_are_located_on_their_lines() {
        let m = medit::tests::sample();
        let dir = tempfile::tempdir().unwrap();
        for ext in ["mesh", "node", "msh"] {
            let p = dir.path().join(format!("m.{ext}"));
            write_volume(&p, &m, &Fields::default()).unwrap();
            let (read, at) = read_volume_located(&p).unwrap();
            assert_eq!(read.tets.len(), m.tets.len(), "{ext}");
            let file = if ext == "node" {
                p.with_extension("ele")
            } else {
                p.clone()
            };
            assert_eq!(at.file, file);
            let text = std::fs::read_to_string(&file).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            for (t, &l) in read.tets.iter().zip(&at.lines) {
                let words: Vec<&str> = lines[l - 1].split_whitespace().collect();
                let want: Vec<String> = t.iter().map(|v| (v + 1).to_string()).collect();
                let shift = usize::from(ext != "mesh");
                assert_eq!(words[shift..shift + 4], want, "{ext}: line {l}");
            }
        }
    }

    /// A folder is refused as a folder, even without a known extension.
    #[test]
    fn folder_inputs_are_named_folders() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["plain", "dir.stl", "dir.node"] {
            let p = dir.path().join(name);
            std::fs::create_dir(&p).unwrap();
            for r in [
                read_surface(&p).map(drop),
                read_volume(&p).map(drop),
                read_points(&p).map(drop),
            ] {
                let msg = r.unwrap_err().to_string();
                assert_eq!(msg, format!("{}: is a folder, expected a file", p.display()));
            }
        }
    }

    #[test]
    fn unsupported_extensions() {
        let m = VolumeMesh::default();
        let p = Path::new("out.ply");
        assert!(matches!(
            write_volume(p, &m, &Fields::default()),
            Err(Error::UnsupportedExtension { .. })
        ));
        assert!(matches!(read_surface(p), Err(Error::UnsupportedExtension { .. })));
        // The message lists every extension read_surface reads.
        let msg = read_surface(Path::new("cube.ply")).unwrap_err().to_string();
        for ext in [".stl", ".mesh", ".msh", ".off", ".obj", ".poly", ".smesh"] {
            assert!(
                msg.split_whitespace().any(|w| w.trim_end_matches(',') == ext),
                "{ext}: {msg}"
            );
        }
        assert!(matches!(
            read_points(Path::new("noext")),
            Err(Error::UnsupportedExtension { .. })
        ));
    }

    #[test]
    fn invalid_mesh_writes_nothing_in_any_format() {
        let mut m = medit::tests::sample();
        m.tri_refs.pop();
        let dir = tempfile::tempdir().unwrap();
        for ext in ["mesh", "msh", "vtu", "node"] {
            let r = write_volume(&dir.path().join(format!("m.{ext}")), &m, &Fields::default());
            assert!(matches!(r, Err(Error::InvalidData { .. })), "{ext}");
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    /// `.node` output is three files: a folder in the way of `.ele` fails the check up front,
    /// and the writer commits none of them.
    #[test]
    fn node_output_with_a_folder_in_the_way_writes_nothing() {
        let m = medit::tests::sample();
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("m.ele")).unwrap();
        let node = dir.path().join("m.node");
        let e = check_volume_output(&node).unwrap_err();
        assert!(e.to_string().contains("m.ele"), "{e}");
        assert!(check_volume_output(&dir.path().join("other.node")).is_ok());
        let e = write_volume(&node, &m, &Fields::default()).unwrap_err();
        assert!(e.to_string().contains("m.ele: is a folder"), "{e}");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["m.ele"], "m.node must not be written");
    }

    #[test]
    fn missing_file_names_the_path() {
        let e = read_surface(Path::new("/nonexistent/x.stl")).unwrap_err();
        assert!(matches!(&e, Error::Io { path, .. } if path == Path::new("/nonexistent/x.stl")));
        assert!(e.to_string().starts_with("/nonexistent/x.stl"));
    }

    #[test]
    fn points_from_node_and_xyz() {
        let dir = tempfile::tempdir().unwrap();
        let pts = vec![DVec3::new(0.5, 1.0, 2.0), DVec3::new(-1.0, 0.0, 1e-3)];
        xyz::write_xyz(&dir.path().join("p.xyz"), &pts).unwrap();
        assert_eq!(read_points(&dir.path().join("p.xyz")).unwrap().points, pts);
        let set = PointSet {
            points: pts.clone(),
            ..Default::default()
        };
        tetgen::write_node(&dir.path().join("p.node"), &set).unwrap();
        assert_eq!(read_points(&dir.path().join("p.node")).unwrap(), set);
    }

    /// Deterministic byte mutations (xorshift) of valid files: every parser returns, never panics.
    #[test]
    fn mutated_inputs_never_panic() {
        let m = medit::tests::sample();
        let mut texts: Vec<(&str, Vec<u8>)> = Vec::new();
        let mut buf = Vec::new();
        medit::write_mesh_to(&mut buf, &m).unwrap();
        texts.push(("mesh", std::mem::take(&mut buf)));
        msh::write_msh_to(&mut buf, &m).unwrap();
        texts.push(("msh", std::mem::take(&mut buf)));
        stl::write_stl_to(&mut buf, &m.surface()).unwrap();
        texts.push(("stl", std::mem::take(&mut buf)));
        sol::write_sol_to(&mut buf, &[1.0, 2.0, 0.5]).unwrap();
        texts.push(("sol", std::mem::take(&mut buf)));
        texts.push((
            "node",
            b"3 3 1 1\n1 0 0 0 5 1\n2 1 0 0 5 1\n3 0 1 0 5 0\n".to_vec(),
        ));
        texts.push(("off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec()));
        texts.push(("obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec()));
        texts.push(("xyz", b"0 0 0\n1 2 3\n".to_vec()));
        // A square with a square hole (bridged ear clipping), a non-convex quad, a triangle; parts 3-4.
        texts.push((
            "poly",
            b"9 3 0 1\n1 0 0 0 1\n2 4 0 0 1\n3 4 4 0 1\n4 0 4 0 1\n5 1 1 0 0\n6 3 1 0 0\n\
7 3 3 0 0\n8 1 3 0 0\n9 2 2 0 0\n3 1\n2 1 7\n4 1 2 3 4\n4 5 6 7 8\n1 2 2 0\n\
1 0 3\n4 1 2 9 4\n1 0 2\n3 1 5 9\n1\n1 2 2 -1\n1\n1 2 2 1 7 0.5\n"
                .to_vec(),
        ));
        texts.push((
            "smesh",
            b"4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n4 1\n3 0 2 1 1\n3 0 1 3 2\n\
3 0 3 2 3\n3 1 2\n3 4\n0\n"
                .to_vec(),
        ));
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let alphabet = b"0123456789 \n#.-+eE$nafEndVertices\xff";
        let p = Path::new("fuzz");
        for (kind, good) in &texts {
            for _ in 0..400 {
                let mut b = good.clone();
                for _ in 0..1 + rand() % 4 {
                    let i = (rand() % b.len() as u64) as usize;
                    match rand() % 3 {
                        0 => b[i] = alphabet[(rand() % alphabet.len() as u64) as usize],
                        1 => {
                            b.remove(i);
                        }
                        _ => b.truncate(i),
                    }
                    if b.is_empty() {
                        break;
                    }
                }
                let _ = match *kind {
                    "mesh" => medit::parse_mesh(&b, p).map(drop),
                    "msh" => msh::parse_msh(&b, p).map(drop),
                    "stl" => stl::parse_stl(&b, p).map(drop),
                    "sol" => sol::parse_sol(&b, p).map(drop),
                    "node" => tetgen::parse_node(&b, p).map(drop),
                    "off" => off::parse_off(&b, p).map(drop),
                    "obj" => obj::parse_obj(&b, p).map(drop),
                    "poly" => poly::parse_poly(&b, p).map(drop),
                    "smesh" => poly::parse_smesh(&b, p).map(drop),
                    _ => xyz::parse_xyz(&b, p).map(drop),
                };
            }
        }
    }
}
