//! Plain `.xyz` point files: `x y z` per line (extra columns, if every line has the same number,
//! are ignored), `#` comments and blank lines allowed.

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{lines, parse_f64};
use crate::PointSet;

/// Reads a `.xyz` file.
pub fn read_xyz(path: &Path) -> Result<PointSet> {
    parse_xyz(&crate::atomic::read_all(path)?, path)
}

/// Parses `.xyz` text; `path` only names the file in errors.
pub fn parse_xyz(src: &[u8], path: &Path) -> Result<PointSet> {
    let mut points = Vec::new();
    let mut columns = None;
    for l in lines(src, path) {
        let (line, toks) = l?;
        if toks.len() < 3 || columns.is_some_and(|c| c != toks.len()) {
            return Err(Error::Count {
                path: path.to_path_buf(),
                at: Location::Line(line),
                what: match columns {
                    Some(c) => format!("{} columns, previous lines have {c}", toks.len()),
                    None => format!("{} columns, expected x y z", toks.len()),
                },
            });
        }
        columns = Some(toks.len());
        let mut c = [0.0; 3];
        for (x, t) in c.iter_mut().zip(&toks) {
            *x = parse_f64(*t, path, "a coordinate")?;
        }
        for t in toks.iter().skip(3) {
            parse_f64(*t, path, "a number")?;
        }
        points.push(DVec3::from_array(c));
    }
    if points.is_empty() {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            expected: "lines of x y z".into(),
        });
    }
    Ok(PointSet {
        points,
        ..Default::default()
    })
}

/// Writes a `.xyz` file atomically.
pub fn write_xyz(path: &Path, points: &[DVec3]) -> Result<()> {
    use crate::text::F;
    crate::invalid(path, crate::check_points(points))?;
    crate::atomic::write_atomic(path, |w| {
        for p in points {
            writeln!(w, "{} {} {}", F(p.x), F(p.y), F(p.z))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_xyz(src.as_bytes(), Path::new("bad.xyz")).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
    }

    #[test]
    fn reads_with_comments() {
        let p = parse_xyz(b"# pts\n0 0 0\n\n1 2.5 -3e-7 # c\n", Path::new("a.xyz")).unwrap();
        assert_eq!(p.points, vec![DVec3::ZERO, DVec3::new(1.0, 2.5, -3e-7)]);
    }

    #[test]
    fn round_trip_is_exact() {
        let pts = vec![DVec3::new(0.1, 1.0 / 3.0, 1e300), DVec3::new(-0.0, 5.0, 1e-9)];
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("p.xyz");
        write_xyz(&p, &pts).unwrap();
        assert_eq!(read_xyz(&p).unwrap().points, pts);
    }

    #[test]
    fn malformed() {
        check_err("# nothing\n\n", |e| matches!(e, Error::Empty { .. }));
        check_err("0 0 0\n1 1\n", |e| {
            matches!(
                e,
                Error::Count {
                    at: Location::Line(2),
                    ..
                }
            )
        });
        check_err("0 0 0\n1 1 1 1\n", |e| matches!(e, Error::Count { .. }));
        check_err("0 0 0\n1 inf 1\n", |e| {
            matches!(
                e,
                Error::NonFinite {
                    at: Location::Line(2),
                    ..
                }
            )
        });
        check_err("0 0 zero\n", |e| matches!(e, Error::Syntax { .. }));
    }
}
