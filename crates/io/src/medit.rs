//! Medit `.mesh` ASCII reader and writer (INRIA Medit / libMeshb format, MeshVersionFormatted
//! 1–3, Dimension 3): Vertices, Triangles, Quadrilaterals (each read as two triangles on its
//! corners with its reference, like the faces of OBJ and OFF files) and Tetrahedra with
//! references; other known sections (Edges, Corners, Ridges, Normals, ...) are skipped by their
//! counts; keywords are case-insensitive and `#` starts a comment. The file ends at `End`, or at
//! its end after a complete section (many writers leave `End` out); a file cut inside a section is
//! an error at that line, and so is an entry short of a number (reported on its own line).

use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{capacity, parse_f64, write_int_line, Lexer, Token, F};
use crate::VolumeMesh;

/// Sections skipped by count: keyword and numbers per entry (Dimension 3).
const SKIPPED: &[(&str, usize)] = &[
    ("edges", 3),
    ("hexahedra", 9),
    ("prisms", 7),
    ("pyramids", 6),
    ("corners", 1),
    ("requiredvertices", 1),
    ("ridges", 1),
    ("requirededges", 1),
    ("requiredtriangles", 1),
    ("requiredquadrilaterals", 1),
    ("requiredtetrahedra", 1),
    ("normals", 3),
    ("normalatvertices", 2),
    ("normalattrianglevertices", 3),
    ("normalatquadrilateralvertices", 3),
    ("tangents", 3),
    ("tangentatvertices", 2),
    ("tangentatedges", 3),
];

const READ: &[&str] = &[
    "meshversionformatted",
    "dimension",
    "vertices",
    "triangles",
    "quadrilaterals",
    "tetrahedra",
    "end",
];

fn is_keyword(s: &str) -> bool {
    let s = s.to_ascii_lowercase();
    READ.contains(&s.as_str()) || SKIPPED.iter().any(|(k, _)| *k == s)
}

/// Reads a Medit `.mesh` file.
pub fn read_mesh(path: &Path) -> Result<VolumeMesh> {
    parse_mesh(&crate::atomic::read_all(path)?, path)
}

/// The triangles of a `.mesh` file as a surface (each quadrilateral split in two), with the place
/// of each in the file: its triangle or quadrilateral, counted from 1 in its section, and that
/// entry's line (Medit counts vertices from 1).
pub fn read_surface_with_faces(path: &Path) -> Result<(crate::SurfaceMesh, crate::FaceMap)> {
    let parsed = parse_located(&crate::atomic::read_all(path)?, path)?;
    Ok((parsed.mesh.surface(), parsed.faces))
}

/// A parsed `.mesh` file and where its elements are in it.
pub(crate) struct Located {
    pub mesh: VolumeMesh,
    /// The entry of each triangle of `mesh`: triangles, then quadrilaterals (two triangles each).
    pub faces: crate::FaceMap,
    /// The line of each tetrahedron.
    pub tet_lines: Vec<usize>,
}

/// The vertex indices of the element sections, checked once Vertices is known (it may come
/// after them): the first index below 1 and the largest one, with their lines.
#[derive(Default)]
struct Indices {
    low: Option<(i64, usize)>,
    max: (i64, usize),
}

impl Indices {
    fn note(&mut self, i: i64, line: usize) {
        if i < 1 && self.low.is_none() {
            self.low = Some((i, line));
        }
        if i > self.max.0 {
            self.max = (i, line);
        }
    }

    /// The index out of `1..=n` seen first, if any.
    fn check(&self, n: usize, seen_vertices: bool, path: &Path) -> Result<()> {
        let high = (self.max.0 > n as i64).then_some(self.max);
        let bad = match (self.low, high) {
            (Some(l), Some(h)) => Some(if l.1 <= h.1 { l } else { h }),
            (l, h) => l.or(h),
        };
        let Some((index, line)) = bad else {
            return Ok(());
        };
        if !seen_vertices {
            return Err(Error::Count {
                path: path.to_path_buf(),
                at: Location::Line(line),
                what: "elements given but no Vertices section".into(),
            });
        }
        Err(Error::IndexOutOfRange {
            path: path.to_path_buf(),
            at: Location::Line(line),
            index,
            min: 1,
            max: n as i64,
        })
    }
}

/// Parses Medit `.mesh` text; `path` only names the file in errors.
pub fn parse_mesh(src: &[u8], path: &Path) -> Result<VolumeMesh> {
    parse_located(src, path).map(|p| p.mesh)
}

/// The most numbers an entry of a section has (a hexahedron: 8 vertices and a reference).
const MAX_PER_ENTRY: usize = 9;

/// Entry `i` of the `n` of `section`: its `need` numbers (`layout` says what they are, for
/// messages) and the line it starts on. A keyword where it should start means the count was
/// wrong; a record cut short (its numbers run onto the next line, which then does not end with
/// them, or into the next keyword) is reported on its own line, not where the shifted numbers
/// stop making sense.
fn entry<'a>(
    lx: &mut Lexer<'a>,
    section: &str,
    n: usize,
    i: usize,
    need: usize,
    layout: &str,
) -> Result<([Token<'a>; MAX_PER_ENTRY], usize)> {
    let blank = Token { text: "", line: 0 };
    let mut toks = [blank; MAX_PER_ENTRY];
    let first = match lx.peek()? {
        Some(t) if is_keyword(t.text) => {
            return Err(Error::Count {
                path: lx.path.to_path_buf(),
                at: Location::Line(t.line),
                what: format!(
                    "section {section} declares {n} entries but `{}` follows entry {i}",
                    t.text
                ),
            })
        }
        Some(t) => t.line,
        None => {
            return Err(Error::Truncated {
                path: lx.path.to_path_buf(),
                at: lx.at(),
                expected: format!("entry {} of {n} of section {section}", i + 1),
            })
        }
    };
    let short = |lx: &Lexer<'_>, got: usize| Error::Count {
        path: lx.path.to_path_buf(),
        at: Location::Line(first),
        what: format!(
            "entry {} of section {section} has {got} number{} on its line, expected {need} ({layout})",
            i + 1,
            if got == 1 { "" } else { "s" }
        ),
    };
    for k in 0..need {
        match lx.next()? {
            Some(t) if t.line != first && is_keyword(t.text) => return Err(short(lx, k)),
            Some(t) => toks[k] = t,
            None => {
                return Err(Error::Truncated {
                    path: lx.path.to_path_buf(),
                    at: Location::Line(first),
                    expected: format!(
                        "{need} numbers in entry {} of section {section} ({layout}), found {k}",
                        i + 1
                    ),
                })
            }
        }
    }
    if toks[need - 1].line != first && lx.rest_of_line()? > 0 {
        let got = toks[..need].iter().filter(|t| t.line == first).count();
        return Err(short(lx, got));
    }
    Ok((toks, first))
}

/// A 1-based vertex index; the range is checked at the end ([`Indices`]).
fn index(lx: &Lexer<'_>, t: Token<'_>, seen: &mut Indices) -> Result<u32> {
    let i = t
        .text
        .parse::<i64>()
        .map_err(|_| lx.syntax(t, "a vertex index"))?;
    seen.note(i, t.line);
    // Out of range: any value, the error comes from `Indices::check`.
    Ok(u32::try_from(i - 1).unwrap_or(u32::MAX))
}

/// A reference (`i32`).
fn reference(lx: &Lexer<'_>, t: Token<'_>, what: &str) -> Result<i32> {
    t.text.parse::<i32>().map_err(|_| lx.syntax(t, what))
}

/// [`parse_mesh`], and where each element is in the file.
pub(crate) fn parse_located(src: &[u8], path: &Path) -> Result<Located> {
    let mut lx = Lexer::new(src, path);
    let err_path = || path.to_path_buf();
    let first = match lx.peek()? {
        Some(t) => t,
        None => {
            return Err(Error::Empty {
                path: err_path(),
                expected: "MeshVersionFormatted".into(),
            })
        }
    };
    if !first.text.eq_ignore_ascii_case("MeshVersionFormatted") {
        return Err(Error::WrongFormat {
            path: err_path(),
            format: "Medit .mesh",
            why: format!(
                "line {} starts with `{}`, expected MeshVersionFormatted",
                first.line, first.text
            ),
        });
    }
    let mut mesh = VolumeMesh::default();
    let mut tri_lines = Vec::new();
    let mut tet_lines = Vec::new();
    // Quadrilaterals: corners, reference and line, split once the points are known.
    let mut quads: Vec<([u32; 4], i32, usize)> = Vec::new();
    let mut seen_vertices = false;
    let mut seen_dimension = false;
    let mut indices = Indices::default();
    let mut seen = Vec::<String>::new();
    // Sections until `End`, or the end of the file after a complete section (many writers
    // leave `End` out).
    while let Some(t) = lx.next()? {
        if t.text.parse::<f64>().is_ok() {
            let what = match seen.last() {
                Some(s) => format!("more data than the count of section {s} announces"),
                None => "a number where a keyword should be".into(),
            };
            return Err(Error::Count {
                path: err_path(),
                at: lx.at(),
                what,
            });
        }
        let kw = t.text.to_ascii_lowercase();
        if kw != "end" && seen.contains(&kw) && kw != "meshversionformatted" {
            return Err(lx.syntax(t, "each section once"));
        }
        seen.push(kw.clone());
        match kw.as_str() {
            "meshversionformatted" => {
                let v = lx.int("a format version (1, 2 or 3)")?;
                if !(1..=3).contains(&v) {
                    return Err(Error::WrongFormat {
                        path: err_path(),
                        format: "Medit .mesh",
                        why: format!("line {}: MeshVersionFormatted {v} (expected 1, 2 or 3)", t.line),
                    });
                }
            }
            "dimension" => {
                let d = lx.int("the dimension 3")?;
                if d != 3 {
                    return Err(Error::WrongFormat {
                        path: err_path(),
                        format: "Medit .mesh",
                        why: format!("line {}: Dimension {d}, only 3 is supported", t.line),
                    });
                }
                seen_dimension = true;
            }
            "vertices" => {
                if !seen_dimension {
                    return Err(lx.syntax(t, "Dimension before Vertices"));
                }
                let n = lx.count("the number of vertices")?;
                mesh.points.reserve(capacity(n, src.len()));
                mesh.point_refs.reserve(capacity(n, src.len()));
                for i in 0..n {
                    let (e, _) = entry(&mut lx, "Vertices", n, i, 4, "x y z and a reference")?;
                    let [x, y, z] = [0, 1, 2].map(|k| parse_f64(e[k], path, ["x", "y", "z"][k]));
                    mesh.points.push(DVec3::new(x?, y?, z?));
                    mesh.point_refs.push(reference(&lx, e[3], "a vertex reference")?);
                }
                seen_vertices = true;
            }
            "triangles" => {
                let n = lx.count("the number of triangles")?;
                mesh.triangles.reserve(capacity(n, src.len()));
                for i in 0..n {
                    let (e, line) = entry(&mut lx, "Triangles", n, i, 4, "3 vertex indices and a reference")?;
                    tri_lines.push(line);
                    let mut v = [0u32; 3];
                    for k in 0..3 {
                        v[k] = index(&lx, e[k], &mut indices)?;
                    }
                    mesh.triangles.push(v);
                    mesh.tri_refs.push(reference(&lx, e[3], "a triangle reference")?);
                }
            }
            "quadrilaterals" => {
                let n = lx.count("the number of quadrilaterals")?;
                quads.reserve(capacity(n, src.len()));
                for i in 0..n {
                    let (e, line) = entry(
                        &mut lx,
                        "Quadrilaterals",
                        n,
                        i,
                        5,
                        "4 vertex indices and a reference",
                    )?;
                    let mut v = [0u32; 4];
                    for k in 0..4 {
                        v[k] = index(&lx, e[k], &mut indices)?;
                    }
                    quads.push((v, reference(&lx, e[4], "a quadrilateral reference")?, line));
                }
            }
            "tetrahedra" => {
                let n = lx.count("the number of tetrahedra")?;
                mesh.tets.reserve(capacity(n, src.len()));
                for i in 0..n {
                    let (e, line) =
                        entry(&mut lx, "Tetrahedra", n, i, 5, "4 vertex indices and a reference")?;
                    tet_lines.push(line);
                    let mut v = [0u32; 4];
                    for k in 0..4 {
                        v[k] = index(&lx, e[k], &mut indices)?;
                    }
                    mesh.tets.push(v);
                    mesh.tet_refs
                        .push(reference(&lx, e[4], "a tetrahedron reference")?);
                }
            }
            "end" => {
                if let Some(t) = lx.next()? {
                    return Err(lx.syntax(t, "nothing after End"));
                }
                break;
            }
            _ => match SKIPPED.iter().find(|(k, _)| *k == kw) {
                Some(&(_, per)) => {
                    let n = lx.count("an entry count")?;
                    for i in 0..n {
                        let (e, _) = entry(&mut lx, t.text, n, i, per, "numbers")?;
                        for tok in &e[..per] {
                            if tok.text.parse::<f64>().is_err() {
                                return Err(lx.syntax(*tok, "a number"));
                            }
                        }
                    }
                }
                None => {
                    return Err(Error::UnknownKeyword {
                        path: err_path(),
                        at: lx.at(),
                        keyword: t.text.into(),
                    })
                }
            },
        }
    }
    indices.check(mesh.points.len(), seen_vertices, path)?;
    // Each quadrilateral as two triangles on its corners with its reference (a fan when valid,
    // else ear clipping in its plane, as for OBJ and OFF faces), after the triangles.
    let mut faces = crate::FaceMap {
        format: "Medit",
        element: "triangle",
        vertex_base: 1,
        ..crate::FaceMap::default()
    };
    for &line in &tri_lines {
        faces.push_face(line, 1);
    }
    if !quads.is_empty() {
        faces.second_kind = Some((tri_lines.len() as u32, "quadrilateral"));
    }
    for (corners, r, line) in quads {
        let tris = crate::polygon::triangles(&mesh.points, &corners, path, "Medit .mesh", line, 1)?;
        faces.push_face(line, tris.len());
        mesh.tri_refs.extend(std::iter::repeat_n(r, tris.len()));
        mesh.triangles.extend(tris);
    }
    Ok(Located {
        mesh,
        faces,
        tet_lines,
    })
}

/// Writes a Medit `.mesh` file (MeshVersionFormatted 2) atomically.
pub fn write_mesh(path: &Path, mesh: &VolumeMesh) -> Result<()> {
    crate::invalid(path, mesh.validate())?;
    crate::atomic::write_atomic(path, |w| write_mesh_to(w, mesh))
}

/// Writes Medit `.mesh` text (the mesh must pass [`VolumeMesh::validate`]).
pub fn write_mesh_to(w: &mut dyn Write, mesh: &VolumeMesh) -> io::Result<()> {
    writeln!(
        w,
        "MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n{}",
        mesh.points.len()
    )?;
    for (p, r) in mesh.points.iter().zip(&mesh.point_refs) {
        writeln!(w, "{} {} {} {r}", F(p.x), F(p.y), F(p.z))?;
    }
    if !mesh.triangles.is_empty() {
        writeln!(w, "\nTriangles\n{}", mesh.triangles.len())?;
        for (t, r) in mesh.triangles.iter().zip(&mesh.tri_refs) {
            let v = |k: usize| i64::from(t[k]) + 1;
            write_int_line(w, &[v(0), v(1), v(2), i64::from(*r)])?;
        }
    }
    if !mesh.tets.is_empty() {
        writeln!(w, "\nTetrahedra\n{}", mesh.tets.len())?;
        for (t, r) in mesh.tets.iter().zip(&mesh.tet_refs) {
            let v = |k: usize| i64::from(t[k]) + 1;
            write_int_line(w, &[v(0), v(1), v(2), v(3), i64::from(*r)])?;
        }
    }
    writeln!(w, "\nEnd")
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn fixture(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures")
            .join(name)
    }

    /// A two-tet mesh with boundary triangles and odd coordinates.
    pub(crate) fn sample() -> VolumeMesh {
        VolumeMesh {
            points: vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(0.1, 1.0 / 3.0, 1.0),
                DVec3::new(-1e-300, 2.5e17, -1.0),
            ],
            point_refs: vec![0, 1, 2, 3, -4],
            tets: vec![[0, 1, 2, 3], [1, 0, 2, 4]],
            tet_refs: vec![1, 7],
            triangles: vec![[0, 1, 3], [1, 2, 3], [2, 0, 3], [0, 2, 4]],
            tri_refs: vec![1, 1, 2, 3],
        }
    }

    fn check_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_mesh(src.as_bytes(), Path::new("bad.mesh")).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
        assert!(e.to_string().starts_with("bad.mesh"), "{e}");
    }

    const HEAD: &str = "MeshVersionFormatted 2\nDimension 3\n";

    #[test]
    fn fixtures_read_with_documented_counts() {
        for (name, nv, nt) in [
            ("paper1_cube.mesh", 1128, 2252),
            ("paper2_cylinders.mesh", 2525, 5066),
            ("paper3_inclusions.mesh", 3016, 5992),
            ("torus.mesh", 2053, 4106),
            ("shell.mesh", 1730, 3452),
        ] {
            let m = read_mesh(&fixture(name)).unwrap();
            assert_eq!(
                (m.points.len(), m.triangles.len(), m.tets.len()),
                (nv, nt, 0),
                "{name}"
            );
            m.validate().unwrap();
        }
    }

    #[test]
    fn gmsh_volume_fixture_reads() {
        let m = read_mesh(&fixture("paper1_cube_gmsh_volume.mesh")).unwrap();
        assert_eq!((m.points.len(), m.tets.len()), (1817, 7131));
        assert!(m.tet_refs.iter().all(|&r| r == 1));
        m.validate().unwrap();
    }

    #[test]
    fn round_trip_is_exact() {
        let m = sample();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.mesh");
        write_mesh(&p, &m).unwrap();
        assert_eq!(read_mesh(&p).unwrap(), m);
    }

    #[test]
    fn tolerant_syntax() {
        let src =
            "# comment\nmeshversionformatted 1\n\n dimension\n3\nVERTICES 3 # three\n0 0 0 0\n1 0 0 0\n\
                   0 1 0 0\nEdges 1 1 2 5\nCorners 1 1\nRequiredVertices 2 1 2\nNormals 1 0 0 1\n\
                   NormalAtVertices 1 1 1\nTriangles 1\n1 2 3 4\nend\n";
        let m = parse_mesh(src.as_bytes(), Path::new("ok.mesh")).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.tri_refs, vec![4]);
    }

    #[test]
    fn empty_file() {
        check_err("  \n# only a comment\n", |e| matches!(e, Error::Empty { .. }));
    }

    #[test]
    fn wrong_format() {
        check_err("solid x\n", |e| matches!(e, Error::WrongFormat { .. }));
        check_err("MeshVersionFormatted 2\nDimension 2\nEnd", |e| {
            matches!(e, Error::WrongFormat { .. })
        });
        check_err("MeshVersionFormatted 9\nEnd", |e| {
            matches!(e, Error::WrongFormat { .. })
        });
    }

    #[test]
    fn truncated() {
        check_err(&format!("{HEAD}Vertices 2\n0 0 0 0\n1 0"), |e| {
            matches!(
                e,
                Error::Truncated {
                    at: Location::Line(5),
                    ..
                }
            )
        });
        check_err(&format!("{HEAD}Vertices 2\n0 0 0 0\n"), |e| {
            matches!(e, Error::Truncated { .. })
        });
        check_err(&format!("{HEAD}Vertices"), |e| {
            matches!(e, Error::Truncated { .. })
        });
    }

    /// The end of the file after a complete section is `End` (many writers leave it out); a
    /// file cut inside a section is still an error, at the line where the cut entry starts.
    #[test]
    fn end_of_file_ends_the_mesh_after_complete_sections() {
        let body = "Vertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTetrahedra\n1\n1 2 3 4 7\n";
        let with_end = parse_mesh(format!("{HEAD}{body}End\n").as_bytes(), Path::new("a.mesh")).unwrap();
        for text in [format!("{HEAD}{body}"), format!("{HEAD}{body}\n# no End\n")] {
            assert_eq!(
                parse_mesh(text.as_bytes(), Path::new("a.mesh")).unwrap(),
                with_end
            );
        }
        let cut = format!("{HEAD}{}", &body[..body.len() - 5]);
        let e = parse_mesh(cut.as_bytes(), Path::new("cut.mesh")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cut.mesh: line 11: file ends early, expected 5 numbers in entry 1 of section Tetrahedra \
             (4 vertex indices and a reference), found 3"
        );
        let cut = format!("{HEAD}{}", &body[..body.len() - 10]);
        let e = parse_mesh(cut.as_bytes(), Path::new("cut.mesh")).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Truncated {
                    at: Location::Line(10),
                    ..
                }
            ),
            "{e}"
        );
    }

    /// A record short of a number is reported on its own line: a Tetrahedra line without its
    /// reference was reported at `End` thousands of lines later, every number after it shifted.
    #[test]
    fn a_short_record_is_reported_on_its_line() {
        let mut text = format!("{HEAD}Vertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTetrahedra\n1000\n");
        for k in 0..1000 {
            text += if k == 3 { "1 2 3 4\n" } else { "1 2 3 4 1\n" };
        }
        text += "End\n";
        let e = parse_mesh(text.as_bytes(), Path::new("t.mesh")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.mesh: line 14: wrong count: entry 4 of section Tetrahedra has 4 numbers on its line, \
             expected 5 (4 vertex indices and a reference)"
        );
        // The last entry short of its reference, with End after it.
        let text = format!("{HEAD}Vertices\n2\n0 0 0 0\n1 0 0\nEnd\n");
        let e = parse_mesh(text.as_bytes(), Path::new("t.mesh")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("t.mesh: line 6: wrong count: entry 2 of section Vertices has 3 numbers"),
            "{e}"
        );
        // Entries wrapped over lines, or several on a line, are still read.
        let text = format!("{HEAD}Vertices 2 0 0 0 0 1 0 0 0\nEdges\n1\n1\n2 0\nEnd\n");
        let m = parse_mesh(text.as_bytes(), Path::new("t.mesh")).unwrap();
        assert_eq!(m.points.len(), 2);
    }

    /// A Quadrilaterals section (skipped before, so that a quad-only surface "had no
    /// triangles") is read as two triangles per quadrilateral on its corners, with its
    /// reference, named in messages as the file's quadrilateral and line.
    #[test]
    fn quadrilaterals_are_split_into_triangles() {
        let text = format!(
            "{HEAD}Vertices\n8\n0 0 0 0\n1 0 0 0\n1 1 0 0\n0 1 0 0\n0 0 1 0\n1 0 1 0\n1 1 1 0\n0 1 1 0\n\
             Quadrilaterals\n5\n1 4 3 2 1\n5 6 7 8 2\n1 2 6 5 3\n2 3 7 6 4\n3 4 8 7 5\n\
             Triangles\n2\n4 1 5 6\n4 5 8 6\nEnd\n"
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("q.mesh");
        std::fs::write(&p, &text).unwrap();
        let (s, faces) = read_surface_with_faces(&p).unwrap();
        assert_eq!(s.triangles.len(), 12);
        assert_eq!(s.tri_refs, [6, 6, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]);
        // Each quadrilateral's two triangles tile it, turning like it.
        let area = |t: [u32; 3]| {
            let [a, b, c] = t.map(|v| s.points[v as usize]);
            (b - a).cross(c - a) / 2.0
        };
        for q in 0..5 {
            let (t0, t1) = (s.triangles[2 + 2 * q], s.triangles[3 + 2 * q]);
            let sum = area(t0) + area(t1);
            assert!(
                (sum.length() - 1.0).abs() < 1e-15 && area(t0).dot(area(t1)) > 0.0,
                "{q}"
            );
        }
        assert_eq!(faces.name(0), "triangle 1 (line 22)");
        assert_eq!(faces.name(5), "quadrilateral 2 (line 16)");
        assert_eq!(
            faces.convention(),
            "triangles and quadrilaterals count from 1 in file order, vertices from 1 as Medit numbers them"
        );
        assert_eq!(read_mesh(&p).unwrap().triangles, s.triangles);
    }

    /// A vertex index 0 is out of the real range, 1 to the number of vertices (it was said to be
    /// out of `1..=4294967295`), wherever the Vertices section is.
    #[test]
    fn index_zero_names_the_real_range() {
        let v = "Vertices 3\n0 0 0 0\n1 0 0 0\n0 1 0 0\n";
        for text in [
            format!("{HEAD}{v}Triangles 1\n1 0 2 0\nEnd"),
            format!("{HEAD}Triangles 1\n1 0 2 0\n{v}End"),
        ] {
            let e = parse_mesh(text.as_bytes(), Path::new("z.mesh")).unwrap_err();
            assert!(
                e.to_string().contains(": vertex index 0 out of range 1..=3"),
                "{e}"
            );
        }
    }

    #[test]
    fn wrong_counts() {
        check_err(
            &format!("{HEAD}Vertices 3\n0 0 0 0\n1 0 0 0\nTriangles 1\n1 2 2 0\nEnd"),
            |e| {
                matches!(
                    e,
                    Error::Count {
                        at: Location::Line(6),
                        ..
                    }
                )
            },
        );
        check_err(&format!("{HEAD}Vertices 1\n0 0 0 0\n1 1 1 1\nEnd"), |e| {
            matches!(
                e,
                Error::Count {
                    at: Location::Line(5),
                    ..
                }
            )
        });
    }

    #[test]
    fn non_finite() {
        check_err(&format!("{HEAD}Vertices 1\n0 NaN 0 0\nEnd"), |e| {
            matches!(
                e,
                Error::NonFinite {
                    at: Location::Line(4),
                    ..
                }
            )
        });
        check_err(&format!("{HEAD}Vertices 1\n0 1e999 0 0\nEnd"), |e| {
            matches!(e, Error::NonFinite { .. })
        });
    }

    #[test]
    fn index_out_of_range() {
        let v = "Vertices 3\n0 0 0 0\n1 0 0 0\n0 1 0 0\n";
        check_err(&format!("{HEAD}{v}Triangles 1\n1 2 0 0\nEnd"), |e| {
            matches!(
                e,
                Error::IndexOutOfRange {
                    index: 0,
                    at: Location::Line(8),
                    ..
                }
            )
        });
        check_err(&format!("{HEAD}{v}Triangles 1\n1 2 4 0\nEnd"), |e| {
            matches!(e, Error::IndexOutOfRange { index: 4, max: 3, .. })
        });
        check_err(&format!("{HEAD}{v}Tetrahedra 1\n1 2 3 99999999999 0\nEnd"), |e| {
            matches!(e, Error::IndexOutOfRange { .. })
        });
    }

    #[test]
    fn unknown_keyword() {
        check_err(
            &format!("{HEAD}Vertixes 0\nEnd"),
            |e| matches!(e, Error::UnknownKeyword { keyword, at: Location::Line(3), .. } if keyword == "Vertixes"),
        );
    }

    #[test]
    fn bad_tokens() {
        check_err(&format!("{HEAD}Vertices 1\n0 x 0 0\nEnd"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        check_err(&format!("{HEAD}Vertices -1\nEnd"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        check_err(&format!("{HEAD}Vertices 1\n0 0 0 0.5\nEnd"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        check_err(&format!("{HEAD}Vertices 0\nVertices 0\nEnd"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        check_err(&format!("{HEAD}End\nVertices"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        check_err(
            "MeshVersionFormatted 2\nDimension 3\nVertices 1\n0 0 \u{ff}\u{fe} 0\nEnd",
            |_| true,
        );
    }

    #[test]
    fn hostile_count_does_not_exhaust_memory() {
        check_err(&format!("{HEAD}Vertices 18446744073709551615\n0 0 0 0\n"), |e| {
            matches!(e, Error::Truncated { .. })
        });
    }

    #[test]
    fn writer_refuses_invalid_mesh_and_writes_nothing() {
        let mut m = sample();
        m.tets[0][2] = 99;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.mesh");
        assert!(matches!(write_mesh(&p, &m), Err(Error::InvalidData { .. })));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
