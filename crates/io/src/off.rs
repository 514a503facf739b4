//! Geomview OFF surface reader and writer: `OFF` header, `nv nf ne`, vertices, then faces
//! `k i1 .. ik` (0-based; polygons triangulated on their corners, see `polygon.rs`; trailing
//! colour values ignored).

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{check_index, lines, parse_f64, Token, F};
use crate::SurfaceMesh;

/// Reads an OFF file (triangle refs are 0).
pub fn read_off(path: &Path) -> Result<SurfaceMesh> {
    parse_off(&crate::atomic::read_all(path)?, path)
}

/// Parses OFF text; `path` only names the file in errors.
pub fn parse_off(src: &[u8], path: &Path) -> Result<SurfaceMesh> {
    let mut it = lines(src, path);
    let pb = || path.to_path_buf();
    let (line, mut head) = it.next().transpose()?.ok_or_else(|| Error::Empty {
        path: pb(),
        expected: "OFF".into(),
    })?;
    let first = head.first().map(|t| t.text).unwrap_or_default();
    if !first.eq_ignore_ascii_case("OFF") {
        return Err(Error::WrongFormat {
            path: pb(),
            format: "OFF",
            why: format!("line {line} starts with `{first}`"),
        });
    }
    head.remove(0);
    let (line, counts) = if head.is_empty() {
        it.next()
            .transpose()?
            .ok_or_else(|| trunc(path, line, "the counts nv nf ne"))?
    } else {
        (line, head)
    };
    let count = |t: Option<&Token<'_>>| -> Result<usize> {
        let t = t.ok_or_else(|| trunc(path, line, "the counts nv nf ne"))?;
        t.text.parse().map_err(|_| syntax(path, *t, "a count"))
    };
    let (nv, nf) = (count(counts.first())?, count(counts.get(1))?);
    let mut mesh = SurfaceMesh::default();
    let mut last = line;
    while mesh.points.len() < nv {
        let (line, toks) = it
            .next()
            .transpose()?
            .ok_or_else(|| trunc(path, last, "a vertex"))?;
        last = line;
        if toks.len() < 3 {
            return Err(Error::Count {
                path: pb(),
                at: Location::Line(line),
                what: "a vertex needs x y z".into(),
            });
        }
        let c = [
            parse_f64(toks[0], path, "x")?,
            parse_f64(toks[1], path, "y")?,
            parse_f64(toks[2], path, "z")?,
        ];
        mesh.points.push(DVec3::from_array(c));
    }
    for _ in 0..nf {
        let (line, toks) = it
            .next()
            .transpose()?
            .ok_or_else(|| trunc(path, last, "a face"))?;
        last = line;
        let k = toks.first().map_or(Ok(0), |t| {
            t.text
                .parse::<usize>()
                .map_err(|_| syntax(path, *t, "a face size"))
        })?;
        if k < 3 || toks.len() <= k {
            return Err(Error::Count {
                path: pb(),
                at: Location::Line(line),
                what: format!("face of {k} vertices"),
            });
        }
        let mut idx = Vec::with_capacity(k);
        for t in toks.iter().skip(1).take(k) {
            let i = t
                .text
                .parse::<i64>()
                .map_err(|_| syntax(path, *t, "a vertex index"))?;
            idx.push(check_index(i, 0, nv, path, Location::Line(line))?);
        }
        for t in crate::polygon::triangles(&mesh.points, &idx, path, "OFF", line, 0)? {
            mesh.triangles.push(t);
            mesh.tri_refs.push(0);
        }
    }
    if let Some((line, _)) = it.next().transpose()? {
        return Err(Error::Count {
            path: pb(),
            at: Location::Line(line),
            what: format!("data after {nf} faces"),
        });
    }
    Ok(mesh)
}

fn trunc(path: &Path, line: usize, expected: &str) -> Error {
    Error::Truncated {
        path: path.to_path_buf(),
        at: Location::Line(line),
        expected: expected.into(),
    }
}

fn syntax(path: &Path, t: Token<'_>, expected: &str) -> Error {
    Error::Syntax {
        path: path.to_path_buf(),
        at: Location::Line(t.line),
        expected: expected.into(),
        found: t.text.into(),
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
        check_err("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", |e| {
            matches!(e, Error::Count { .. })
        });
        check_err("OFF\n1 0 0\n0 0 0\n0 0 0\n", |e| matches!(e, Error::Count { .. }));
    }
}
