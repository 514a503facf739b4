//! TetGen `.node` / `.ele` / `.face` files (TetGen 1.6 manual, file formats): `#` comments,
//! 0- or 1-based numbering fixed by the first `.node` entry, optional attributes and boundary
//! markers. `.ele` region ids are the first tet attribute.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{capacity, write_int_line, Lexer, Token, F};
use crate::{PointSet, VolumeMesh};

/// Reads a `.node` file.
pub fn read_node(path: &Path) -> Result<PointSet> {
    parse_node(&crate::atomic::read_all(path)?, path).map(|(p, _)| p)
}

/// Parses `.node` text; returns the points and the first index (0 or 1).
pub fn parse_node(src: &[u8], path: &Path) -> Result<(PointSet, i64)> {
    let mut lx = Lexer::new(src, path);
    if lx.peek()?.is_none() {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            expected: "a .node header".into(),
        });
    }
    // The header is one line whose trailing fields are optional, with
    // TetGen's defaults (dimension 3, no attributes, no markers): reading
    // them as a token stream took the first point's number and coordinates
    // for them when a header such as `4 3` omitted some.
    let n = lx.count("the number of points")?;
    let dim = match lx.on_line()? {
        Some(t) => t
            .text
            .parse::<i64>()
            .map_err(|_| lx.syntax(t, "the dimension 3"))?,
        None => 3,
    };
    if dim != 3 {
        return Err(Error::WrongFormat {
            path: path.to_path_buf(),
            format: "TetGen .node",
            why: format!("dimension {dim}, expected 3"),
        });
    }
    let nattr = opt_count(&mut lx, "the number of attributes")?;
    let markers = opt_flag(&mut lx, "the boundary marker flag (0 or 1)")?;
    let mut set = PointSet {
        points: Vec::with_capacity(capacity(n, src.len())),
        num_attributes: nattr,
        attributes: Vec::new(),
        markers: markers.then(Vec::new),
    };
    let mut base = 0;
    let mut numbering = Numbering::default();
    for i in 0..n {
        let k = numbering.read(&mut lx)?;
        if i == 0 {
            base = k;
        }
        set.points
            .push(DVec3::new(lx.f64("x")?, lx.f64("y")?, lx.f64("z")?));
        for _ in 0..nattr {
            set.attributes.push(lx.f64("a point attribute")?);
        }
        if let Some(m) = set.markers.as_mut() {
            m.push(lx.i32("a boundary marker")?);
        }
    }
    no_trailing(&mut lx, n)?;
    Ok((set, base))
}

/// An optional 0/1 flag at the end of a header line (0 when absent).
fn opt_flag(lx: &mut Lexer<'_>, what: &str) -> Result<bool> {
    match lx.on_line()? {
        None => Ok(false),
        Some(t) => match t.text {
            "0" => Ok(false),
            "1" => Ok(true),
            _ => Err(lx.syntax(t, what)),
        },
    }
}

/// An optional count at the end of a header line (0 when absent).
fn opt_count(lx: &mut Lexer<'_>, what: &str) -> Result<usize> {
    match lx.on_line()? {
        None => Ok(0),
        Some(t) => t.text.parse::<usize>().map_err(|_| lx.syntax(t, what)),
    }
}

/// Entry numbers: the first is 0 or 1, each next one follows on.
#[derive(Default)]
struct Numbering {
    next: Option<i64>,
}

impl Numbering {
    /// Reads one entry number and returns the first number of the file (the base).
    fn read(&mut self, lx: &mut Lexer<'_>) -> Result<i64> {
        let t = lx.expect("an entry number")?;
        let k = t
            .text
            .parse::<i64>()
            .map_err(|_| lx.syntax(t, "an entry number"))?;
        match self.next {
            None if k == 0 || k == 1 => self.next = Some(k),
            None => return Err(lx.syntax(t, "first entry number 0 or 1")),
            Some(n) if n == k => {}
            Some(n) => return Err(lx.syntax(t, &format!("entry number {n}"))),
        }
        let n = self.next.unwrap_or(k);
        self.next = Some(n + 1);
        Ok(k)
    }
}

fn no_trailing(lx: &mut Lexer<'_>, n: usize) -> Result<()> {
    match lx.next()? {
        Some(t) => Err(trailing(lx, t, n)),
        None => Ok(()),
    }
}

fn trailing(lx: &Lexer<'_>, t: Token<'_>, n: usize) -> Error {
    Error::Count {
        path: lx.path.to_path_buf(),
        at: Location::Line(t.line),
        what: format!("header declares {n} entries but `{}` follows them", t.text),
    }
}

/// Parses `.ele` text against `n_points` points numbered from `base`: tets and region ids.
pub fn parse_ele(src: &[u8], path: &Path, n_points: usize, base: i64) -> Result<(Vec<[u32; 4]>, Vec<i32>)> {
    parse_ele_lines(src, path, n_points, base).map(|(tets, refs, _)| (tets, refs))
}

/// [`parse_ele`], and the line of each tetrahedron.
type EleLines = (Vec<[u32; 4]>, Vec<i32>, Vec<usize>);

fn parse_ele_lines(src: &[u8], path: &Path, n_points: usize, base: i64) -> Result<EleLines> {
    let mut lx = Lexer::new(src, path);
    if lx.peek()?.is_none() {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            expected: "an .ele header".into(),
        });
    }
    let n = lx.count("the number of tetrahedra")?;
    let per = match lx.on_line()? {
        Some(t) => t
            .text
            .parse::<usize>()
            .map_err(|_| lx.syntax(t, "nodes per tetrahedron (4 or 10)"))?,
        None => 4,
    };
    if per != 4 && per != 10 {
        return Err(Error::WrongFormat {
            path: path.to_path_buf(),
            format: "TetGen .ele",
            why: format!("{per} nodes per tetrahedron"),
        });
    }
    let nattr = opt_count(&mut lx, "the number of attributes")?;
    let mut tets = Vec::with_capacity(capacity(n, src.len()));
    let mut refs = Vec::with_capacity(capacity(n, src.len()));
    let mut numbering = Numbering::default();
    let mut lines = Vec::with_capacity(capacity(n, src.len()));
    for _ in 0..n {
        lines.push(lx.peek()?.map_or(0, |t| t.line));
        numbering.read(&mut lx)?;
        let mut t = [0u32; 4];
        for v in t.iter_mut() {
            *v = lx.index(base, n_points)?;
        }
        for _ in 4..per {
            lx.index(base, n_points)?;
        }
        let mut region = 0;
        for a in 0..nattr {
            let t = lx.expect("a tetrahedron attribute")?;
            let v = crate::text::parse_f64(t, path, "a tetrahedron attribute")?;
            if a == 0 {
                if v.fract() != 0.0 || v.abs() > i32::MAX as f64 {
                    return Err(lx.syntax(t, "an integer region attribute"));
                }
                region = v as i32;
            }
        }
        tets.push(t);
        refs.push(region);
    }
    no_trailing(&mut lx, n)?;
    Ok((tets, refs, lines))
}

/// Parses `.face` text: triangles and boundary markers (0 without markers).
pub fn parse_face(src: &[u8], path: &Path, n_points: usize, base: i64) -> Result<(Vec<[u32; 3]>, Vec<i32>)> {
    let mut lx = Lexer::new(src, path);
    if lx.peek()?.is_none() {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            expected: "a .face header".into(),
        });
    }
    let n = lx.count("the number of faces")?;
    let markers = opt_flag(&mut lx, "the boundary marker flag (0 or 1)")?;
    let mut tris = Vec::with_capacity(capacity(n, src.len()));
    let mut refs = Vec::with_capacity(capacity(n, src.len()));
    let mut numbering = Numbering::default();
    for _ in 0..n {
        numbering.read(&mut lx)?;
        tris.push([
            lx.index(base, n_points)?,
            lx.index(base, n_points)?,
            lx.index(base, n_points)?,
        ]);
        refs.push(if markers { lx.i32("a boundary marker")? } else { 0 });
    }
    no_trailing(&mut lx, n)?;
    Ok((tris, refs))
}

fn sibling(path: &Path, ext: &str) -> PathBuf {
    path.with_extension(ext)
}

/// Reads `NAME.node` and, when present beside it, `NAME.ele` and `NAME.face`.
pub fn read_tetgen(node_path: &Path) -> Result<VolumeMesh> {
    read_tetgen_located(node_path).map(|(mesh, _)| mesh)
}

/// [`read_tetgen`], and the line of each tetrahedron in `NAME.ele`.
pub(crate) fn read_tetgen_located(node_path: &Path) -> Result<(VolumeMesh, Vec<usize>)> {
    let (set, base) = parse_node(&crate::atomic::read_all(node_path)?, node_path)?;
    let n = set.points.len();
    let mut mesh = VolumeMesh {
        point_refs: set.markers.unwrap_or_else(|| vec![0; n]),
        points: set.points,
        ..Default::default()
    };
    let ele = sibling(node_path, "ele");
    let mut lines = Vec::new();
    if ele.exists() {
        (mesh.tets, mesh.tet_refs, lines) = parse_ele_lines(&crate::atomic::read_all(&ele)?, &ele, n, base)?;
    }
    let face = sibling(node_path, "face");
    if face.exists() {
        (mesh.triangles, mesh.tri_refs) = parse_face(&crate::atomic::read_all(&face)?, &face, n, base)?;
    }
    Ok((mesh, lines))
}

/// Writes `NAME.node`, `NAME.ele` and `NAME.face` (1-based, markers = refs, region attribute);
/// all three or none appear.
pub fn write_tetgen(node_path: &Path, mesh: &VolumeMesh) -> Result<()> {
    crate::invalid(node_path, mesh.validate())?;
    let node = crate::atomic::stage(node_path, |w| write_node_to(w, &mesh.points, &mesh.point_refs))?;
    let ele = crate::atomic::stage(&sibling(node_path, "ele"), |w| write_ele_to(w, mesh))?;
    let face = crate::atomic::stage(&sibling(node_path, "face"), |w| write_face_to(w, mesh))?;
    crate::atomic::Staged::commit_all(vec![node, ele, face])
}

/// Writes a `.node` file of a point set (attributes and markers kept).
pub fn write_node(path: &Path, set: &PointSet) -> Result<()> {
    crate::invalid(path, crate::check_points(&set.points))?;
    let n = set.points.len();
    let ok_markers = set.markers.as_ref().is_none_or(|m| m.len() == n);
    if Some(set.attributes.len()) != n.checked_mul(set.num_attributes) || !ok_markers {
        return Err(Error::InvalidData {
            path: path.to_path_buf(),
            what: "attribute or marker count".into(),
        });
    }
    crate::atomic::write_atomic(path, |w| {
        let m = set.markers.is_some() as u8;
        writeln!(w, "# written by cvdt\n{n} 3 {} {m}", set.num_attributes)?;
        for (i, p) in set.points.iter().enumerate() {
            write!(w, "{} {} {} {}", i + 1, F(p.x), F(p.y), F(p.z))?;
            for a in set
                .attributes
                .get(i * set.num_attributes..(i + 1) * set.num_attributes)
                .unwrap_or_default()
            {
                write!(w, " {}", F(*a))?;
            }
            match set.markers.as_ref().and_then(|m| m.get(i)) {
                Some(m) => writeln!(w, " {m}")?,
                None => writeln!(w)?,
            }
        }
        Ok(())
    })
}

fn write_node_to(w: &mut dyn Write, points: &[DVec3], refs: &[i32]) -> io::Result<()> {
    writeln!(w, "# written by cvdt\n{} 3 0 1", points.len())?;
    for (i, (p, r)) in points.iter().zip(refs).enumerate() {
        writeln!(w, "{} {} {} {} {r}", i + 1, F(p.x), F(p.y), F(p.z))?;
    }
    Ok(())
}

fn write_ele_to(w: &mut dyn Write, mesh: &VolumeMesh) -> io::Result<()> {
    writeln!(w, "# written by cvdt\n{} 4 1", mesh.tets.len())?;
    for (i, (t, r)) in mesh.tets.iter().zip(&mesh.tet_refs).enumerate() {
        let v = |k: usize| i64::from(t[k]) + 1;
        write_int_line(w, &[i as i64 + 1, v(0), v(1), v(2), v(3), i64::from(*r)])?;
    }
    Ok(())
}

fn write_face_to(w: &mut dyn Write, mesh: &VolumeMesh) -> io::Result<()> {
    writeln!(w, "# written by cvdt\n{} 1", mesh.triangles.len())?;
    for (i, (t, r)) in mesh.triangles.iter().zip(&mesh.tri_refs).enumerate() {
        let v = |k: usize| i64::from(t[k]) + 1;
        write_int_line(w, &[i as i64 + 1, v(0), v(1), v(2), i64::from(*r)])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_node(src.as_bytes(), Path::new("bad.node")).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
    }

    fn ele_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_ele(src.as_bytes(), Path::new("bad.ele"), 4, 1).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
    }

    #[test]
    fn volume_round_trip_is_exact() {
        let m = crate::medit::tests::sample();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.node");
        write_tetgen(&p, &m).unwrap();
        assert!(dir.path().join("m.ele").exists() && dir.path().join("m.face").exists());
        assert_eq!(read_tetgen(&p).unwrap(), m);
    }

    /// A `.face` whose commit fails (a link into a missing folder: the copy through it
    /// cannot open its target) leaves no `.node` nor `.ele` behind: the copies are committed
    /// before the renames.
    #[cfg(unix)]
    #[test]
    fn a_failing_sibling_leaves_no_partial_output() {
        let m = crate::medit::tests::sample();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.node");
        std::os::unix::fs::symlink(
            dir.path().join("missing").join("m.face"),
            dir.path().join("m.face"),
        )
        .unwrap();
        assert!(write_tetgen(&p, &m).is_err());
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(left, ["m.face"], "only the user's link is left");
    }

    #[test]
    fn point_set_round_trip_with_attributes() {
        let set = PointSet {
            points: vec![DVec3::new(0.1, 0.2, 0.3), DVec3::new(1.0 / 3.0, -5.0, 1e-20)],
            num_attributes: 2,
            attributes: vec![1.0, 2.0, 3.5, -4.0],
            markers: Some(vec![7, -1]),
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("p.node");
        write_node(&p, &set).unwrap();
        assert_eq!(read_node(&p).unwrap(), set);
    }

    #[test]
    fn zero_based_with_comments() {
        let src = "# c\n3 3 0 0 # header\n0 0 0 0\n1 1 0 0\n# mid\n2 0 1 0\n";
        let (set, base) = parse_node(src.as_bytes(), Path::new("z.node")).unwrap();
        assert_eq!((set.points.len(), base, set.markers), (3, 0, None));
        let (t, r) = parse_ele(b"1 4 0\n0 0 1 2 3\n", Path::new("z.ele"), 4, 0).unwrap();
        assert_eq!((t, r), (vec![[0, 1, 2, 3]], vec![0]));
    }

    /// TetGen's headers end in optional fields (`4 3`, or just `4`): they
    /// used to be read across the line end, taking the first point's
    /// number and coordinates for the attribute count and marker flag.
    #[test]
    fn short_headers_take_tetgen_defaults() {
        let pts = "0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n";
        for head in ["4 3 0 0", "4 3 0", "4 3", "4"] {
            let src = format!("{head}\n{pts}");
            let (set, base) =
                parse_node(src.as_bytes(), Path::new("s.node")).unwrap_or_else(|e| panic!("{head}: {e}"));
            assert_eq!((set.points.len(), base, set.num_attributes), (4, 0, 0), "{head}");
            assert_eq!(set.points[3], DVec3::new(0.0, 0.0, 1.0), "{head}");
            assert_eq!(set.markers, None, "{head}");
        }
        let (set, _) = parse_node(b"2 3 1\n1 0 0 0 5\n2 1 1 1 6\n", Path::new("a.node")).unwrap();
        assert_eq!((set.attributes, set.markers), (vec![5.0, 6.0], None));
        for head in ["1 4", "1"] {
            let src = format!("{head}\n0 0 1 2 3\n");
            let (t, r) =
                parse_ele(src.as_bytes(), Path::new("s.ele"), 4, 0).unwrap_or_else(|e| panic!("{head}: {e}"));
            assert_eq!((t, r), (vec![[0, 1, 2, 3]], vec![0]), "{head}");
        }
        let (t, r) = parse_face(b"1\n0 0 1 2\n", Path::new("s.face"), 4, 0).unwrap();
        assert_eq!((t, r), (vec![[0, 1, 2]], vec![0]));
    }

    #[test]
    fn malformed_node() {
        node_err("# only\n", |e| matches!(e, Error::Empty { .. }));
        node_err("2 3 0 0\n1 0 0 0\n", |e| matches!(e, Error::Truncated { .. }));
        node_err("1 3 0 0\n1 0 0 0\n2 1 1 1\n", |e| {
            matches!(
                e,
                Error::Count {
                    at: Location::Line(3),
                    ..
                }
            )
        });
        node_err("1 3 0 0\n1 0 nan 0\n", |e| matches!(e, Error::NonFinite { .. }));
        node_err("1 2 0 0\n1 0 0\n", |e| matches!(e, Error::WrongFormat { .. }));
        node_err("2 3 0 0\n1 0 0 0\n3 0 0 0\n", |e| {
            matches!(
                e,
                Error::Syntax {
                    at: Location::Line(3),
                    ..
                }
            )
        });
        node_err("1 3 0 2\n1 0 0 0\n", |e| matches!(e, Error::Syntax { .. }));
    }

    #[test]
    fn malformed_ele() {
        ele_err("", |e| matches!(e, Error::Empty { .. }));
        ele_err("1 4 0\n1 1 2 3 5\n", |e| {
            matches!(e, Error::IndexOutOfRange { index: 5, .. })
        });
        ele_err("1 4 0\n1 0 2 3 4\n", |e| {
            matches!(e, Error::IndexOutOfRange { index: 0, .. })
        });
        ele_err("2 4 0\n1 1 2 3 4\n", |e| matches!(e, Error::Truncated { .. }));
        ele_err("1 4 1\n1 1 2 3 4 0.5\n", |e| matches!(e, Error::Syntax { .. }));
        ele_err("1 3 0\n1 1 2 3\n", |e| matches!(e, Error::WrongFormat { .. }));
        ele_err("1 4 0\n1 1 2 3 4\n2 1 2 3 4\n", |e| {
            matches!(e, Error::Count { .. })
        });
    }

    #[test]
    fn malformed_face() {
        let e = parse_face(b"1 1\n1 1 2 9 0\n", Path::new("f.face"), 4, 1).unwrap_err();
        assert!(matches!(e, Error::IndexOutOfRange { index: 9, .. }), "{e:?}");
    }
}
