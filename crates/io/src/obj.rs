//! Wavefront OBJ surface reader and writer: `v x y z`, `f a b c ...` (1-based or negative
//! relative indices, `i/t/n` forms; polygons triangulated on their corners, see `polygon.rs`). Triangle refs count the `g`/`o`
//! groups seen before the face (0 before any).

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{check_index, lines, parse_f64, F};
use crate::{FaceMap, SurfaceMesh};

const IGNORED: &[&str] = &["vn", "vt", "vp", "s", "usemtl", "mtllib", "l", "p"];

/// Reads an OBJ file.
pub fn read_obj(path: &Path) -> Result<SurfaceMesh> {
    read_obj_with_faces(path).map(|(m, _)| m)
}

/// Reads an OBJ file, and where each triangle is in it.
pub fn read_obj_with_faces(path: &Path) -> Result<(SurfaceMesh, FaceMap)> {
    parse_obj_with_faces(&crate::atomic::read_all(path)?, path)
}

/// Parses OBJ text; `path` only names the file in errors.
pub fn parse_obj(src: &[u8], path: &Path) -> Result<SurfaceMesh> {
    parse_obj_with_faces(src, path).map(|(m, _)| m)
}

/// Parses OBJ text, and where each triangle is in it (faces are the `f` lines).
pub fn parse_obj_with_faces(src: &[u8], path: &Path) -> Result<(SurfaceMesh, FaceMap)> {
    let mut mesh = SurfaceMesh::default();
    let mut faces = FaceMap {
        format: "OBJ",
        element: "face",
        vertex_base: 1,
        ..FaceMap::default()
    };
    let mut group = 0;
    let mut any = false;
    for l in lines(src, path) {
        let (line, toks) = l?;
        any = true;
        let at = Location::Line(line);
        let Some((head, rest)) = toks.split_first() else {
            continue;
        };
        match head.text {
            "v" => {
                if rest.len() < 3 {
                    return Err(Error::Count {
                        path: path.to_path_buf(),
                        at,
                        what: "a vertex needs x y z".into(),
                    });
                }
                let c = [
                    parse_f64(rest[0], path, "x")?,
                    parse_f64(rest[1], path, "y")?,
                    parse_f64(rest[2], path, "z")?,
                ];
                mesh.points.push(DVec3::from_array(c));
            }
            "f" => {
                if rest.len() < 3 {
                    return Err(Error::Count {
                        path: path.to_path_buf(),
                        at,
                        what: "a face needs 3 vertices".into(),
                    });
                }
                let n = mesh.points.len();
                let mut idx = Vec::with_capacity(rest.len());
                for t in rest {
                    let first = t.text.split('/').next().unwrap_or_default();
                    let i = first.parse::<i64>().map_err(|_| Error::Syntax {
                        path: path.to_path_buf(),
                        at,
                        expected: "a vertex index".into(),
                        found: t.text.into(),
                    })?;
                    let i = if i < 0 { n as i64 + 1 + i } else { i };
                    idx.push(check_index(i, 1, n, path, at)?);
                }
                let tris = crate::polygon::triangles(&mesh.points, &idx, path, "OBJ", line, 1)?;
                faces.push_face(line, tris.len());
                for t in tris {
                    mesh.triangles.push(t);
                    mesh.tri_refs.push(group);
                }
            }
            "g" | "o" => group += 1,
            k if IGNORED.contains(&k) => {}
            k => {
                return Err(Error::UnknownKeyword {
                    path: path.to_path_buf(),
                    at,
                    keyword: k.into(),
                })
            }
        }
    }
    if !any {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            expected: "v and f lines".into(),
        });
    }
    Ok((mesh, faces))
}

/// Writes an OBJ file atomically (refs are not stored).
pub fn write_obj(path: &Path, mesh: &SurfaceMesh) -> Result<()> {
    crate::invalid(path, mesh.validate())?;
    crate::atomic::write_atomic(path, |w| {
        writeln!(w, "# written by cvdt")?;
        for p in &mesh.points {
            writeln!(w, "v {} {} {}", F(p.x), F(p.y), F(p.z))?;
        }
        for t in &mesh.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_obj(src.as_bytes(), Path::new("bad.obj")).unwrap_err();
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
        let p = dir.path().join("s.obj");
        write_obj(&p, &m).unwrap();
        assert_eq!(read_obj(&p).unwrap(), m);
    }

    #[test]
    fn slashes_negative_indices_groups() {
        let src =
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\ng a\nf 1//1 2//1 3//1\ng b\nf -4/1/1 -2 -1\n";
        let m = parse_obj(src.as_bytes(), Path::new("a.obj")).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.tri_refs, vec![1, 2]);
    }

    #[test]
    fn face_map_names_faces_and_lines() {
        let src =
            "# a quad and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 4\n\nf -5 -4 -1\n";
        let (m, faces) = parse_obj_with_faces(src.as_bytes(), Path::new("a.obj")).unwrap();
        assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3], [0, 1, 4]]);
        assert_eq!(
            (&faces.tri_face[..], &faces.face_line[..]),
            (&[0, 0, 1][..], &[7, 9][..])
        );
        let names: Vec<String> = (0..4).map(|t| faces.name(t)).collect();
        assert_eq!(
            names,
            [
                "face 1 (line 7)",
                "face 1 (line 7)",
                "face 2 (line 9)",
                "triangle 3"
            ]
        );
        assert_eq!(faces.vertex(0), 1);
        assert_eq!(
            faces.convention(),
            "faces count from 1 in file order, vertices from 1 as OBJ numbers them"
        );
    }

    #[test]
    fn malformed() {
        check_err("# nothing\n", |e| matches!(e, Error::Empty { .. }));
        check_err("v 0 0\n", |e| matches!(e, Error::Count { .. }));
        check_err("v 0 0 inf\n", |e| matches!(e, Error::NonFinite { .. }));
        check_err("v 0 0 0\nf 1 1 2\n", |e| {
            matches!(
                e,
                Error::IndexOutOfRange {
                    index: 2,
                    at: Location::Line(2),
                    ..
                }
            )
        });
        check_err("v 0 0 0\nf 0 1 1\n", |e| {
            matches!(e, Error::IndexOutOfRange { index: 0, .. })
        });
        check_err("v 0 0 0\nvx 1\n", |e| matches!(e, Error::UnknownKeyword { .. }));
        check_err("v 0 0 0\nf a b c\n", |e| matches!(e, Error::Syntax { .. }));
    }
}
