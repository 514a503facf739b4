//! TetGen `.poly` and `.smesh` piecewise linear complexes (TetGen 1.5 manual §5.2.2–5.2.3), read
//! as triangulated surfaces.
//!
//! Four parts: the points (`.node` syntax; an empty list means they are in `NAME.node` beside
//! the file, as TetGen reads them), the facets, the volume hole points and, optionally, the
//! region points. `#` starts a comment, blank lines are skipped, omitted optional header fields
//! take TetGen's defaults, and the first point's number (0 or 1) is the base of every corner
//! index. A `.poly` facet is a line `polygons [holes [marker]]`, one line `k i1 .. ik` per
//! polygon (corners may continue on the next lines) and one line `n x y z` per facet hole point;
//! a `.smesh` facet is a single polygon `k i1 .. ik [marker]`. Messages number facets and
//! polygons from 1 in file order, and vertices as the file does.
//!
//! Each facet becomes triangles on its own corners (no new points) with the facet's boundary
//! marker as surface reference (0 without markers). A triangle passes as it is. Any other facet
//! is triangulated in its plane: its corners must lie within [`PLANARITY_TOLERANCE`] of the
//! plane, each polygon must be simple with non-zero area, and the polygons of a facet disjoint
//! or nested. A nested polygon splits the facet along its boundary; a facet hole point removes
//! the piece it falls in. Each piece is ear-clipped after its inner boundaries are joined to the
//! outer one by bridge edges (Eberly 2002, "Triangulation by ear clipping"), every sign from a
//! floating-point orientation with Shewchuk's error bound, an uncertain sign counting as
//! degenerate (so near-degenerate input is refused rather than folded). The triangles turn like
//! the facet's outermost polygon, so an outward-ordered PLC stays outward.
//!
//! Not read (a typed error, never a wrong surface): polygons of one or two corners (points and
//! segments inside a facet) and polygons of one facet that touch or cross (a facet split by
//! shared edges). The volume holes and regions of parts 3 and 4 are parsed and checked and
//! returned in the [`Plc`] (with each triangle's facet and line, [`Plc::faces`]). cvdt tells
//! cavities from material by shell orientation, which TetGen ignores: `cvdt-pipeline` orients the
//! facets by the hole points (`cvdt_boundary_recovery::surface::orient_plc`: each shell
//! consistently, outwards, and inwards where a hole point lies directly inside it); it numbers the
//! regions itself, so region attributes and volume bounds are not used (it says so).

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{capacity, check_index, lines, parse_f64, Token};
use crate::{FaceMap, SurfaceMesh};

pub(crate) mod facet;

use facet::triangulate;

/// Largest distance of a facet corner from the facet's plane, relative to the diagonal of the
/// facet's bounding box.
pub const PLANARITY_TOLERANCE: f64 = 1e-6;

/// A region point of part 4: `n x y z attribute [max volume]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    pub point: DVec3,
    pub attribute: f64,
    pub max_volume: Option<f64>,
}

/// A piecewise linear complex: the triangulated facets, the volume hole points and the regions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plc {
    pub surface: SurfaceMesh,
    /// The facet and line of each triangle of `surface`, for messages.
    pub faces: FaceMap,
    pub holes: Vec<DVec3>,
    pub regions: Vec<Region>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Poly,
    Smesh,
}

/// Reads a `.poly` file (and `NAME.node` when its point list is empty).
pub fn read_poly(path: &Path) -> Result<Plc> {
    parse_poly(&crate::atomic::read_all(path)?, path)
}

/// Reads a `.smesh` file (and `NAME.node` when its point list is empty).
pub fn read_smesh(path: &Path) -> Result<Plc> {
    parse_smesh(&crate::atomic::read_all(path)?, path)
}

/// Parses `.poly` text; `path` names the file in errors and locates `NAME.node`, read only when
/// the point list is empty.
pub fn parse_poly(src: &[u8], path: &Path) -> Result<Plc> {
    parse(src, path, Kind::Poly)
}

/// Parses `.smesh` text, as [`parse_poly`].
pub fn parse_smesh(src: &[u8], path: &Path) -> Result<Plc> {
    parse(src, path, Kind::Smesh)
}

/// The records of a text file: its non-blank lines, read field by field.
struct Cursor<'a> {
    path: &'a Path,
    lines: Vec<(usize, Vec<Token<'a>>)>,
    /// Index of the next line to open; the current line is the one before.
    next: usize,
    /// Next token of the current line.
    tok: usize,
    /// What the current line holds, for messages.
    what: &'static str,
}

impl<'a> Cursor<'a> {
    fn current(&self) -> &[Token<'a>] {
        match self.next.checked_sub(1).and_then(|i| self.lines.get(i)) {
            Some((_, toks)) => toks,
            None => &[],
        }
    }

    /// Line number of the current line (of the last line before the first record).
    fn line(&self) -> usize {
        let i = self
            .next
            .saturating_sub(1)
            .min(self.lines.len().saturating_sub(1));
        self.lines.get(i).map_or(1, |l| l.0)
    }

    /// Fails when the current line has tokens left.
    fn done(&self) -> Result<()> {
        match self.current().get(self.tok) {
            Some(t) => Err(Error::Count {
                path: self.path.to_path_buf(),
                at: Location::Line(t.line),
                what: format!("unexpected `{}` after {}", t.text, self.what),
            }),
            None => Ok(()),
        }
    }

    /// Opens the next line, holding `what`.
    fn record(&mut self, what: &'static str) -> Result<()> {
        self.done()?;
        if self.next >= self.lines.len() {
            return Err(Error::Truncated {
                path: self.path.to_path_buf(),
                at: Location::Line(self.line()),
                expected: what.into(),
            });
        }
        (self.next, self.tok, self.what) = (self.next + 1, 0, what);
        Ok(())
    }

    /// Whether lines follow the current one (which must be finished).
    fn more(&self) -> Result<bool> {
        self.done()?;
        Ok(self.next < self.lines.len())
    }

    /// The next token of the current line, if any.
    fn opt(&mut self) -> Option<Token<'a>> {
        let t = self.current().get(self.tok).copied();
        self.tok += t.is_some() as usize;
        t
    }

    /// The next token of the current line.
    fn field(&mut self, expected: &str) -> Result<Token<'a>> {
        self.opt().ok_or_else(|| Error::Count {
            path: self.path.to_path_buf(),
            at: Location::Line(self.line()),
            what: format!("{} ends before {expected}", self.what),
        })
    }

    /// The next token of the current line, or else the first of the next line.
    fn spill(&mut self, expected: &str) -> Result<Token<'a>> {
        if let Some(t) = self.opt() {
            return Ok(t);
        }
        let what = self.what;
        self.record(what).map_err(|_| Error::Truncated {
            path: self.path.to_path_buf(),
            at: Location::Line(self.line()),
            expected: expected.into(),
        })?;
        self.field(expected)
    }

    fn syntax(&self, t: Token<'_>, expected: &str) -> Error {
        Error::Syntax {
            path: self.path.to_path_buf(),
            at: Location::Line(t.line),
            expected: expected.into(),
            found: t.text.into(),
        }
    }

    fn count(&mut self, expected: &str) -> Result<usize> {
        let t = self.field(expected)?;
        t.text.parse().map_err(|_| self.syntax(t, expected))
    }

    fn int(&mut self, expected: &str) -> Result<i64> {
        let t = self.field(expected)?;
        t.text.parse().map_err(|_| self.syntax(t, expected))
    }

    fn f64(&mut self, expected: &str) -> Result<f64> {
        let t = self.field(expected)?;
        parse_f64(t, self.path, expected)
    }

    fn point(&mut self) -> Result<DVec3> {
        Ok(DVec3::new(self.f64("x")?, self.f64("y")?, self.f64("z")?))
    }

    fn opt_i32(&mut self, expected: &str) -> Result<i32> {
        match self.opt() {
            Some(t) => t.text.parse().map_err(|_| self.syntax(t, expected)),
            None => Ok(0),
        }
    }

    fn opt_flag(&mut self, expected: &str) -> Result<bool> {
        match self.opt() {
            None => Ok(false),
            Some(t) if t.text == "0" => Ok(false),
            Some(t) if t.text == "1" => Ok(true),
            Some(t) => Err(self.syntax(t, expected)),
        }
    }
}

/// One polygon of a facet: 0-based corners and the line its record starts on.
struct Polygon {
    corners: Vec<u32>,
    line: usize,
}

/// One facet as read: its polygons, hole points, boundary marker and first line.
struct Facet {
    polygons: Vec<Polygon>,
    holes: Vec<DVec3>,
    marker: i32,
    line: usize,
}

impl Cursor<'_> {
    /// Part 1, or the `.node` file beside `path` when it is empty: the points and the base index.
    fn points(&mut self, src_len: usize, format: &'static str) -> Result<(Vec<DVec3>, i64)> {
        self.record("the point-list header")?;
        let n = self.count("the number of points")?;
        if let Some(t) = self.opt().filter(|t| t.text != "3") {
            return Err(Error::WrongFormat {
                path: self.path.to_path_buf(),
                format,
                why: format!("dimension `{}` on line {}, only 3 is read", t.text, t.line),
            });
        }
        let nattr = match self.opt() {
            Some(t) => t
                .text
                .parse()
                .map_err(|_| self.syntax(t, "the number of attributes"))?,
            None => 0usize,
        };
        let markers = self.opt_flag("the point marker flag (0 or 1)")?;
        if n == 0 {
            let node = self.path.with_extension("node");
            let (set, base) = crate::tetgen::parse_node(&crate::atomic::read_all(&node)?, &node)?;
            return Ok((set.points, base));
        }
        let mut points = Vec::with_capacity(capacity(n, src_len));
        let mut base = 0;
        for i in 0..n as i64 {
            self.record("a point")?;
            let t = self.field("a point number")?;
            let k: i64 = t.text.parse().map_err(|_| self.syntax(t, "a point number"))?;
            if i == 0 && (k == 0 || k == 1) {
                base = k;
            } else if i == 0 {
                return Err(self.syntax(t, "first point number 0 or 1"));
            } else if k != base + i {
                return Err(self.syntax(t, &format!("point number {}", base + i)));
            }
            points.push(self.point()?);
            for _ in 0..nattr {
                let Some(t) = self.opt() else { break };
                parse_f64(t, self.path, "a point attribute")?;
            }
            if markers {
                self.opt_i32("a point marker")?;
            }
        }
        Ok((points, base))
    }

    /// A polygon `k i1 .. ik` from the current line on, its corners checked against `n` points
    /// numbered from `base`.
    fn polygon(&mut self, base: i64, n: usize, src_len: usize) -> Result<Polygon> {
        let line = self.line();
        let k = self.count("the number of corners")?;
        if k == 0 {
            return Err(Error::Count {
                path: self.path.to_path_buf(),
                at: Location::Line(line),
                what: "a polygon of 0 corners".into(),
            });
        }
        let mut corners = Vec::with_capacity(capacity(k, src_len));
        for _ in 0..k {
            let t = self.spill("a corner index")?;
            let i = t.text.parse().map_err(|_| self.syntax(t, "a corner index"))?;
            corners.push(check_index(i, base, n, self.path, Location::Line(t.line))?);
        }
        Ok(Polygon { corners, line })
    }

    /// Facet number `f` (from 1), with a marker when `markers`.
    fn facet(
        &mut self,
        kind: Kind,
        f: usize,
        markers: bool,
        base: i64,
        n: usize,
        src_len: usize,
    ) -> Result<Facet> {
        let read_marker = |cur: &mut Self| {
            if markers {
                cur.opt_i32("a facet marker")
            } else {
                Ok(0)
            }
        };
        if kind == Kind::Smesh {
            self.record("a facet")?;
            let polygon = self.polygon(base, n, src_len)?;
            return Ok(Facet {
                line: polygon.line,
                marker: read_marker(self)?,
                polygons: vec![polygon],
                holes: Vec::new(),
            });
        }
        self.record("a facet header")?;
        let line = self.line();
        let np = self.count("the number of polygons")?;
        if np == 0 {
            return Err(Error::Count {
                path: self.path.to_path_buf(),
                at: Location::Line(line),
                what: format!("facet {f} has no polygon"),
            });
        }
        let nh = match self.opt() {
            Some(t) => t
                .text
                .parse()
                .map_err(|_| self.syntax(t, "the number of holes"))?,
            None => 0usize,
        };
        let marker = read_marker(self)?;
        let mut polygons = Vec::with_capacity(capacity(np, src_len));
        for _ in 0..np {
            self.record("a polygon")?;
            polygons.push(self.polygon(base, n, src_len)?);
        }
        let mut holes = Vec::with_capacity(capacity(nh, src_len));
        for _ in 0..nh {
            self.record("a facet hole")?;
            self.int("a hole number")?;
            holes.push(self.point()?);
        }
        Ok(Facet {
            polygons,
            holes,
            marker,
            line,
        })
    }

    /// Parts 3 and 4 (optional), then the end of the file.
    fn holes_and_regions(&mut self, plc: &mut Plc) -> Result<()> {
        self.record("the number of volume holes (part 3)")?;
        let nh = self.count("the number of volume holes")?;
        for _ in 0..nh {
            self.record("a volume hole")?;
            self.int("a hole number")?;
            plc.holes.push(self.point()?);
        }
        if self.more()? {
            self.record("the number of regions (part 4)")?;
            let nr = self.count("the number of regions")?;
            for _ in 0..nr {
                self.record("a region")?;
                self.int("a region number")?;
                let point = self.point()?;
                let attribute = self.f64("the region attribute")?;
                let max_volume = match self.opt() {
                    Some(t) => Some(parse_f64(t, self.path, "the region's volume bound")?),
                    None => None,
                };
                plc.regions.push(Region {
                    point,
                    attribute,
                    max_volume,
                });
            }
        }
        if self.more()? {
            return Err(Error::Count {
                path: self.path.to_path_buf(),
                at: Location::Line(self.lines.get(self.next).map_or(0, |l| l.0)),
                what: "data after the last part".into(),
            });
        }
        Ok(())
    }
}

fn parse(src: &[u8], path: &Path, kind: Kind) -> Result<Plc> {
    let format = match kind {
        Kind::Poly => "TetGen .poly",
        Kind::Smesh => "TetGen .smesh",
    };
    let mut cur = Cursor {
        path,
        lines: lines(src, path).collect::<Result<_>>()?,
        next: 0,
        tok: 0,
        what: "",
    };
    if cur.lines.is_empty() {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            expected: "a point-list header".into(),
        });
    }
    let (points, base) = cur.points(src.len(), format)?;
    let mut plc = Plc {
        surface: SurfaceMesh {
            points,
            ..Default::default()
        },
        faces: FaceMap {
            format,
            element: "facet",
            vertex_base: base as u32,
            ..FaceMap::default()
        },
        ..Default::default()
    };
    let n = plc.surface.points.len();
    cur.record("the facet-list header")?;
    let nf = cur.count("the number of facets")?;
    let markers = cur.opt_flag("the facet marker flag (0 or 1)")?;
    for f in 1..=nf {
        let facet = cur.facet(kind, f, markers, base, n, src.len())?;
        let tris = match facet.polygons.as_slice() {
            [p] if p.corners.len() == 3 && facet.holes.is_empty() => {
                Ok(vec![[p.corners[0], p.corners[1], p.corners[2]]])
            }
            polygons => {
                let rings: Vec<&[u32]> = polygons.iter().map(|p| p.corners.as_slice()).collect();
                triangulate(&plc.surface.points, &rings, &facet.holes, base)
            }
        };
        let tris = tris.map_err(|d| {
            let line = d
                .polygon
                .and_then(|j| facet.polygons.get(j))
                .map_or(facet.line, |p| p.line);
            let tag = if d.unsupported { "unsupported: " } else { "" };
            Error::WrongFormat {
                path: path.to_path_buf(),
                format,
                why: format!("{tag}facet {f} (line {line}): {}", d.what),
            }
        })?;
        plc.faces.push_face(facet.line, tris.len());
        plc.surface
            .tri_refs
            .extend(std::iter::repeat_n(facet.marker, tris.len()));
        plc.surface.triangles.extend(tris);
    }
    cur.holes_and_regions(&mut plc)?;
    Ok(plc)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: [[f64; 3]; 8] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    /// The cube's faces as outward quadrilaterals (0-based).
    const QUADS: [[u32; 4]; 6] = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];

    fn nodes(base: u32) -> String {
        let mut s = "8 3 0 0\n".to_string();
        for (i, p) in CUBE.iter().enumerate() {
            s += &format!("{} {} {} {}\n", i as u32 + base, p[0], p[1], p[2]);
        }
        s
    }

    /// The cube as `.poly` text: facet marker flag `flag`, facet `f` (from 0) headed by
    /// `header(f)`, no holes, no regions.
    fn cube_text(base: u32, with_nodes: bool, flag: u32, header: impl Fn(usize) -> String) -> String {
        let mut s = if with_nodes {
            nodes(base)
        } else {
            "0 3 0 0\n".into()
        };
        s += &format!("6 {flag}\n");
        for (f, q) in QUADS.iter().enumerate() {
            let q = q.map(|v| v + base);
            s += &format!("{}\n4 {} {} {} {}\n", header(f), q[0], q[1], q[2], q[3]);
        }
        s + "0\n"
    }

    /// The cube as `.poly` text: markers 1..6.
    fn cube_poly(base: u32, with_nodes: bool) -> String {
        cube_text(base, with_nodes, 1, |f| format!("1 0 {}", f + 1))
    }

    fn cube_smesh(base: u32, with_nodes: bool) -> String {
        let mut s = if with_nodes {
            nodes(base)
        } else {
            "0 3 0 0\n".into()
        };
        s += "6 1\n";
        for (f, q) in QUADS.iter().enumerate() {
            let q = q.map(|v| v + base);
            s += &format!("4 {} {} {} {} {}\n", q[0], q[1], q[2], q[3], f + 1);
        }
        s + "0\n0\n"
    }

    fn poly(src: &str) -> Result<Plc> {
        parse_poly(src.as_bytes(), Path::new("t.poly"))
    }

    fn smesh(src: &str) -> Result<Plc> {
        parse_smesh(src.as_bytes(), Path::new("t.smesh"))
    }

    fn tri(m: &SurfaceMesh, t: [u32; 3]) -> [DVec3; 3] {
        t.map(|v| m.points[v as usize])
    }

    fn signed_volume(m: &SurfaceMesh) -> f64 {
        m.triangles
            .iter()
            .map(|&t| {
                let [a, b, c] = tri(m, t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    fn area(m: &SurfaceMesh) -> f64 {
        let a = |t| {
            let [a, b, c]: [DVec3; 3] = tri(m, t);
            (b - a).cross(c - a).length() / 2.0
        };
        m.triangles.iter().map(|&t| a(t)).sum()
    }

    /// 12 triangles tiling the 6 unit faces, outward, two per marker.
    fn check_cube(m: &SurfaceMesh) {
        m.validate().unwrap();
        assert_eq!(m.triangles.len(), 12);
        assert!((signed_volume(m) - 1.0).abs() < 1e-12, "{}", signed_volume(m));
        assert!((area(m) - 6.0).abs() < 1e-12);
        for &t in &m.triangles {
            let [a, b, c] = tri(m, t);
            let n = (b - a).cross(c - a);
            let out = (a + b + c) / 3.0 - DVec3::splat(0.5);
            let axis = n.normalize().abs().max_element();
            assert!(n.dot(out) > 0.0 && axis == 1.0, "{t:?} not outward on a face");
        }
        assert_eq!(m.tri_refs, [1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6]);
    }

    /// The same complex, whatever the lines its facets are on.
    fn same(a: &Plc, b: &Plc) -> bool {
        (&a.surface, &a.holes, &a.regions) == (&b.surface, &b.holes, &b.regions)
    }

    #[test]
    fn cube_of_quads_in_both_formats_and_bases() {
        for base in [0, 1] {
            let p = poly(&cube_poly(base, true)).unwrap();
            check_cube(&p.surface);
            assert!(p.holes.is_empty() && p.regions.is_empty());
            let s = smesh(&cube_smesh(base, true)).unwrap();
            assert!(same(&s, &p));
            // Each triangle named by its facet and the facet's line, vertices as numbered.
            for f in 0..6 {
                assert_eq!(
                    p.faces.name(2 * f + 1),
                    format!("facet {} (line {})", f + 1, 11 + 2 * f)
                );
                assert_eq!(s.faces.name(2 * f), format!("facet {} (line {})", f + 1, 11 + f));
            }
            assert_eq!(p.faces.vertex(0), base as u64);
        }
    }

    #[test]
    fn empty_point_list_reads_the_node_file_beside() {
        let dir = tempfile::tempdir().unwrap();
        let node = nodes(1)
            .replace("8 3 0 0", "8 3 0 1")
            .replace('\n', " 7\n")
            .replacen(" 7\n", "\n", 1);
        std::fs::write(dir.path().join("cube.node"), node).unwrap();
        std::fs::write(dir.path().join("cube.poly"), cube_poly(1, false)).unwrap();
        std::fs::write(dir.path().join("cube.smesh"), cube_smesh(1, false)).unwrap();
        check_cube(&read_poly(&dir.path().join("cube.poly")).unwrap().surface);
        check_cube(&crate::read_surface(&dir.path().join("cube.smesh")).unwrap());
        // Without it: an I/O error naming the .node file.
        std::fs::write(dir.path().join("lone.poly"), cube_poly(1, false)).unwrap();
        let e = read_poly(&dir.path().join("lone.poly")).unwrap_err();
        assert!(
            matches!(&e, Error::Io { path, .. } if path.ends_with("lone.node")),
            "{e:?}"
        );
    }

    #[test]
    fn comments_blank_lines_and_continued_corner_lists() {
        let clean = poly(&cube_poly(1, true)).unwrap();
        let noisy = format!(
            "# A cube.\n\n  # indented comment\n{}",
            cube_poly(1, true)
                .replace("6 1\n", "\n6 1 # six facets, markers\n\n")
                .replace("4 1 4 3 2\n", "4 1 4 # corners go on\n\n  3 2\n")
                .replace("2 1 0 0\n", "2 1 0 0 # a point\n")
        );
        assert!(same(&poly(&noisy).unwrap(), &clean));
        // .smesh: the marker follows the last corner on its line.
        let s = cube_smesh(1, true).replace("4 1 4 3 2 1\n", "4 1 4\n3 2 1\n");
        assert!(same(&smesh(&s).unwrap(), &clean));
    }

    #[test]
    fn markers_holes_and_regions() {
        // Without facet markers every ref is 0, and a marker is extra data.
        let p = poly(&cube_text(0, true, 0, |_| "1 0".into())).unwrap();
        assert_eq!(p.surface.tri_refs, [0; 12]);
        let e = poly(&cube_text(0, true, 0, |f| format!("1 0 {f}"))).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Count {
                    at: Location::Line(11),
                    ..
                }
            ),
            "{e:?}"
        );
        // A header without a hole count has marker 0 (TetGen reads the marker after it).
        let p = poly(&cube_text(0, true, 1, |f| {
            if f == 0 {
                "1".into()
            } else {
                format!("1 0 {f}")
            }
        }))
        .unwrap();
        assert_eq!(p.surface.tri_refs[..4], [0, 0, 1, 1]);
        // Parts 3 and 4 are kept in the Plc.
        let src = cube_poly(0, true) + "# regions\n2\n0 0.5 0.5 0.5 3\n1 0.2 0.2 0.2 -1 0.01\n";
        let src = src.replacen("\n0\n# regions", "\n1\n0 0.5 0.5 0.5\n# regions", 1);
        let p = poly(&src).unwrap();
        assert_eq!(p.holes, [DVec3::splat(0.5)]);
        assert_eq!(
            p.regions,
            [
                Region {
                    point: DVec3::splat(0.5),
                    attribute: 3.0,
                    max_volume: None
                },
                Region {
                    point: DVec3::splat(0.2),
                    attribute: -1.0,
                    max_volume: Some(0.01)
                }
            ]
        );
    }

    /// The L-shaped hexagon (0,0) (2,0) (2,1) (1,1) (1,2) (0,2), tilted out of the coordinate
    /// planes: 4 triangles, turning like it, covering it (see `facet` for the planar cases).
    #[test]
    fn l_shaped_hexagon_facet() {
        const L: [[f64; 2]; 6] = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let mut src = "6 3 0 0\n".to_string();
        for (i, p) in L.iter().enumerate() {
            src += &format!("{i} {} {} {}\n", p[0], p[1], 0.5 * p[0] + 0.25 * p[1]);
        }
        let m = poly(&(src + "1 0\n1\n6 0 1 2 3 4 5\n0\n")).unwrap().surface;
        assert_eq!(m.triangles.len(), 4);
        let n = DVec3::new(-0.5, -0.25, 1.0);
        assert!((area(&m) - 3.0 * n.length()).abs() < 1e-12);
        for &t in &m.triangles {
            let [a, b, c] = tri(&m, t);
            assert!((b - a).cross(c - a).dot(n) > 0.0);
            // Inside the L: points near each corner, seen from above.
            let g = (a + b + c) / 3.0;
            for x in [a, b, c] {
                let y = g + (x - g) * 0.9;
                assert!(
                    y.x > 0.0 && y.y > 0.0 && (y.x < 2.0 && y.y < 1.0 || y.x < 1.0 && y.y < 2.0),
                    "{y}"
                );
            }
        }
    }

    /// A unit cube with a square tunnel along z: top and bottom are facets with a hole.
    #[test]
    fn holed_facets_through_the_reader() {
        let mut src = "16 3 0 0\n".to_string();
        let sq = |lo: f64, hi: f64| [[lo, lo], [hi, lo], [hi, hi], [lo, hi]];
        let mut k = 0;
        for z in [0.0, 1.0] {
            for [x, y] in sq(0.0, 1.0).into_iter().chain(sq(0.25, 0.75)) {
                src += &format!("{k} {x} {y} {z}\n");
                k += 1;
            }
        }
        // Outer 0-3 / 8-11, inner 4-7 / 12-15.
        src += "10 0\n2 1\n4 0 3 2 1\n4 4 5 6 7\n0 0.5 0.5 0\n2 1\n4 8 9 10 11\n4 12 13 14 15\n0 0.5 0.5 1\n";
        for i in 0..4 {
            let j = (i + 1) % 4;
            src += &format!("1\n4 {i} {j} {} {}\n", j + 8, i + 8);
            src += &format!("1\n4 {} {} {} {}\n", i + 4, i + 12, j + 12, j + 4);
        }
        let m = poly(&(src + "0\n")).unwrap().surface;
        assert_eq!(m.triangles.len(), 2 * 8 + 8 * 2);
        assert!((signed_volume(&m) - 0.75).abs() < 1e-12, "{}", signed_volume(&m));
        assert!((area(&m) - (2.0 * 0.75 + 4.0 + 4.0 * 0.5)).abs() < 1e-12);
    }

    fn why(r: Result<Plc>) -> String {
        match r {
            Err(Error::WrongFormat { why, .. }) => why,
            other => panic!("expected WrongFormat, got {other:?}"),
        }
    }

    /// A one-facet `.poly` of the points `pts` (z = 0 unless given) with polygons `polys`.
    fn one_facet(pts: &[[f64; 3]], polys: &[&[u32]]) -> String {
        let mut s = format!("{} 3 0 0\n", pts.len());
        for (i, p) in pts.iter().enumerate() {
            s += &format!("{} {} {} {}\n", i + 1, p[0], p[1], p[2]);
        }
        s += &format!("1 0\n{}\n", polys.len());
        for p in polys {
            s += &format!(
                "{} {}\n",
                p.len(),
                p.iter()
                    .map(|v| (v + 1).to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        s + "0\n"
    }

    #[test]
    fn defective_facets_name_facet_polygon_and_line() {
        let quad = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.1], [0.0, 1.0, 0.0]];
        let w = why(poly(&one_facet(&quad, &[&[0, 1, 2, 3]])));
        assert!(
            w.starts_with("facet 1 (line 8): polygon 1 is not planar: vertex "),
            "{w}"
        );
        assert!(
            w.contains(" lies 2.494e-2 off the facet's plane (tolerance 1.418e-6)"),
            "{w}"
        );
        let e = poly(&one_facet(&quad, &[&[0, 1, 2, 3]])).unwrap_err().to_string();
        assert!(
            e.starts_with("t.poly: not a valid TetGen .poly file: facet 1 (line 8)"),
            "{e}"
        );
        let flat = quad.map(|p| [p[0], p[1], 0.0]);
        let bow = [[0.0, 0.0, 0.0], [4.0, 2.0, 0.0], [4.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let w = why(poly(&one_facet(&bow, &[&[0, 1, 2, 3]])));
        assert!(
            w.contains("polygon 1 intersects itself (edges 1-2 and 3-4)"),
            "{w}"
        );
        // A symmetric bow tie has no area at all.
        let w = why(poly(&one_facet(&flat, &[&[0, 2, 1, 3]])));
        assert!(
            w.contains("polygon 1 has zero area (degenerate or self-intersecting)"),
            "{w}"
        );
        let w = why(poly(&one_facet(&flat, &[&[0, 1, 0, 2]])));
        assert!(w.contains("polygon 1 repeats vertex 1"), "{w}");
        let line = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
        let w = why(poly(&one_facet(&line, &[&[0, 1, 2, 3]])));
        assert!(w.contains("polygon 1 has zero area"), "{w}");
        // A spike: the boundary folds back on itself.
        let spike = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let w = why(poly(&one_facet(&spike, &[&[0, 1, 2, 3]])));
        assert!(w.contains("intersects itself"), "{w}");
        // Unsupported: segments and points in a facet, touching polygons.
        let w = why(poly(&one_facet(&flat, &[&[0, 1, 2, 3], &[0, 2]])));
        assert!(
            w.starts_with("unsupported: facet 1 (line 9): polygon 2 has 2 corner(s)"),
            "{w}"
        );
        let w = why(poly(&one_facet(&flat, &[&[0, 1, 2], &[0, 2, 3]])));
        assert!(
            w.starts_with("unsupported: facet 1 (line 9): polygons 1 and 2 share vertex 1"),
            "{w}"
        );
        let sq = |lo: f64, hi: f64| [[lo, lo, 0.0], [hi, lo, 0.0], [hi, hi, 0.0], [lo, hi, 0.0]];
        let mut pts = [sq(0.0, 4.0), sq(1.0, 2.0)].concat();
        pts[5] = [4.0, 1.0, 0.0];
        let w = why(poly(&one_facet(&pts, &[&[0, 1, 2, 3], &[4, 5, 6, 7]])));
        assert!(
            w.starts_with("unsupported: facet 1 (line ") && w.contains("polygons 1 and 2 touch or cross"),
            "{w}"
        );
        // .smesh names its own format.
        let e = smesh("4 3 0 0\n0 0 0 0\n1 1 0 0\n2 1 1 1\n3 0 1 0\n1 0\n4 0 1 2 3\n0\n").unwrap_err();
        assert!(
            e.to_string()
                .contains("not a valid TetGen .smesh file: facet 1 (line 7): polygon 1 is not planar"),
            "{e}"
        );
    }

    fn err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = poly(src).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
        assert!(e.to_string().starts_with("t.poly: "), "{e}");
    }

    fn at(e: &Error) -> Option<usize> {
        match e {
            Error::Truncated {
                at: Location::Line(l),
                ..
            }
            | Error::Syntax {
                at: Location::Line(l),
                ..
            }
            | Error::Count {
                at: Location::Line(l),
                ..
            }
            | Error::NonFinite {
                at: Location::Line(l),
                ..
            }
            | Error::IndexOutOfRange {
                at: Location::Line(l),
                ..
            } => Some(*l),
            _ => None,
        }
    }

    #[test]
    fn malformed_files() {
        let cube = cube_poly(1, true);
        err("# nothing\n\n", |e| matches!(e, Error::Empty { .. }));
        err(
            "8 2 0 0\n",
            |e| matches!(e, Error::WrongFormat { why, .. } if why.contains("dimension `2`")),
        );
        // Truncated: inside the points, inside a polygon, before part 3.
        err(&cube[..40], |e| matches!(e, Error::Truncated { .. }));
        let cut = cube.find("4 5 6 7 8").unwrap() + 4;
        err(
            &cube[..cut],
            |e| matches!(e, Error::Truncated { expected, .. } if expected == "a corner index"),
        );
        err(
            cube.trim_end_matches("0\n"),
            |e| matches!(e, Error::Truncated { expected, at: Location::Line(22), .. } if expected.contains("part 3")),
        );
        // Counts.
        err(&cube.replace("2 1 0 0\n", "2 1 0\n"), |e| {
            matches!(e, Error::Count { .. }) && at(e) == Some(3)
        });
        err(&cube.replace("2 1 0 0\n", "2 1 0 0 5\n"), |e| {
            matches!(e, Error::Count { .. }) && at(e) == Some(3)
        });
        err(
            &cube.replace("1 0 2\n", "0 0 2\n"),
            |e| matches!(e, Error::Count { what, .. } if what.contains("facet 2 has no polygon")),
        );
        err(&cube.replace("\n4 1 4 3 2\n", "\n0\n"), |e| {
            matches!(e, Error::Count { .. })
        });
        err(
            &(cube.clone() + "0\n7\n"),
            |e| matches!(e, Error::Count { what, .. } if what.contains("after the last part")),
        );
        err(&(cube.clone() + "1\n1 0 0\n"), |e| {
            matches!(e, Error::Count { .. })
        });
        // Indices, numbers, flags.
        err(&cube.replace("4 1 4 3 2", "4 1 4 3 9"), |e| {
            matches!(e, Error::IndexOutOfRange { index: 9, max: 8, .. }) && at(e) == Some(12)
        });
        err(&cube.replace("4 1 4 3 2", "4 0 4 3 2"), |e| {
            matches!(e, Error::IndexOutOfRange { index: 0, min: 1, .. })
        });
        err(&cube.replace("4 1 4 3 2", "4 1 4 3 x"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        err(&cube.replace("2 1 0 0\n", "2 nan 0 0\n"), |e| {
            matches!(e, Error::NonFinite { .. }) && at(e) == Some(3)
        });
        err(
            &cube.replace("\n1 0 0 0\n", "\n2 0 0 0\n"),
            |e| matches!(e, Error::Syntax { expected, .. } if expected == "first point number 0 or 1"),
        );
        err(
            &cube.replace("\n3 1 1 0\n", "\n4 1 1 0\n"),
            |e| matches!(e, Error::Syntax { expected, .. } if expected == "point number 3"),
        );
        err(&cube.replace("6 1\n", "6 2\n"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        err(&cube.replace("8 3 0 0", "8 3 0 3"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        err(&cube.replace("6 1\n", "-6 1\n"), |e| {
            matches!(e, Error::Syntax { .. })
        });
        err(
            &(cube.trim_end_matches("0\n").to_string() + "1\n1 0.5 inf 0.5\n"),
            |e| matches!(e, Error::NonFinite { .. }),
        );
        err(
            &(cube.clone() + "1\n1 0.5 0.5 0.5\n"),
            |e| matches!(e, Error::Count { what, .. } if what.contains("before the region attribute")),
        );
    }
}
