//! Gmsh `.msh` 4.1 ASCII writer (Gmsh reference manual, "MSH file format", version 4.1):
//! `$MeshFormat`, `$PhysicalNames` (regions as 3D and boundary surfaces as 2D physical groups),
//! `$Entities` (one discrete volume per region id, one discrete surface per surface id),
//! `$Nodes` (one block on the first volume), `$Elements` (type 2 triangles and type 4 tets, one
//! block per entity). The reader takes triangles and tets back with their physical tags from
//! MSH 4.1 and 2.x (2.2), ASCII or binary: this file reads the header and 4.1 ASCII and holds
//! the [`Builder`] every flavour fills, `v2` reads 2.x ASCII and `binary` both binary flavours.
use std::collections::HashMap;
use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Location, Result};
use crate::text::{Lexer, F};
use crate::VolumeMesh;

mod binary;
#[cfg(test)]
mod flavours;
mod v2;

/// Elements of one entity: its ref, the entity tag, the physical tag and member indices.
struct Group {
    reference: i32,
    physical: i32,
    members: Vec<usize>,
}

/// Groups cells by ref (sorted); physical tag = ref when all refs are positive, else rank + 1.
fn groups(refs: &[i32]) -> Vec<Group> {
    let mut ids: Vec<i32> = refs.to_vec();
    ids.sort_unstable();
    ids.dedup();
    let positive = ids.iter().all(|&r| r > 0);
    let mut out: Vec<Group> = ids
        .iter()
        .enumerate()
        .map(|(k, &r)| Group {
            reference: r,
            physical: if positive { r } else { k as i32 + 1 },
            members: vec![],
        })
        .collect();
    for (i, r) in refs.iter().enumerate() {
        if let Ok(k) = ids.binary_search(r) {
            out[k].members.push(i);
        }
    }
    out
}

fn bbox<const N: usize>(points: &[DVec3], cells: &[[u32; N]], members: &[usize]) -> (DVec3, DVec3) {
    let mut lo = DVec3::INFINITY;
    let mut hi = DVec3::NEG_INFINITY;
    for &c in members {
        for &v in &cells[c] {
            lo = lo.min(points[v as usize]);
            hi = hi.max(points[v as usize]);
        }
    }
    (lo, hi)
}

/// Writes a Gmsh 4.1 ASCII `.msh` file atomically.
pub fn write_msh(path: &Path, mesh: &VolumeMesh) -> Result<()> {
    crate::invalid(path, mesh.validate())?;
    crate::atomic::write_atomic(path, |w| write_msh_to(w, mesh))
}

/// Writes `.msh` 4.1 text (the mesh must pass [`VolumeMesh::validate`]).
pub fn write_msh_to(w: &mut dyn Write, mesh: &VolumeMesh) -> io::Result<()> {
    let surfaces = groups(&mesh.tri_refs);
    let mut volumes = groups(&mesh.tet_refs);
    let n = mesh.points.len();
    // Nodes must sit on an entity: a mesh without any element gets one bare volume.
    let bare = surfaces.is_empty() && volumes.is_empty() && n > 0;
    if bare {
        volumes.push(Group {
            reference: 0,
            physical: 0,
            members: vec![],
        });
    }
    writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;

    let named = surfaces.len() + if bare { 0 } else { volumes.len() };
    writeln!(w, "$PhysicalNames\n{named}")?;
    for g in &surfaces {
        writeln!(w, "2 {} \"surface_{}\"", g.physical, g.reference)?;
    }
    for g in volumes.iter().filter(|_| !bare) {
        writeln!(w, "3 {} \"region_{}\"", g.physical, g.reference)?;
    }
    writeln!(w, "$EndPhysicalNames")?;

    writeln!(w, "$Entities\n0 0 {} {}", surfaces.len(), volumes.len())?;
    for (k, g) in surfaces.iter().enumerate() {
        let (lo, hi) = bbox(&mesh.points, &mesh.triangles, &g.members);
        writeln!(w, "{} {} 1 {} 0", k + 1, boxed(lo, hi), g.physical)?;
    }
    for (k, g) in volumes.iter().enumerate() {
        if bare {
            let (lo, hi) = mesh
                .points
                .iter()
                .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), p| {
                    (l.min(*p), h.max(*p))
                });
            writeln!(w, "{} {} 0 0", k + 1, boxed(lo, hi))?;
        } else {
            let (lo, hi) = bbox(&mesh.points, &mesh.tets, &g.members);
            writeln!(w, "{} {} 1 {} 0", k + 1, boxed(lo, hi), g.physical)?;
        }
    }
    writeln!(w, "$EndEntities")?;

    writeln!(w, "$Nodes")?;
    if n == 0 {
        writeln!(w, "0 0 0 0")?;
    } else {
        let dim = if volumes.is_empty() { 2 } else { 3 };
        writeln!(w, "1 {n} 1 {n}\n{dim} 1 0 {n}")?;
        for i in 1..=n {
            writeln!(w, "{i}")?;
        }
        for p in &mesh.points {
            writeln!(w, "{} {} {}", F(p.x), F(p.y), F(p.z))?;
        }
    }
    writeln!(w, "$EndNodes")?;

    let ne = mesh.triangles.len() + mesh.tets.len();
    let blocks = surfaces.len() + volumes.iter().filter(|g| !g.members.is_empty()).count();
    writeln!(w, "$Elements\n{blocks} {ne} {} {ne}", ne.min(1))?;
    let mut tag = 0usize;
    for (k, g) in surfaces.iter().enumerate() {
        writeln!(w, "2 {} 2 {}", k + 1, g.members.len())?;
        for &c in &g.members {
            tag += 1;
            let t = mesh.triangles[c];
            writeln!(w, "{tag} {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
    }
    for (k, g) in volumes.iter().enumerate().filter(|(_, g)| !g.members.is_empty()) {
        writeln!(w, "3 {} 4 {}", k + 1, g.members.len())?;
        for &c in &g.members {
            tag += 1;
            let t = mesh.tets[c];
            writeln!(w, "{tag} {} {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1)?;
        }
    }
    writeln!(w, "$EndElements")
}

/// Nodes per element of the Gmsh element types a reader may meet (index = type).
const NODES_PER_TYPE: &[usize] = &[0, 2, 3, 4, 4, 8, 6, 5, 3, 6, 9, 10, 27, 18, 14, 1, 8, 20, 15, 13];

/// Nodes of a Gmsh element type, `None` for a type this table does not know.
fn nodes_per(ty: i64) -> Option<usize> {
    usize::try_from(ty)
        .ok()
        .and_then(|t| NODES_PER_TYPE.get(t))
        .copied()
        .filter(|&p| p > 0)
}

/// An element type token of a text file, and its number of nodes.
fn element_type(lx: &mut Lexer<'_>) -> Result<(usize, usize)> {
    let t = lx.expect("an element type")?;
    let ty = t
        .text
        .parse::<i64>()
        .map_err(|_| lx.syntax(t, "an element type"))?;
    let per = nodes_per(ty).ok_or_else(|| lx.syntax(t, "a known element type"))?;
    Ok((ty as usize, per))
}

/// A 4.1 `$Nodes` section must hold the number of nodes its header declares.
fn check_held(path: &Path, at: Location, total: usize, held: usize) -> Result<()> {
    if held != total {
        return Err(Error::Count {
            path: path.to_path_buf(),
            at,
            what: format!("$Nodes declares {total} nodes, its blocks hold {held}"),
        });
    }
    Ok(())
}

/// Reads a Gmsh `.msh` file, MSH 4.1 or 2.x (2.2), ASCII or binary: triangles (type 2) and tets
/// (type 4) with their physical tag as ref; other elements skipped. See [`parse_msh`].
pub fn read_msh(path: &Path) -> Result<VolumeMesh> {
    parse_msh(&crate::atomic::read_all(path)?, path)
}

/// Parses `.msh` bytes; `path` only names the file in errors. The flavour comes from
/// `$MeshFormat`: 4.1 or 2.x, file type 0 (ASCII) or 1 (binary, either endianness, told by the
/// int 1 after the header). The ref of an element is, in 4.1, the first physical tag of its
/// entity (the entity tag when it has none) and, in 2.x, its first tag (the physical one; its
/// second, the elementary entity, when the first is 0), so every flavour of one mesh reads the
/// same. `$Nodes` and `$Elements` are required; `$PhysicalNames` and other sections are skipped.
pub fn parse_msh(src: &[u8], path: &Path) -> Result<VolumeMesh> {
    parse_msh_located(src, path).map(|(mesh, _)| mesh)
}

/// The two format versions read: they differ in every section but `$MeshFormat`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Version {
    V2,
    V41,
}

/// [`parse_msh`], and the line of each tetrahedron (none for a binary file).
pub(crate) fn parse_msh_located(src: &[u8], path: &Path) -> Result<(VolumeMesh, Vec<usize>)> {
    let mut lx = Lexer::new(src, path);
    let wrong = |why: String| Error::WrongFormat {
        path: path.to_path_buf(),
        format: "Gmsh .msh",
        why,
    };
    match lx.next()? {
        None => {
            return Err(Error::Empty {
                path: path.to_path_buf(),
                expected: "$MeshFormat".into(),
            })
        }
        Some(t) if t.text != "$MeshFormat" => return Err(wrong(format!("line {} is `{}`", t.line, t.text))),
        _ => {}
    }
    let v = lx.expect("the version (2.2 or 4.1)")?;
    let ty = lx.int("the file type (0 = ASCII, 1 = binary)")?;
    let size = lx.int("the data size")?;
    let version = match v.text {
        "4.1" => Version::V41,
        t if t.parse::<f64>().is_ok_and(|x| (2.0..3.0).contains(&x)) => Version::V2,
        _ => {
            return Err(wrong(format!(
                "line {}: version {}, this reader reads MSH 2.x (2.2) and 4.1, ASCII or binary",
                v.line, v.text
            )))
        }
    };
    let mut b = Builder::default();
    match ty {
        0 => {
            let end = lx.expect("$EndMeshFormat")?;
            if end.text != "$EndMeshFormat" {
                return Err(lx.syntax(end, "$EndMeshFormat"));
            }
            let mut seen = Seen::default();
            match version {
                Version::V41 => read_ascii41(&mut lx, &mut b, &mut seen)?,
                Version::V2 => v2::read_ascii(&mut lx, &mut b, &mut seen)?,
            }
            seen.check(path)?;
        }
        1 => binary::read(src, lx.offset(), version, size, path, &mut b)?,
        _ => {
            return Err(wrong(format!(
                "line {}: file type {ty}, expected 0 (ASCII) or 1 (binary)",
                v.line
            )))
        }
    }
    let (mesh, at) = b.finish(path)?;
    let lines = at
        .iter()
        .map_while(|a| match a {
            Location::Line(l) => Some(*l),
            _ => None,
        })
        .collect();
    Ok((mesh, lines))
}

/// Which of the two required sections a reader met.
#[derive(Debug, Default)]
struct Seen {
    nodes: bool,
    elements: bool,
}

impl Seen {
    /// A file without `$Nodes` or `$Elements` (one cut at a section end) is refused.
    fn check(&self, path: &Path) -> Result<()> {
        for (seen, name) in [(self.nodes, "$Nodes"), (self.elements, "$Elements")] {
            if !seen {
                return Err(Error::Truncated {
                    path: path.to_path_buf(),
                    at: Location::End,
                    expected: format!("a {name} section"),
                });
            }
        }
        Ok(())
    }
}

/// A triangle or tet read, by node tags, until [`Builder::finish`] resolves them.
struct Pending {
    at: Location,
    ty: usize,
    nodes: [i64; 4],
    reference: i32,
}

/// What every flavour's reader hands over: node tags and points in file order, and the
/// triangles and tets by node tags; [`Builder::finish`] turns them into the [`VolumeMesh`].
#[derive(Default)]
struct Builder {
    mesh: VolumeMesh,
    node_index: HashMap<i64, u32>,
    pending: Vec<Pending>,
}

impl Builder {
    /// Whether an element type is read (2 triangle, 4 tet); the others are skipped.
    fn takes(ty: usize) -> bool {
        ty == 2 || ty == 4
    }

    /// Gives the next node (in file order) its tag; false when the tag was used before.
    fn tag(&mut self, tag: i64) -> bool {
        let next = self.node_index.len() as u32;
        match self.node_index.entry(tag) {
            std::collections::hash_map::Entry::Occupied(_) => false,
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(next);
                true
            }
        }
    }

    /// Keeps an element of a taken type (`nodes` holds at least its node tags).
    fn element(&mut self, at: Location, ty: usize, nodes: &[i64], reference: i32) {
        if Self::takes(ty) {
            let mut v = [0; 4];
            for (slot, &n) in v.iter_mut().zip(nodes) {
                *slot = n;
            }
            self.pending.push(Pending {
                at,
                ty,
                nodes: v,
                reference,
            });
        }
    }

    /// Resolves node tags (a tag no node has is [`Error::IndexOutOfRange`] where its element
    /// is); returns the mesh and where each tet is.
    fn finish(self, path: &Path) -> Result<(VolumeMesh, Vec<Location>)> {
        let Builder {
            mut mesh,
            node_index,
            pending,
        } = self;
        let mut tet_at = Vec::new();
        for p in pending {
            let mut v = [0u32; 4];
            let per = if p.ty == 2 { 3 } else { 4 };
            for (slot, tag) in v.iter_mut().zip(&p.nodes[..per]) {
                *slot = *node_index.get(tag).ok_or(Error::IndexOutOfRange {
                    path: path.to_path_buf(),
                    at: p.at,
                    index: *tag,
                    min: 1,
                    max: mesh.points.len() as i64,
                })?;
            }
            if p.ty == 2 {
                mesh.triangles.push([v[0], v[1], v[2]]);
                mesh.tri_refs.push(p.reference);
            } else {
                mesh.tets.push(v);
                mesh.tet_refs.push(p.reference);
                tet_at.push(p.at);
            }
        }
        mesh.point_refs = vec![0; mesh.points.len()];
        Ok((mesh, tet_at))
    }
}

/// Runs `body` on each `$Name` section of an ASCII file and checks its `$EndName`; `body`
/// returns false for a section it does not read, which is skipped to its end.
fn ascii_sections<'a>(
    lx: &mut Lexer<'a>,
    mut body: impl FnMut(&mut Lexer<'a>, &str) -> Result<bool>,
) -> Result<()> {
    while let Some(t) = lx.next()? {
        let Some(name) = t.text.strip_prefix('$') else {
            return Err(lx.syntax(t, "a $Section"));
        };
        let end = format!("$End{name}");
        if body(lx, name)? {
            let e = lx.expect(&end)?;
            if e.text != end {
                return Err(lx.syntax(e, &end));
            }
        } else {
            while lx.expect(&end)?.text != end {}
        }
    }
    Ok(())
}

/// The `per` node tags of an element of type `ty` in a text file, handed to `b` (`nodes` is
/// scratch space).
fn ascii_element(
    lx: &mut Lexer<'_>,
    b: &mut Builder,
    (ty, per): (usize, usize),
    reference: i32,
    nodes: &mut Vec<i64>,
) -> Result<()> {
    let line = lx.peek()?.map_or(0, |t| t.line);
    nodes.clear();
    for _ in 0..per {
        nodes.push(lx.int("a node tag")?);
    }
    b.element(Location::Line(line), ty, nodes, reference);
    Ok(())
}

/// The sections of a 4.1 ASCII file after `$MeshFormat`.
fn read_ascii41(lx: &mut Lexer<'_>, b: &mut Builder, seen: &mut Seen) -> Result<()> {
    let mut physical: HashMap<(i64, i64), i32> = HashMap::new();
    let src_len = lx.src_len();
    ascii_sections(lx, |lx, name| {
        match name {
            "Entities" => {
                let counts = [
                    lx.count("points")?,
                    lx.count("curves")?,
                    lx.count("surfaces")?,
                    lx.count("volumes")?,
                ];
                for (dim, &n) in counts.iter().enumerate() {
                    for _ in 0..n {
                        let tag = lx.int("an entity tag")?;
                        for _ in 0..if dim == 0 { 3 } else { 6 } {
                            lx.f64("a coordinate")?;
                        }
                        let np = lx.count("the number of physical tags")?;
                        for k in 0..np {
                            let p = lx.i32("a physical tag")?;
                            if k == 0 {
                                physical.insert((dim as i64, tag), p);
                            }
                        }
                        if dim > 0 {
                            for _ in 0..lx.count("the number of bounding entities")? {
                                lx.int("a bounding entity tag")?;
                            }
                        }
                    }
                }
            }
            "Nodes" => {
                seen.nodes = true;
                let blocks = lx.count("the number of node blocks")?;
                let total = lx.count("the number of nodes")?;
                lx.int("the minimum node tag")?;
                lx.int("the maximum node tag")?;
                let first = b.mesh.points.len();
                b.mesh.points.reserve(crate::text::capacity(total, src_len));
                for _ in 0..blocks {
                    let dim = lx.int("an entity dimension")?;
                    lx.int("an entity tag")?;
                    let parametric = lx.int("the parametric flag")? != 0;
                    let n = lx.count("the number of nodes in the block")?;
                    for _ in 0..n {
                        let t = lx.expect("a node tag")?;
                        let tag = t.text.parse::<i64>().map_err(|_| lx.syntax(t, "a node tag"))?;
                        if !b.tag(tag) {
                            return Err(lx.syntax(t, "a node tag not used before"));
                        }
                    }
                    for _ in 0..n {
                        b.mesh
                            .points
                            .push(DVec3::new(lx.f64("x")?, lx.f64("y")?, lx.f64("z")?));
                        for _ in 0..if parametric { dim.clamp(0, 3) } else { 0 } {
                            lx.f64("a parametric coordinate")?;
                        }
                    }
                }
                check_held(lx.path, lx.at(), total, b.mesh.points.len() - first)?;
            }
            "Elements" => {
                seen.elements = true;
                let blocks = lx.count("the number of element blocks")?;
                lx.count("the number of elements")?;
                lx.int("the minimum element tag")?;
                lx.int("the maximum element tag")?;
                let mut nodes = Vec::new();
                for _ in 0..blocks {
                    let dim = lx.int("an entity dimension")?;
                    let tag = lx.int("an entity tag")?;
                    let (ty, per) = element_type(lx)?;
                    let reference = physical.get(&(dim, tag)).copied().unwrap_or(tag as i32);
                    for _ in 0..lx.count("the number of elements in the block")? {
                        lx.int("an element tag")?;
                        ascii_element(lx, b, (ty, per), reference, &mut nodes)?;
                    }
                }
            }
            _ => return Ok(false),
        }
        Ok(true)
    })
}

fn boxed(lo: DVec3, hi: DVec3) -> String {
    format!(
        "{} {} {} {} {} {}",
        F(lo.x),
        F(lo.y),
        F(lo.z),
        F(hi.x),
        F(hi.y),
        F(hi.z)
    )
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A small independent MSH 4.1 parser: sections in order and their token lines.
    pub(super) fn sections(text: &str) -> Vec<(String, Vec<Vec<String>>)> {
        let mut out = Vec::new();
        let mut lines = text.lines();
        while let Some(l) = lines.next() {
            let name = l.strip_prefix('$').expect("section start").to_string();
            let mut body = Vec::new();
            for l in lines.by_ref() {
                if l == format!("$End{name}") {
                    break;
                }
                body.push(l.split_whitespace().map(str::to_string).collect());
            }
            out.push((name, body));
        }
        out
    }

    fn nums(v: &[String]) -> Vec<i64> {
        v.iter().map(|s| s.parse().unwrap()).collect()
    }

    /// Parses the written file back and checks structure, counts and contents.
    fn check(mesh: &VolumeMesh) {
        let mut bytes = Vec::new();
        write_msh_to(&mut bytes, mesh).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let secs = sections(&text);
        let names: Vec<&str> = secs.iter().map(|s| s.0.as_str()).collect();
        assert_eq!(
            names,
            ["MeshFormat", "PhysicalNames", "Entities", "Nodes", "Elements"]
        );
        assert_eq!(secs[0].1, vec![vec!["4.1", "0", "8"]]);

        let pn = &secs[1].1;
        let n_phys = nums(&pn[0])[0] as usize;
        assert_eq!(pn.len(), n_phys + 1);
        let phys: Vec<(i64, i64)> = pn[1..]
            .iter()
            .map(|l| (l[0].parse().unwrap(), l[1].parse().unwrap()))
            .collect();
        assert!(pn[1..]
            .iter()
            .all(|l| l[2].starts_with('"') && l[2].ends_with('"')));

        let en = &secs[2].1;
        let c = nums(&en[0]);
        assert_eq!(&c[..2], &[0, 0]);
        assert_eq!(en.len() as i64, 1 + c[2] + c[3]);
        let mut entity_phys = BTreeMap::new();
        for (k, l) in en[1..].iter().enumerate() {
            let dim = if (k as i64) < c[2] { 2 } else { 3 };
            let tag: i64 = l[0].parse().unwrap();
            let np: usize = l[7].parse().unwrap();
            let tags = nums(&l[8..8 + np]);
            assert!(
                tags.iter().all(|t| phys.contains(&(dim, *t))),
                "entity {dim} {tag}"
            );
            assert_eq!(l.len(), 8 + np + 1);
            entity_phys.insert((dim, tag), tags);
        }
        assert_eq!(phys.len(), entity_phys.values().filter(|t| !t.is_empty()).count());

        let nd = &secs[3].1;
        let h = nums(&nd[0]);
        let n = mesh.points.len();
        assert_eq!(h[1] as usize, n);
        let mut row = 1;
        let mut points = vec![DVec3::NAN; n];
        for _ in 0..h[0] {
            let b = nums(&nd[row]);
            assert!(entity_phys.contains_key(&(b[0], b[1])));
            let k = b[3] as usize;
            for j in 0..k {
                let tag = nums(&nd[row + 1 + j])[0] as usize;
                let xyz: Vec<f64> = nd[row + 1 + k + j].iter().map(|s| s.parse().unwrap()).collect();
                points[tag - 1] = DVec3::new(xyz[0], xyz[1], xyz[2]);
            }
            row += 1 + 2 * k;
        }
        assert_eq!(row, nd.len());
        assert_eq!(points, mesh.points);

        let el = &secs[4].1;
        let h = nums(&el[0]);
        assert_eq!(h[1] as usize, mesh.tets.len() + mesh.triangles.len());
        let (mut tris, mut tets) = (Vec::new(), Vec::new());
        let mut row = 1;
        let mut next_tag = 1;
        for _ in 0..h[0] {
            let b = nums(&el[row]);
            let phys = &entity_phys[&(b[0], b[1])];
            assert_eq!(phys.len(), 1);
            for j in 0..b[3] as usize {
                let e = nums(&el[row + 1 + j]);
                assert_eq!(e[0], next_tag);
                next_tag += 1;
                let v: Vec<u32> = e[1..].iter().map(|&x| x as u32 - 1).collect();
                match (b[0], b[2]) {
                    (2, 2) => tris.push(([v[0], v[1], v[2]], phys[0])),
                    (3, 4) => tets.push(([v[0], v[1], v[2], v[3]], phys[0])),
                    other => panic!("block {other:?}"),
                }
            }
            row += 1 + b[3] as usize;
        }
        assert_eq!(row, el.len());
        let mut want_tris: Vec<_> = mesh
            .triangles
            .iter()
            .copied()
            .zip(mesh.tri_refs.iter().map(|&r| r as i64))
            .collect();
        let mut want_tets: Vec<_> = mesh
            .tets
            .iter()
            .copied()
            .zip(mesh.tet_refs.iter().map(|&r| r as i64))
            .collect();
        for v in [&mut tris, &mut want_tris] {
            v.sort();
        }
        for v in [&mut tets, &mut want_tets] {
            v.sort();
        }
        assert_eq!(tris, want_tris);
        assert_eq!(tets, want_tets);
    }

    pub(super) fn read_err(src: &str, pred: impl Fn(&Error) -> bool) {
        let e = parse_msh(src.as_bytes(), Path::new("bad.msh")).unwrap_err();
        assert!(pred(&e), "unexpected error: {e:?}");
    }

    #[test]
    fn round_trip_up_to_element_order() {
        let m = crate::medit::tests::sample();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.msh");
        write_msh(&p, &m).unwrap();
        let r = read_msh(&p).unwrap();
        assert_eq!(r.points, m.points);
        let sorted = |c: &[[u32; 4]], r: &[i32]| {
            let mut v: Vec<_> = c.iter().copied().zip(r.iter().copied()).collect();
            v.sort();
            v
        };
        assert_eq!(sorted(&r.tets, &r.tet_refs), sorted(&m.tets, &m.tet_refs));
        let mut a: Vec<_> = r.triangles.iter().zip(&r.tri_refs).collect();
        let mut b: Vec<_> = m.triangles.iter().zip(&m.tri_refs).collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }

    const OK: &str =
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n\
                      $EndNodes\n$Elements\n1 1 1 1\n2 1 2 1\n1 1 2 3\n$EndElements\n";

    #[test]
    fn reader_malformed() {
        assert_eq!(
            parse_msh(OK.as_bytes(), Path::new("ok.msh")).unwrap().triangles,
            vec![[0, 1, 2]]
        );
        read_err("", |e| matches!(e, Error::Empty { .. }));
        read_err(&OK.replace("4.1 0 8", "4.0 0 8"), |e| {
            matches!(e, Error::WrongFormat { .. })
        });
        read_err(&OK[..OK.len() - 30], |e| matches!(e, Error::Truncated { .. }));
        read_err(&OK.replace("1 1 2 3\n", "1 1 2 7\n"), |e| {
            matches!(e, Error::IndexOutOfRange { index: 7, .. })
        });
        read_err(&OK.replace("1 0 0\n", "1 nan 0\n"), |e| {
            matches!(e, Error::NonFinite { .. })
        });
        read_err(&OK.replace("1 3 1 3\n", "1 4 1 4\n"), |e| {
            matches!(e, Error::Count { .. })
        });
        read_err(&OK.replace("2 1 2 1\n", "2 1 99 1\n"), |e| {
            matches!(e, Error::Syntax { .. })
        });
    }

    #[test]
    fn volume_structure() {
        check(&crate::medit::tests::sample());
    }

    /// The sample's triangles alone.
    pub(super) fn surface() -> VolumeMesh {
        VolumeMesh {
            tets: vec![],
            tet_refs: vec![],
            ..crate::medit::tests::sample()
        }
    }

    /// A tet mesh Gmsh made (7131 tets, no triangles).
    pub(super) fn gmsh_fixture() -> VolumeMesh {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper1_cube_gmsh_volume.mesh");
        crate::medit::read_mesh(&p).unwrap()
    }

    #[test]
    fn surface_only_structure() {
        check(&surface());
    }

    #[test]
    fn gmsh_fixture_structure() {
        check(&gmsh_fixture());
    }

    #[test]
    fn non_positive_refs_get_fresh_physical_tags() {
        let g = groups(&[0, -2, 0, 5]);
        let got: Vec<(i32, i32, Vec<usize>)> = g
            .into_iter()
            .map(|g| (g.reference, g.physical, g.members))
            .collect();
        assert_eq!(got, vec![(-2, 1, vec![1]), (0, 2, vec![0, 2]), (5, 3, vec![3])]);
    }

    #[test]
    fn points_only() {
        let m = VolumeMesh {
            points: vec![DVec3::ZERO, DVec3::ONE],
            point_refs: vec![0, 0],
            ..Default::default()
        };
        let mut bytes = Vec::new();
        write_msh_to(&mut bytes, &m).unwrap();
        let secs = sections(&String::from_utf8(bytes).unwrap());
        assert_eq!(secs[2].1[0], vec!["0", "0", "0", "1"]);
        assert_eq!(secs[3].1[1], vec!["3", "1", "0", "2"]);
    }
}
