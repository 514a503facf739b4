//! Medit `.sol` solution files: one scalar per vertex (`SolAtVertices`, 1 field of type 1),
//! as used for per-vertex sizing H_B beside a `.mesh` (same vertex order).

use std::io::{self, Write};
use std::path::Path;

use crate::error::{Error, Location, Result};
use crate::text::{capacity, Lexer, F};

/// Reads a `.sol` file with one scalar per vertex.
pub fn read_sol(path: &Path) -> Result<Vec<f64>> {
    parse_sol(&crate::atomic::read_all(path)?, path)
}

/// Reads a `.sol` file and checks it has one value per vertex of a mesh with `n_vertices`.
pub fn read_sol_for(path: &Path, n_vertices: usize) -> Result<Vec<f64>> {
    let v = read_sol(path)?;
    check_count(path, &v, n_vertices)?;
    Ok(v)
}

/// Reads per-vertex sizes H_B: [`read_sol_for`], and every value must be > 0. A size of zero
/// or below is reported here, at its line of this file (the mesher would only find it later,
/// and name the surface instead).
pub fn read_sizes_for(path: &Path, n_vertices: usize) -> Result<Vec<f64>> {
    let src = crate::atomic::read_all(path)?;
    let v = parse_sol(&src, path)?;
    check_count(path, &v, n_vertices)?;
    if let Some(i) = v.iter().position(|&h| h <= 0.0) {
        let token = value_token(&src, path, i);
        return Err(Error::Syntax {
            path: path.to_path_buf(),
            at: token.map_or(Location::End, |t| Location::Line(t.line)),
            expected: format!(
                "a size > 0 (value {} of SolAtVertices, for vertex {})",
                i + 1,
                i + 1
            ),
            found: token.map_or_else(|| F(v[i]).to_string(), |t| t.text.to_owned()),
        });
    }
    Ok(v)
}

fn check_count(path: &Path, v: &[f64], n_vertices: usize) -> Result<()> {
    if v.len() != n_vertices {
        return Err(Error::Count {
            path: path.to_path_buf(),
            at: Location::End,
            what: format!("{} values for a mesh of {n_vertices} vertices", v.len()),
        });
    }
    Ok(())
}

/// The token of value `i` (0-based) of the `SolAtVertices` section, in a file [`parse_sol`]
/// accepted: after the keyword come the count, the number of fields and the type.
fn value_token<'a>(src: &'a [u8], path: &'a Path, i: usize) -> Option<crate::text::Token<'a>> {
    let mut lx = Lexer::new(src, path);
    while let Some(t) = lx.next().ok()? {
        if t.text.eq_ignore_ascii_case("solatvertices") {
            for _ in 0..3 + i {
                lx.next().ok()??;
            }
            return lx.next().ok()?;
        }
    }
    None
}

/// What a Medit field type holds (the `.sol` convention).
fn field_type(ty: i64) -> &'static str {
    match ty {
        1 => "a scalar",
        2 => "a vector",
        3 => "a symmetric tensor: an anisotropic metric",
        _ => "not a Medit type",
    }
}

/// Parses `.sol` text; `path` only names the file in errors.
pub fn parse_sol(src: &[u8], path: &Path) -> Result<Vec<f64>> {
    let mut lx = Lexer::new(src, path);
    let wrong = |why: String| Error::WrongFormat {
        path: path.to_path_buf(),
        format: "Medit .sol",
        why,
    };
    match lx.peek()? {
        None => {
            return Err(Error::Empty {
                path: path.to_path_buf(),
                expected: "MeshVersionFormatted".into(),
            })
        }
        Some(t) if !t.text.eq_ignore_ascii_case("MeshVersionFormatted") => {
            return Err(wrong(format!("line {} starts with `{}`", t.line, t.text)))
        }
        _ => {}
    }
    let mut values: Option<Vec<f64>> = None;
    // `End` may be missing at the end of the file, as in a `.mesh`.
    while let Some(t) = lx.next()? {
        match t.text.to_ascii_lowercase().as_str() {
            "meshversionformatted" => {
                let v = lx.int("a format version")?;
                if !(1..=3).contains(&v) {
                    return Err(wrong(format!("line {}: MeshVersionFormatted {v}", t.line)));
                }
            }
            "dimension" => {
                let d = lx.int("the dimension 3")?;
                if d != 3 {
                    return Err(wrong(format!(
                        "line {}: Dimension {d}, only 3 is supported",
                        t.line
                    )));
                }
            }
            "solatvertices" => {
                if values.is_some() {
                    return Err(lx.syntax(t, "one SolAtVertices section"));
                }
                let n = lx.count("the number of vertices")?;
                // The field line: the number of fields, then each one's type.
                let at = lx.peek()?.map_or(t.line, |k| k.line);
                let nfields = lx.int("the number of fields")?;
                let ty = lx.int("the field type")?;
                if nfields != 1 || ty != 1 {
                    let what = if nfields != 1 {
                        format!("{nfields} fields per vertex")
                    } else {
                        format!("a field of type {ty} ({})", field_type(ty))
                    };
                    return Err(wrong(format!(
                        "line {at}: {what}; cvdt reads one scalar size per vertex, the field line `1 1`"
                    )));
                }
                let mut v = Vec::with_capacity(capacity(n, src.len()));
                for i in 0..n {
                    if let Some(k) = lx.peek()?.filter(|k| k.text.eq_ignore_ascii_case("end")) {
                        return Err(Error::Count {
                            path: path.to_path_buf(),
                            at: Location::Line(k.line),
                            what: format!("SolAtVertices declares {n} values, found {i}"),
                        });
                    }
                    v.push(lx.f64("a scalar value")?);
                }
                values = Some(v);
            }
            "end" => break,
            "vertices" | "triangles" | "tetrahedra" | "edges" | "quadrilaterals" => {
                return Err(wrong(format!(
                    "line {}: a `{}` section: this is a Medit mesh (.mesh), not a solution (.sol) file",
                    t.line, t.text
                )))
            }
            _ => {
                return Err(Error::UnknownKeyword {
                    path: path.to_path_buf(),
                    at: lx.at(),
                    keyword: t.text.into(),
                })
            }
        }
    }
    if let Some(t) = lx.next()? {
        return Err(lx.syntax(t, "nothing after End"));
    }
    values.ok_or_else(|| wrong("no SolAtVertices section".into()))
}

/// Writes a `.sol` file atomically.
pub fn write_sol(path: &Path, values: &[f64]) -> Result<()> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidData {
            path: path.to_path_buf(),
            what: format!("value {i} is not finite"),
        });
    }
    crate::atomic::write_atomic(path, |w| write_sol_to(w, values))
}

/// Writes `.sol` text.
pub fn write_sol_to(w: &mut dyn Write, values: &[f64]) -> io::Result<()> {
    writeln!(
        w,
        "MeshVersionFormatted 2\n\nDimension 3\n\nSolAtVertices\n{}\n1 1",
        values.len()
    )?;
    for v in values {
        writeln!(w, "{}", F(*v))?;
    }
    writeln!(w, "\nEnd")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures")
            .join(name)
    }

    fn check_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_sol(src.as_bytes(), Path::new("bad.sol")).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
    }

    const HEAD: &str = "MeshVersionFormatted 2\nDimension 3\n";

    #[test]
    fn fixtures_match_their_meshes() {
        for name in [
            "paper1_cube",
            "paper2_cylinders",
            "paper3_inclusions",
            "torus",
            "shell",
        ] {
            let mesh = crate::medit::read_mesh(&fixture(&format!("{name}.mesh"))).unwrap();
            let sol = read_sol_for(&fixture(&format!("{name}.sol")), mesh.points.len()).unwrap();
            assert!(sol.iter().all(|&h| h > 0.0), "{name}");
        }
        let cube = read_sol(&fixture("paper1_cube.sol")).unwrap();
        assert_eq!(cube.len(), 1128);
        assert_eq!((cube[0], cube[2]), (0.019, 0.12));
    }

    /// Sizes of zero or below are refused at their line, naming the value and the vertex.
    #[test]
    fn non_positive_sizes_are_located() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("h.sol");
        std::fs::write(&p, format!("{HEAD}SolAtVertices\n3\n1 1\n0.1\n0.2\n-0.5\nEnd\n")).unwrap();
        let e = read_sizes_for(&p, 3).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Syntax {
                    at: Location::Line(8),
                    ..
                }
            ),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("h.sol: line 8") && msg.contains("vertex 3") && msg.contains("`-0.5`"),
            "{msg}"
        );
        std::fs::write(&p, format!("{HEAD}SolAtVertices 2 1 1 0 0.3 End")).unwrap();
        assert!(matches!(
            read_sizes_for(&p, 2),
            Err(Error::Syntax {
                at: Location::Line(3),
                ..
            })
        ));
        assert!(matches!(read_sizes_for(&p, 3), Err(Error::Count { .. })));
        assert_eq!(
            read_sol_for(&p, 2).unwrap(),
            [0.0, 0.3],
            "a .sol in general may hold zeros"
        );
    }

    #[test]
    fn round_trip_is_exact() {
        let v = vec![0.019, 1.0 / 3.0, 1e-12, 7.0];
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("h.sol");
        write_sol(&p, &v).unwrap();
        assert_eq!(read_sol(&p).unwrap(), v);
        assert!(matches!(read_sol_for(&p, 5), Err(Error::Count { .. })));
    }

    #[test]
    fn malformed() {
        check_err("", |e| matches!(e, Error::Empty { .. }));
        check_err("Vertices 3", |e| matches!(e, Error::WrongFormat { .. }));
        check_err(&format!("{HEAD}SolAtVertices 3 1 1\n1\n2\n"), |e| {
            matches!(e, Error::Truncated { .. })
        });
        check_err(&format!("{HEAD}SolAtVertices 3 1 1\n1\n2\nEnd"), |e| {
            matches!(
                e,
                Error::Count {
                    at: Location::Line(6),
                    ..
                }
            )
        });
        check_err(&format!("{HEAD}SolAtVertices 2 1 1\n1\ninf\nEnd"), |e| {
            matches!(e, Error::NonFinite { .. })
        });
        check_err(&format!("{HEAD}SolAtVertices 1 1 2\n1 2 3\nEnd"), |e| {
            matches!(e, Error::WrongFormat { .. })
        });
        // The message names the field line and what it declares.
        for (line, found) in [
            ("2 1 1", "2 fields per vertex"),
            ("1 3", "type 3 (a symmetric tensor"),
        ] {
            let src = format!("{HEAD}SolAtVertices\n1\n{line}\n1\nEnd");
            let e = parse_sol(src.as_bytes(), Path::new("bad.sol"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("line 5: ") && e.contains(found), "{e}");
        }
        // `End` may be left out at the end of the file (as in a `.mesh`).
        let v = parse_sol(
            format!("{HEAD}SolAtVertices\n2\n1 1\n0.5\n0.25\n").as_bytes(),
            Path::new("ok.sol"),
        );
        assert_eq!(v.unwrap(), vec![0.5, 0.25]);
        // A mesh given as sizes is named as a mesh.
        let e = parse_sol(
            format!("{HEAD}Vertices\n1\n0 0 0 0\nEnd").as_bytes(),
            Path::new("bad.sol"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("line 3: a `Vertices` section: this is a Medit mesh (.mesh)"),
            "{e}"
        );
        check_err(&format!("{HEAD}SolAtTetrahedra 1 1 1\n1\nEnd"), |e| {
            matches!(e, Error::UnknownKeyword { .. })
        });
        check_err(&format!("{HEAD}End"), |e| matches!(e, Error::WrongFormat { .. }));
    }
}
