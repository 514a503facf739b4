//! Gmsh binary `.msh` readers (Gmsh reference manual, "MSH file format", binary variants of
//! version 4.1 and of version 2): section headers and `$End...` lines are text, the data
//! between them raw little- or big-endian values, the byte order told by the int 1 written after
//! `$MeshFormat`'s line. 4.1 sections hold `size_t` (data size 8) counts and tags, `int` entity
//! dimensions, tags and element types and `double` coordinates; 2.x holds text counts, `int` node
//! numbers with `double` coordinates, and elements in blocks of `type, count, ntags` headers
//! followed by `int` records. A count is checked against the bytes left before anything is
//! allocated for it, and every error names the byte offset.

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;

use super::{check_held, nodes_per, v2, Builder, Seen, Version};
use crate::error::{Error, Location, Result};

/// A read position in a binary `.msh` file and its byte order.
struct Cursor<'a> {
    src: &'a [u8],
    pos: usize,
    big: bool,
    path: &'a Path,
}

impl<'a> Cursor<'a> {
    fn at(&self) -> Location {
        Location::Byte(self.pos as u64)
    }

    fn left(&self) -> usize {
        self.src.len().saturating_sub(self.pos)
    }

    fn syntax(&self, at: Location, expected: &str, found: String) -> Error {
        Error::Syntax {
            path: self.path.to_path_buf(),
            at,
            expected: expected.to_string(),
            found,
        }
    }

    fn take(&mut self, n: usize, expected: &str) -> Result<&'a [u8]> {
        match self.src.get(self.pos..).and_then(|rest| rest.get(..n)) {
            Some(bytes) => {
                self.pos += n;
                Ok(bytes)
            }
            None => Err(Error::Truncated {
                path: self.path.to_path_buf(),
                at: self.at(),
                expected: expected.to_string(),
            }),
        }
    }

    /// `N` bytes, in little-endian order whatever the file's.
    fn le<const N: usize>(&mut self, expected: &str) -> Result<[u8; N]> {
        let mut out = [0; N];
        out.copy_from_slice(self.take(N, expected)?);
        if self.big {
            out.reverse();
        }
        Ok(out)
    }

    fn i32(&mut self, expected: &str) -> Result<i32> {
        Ok(i32::from_le_bytes(self.le(expected)?))
    }

    /// A `size_t` of 8 bytes.
    fn size(&mut self, expected: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.le(expected)?))
    }

    /// A `size_t` node tag, which must fit in `i64`.
    fn tag(&mut self, expected: &str) -> Result<i64> {
        let at = self.at();
        let t = self.size(expected)?;
        i64::try_from(t).map_err(|_| self.syntax(at, expected, t.to_string()))
    }

    /// A finite `double`.
    fn f64(&mut self, expected: &str) -> Result<f64> {
        let at = self.at();
        let v = f64::from_le_bytes(self.le(expected)?);
        if !v.is_finite() {
            return Err(Error::NonFinite {
                path: self.path.to_path_buf(),
                at,
                found: v.to_string(),
            });
        }
        Ok(v)
    }

    fn point(&mut self) -> Result<DVec3> {
        Ok(DVec3::new(self.f64("x")?, self.f64("y")?, self.f64("z")?))
    }

    /// `n` (found at `at`) as a count of records of at least `record` bytes, refused when the
    /// bytes left cannot hold them.
    fn fits(&self, n: u64, record: usize, what: &str, at: Location) -> Result<usize> {
        let left = self.left();
        match usize::try_from(n)
            .ok()
            .filter(|&n| n.checked_mul(record).is_some_and(|b| b <= left))
        {
            Some(n) => Ok(n),
            None => Err(Error::Truncated {
                path: self.path.to_path_buf(),
                at,
                expected: format!("{n} {what} of {record} bytes or more, {left} bytes left"),
            }),
        }
    }

    /// A `size_t` count of records of at least `record` bytes.
    fn count(&mut self, record: usize, what: &str) -> Result<usize> {
        let at = self.at();
        let n = self.size(&format!("the number of {what}"))?;
        self.fits(n, record, what, at)
    }

    /// The end of a text line: optional spaces, tabs or `\r`, then `\n`.
    fn newline(&mut self) -> Result<()> {
        while matches!(self.src.get(self.pos), Some(b' ' | b'\t' | b'\r')) {
            self.pos += 1;
        }
        let at = self.at();
        match self.take(1, "the end of the line")? {
            b"\n" => Ok(()),
            other => Err(self.syntax(at, "the end of the line", format!("byte {:#04x}", other[0]))),
        }
    }

    /// Skips whitespace; true at the end of the file.
    fn at_end(&mut self) -> bool {
        while self.src.get(self.pos).is_some_and(|c| c.is_ascii_whitespace()) {
            self.pos += 1;
        }
        self.pos >= self.src.len()
    }

    /// A text line after optional whitespace (its `\n`, if any, consumed), and where it starts.
    fn line(&mut self, expected: &str) -> Result<(&'a str, Location)> {
        if self.at_end() {
            return Err(Error::Truncated {
                path: self.path.to_path_buf(),
                at: self.at(),
                expected: expected.to_string(),
            });
        }
        let at = self.at();
        let rest = self.src.get(self.pos..).unwrap_or_default();
        let n = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
        let raw = rest.get(..n).unwrap_or_default();
        self.pos = (self.pos + n + 1).min(self.src.len());
        match std::str::from_utf8(raw) {
            Ok(text) => Ok((text.trim_end(), at)),
            Err(_) => {
                let shown: String = String::from_utf8_lossy(raw).chars().take(40).collect();
                Err(self.syntax(at, expected, shown))
            }
        }
    }

    /// A text count line (2.x `$Nodes` and `$Elements`).
    fn text_count(&mut self, expected: &str) -> Result<(u64, Location)> {
        let (text, at) = self.line(expected)?;
        let n = text
            .parse::<u64>()
            .map_err(|_| self.syntax(at, expected, text.into()))?;
        Ok((n, at))
    }

    /// The `$EndName` line closing a section.
    fn end(&mut self, name: &str) -> Result<()> {
        let end = format!("$End{name}");
        let (text, at) = self.line(&end)?;
        if text != end {
            let shown: String = text.chars().take(40).collect();
            return Err(self.syntax(at, &end, shown));
        }
        Ok(())
    }

    /// The `per` node tags of an element of type `ty`, `width` bytes each (8: `size_t`,
    /// 4: `int`), handed to `b` or skipped.
    fn element(
        &mut self,
        b: &mut Builder,
        (ty, per): (i32, usize),
        reference: i32,
        width: usize,
    ) -> Result<()> {
        let at = self.at();
        let ty = ty as usize;
        if !Builder::takes(ty) {
            self.take(width * per, "the node tags")?;
            return Ok(());
        }
        let mut nodes = [0i64; 4];
        for n in nodes.iter_mut().take(per) {
            *n = match width {
                8 => self.tag("a node tag")?,
                _ => self.i32("a node number")?.into(),
            };
        }
        b.element(at, ty, &nodes, reference);
        Ok(())
    }

    /// Skips a section this reader does not read, to the line after its `$EndName`.
    fn skip(&mut self, name: &str) -> Result<()> {
        let end = format!("\n$End{name}");
        let rest = self.src.get(self.pos.saturating_sub(1)..).unwrap_or_default();
        match rest.windows(end.len()).position(|w| w == end.as_bytes()) {
            Some(k) => {
                self.pos = self.pos.saturating_sub(1) + k;
                self.end(name)
            }
            None => Err(Error::Truncated {
                path: self.path.to_path_buf(),
                at: Location::End,
                expected: end.trim_start().to_string(),
            }),
        }
    }
}

/// Reads a binary file from `start`, just after the data size on `$MeshFormat`'s line.
pub(super) fn read(
    src: &[u8],
    start: usize,
    version: Version,
    size: i64,
    path: &Path,
    b: &mut Builder,
) -> Result<()> {
    let mut c = Cursor {
        src,
        pos: start,
        big: false,
        path,
    };
    c.newline()?;
    let at = c.at();
    let mut one = [0; 4];
    one.copy_from_slice(c.take(4, "the int 1 that tells the byte order")?);
    c.big = match one {
        [1, 0, 0, 0] => false,
        [0, 0, 0, 1] => true,
        other => {
            return Err(c.syntax(
                at,
                "the int 1, little- or big-endian, that tells the byte order",
                format!("bytes {other:02x?}"),
            ))
        }
    };
    c.end("MeshFormat")?;
    if version == Version::V41 && size != 8 {
        return Err(Error::WrongFormat {
            path: path.to_path_buf(),
            format: "Gmsh .msh",
            why: format!("binary 4.1 with data size {size}, expected 8 (8-byte size_t)"),
        });
    }
    let mut seen = Seen::default();
    let mut physical: HashMap<(i64, i64), i32> = HashMap::new();
    while !c.at_end() {
        let (text, at) = c.line("a $Section")?;
        let Some(name) = text.strip_prefix('$') else {
            return Err(c.syntax(at, "a $Section", text.chars().take(40).collect()));
        };
        match (version, name) {
            (Version::V41, "Entities") => entities41(&mut c, &mut physical)?,
            (Version::V41, "Nodes") => {
                seen.nodes = true;
                nodes41(&mut c, b)?;
            }
            (Version::V41, "Elements") => {
                seen.elements = true;
                elements41(&mut c, b, &physical)?;
            }
            (Version::V2, "Nodes") => {
                seen.nodes = true;
                nodes2(&mut c, b)?;
            }
            (Version::V2, "Elements") => {
                seen.elements = true;
                elements2(&mut c, b)?;
            }
            _ => {
                c.skip(name)?;
                continue;
            }
        }
        c.end(name)?;
    }
    seen.check(path)
}

/// 4.1 `$Entities`: the first physical tag of each entity, by (dimension, tag).
fn entities41(c: &mut Cursor<'_>, physical: &mut HashMap<(i64, i64), i32>) -> Result<()> {
    let mut counts = [0u64; 4];
    for (n, what) in counts.iter_mut().zip(["points", "curves", "surfaces", "volumes"]) {
        *n = c.size(&format!("the number of {what}"))?;
    }
    for (dim, &n) in counts.iter().enumerate() {
        let boxed = if dim == 0 { 3 } else { 6 };
        let record = 4 + 8 * boxed + if dim == 0 { 8 } else { 16 };
        for _ in 0..c.fits(n, record, "entities", c.at())? {
            let tag = c.i32("an entity tag")?;
            c.take(8 * boxed, "the entity's bounding box")?;
            for k in 0..c.count(4, "physical tags")? {
                let p = c.i32("a physical tag")?;
                if k == 0 {
                    physical.insert((dim as i64, tag.into()), p);
                }
            }
            if dim > 0 {
                let n = c.count(4, "bounding entities")?;
                c.take(4 * n, "the bounding entity tags")?;
            }
        }
    }
    Ok(())
}

/// 4.1 `$Nodes`: blocks of `size_t` tags, then coordinates (and parametric ones, skipped).
fn nodes41(c: &mut Cursor<'_>, b: &mut Builder) -> Result<()> {
    let blocks = c.count(20, "node blocks")?;
    let total = c.count(32, "nodes")?;
    c.size("the minimum node tag")?;
    c.size("the maximum node tag")?;
    let first = b.mesh.points.len();
    b.mesh.points.reserve(total);
    for _ in 0..blocks {
        let dim = c.i32("an entity dimension")?;
        c.i32("an entity tag")?;
        let parametric = if c.i32("the parametric flag")? != 0 {
            dim.clamp(0, 3) as usize
        } else {
            0
        };
        let n = c.count(32 + 8 * parametric, "nodes in the block")?;
        for _ in 0..n {
            let at = c.at();
            let tag = c.tag("a node tag")?;
            if !b.tag(tag) {
                return Err(c.syntax(at, "a node tag not used before", tag.to_string()));
            }
        }
        for _ in 0..n {
            let p = c.point()?;
            b.mesh.points.push(p);
            c.take(8 * parametric, "parametric coordinates")?;
        }
    }
    check_held(c.path, c.at(), total, b.mesh.points.len() - first)
}

/// 4.1 `$Elements`: blocks of one entity and type, `size_t` element tag and node tags each.
fn elements41(c: &mut Cursor<'_>, b: &mut Builder, physical: &HashMap<(i64, i64), i32>) -> Result<()> {
    let blocks = c.count(20, "element blocks")?;
    c.size("the number of elements")?;
    c.size("the minimum element tag")?;
    c.size("the maximum element tag")?;
    for _ in 0..blocks {
        let dim = c.i32("an entity dimension")?;
        let tag = c.i32("an entity tag")?;
        let at = c.at();
        let ty = c.i32("an element type")?;
        let per = nodes_per(ty.into()).ok_or_else(|| c.syntax(at, "a known element type", ty.to_string()))?;
        let reference = physical.get(&(dim.into(), tag.into())).copied().unwrap_or(tag);
        for _ in 0..c.count(8 * (1 + per), "elements in the block")? {
            c.size("an element tag")?;
            c.element(b, (ty, per), reference, 8)?;
        }
    }
    Ok(())
}

/// 2.x `$Nodes`: a text count, then `int` number and three `double`s per node.
fn nodes2(c: &mut Cursor<'_>, b: &mut Builder) -> Result<()> {
    let (n, at) = c.text_count("the number of nodes")?;
    let n = c.fits(n, 28, "nodes", at)?;
    b.mesh.points.reserve(n);
    for _ in 0..n {
        let at = c.at();
        let tag = c.i32("a node number")?;
        if !b.tag(tag.into()) {
            return Err(c.syntax(at, "a node number not used before", tag.to_string()));
        }
        let p = c.point()?;
        b.mesh.points.push(p);
    }
    Ok(())
}

/// 2.x `$Elements`: a text count, then blocks of a `type, count, ntags` header and `count`
/// records of `int` number, tags and node numbers.
fn elements2(c: &mut Cursor<'_>, b: &mut Builder) -> Result<()> {
    let (total, _) = c.text_count("the number of elements")?;
    let mut read = 0u64;
    while read < total {
        let at = c.at();
        let ty = c.i32("an element type")?;
        let follow = c.i32("the number of elements in the block")?;
        let ntags = c.i32("the number of tags")?;
        let per = nodes_per(ty.into()).ok_or_else(|| c.syntax(at, "a known element type", ty.to_string()))?;
        let (Ok(follow), Ok(ntags)) = (u64::try_from(follow), usize::try_from(ntags)) else {
            return Err(c.syntax(
                at,
                "non-negative counts",
                format!("{follow} elements, {ntags} tags"),
            ));
        };
        if read + follow > total {
            return Err(Error::Count {
                path: c.path.to_path_buf(),
                at,
                what: format!("$Elements declares {total} elements, its blocks hold more"),
            });
        }
        read += follow;
        for _ in 0..c.fits(follow, 4 * (1 + ntags + per), "elements", at)? {
            c.i32("an element number")?;
            let reference = v2::reference(ntags, || c.i32("a tag"))?;
            c.element(b, (ty, per), reference, 4)?;
        }
    }
    Ok(())
}
