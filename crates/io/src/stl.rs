//! STL reader (ASCII and binary) and binary writer. Binary is recognised by its exact size
//! (84 + 50 n bytes for the n triangles its header declares), since binary files may also start
//! with `solid`; otherwise a text file starting with `solid` is ASCII, and a binary file with
//! bytes after its n triangles (padding some exporters write) is read without them. Vertices are
//! welded by exact coordinate equality (hash on the bit patterns of the `f64` coordinates,
//! `-0` = `0`); copies that differ by rounding stay apart, and surface validation then names
//! them when they leave the surface open (`SurfaceError::NearDuplicateVertices` in
//! `cvdt-boundary-recovery`).

use std::collections::HashMap;
use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{parse_f64, Lexer};
use crate::SurfaceMesh;

/// Reads an ASCII or binary STL file. Triangle refs are the 0-based solid index (ASCII, one per
/// `solid ... endsolid` block) or 0 (binary).
pub fn read_stl(path: &Path) -> Result<SurfaceMesh> {
    parse_stl(&crate::atomic::read_all(path)?, path)
}

/// Parses STL bytes; `path` only names the file in errors.
pub fn parse_stl(src: &[u8], path: &Path) -> Result<SurfaceMesh> {
    if src.iter().all(|c| c.is_ascii_whitespace()) {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            expected: "an STL solid".into(),
        });
    }
    let declared = src
        .get(80..84)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64);
    if let Some(n) = declared {
        if src.len() as u64 == 84 + 50 * n {
            return parse_binary(src, n as usize, path);
        }
    }
    if is_ascii_stl(src) {
        return parse_ascii(src, path);
    }
    // Neither STL (a padded binary one is read below).
    let binary = declared.is_some_and(|n| src.len() as u64 >= 84 + 50 * n);
    if let Some((start, like)) = other_format(src).filter(|_| !binary) {
        return Err(Error::WrongFormat {
            path: path.to_path_buf(),
            format: "STL",
            why: format!("it starts with `{start}`, like {like}"),
        });
    }
    match declared {
        None => Err(Error::Truncated {
            path: path.to_path_buf(),
            at: Location::Byte(src.len() as u64),
            expected: "an 84-byte binary STL header".into(),
        }),
        Some(n) if (src.len() as u64) < 84 + 50 * n => Err(Error::Truncated {
            path: path.to_path_buf(),
            at: Location::Byte(src.len() as u64),
            expected: format!(
                "{n} triangles ({} bytes), as a binary STL header declares at byte 80, but the file has \
                 {} bytes (an ASCII STL starts with `solid`)",
                84 + 50 * n,
                src.len()
            ),
        }),
        // Padding after the declared triangles (some exporters write it) is
        // not part of the mesh: ignored.
        Some(n) => parse_binary(src, n as usize, path),
    }
}

/// The first word of `src` and the format it suggests, when it is the
/// keyword another mesh format starts with (a file named `.stl` by
/// mistake; as binary STL it would be read as a header and a wrong
/// triangle count).
fn other_format(src: &[u8]) -> Option<(String, &'static str)> {
    let text = std::str::from_utf8(src.get(..src.len().min(256))?).ok()?;
    let first = text.split_ascii_whitespace().next()?;
    let like = match first.to_ascii_lowercase().as_str() {
        "meshversionformatted" => "a Medit file: name it .mesh",
        "$meshformat" => "a Gmsh file: name it .msh",
        "off" | "coff" | "noff" => "an OFF file: name it .off",
        "ply" => "a PLY file, which cvdt does not read: convert it to STL, OBJ or OFF",
        "v" | "o" | "g" | "mtllib" => "a Wavefront OBJ file: name it .obj",
        _ => return None,
    };
    Some((first.to_string(), like))
}

/// Whether `src` is an ASCII STL: text (UTF-8 without NUL bytes) starting
/// with `solid` after any whitespace. A binary STL may start with `solid`
/// too, but its triangle count (bytes 80..84, little-endian) has a NUL high
/// byte below 2^24 triangles, and its `f32` records hold NULs (every 0.0 and
/// the attribute count) or bytes that are not UTF-8.
fn is_ascii_stl(src: &[u8]) -> bool {
    let start = src
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .and_then(|i| src.get(i..i + 5));
    start.is_some_and(|s| s.eq_ignore_ascii_case(b"solid"))
        && !src.contains(&0)
        && std::str::from_utf8(src).is_ok()
}

/// Welds points by exact equality.
#[derive(Default)]
struct Welder {
    map: HashMap<[u64; 3], u32>,
    points: Vec<DVec3>,
}

impl Welder {
    fn add(&mut self, p: DVec3) -> u32 {
        let p = p + DVec3::ZERO; // -0.0 + 0.0 = +0.0
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let next = self.points.len() as u32;
        *self.map.entry(key).or_insert_with(|| {
            self.points.push(p);
            next
        })
    }
}

fn parse_binary(src: &[u8], n: usize, path: &Path) -> Result<SurfaceMesh> {
    let mut weld = Welder::default();
    let mut mesh = SurfaceMesh::default();
    for rec in src.get(84..).unwrap_or_default().chunks_exact(50).take(n) {
        let f = |k: usize| {
            let b = rec.get(k * 4..k * 4 + 4).unwrap_or(&[0; 4]);
            f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
        };
        let mut tri = [0u32; 3];
        for (j, t) in tri.iter_mut().enumerate() {
            let p = DVec3::new(f(3 + 3 * j), f(4 + 3 * j), f(5 + 3 * j));
            if !p.is_finite() {
                let offset = 84 + 50 * mesh.triangles.len() + 12 + 12 * j;
                return Err(Error::NonFinite {
                    path: path.to_path_buf(),
                    at: Location::Byte(offset as u64),
                    found: format!("{p}"),
                });
            }
            *t = weld.add(p);
        }
        mesh.triangles.push(tri);
        mesh.tri_refs.push(0);
    }
    mesh.points = weld.points;
    Ok(mesh)
}

fn parse_ascii(src: &[u8], path: &Path) -> Result<SurfaceMesh> {
    let mut lx = Lexer::new(src, path);
    let mut weld = Welder::default();
    let mut mesh = SurfaceMesh::default();
    let mut solid = -1;
    let kw = |lx: &mut Lexer<'_>, k: &str| -> Result<()> {
        let t = lx.expect(k)?;
        if t.text.eq_ignore_ascii_case(k) {
            Ok(())
        } else {
            Err(lx.syntax(t, &format!("`{k}`")))
        }
    };
    while let Some(t) = lx.next()? {
        if !t.text.eq_ignore_ascii_case("solid") {
            return Err(lx.syntax(t, "`solid`"));
        }
        solid += 1;
        skip_rest_of_line(&mut lx, t.line)?;
        loop {
            let t = lx.expect("`facet` or `endsolid`")?;
            if t.text.eq_ignore_ascii_case("endsolid") {
                skip_rest_of_line(&mut lx, t.line)?;
                break;
            }
            if !t.text.eq_ignore_ascii_case("facet") {
                return Err(lx.syntax(t, "`facet` or `endsolid`"));
            }
            kw(&mut lx, "normal")?;
            // The normal is not used (the orientation comes from the
            // vertex order), so any number goes, `nan` included (some
            // exporters write it for degenerate facets).
            for _ in 0..3 {
                let t = lx.expect("a normal component")?;
                if t.text.parse::<f64>().is_err() {
                    return Err(lx.syntax(t, "a normal component (a number)"));
                }
            }
            kw(&mut lx, "outer")?;
            kw(&mut lx, "loop")?;
            let mut tri = [0u32; 3];
            for v in tri.iter_mut() {
                kw(&mut lx, "vertex")?;
                let mut c = [0.0; 3];
                for x in c.iter_mut() {
                    let t = lx.expect("a coordinate")?;
                    *x = parse_f64(t, path, "a coordinate")?;
                }
                *v = weld.add(DVec3::from_array(c));
            }
            kw(&mut lx, "endloop")?;
            kw(&mut lx, "endfacet")?;
            mesh.triangles.push(tri);
            mesh.tri_refs.push(solid);
        }
    }
    mesh.points = weld.points;
    Ok(mesh)
}

/// Skips the solid's name: the tokens left on `line`.
fn skip_rest_of_line(lx: &mut Lexer<'_>, line: usize) -> Result<()> {
    while lx.peek()?.is_some_and(|t| t.line == line) {
        lx.next()?;
    }
    Ok(())
}

/// Writes a binary STL file atomically (coordinates rounded to `f32`, refs not stored).
pub fn write_stl(path: &Path, mesh: &SurfaceMesh) -> Result<()> {
    crate::invalid(path, mesh.validate())?;
    if mesh.triangles.len() > u32::MAX as usize {
        return Err(Error::InvalidData {
            path: path.to_path_buf(),
            what: "too many triangles for STL".into(),
        });
    }
    crate::atomic::write_atomic(path, |w| write_stl_to(w, mesh))
}

/// Writes binary STL bytes (the mesh must pass [`SurfaceMesh::validate`]).
pub fn write_stl_to(w: &mut dyn Write, mesh: &SurfaceMesh) -> io::Result<()> {
    let mut header = [b' '; 80];
    let title = b"binary STL written by cvdt";
    header[..title.len()].copy_from_slice(title);
    w.write_all(&header)?;
    w.write_all(&(mesh.triangles.len() as u32).to_le_bytes())?;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.points[i as usize]);
        let n = (b - a).cross(c - a).normalize_or_zero().as_vec3();
        let mut rec = [0u8; 50];
        for (k, v) in [n, a.as_vec3(), b.as_vec3(), c.as_vec3()].iter().enumerate() {
            for (j, x) in v.to_array().iter().enumerate() {
                let o = 12 * k + 4 * j;
                rec[o..o + 4].copy_from_slice(&x.to_le_bytes());
            }
        }
        w.write_all(&rec)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_err(src: &[u8], pred: impl Fn(&Error) -> bool) {
        let e = parse_stl(src, Path::new("bad.stl")).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
    }

    fn tetra_surface() -> SurfaceMesh {
        SurfaceMesh {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.25, 0.5, 1.5)],
            triangles: vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]],
            tri_refs: vec![0; 4],
        }
    }

    const ASCII: &str =
        "solid cube part\n facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0 1 0\n\
        vertex 1 0 0\n  endloop\n endfacet\n FACET NORMAL 0 0 0\n outer loop\n vertex -0 0 0\n vertex 1 0 0\n\
        vertex 0 0 1\n endloop\n endfacet\nendsolid cube part\nsolid two\nendsolid\n";

    #[test]
    fn binary_round_trip_welds_vertices() {
        let m = tetra_surface();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.stl");
        write_stl(&p, &m).unwrap();
        assert_eq!(std::fs::metadata(&p).unwrap().len(), 84 + 50 * 4);
        assert_eq!(read_stl(&p).unwrap(), m);
    }

    #[test]
    fn binary_starting_with_solid_is_binary() {
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, &tetra_surface()).unwrap();
        bytes[..6].copy_from_slice(b"solid ");
        assert_eq!(parse_stl(&bytes, Path::new("x.stl")).unwrap(), tetra_surface());
    }

    /// Bytes after the declared triangles (exporters' padding) used to be
    /// refused; they are ignored, also behind a header starting with `solid`.
    #[test]
    fn binary_with_trailing_bytes_is_read_without_them() {
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, &tetra_surface()).unwrap();
        for header in [&b"binary"[..], b"solid "] {
            bytes[..6].copy_from_slice(header);
            for extra in [&[0u8][..], b"\n", b"  \n", &[0xff; 50], &[0; 133]] {
                let mut padded = bytes.clone();
                padded.extend_from_slice(extra);
                let m = parse_stl(&padded, Path::new("p.stl")).unwrap();
                assert_eq!(m, tetra_surface(), "{:?} + {extra:?}", header);
            }
        }
    }

    /// A binary STL behind a `solid` header whose bytes are all UTF-8 (no
    /// byte above 0x7f: coordinates 0, 2 and 3, zero normals), with a
    /// trailing newline: its NUL bytes say it is not text.
    #[test]
    fn utf8_binary_behind_solid_is_binary() {
        let m = SurfaceMesh {
            points: vec![DVec3::ZERO, DVec3::X * 2.0, DVec3::Y * 2.0, DVec3::Z * 3.0],
            ..tetra_surface()
        };
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, &m).unwrap();
        bytes[..12].copy_from_slice(b"solid tetra ");
        for rec in bytes[84..].chunks_exact_mut(50) {
            rec[..12].fill(0);
        }
        bytes.push(b'\n');
        assert!(std::str::from_utf8(&bytes).is_ok());
        assert_eq!(parse_stl(&bytes, Path::new("u.stl")).unwrap(), m);
    }

    #[test]
    fn ascii_reads_and_welds() {
        let m = parse_stl(ASCII.as_bytes(), Path::new("a.stl")).unwrap();
        assert_eq!(m.points.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.tri_refs, vec![0, 0]);
    }

    #[test]
    fn malformed_ascii() {
        check_err(b"  \n", |e| matches!(e, Error::Empty { .. }));
        check_err(ASCII.replacen("vertex 1 0 0\n", "", 1).as_bytes(), |e| {
            matches!(
                e,
                Error::Syntax {
                    at: Location::Line(6),
                    ..
                }
            )
        });
        check_err(&ASCII.as_bytes()[..60], |e| matches!(e, Error::Truncated { .. }));
        check_err(
            ASCII.replacen("vertex 0 1 0", "vertex 0 nan 0", 1).as_bytes(),
            |e| {
                matches!(
                    e,
                    Error::NonFinite {
                        at: Location::Line(5),
                        ..
                    }
                )
            },
        );
        check_err(ASCII.replacen("outer loop", "outer lop", 1).as_bytes(), |e| {
            matches!(
                e,
                Error::Syntax {
                    at: Location::Line(3),
                    ..
                }
            )
        });
        // The normal is not used: a `nan` one is read, a word is not.
        let nan_normal = ASCII.replacen("facet normal 0 0 -1", "facet normal nan nan nan", 1);
        assert!(parse_stl(nan_normal.as_bytes(), Path::new("n.stl")).is_ok());
        let word = ASCII.replacen("facet normal 0 0 -1", "facet normal x 0 -1", 1);
        check_err(word.as_bytes(), |e| matches!(e, Error::Syntax { .. }));
    }

    /// Another format's file named `.stl` is named as such, not read as a
    /// binary header with a wrong triangle count.
    #[test]
    fn other_formats_are_named() {
        let medit =
            std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/torus.mesh")).unwrap();
        for (src, found) in [
            (
                medit,
                "starts with `MeshVersionFormatted`, like a Medit file: name it .mesh",
            ),
            (b"$MeshFormat\n4.1 0 8\n".to_vec(), "name it .msh"),
            (
                b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec(),
                "name it .off",
            ),
            (b"# made by hand\nv 0 0 0\n".to_vec(), ""),
            (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(), "name it .obj"),
            (b"ply\nformat ascii 1.0\n".to_vec(), "does not read"),
        ] {
            let e = parse_stl(&src, Path::new("part.stl")).unwrap_err();
            let text = e.to_string();
            if found.is_empty() {
                // A comment first: no guess, the binary STL error.
                assert!(matches!(e, Error::Truncated { .. }), "{text}");
            } else {
                assert!(
                    text.starts_with("part.stl: not a valid STL file: it starts with"),
                    "{text}"
                );
                assert!(text.contains(found), "{text}");
            }
        }
    }

    #[test]
    fn malformed_binary() {
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, &tetra_surface()).unwrap();
        check_err(&bytes[..50], |e| matches!(e, Error::Truncated { .. }));
        check_err(&bytes[..bytes.len() - 7], |e| {
            matches!(
                e,
                Error::Truncated {
                    at: Location::Byte(277),
                    ..
                }
            )
        });
        // Not an STL at all: the message says what either kind would look like.
        let junk: Vec<u8> = (0..300u32).map(|i| (i * 7919 % 251) as u8).collect();
        let msg = parse_stl(&junk, Path::new("junk.stl")).unwrap_err().to_string();
        assert!(
            msg.starts_with("junk.stl: byte 300: file ends early")
                && msg.contains("binary STL header declares at byte 80")
                && msg.contains("`solid`"),
            "{msg}"
        );
        // Shorter than declared: the message names the file, the count and both sizes.
        let msg = parse_stl(&bytes[..bytes.len() - 1], Path::new("cut.stl"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            msg,
            "cut.stl: byte 283: file ends early, expected 4 triangles (284 bytes), as a binary STL \
             header declares at byte 80, but the file has 283 bytes (an ASCII STL starts with `solid`)"
        );
        let mut nan = bytes.clone();
        nan[84 + 50 + 16..84 + 50 + 20].copy_from_slice(&f32::NAN.to_le_bytes());
        check_err(&nan, |e| {
            matches!(
                e,
                Error::NonFinite {
                    at: Location::Byte(146),
                    ..
                }
            )
        });
    }
}
