//! Medit `.mesh` ASCII reader and writer (INRIA Medit / libMeshb format, MeshVersionFormatted
//! 1–3, Dimension 3): Vertices, Triangles and Tetrahedra with references; other known sections
//! (Edges, Corners, Ridges, Normals, ...) are skipped by their counts; keywords are
//! case-insensitive and `#` starts a comment.

use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{capacity, check_index, Lexer, F};
use crate::VolumeMesh;

/// Sections skipped by count: keyword and numbers per entry (Dimension 3).
const SKIPPED: &[(&str, usize)] = &[
    ("edges", 3),
    ("quadrilaterals", 5),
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

/// The triangles of a `.mesh` file as a surface, with the line of each triangle (Medit counts
/// triangles and vertices from 1).
pub fn read_surface_with_faces(path: &Path) -> Result<(crate::SurfaceMesh, crate::FaceMap)> {
    let (mesh, lines) = parse_mesh_lines(&crate::atomic::read_all(path)?, path)?;
    let faces = crate::FaceMap {
        format: "Medit",
        element: "triangle",
        vertex_base: 1,
        tri_face: (0..lines.len() as u32).collect(),
        face_line: lines,
    };
    Ok((mesh.surface(), faces))
}

/// Largest vertex index of an element section and its line, checked once Vertices is known.
#[derive(Default)]
struct MaxIndex {
    index: i64,
    line: usize,
}

/// Parses Medit `.mesh` text; `path` only names the file in errors.
pub fn parse_mesh(src: &[u8], path: &Path) -> Result<VolumeMesh> {
    parse_mesh_lines(src, path).map(|(mesh, _)| mesh)
}

/// [`parse_mesh`], and the line of each triangle.
fn parse_mesh_lines(src: &[u8], path: &Path) -> Result<(VolumeMesh, Vec<usize>)> {
    let mut lx = Lexer::new(src, path);
    let mut tri_lines = Vec::new();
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
    let mut seen_vertices = false;
    let mut seen_dimension = false;
    let mut max_index = MaxIndex { index: 0, line: 0 };
    let mut seen = Vec::<String>::new();
    loop {
        let t = lx.expect("a section keyword or End")?;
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
                    entry_start(&mut lx, "Vertices", n, i)?;
                    let p = DVec3::new(lx.f64("x")?, lx.f64("y")?, lx.f64("z")?);
                    mesh.points.push(p);
                    mesh.point_refs.push(lx.i32("a vertex reference")?);
                }
                seen_vertices = true;
            }
            "triangles" => {
                let n = lx.count("the number of triangles")?;
                mesh.triangles.reserve(capacity(n, src.len()));
                for i in 0..n {
                    entry_start(&mut lx, "Triangles", n, i)?;
                    tri_lines.push(lx.peek()?.map_or(0, |t| t.line));
                    mesh.triangles.push([
                        index(&mut lx, &mut max_index)?,
                        index(&mut lx, &mut max_index)?,
                        index(&mut lx, &mut max_index)?,
                    ]);
                    mesh.tri_refs.push(lx.i32("a triangle reference")?);
                }
            }
            "tetrahedra" => {
                let n = lx.count("the number of tetrahedra")?;
                mesh.tets.reserve(capacity(n, src.len()));
                for i in 0..n {
                    entry_start(&mut lx, "Tetrahedra", n, i)?;
                    mesh.tets.push([
                        index(&mut lx, &mut max_index)?,
                        index(&mut lx, &mut max_index)?,
                        index(&mut lx, &mut max_index)?,
                        index(&mut lx, &mut max_index)?,
                    ]);
                    mesh.tet_refs.push(lx.i32("a tetrahedron reference")?);
                }
            }
            "end" => break,
            _ => match SKIPPED.iter().find(|(k, _)| *k == kw) {
                Some(&(_, per)) => {
                    let n = lx.count("an entry count")?;
                    for i in 0..n {
                        entry_start(&mut lx, t.text, n, i)?;
                        for _ in 0..per {
                            lx.expect("a number")?;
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
    if let Some(t) = lx.next()? {
        return Err(lx.syntax(t, "nothing after End"));
    }
    let n = mesh.points.len();
    if max_index.index > n as i64 {
        if !seen_vertices {
            return Err(Error::Count {
                path: err_path(),
                at: Location::Line(max_index.line),
                what: "elements given but no Vertices section".into(),
            });
        }
        check_index(max_index.index, 1, n, path, Location::Line(max_index.line))?;
    }
    Ok((mesh, tri_lines))
}

/// A keyword where entry `i` of `n` should start means the count was wrong.
fn entry_start(lx: &mut Lexer<'_>, section: &str, n: usize, i: usize) -> Result<()> {
    match lx.peek()? {
        Some(t) if is_keyword(t.text) => Err(Error::Count {
            path: lx.path.to_path_buf(),
            at: Location::Line(t.line),
            what: format!(
                "section {section} declares {n} entries but `{}` follows entry {i}",
                t.text
            ),
        }),
        _ => Ok(()),
    }
}

/// A 1-based index; the upper bound is checked at the end (Vertices may come later).
fn index(lx: &mut Lexer<'_>, max: &mut MaxIndex) -> Result<u32> {
    let t = lx.expect("a vertex index")?;
    let i = t
        .text
        .parse::<i64>()
        .map_err(|_| lx.syntax(t, "a vertex index"))?;
    let v = check_index(i, 1, u32::MAX as usize, lx.path, Location::Line(t.line))?;
    if i > max.index {
        *max = MaxIndex {
            index: i,
            line: t.line,
        };
    }
    Ok(v)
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
            writeln!(w, "{} {} {} {r}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
    }
    if !mesh.tets.is_empty() {
        writeln!(w, "\nTetrahedra\n{}", mesh.tets.len())?;
        for (t, r) in mesh.tets.iter().zip(&mesh.tet_refs) {
            writeln!(w, "{} {} {} {} {r}", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1)?;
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
        check_err(&format!("{HEAD}Vertices 1\n0 0 0 0\n"), |e| {
            matches!(e, Error::Truncated { .. })
        });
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
