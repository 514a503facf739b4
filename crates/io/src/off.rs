//! Geomview OFF surface reader and writer: `OFF` header, `nv nf ne`, vertices `x y z`, then faces
//! `k i1 .. ik` (0-based; polygons triangulated on their corners, see `polygon.rs`). The format
//! is a stream of whitespace-separated tokens (`#` comments ignored), so line breaks may fall
//! anywhere, the whole file on one line included; `ne` is read when it is on `nf`'s line. The one
//! place lines matter is a face's optional colour, which in Geomview's definition runs from the
//! face's last index to the end of its line (0 to 4 numbers): a face that begins its line takes the
//! rest of that line as its colour (ignored) when it holds at most 4 tokens; a face written after
//! other data on its line, or followed by more than 4 tokens on it, has no colour, and the next
//! token starts the next face.

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{check_index, parse_f64, Lexer, Token, F};
use crate::{FaceMap, SurfaceMesh};

/// The most tokens a face's colour can hold (RGBA).
const MAX_COLOUR: usize = 4;

/// Reads an OFF file (triangle refs are 0).
pub fn read_off(path: &Path) -> Result<SurfaceMesh> {
    read_off_with_faces(path).map(|(m, _)| m)
}

/// Reads an OFF file, and where each triangle is in it.
pub fn read_off_with_faces(path: &Path) -> Result<(SurfaceMesh, FaceMap)> {
    parse_off_with_faces(&crate::atomic::read_all(path)?, path)
}

/// Parses OFF text; `path` only names the file in errors.
pub fn parse_off(src: &[u8], path: &Path) -> Result<SurfaceMesh> {
    parse_off_with_faces(src, path).map(|(m, _)| m)
}

/// Parses OFF text, and where each triangle is in it.
pub fn parse_off_with_faces(src: &[u8], path: &Path) -> Result<(SurfaceMesh, FaceMap)> {
    let mut lx = Lexer::new(src, path);
    let pb = || path.to_path_buf();
    let head = lx.next()?.ok_or_else(|| Error::Empty {
        path: pb(),
        expected: "OFF".into(),
    })?;
    if !head.text.eq_ignore_ascii_case("OFF") {
        return Err(Error::WrongFormat {
            path: pb(),
            format: "OFF",
            why: format!("line {} starts with `{}`", head.line, head.text),
        });
    }
    let nv = lx.count("the counts nv nf ne after OFF")?;
    let nf = lx.count("the face count nf after the vertex count")?;
    if let Some(t) = lx.on_line()? {
        t.text
            .parse::<usize>()
            .map_err(|_| lx.syntax(t, "the edge count ne"))?;
    }
    let mut mesh = SurfaceMesh::default();
    let mut faces = FaceMap {
        format: "OFF",
        element: "face",
        vertex_base: 0,
        ..FaceMap::default()
    };
    for i in 0..nv {
        let mut c = [0.0; 3];
        for (x, name) in c.iter_mut().zip(["x", "y", "z"]) {
            let t = need(&mut lx, || {
                format!("{name} of vertex {i} (of {nv}, numbered from 0)")
            })?;
            *x = parse_f64(t, path, name)?;
        }
        mesh.points.push(DVec3::from_array(c));
    }
    let mut idx = Vec::new();
    for f in 0..nf {
        let before = lx.at();
        let t = need(&mut lx, || format!("face {} of {nf}", f + 1))?;
        let k = t.text.parse::<usize>().map_err(|_| lx.syntax(t, "a face size"))?;
        let at = Location::Line(t.line);
        if k < 3 {
            return Err(Error::Count {
                path: pb(),
                at,
                what: format!("face {} has {k} vertices, at least 3 needed", f + 1),
            });
        }
        idx.clear();
        for j in 0..k {
            let v = need(&mut lx, || {
                format!("vertex {} of the {k} of face {} (of {nf})", j + 1, f + 1)
            })?;
            let i = v
                .text
                .parse::<i64>()
                .map_err(|_| lx.syntax(v, "a vertex index"))?;
            idx.push(check_index(i, 0, nv, path, Location::Line(v.line))?);
        }
        if before != at && lx.rest_of_line()? <= MAX_COLOUR {
            while lx.on_line()?.is_some() {}
        }
        let tris = crate::polygon::triangles(&mesh.points, &idx, path, "OFF", t.line, 0)?;
        faces.push_face(t.line, tris.len());
        for tri in tris {
            mesh.triangles.push(tri);
            mesh.tri_refs.push(0);
        }
    }
    if let Some(t) = lx.next()? {
        return Err(Error::Count {
            path: pb(),
            at: Location::Line(t.line),
            what: format!("data after {nf} faces, starting with `{}`", t.text),
        });
    }
    Ok((mesh, faces))
}

/// The next token; the end of the file is [`Error::Truncated`] naming `what` was expected.
fn need<'a>(lx: &mut Lexer<'a>, what: impl FnOnce() -> String) -> Result<Token<'a>> {
    match lx.next()? {
        Some(t) => Ok(t),
        None => Err(Error::Truncated {
            path: lx.path.to_path_buf(),
            at: lx.at(),
            expected: what(),
        }),
    }
}

/// Writes an OFF file atomically (refs are not stored).
pub fn write_off(path: &Path, mesh: &SurfaceMesh) -> Result<()> {
    crate::invalid(path, mesh.validate())?;
    crate::atomic::write_atomic(path, |w| {
        writeln!(w, "OFF\n{} {} 0", mesh.points.len(), mesh.triangles.len())?;
        for p in &mesh.points {
            writeln!(w, "{} {} {}", F(p.x), F(p.y), F(p.z))?;
        }
        for t in &mesh.triangles {
            writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_off(src.as_bytes(), Path::new("bad.off")).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
    }

    #[test]
    fn round_trip_is_exact() {
        let m = crate::medit::tests::sample().surface();
        let m = SurfaceMesh {
            tri_refs: vec![0; m.triangles.len()],
            ..m
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.off");
        write_off(&p, &m).unwrap();
        assert_eq!(read_off(&p).unwrap(), m);
    }

    #[test]
    fn quads_and_inline_counts() {
        let m = parse_off(
            b"OFF 4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n",
            Path::new("q.off"),
        )
        .unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn malformed() {
        check_err("", |e| matches!(e, Error::Empty { .. }));
        check_err("PLY\n", |e| matches!(e, Error::WrongFormat { .. }));
        check_err("OFF\n3 1 0\n0 0 0\n1 0 0\n", |e| {
            matches!(e, Error::Truncated { .. })
        });
        check_err("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", |e| {
            matches!(e, Error::IndexOutOfRange { .. })
        });
        check_err("OFF\n1 0 0\n0 nan 0\n", |e| matches!(e, Error::NonFinite { .. }));
        check_err("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", |e| {
            matches!(e, Error::Count { .. })
        });
        check_err("OFF\n1 0 0\n0 0 0\n0 0 0\n", |e| matches!(e, Error::Count { .. }));
        check_err("OFF 3 1 x\n", |e| matches!(e, Error::Syntax { .. }));
    }

    #[test]
    fn face_map_names_faces_and_lines() {
        let src = "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n# faces\n4 0 1 2 3\n3 0 1\n4\n";
        let (m, faces) = parse_off_with_faces(src.as_bytes(), Path::new("a.off")).unwrap();
        assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3], [0, 1, 4]]);
        let names: Vec<String> = (0..3).map(|t| faces.name(t)).collect();
        assert_eq!(names, ["face 1 (line 9)", "face 1 (line 9)", "face 2 (line 10)"]);
        assert_eq!(faces.vertex(0), 0);
        assert_eq!(
            faces.convention(),
            "faces count from 1 in file order, vertices from 0 as OFF numbers them"
        );
    }

    /// The tetrahedron of the one-line file `OFF 4 4 0 ...`.
    fn tetrahedron() -> SurfaceMesh {
        SurfaceMesh {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
            tri_refs: vec![0; 4],
        }
    }

    fn check(src: &str, expected: &SurfaceMesh) {
        let m = parse_off(src.as_bytes(), Path::new("t.off")).unwrap_or_else(|e| panic!("{src:?}: {e}"));
        assert_eq!(&m, expected, "{src:?}");
    }

    /// OFF is whitespace-token based: a valid file on one line used to be
    /// refused with "file ends early".
    #[test]
    fn one_line_file() {
        check(
            "OFF 4 4 0 0 0 0 1 0 0 0 1 0 0 0 1 3 0 1 2 3 0 1 3 3 0 2 3 3 1 2 3",
            &tetrahedron(),
        );
        check(
            "OFF 4 4 0 0 0 0 1 0 0 0 1 0 0 0 1 3 0 1 2 3 0 1 3 3 0 2 3 3 1 2 3\n",
            &tetrahedron(),
        );
    }

    #[test]
    fn line_breaks_anywhere() {
        let t = tetrahedron();
        // Vertices several to a line, or split across lines; comments between tokens.
        check(
            "OFF\n4 4\n0 0 0 1 0 0\n0 1 0 0 0 # z\n1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n",
            &t,
        );
        check(
            "OFF\n4\n4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3\n0 1 2 3 0 1 3 3 0\n2 3 3 1 2 3\n",
            &t,
        );
        // Faces all on one line, starting a line: more than 4 tokens after a
        // face cannot be its colour.
        check(
            "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2 3 0 1 3 3 0 2 3 3 1 2 3\n",
            &t,
        );
    }

    /// A face on its own line takes the rest of the line (at most 4 numbers)
    /// as its colour, in Geomview's definition.
    #[test]
    fn face_colours_run_to_the_end_of_the_line() {
        let t = tetrahedron();
        let v = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
        check(
            &format!("{v}3 0 1 2 255 0 0\n3 0 1 3 1\n3 0 2 3 0.5 0.5 0.5 1\n3 1 2 3\n"),
            &t,
        );
        // Without the end of the line after a face on its own line, its
        // colour takes the next face: one face short.
        let e = parse_off(
            format!("{v}3 0 1 2 3 0 1 3\n3 0 2 3 3 1 2 3\n").as_bytes(),
            Path::new("c.off"),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "c.off: line 8: file ends early, expected face 3 of 4"
        );
    }

    /// A truncated file names what is missing.
    #[test]
    fn truncated_files_say_what_is_missing() {
        for (src, msg) in [
            (
                "OFF",
                "line 1: file ends early, expected the counts nv nf ne after OFF",
            ),
            (
                "OFF 4",
                "line 1: file ends early, expected the face count nf after the vertex count",
            ),
            (
                "OFF 4 4 0 0 0 0 1 0 0 0 1",
                "line 1: file ends early, expected z of vertex 2 (of 4, numbered from 0)",
            ),
            (
                "OFF 4 4 0 0 0 0 1 0 0 0 1 0 0 0 1 3 0 1 2 3 0 1 3 3 0 2 3",
                "line 1: file ends early, expected face 4 of 4",
            ),
            (
                "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2\n",
                "line 10: file ends early, expected vertex 3 of the 3 of face 4 (of 4)",
            ),
        ] {
            let e = parse_off(src.as_bytes(), Path::new("cut.off")).unwrap_err();
            assert_eq!(e.to_string(), format!("cut.off: {msg}"), "{src:?}");
        }
    }
}
