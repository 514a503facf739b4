//! Tests of the MSH 2.2 ASCII, 2.2 binary and 4.1 binary readers: a small writer of each
//! flavour, independent of the readers, converts what the 4.1 ASCII writer wrote, and every
//! flavour must read back as the same [`VolumeMesh`] as the 4.1 ASCII text; then truncation at
//! every byte, both byte orders, and located errors for malformed counts, types and tags.

use std::path::Path;

use super::tests::{gmsh_fixture, read_err, sections, surface};
use super::*;

/// `(dim, tag, box or point coordinates, physical tags, bounding tags)`.
type Entity = (i32, i32, Vec<f64>, Vec<i32>, Vec<i32>);
/// `(dim, tag, [(node tag, coordinates as written)])`.
type NodeBlock = (i32, i32, Vec<(u64, [String; 3])>);
/// `(dim, tag, type, [(element tag, node tags)])`.
type ElementBlock = (i32, i32, i32, Vec<(u64, Vec<u64>)>);

/// A mesh as the 4.1 ASCII text states it, read by the test's own tokenizer.
struct Msh41 {
    entities: Vec<Entity>,
    physical_names: Vec<String>,
    node_blocks: Vec<NodeBlock>,
    element_blocks: Vec<ElementBlock>,
}

fn num<T: std::str::FromStr>(s: &str) -> T {
    match s.parse() {
        Ok(v) => v,
        Err(_) => panic!("not a number: {s}"),
    }
}

impl Msh41 {
    fn parse(text: &str) -> Msh41 {
        let mut m = Msh41 {
            entities: vec![],
            physical_names: vec![],
            node_blocks: vec![],
            element_blocks: vec![],
        };
        for (name, body) in sections(text) {
            match name.as_str() {
                "MeshFormat" => assert_eq!(body, [["4.1", "0", "8"]]),
                "PhysicalNames" => m.physical_names = body[1..].iter().map(|l| l.join(" ")).collect(),
                "Entities" => {
                    let counts: Vec<usize> = body[0].iter().map(|s| num(s)).collect();
                    let dims = (0..4).flat_map(|d| std::iter::repeat_n(d as i32, counts[d]));
                    for (dim, l) in dims.zip(&body[1..]) {
                        let nb = if dim == 0 { 3 } else { 6 };
                        let np: usize = num(&l[1 + nb]);
                        let phys = l[2 + nb..2 + nb + np].iter().map(|s| num(s)).collect();
                        let bounds = match dim {
                            0 => vec![],
                            _ => l[3 + nb + np..].iter().map(|s| num(s)).collect(),
                        };
                        let coords = l[1..1 + nb].iter().map(|s| num(s)).collect();
                        m.entities.push((dim, num(&l[0]), coords, phys, bounds));
                    }
                }
                "Nodes" => {
                    let mut row = 1;
                    for _ in 0..num::<usize>(&body[0][0]) {
                        let h = &body[row];
                        let n: usize = num(&h[3]);
                        let nodes = (0..n)
                            .map(|j| {
                                let xyz = &body[row + 1 + n + j];
                                (num(&body[row + 1 + j][0]), [0, 1, 2].map(|k| xyz[k].clone()))
                            })
                            .collect();
                        m.node_blocks.push((num(&h[0]), num(&h[1]), nodes));
                        row += 1 + 2 * n;
                    }
                }
                "Elements" => {
                    let mut row = 1;
                    for _ in 0..num::<usize>(&body[0][0]) {
                        let h = &body[row];
                        let n: usize = num(&h[3]);
                        let elements = body[row + 1..row + 1 + n]
                            .iter()
                            .map(|e| (num(&e[0]), e[1..].iter().map(|s| num(s)).collect()))
                            .collect();
                        m.element_blocks
                            .push((num(&h[0]), num(&h[1]), num(&h[2]), elements));
                        row += 1 + n;
                    }
                }
                other => panic!("section {other}"),
            }
        }
        m.add_skipped_elements();
        m
    }

    /// Adds a point (type 15) and a line (type 1) block in front, which every reader skips.
    fn add_skipped_elements(&mut self) {
        let tags: Vec<u64> = self
            .node_blocks
            .iter()
            .flat_map(|b| b.2.iter().map(|n| n.0))
            .collect();
        if tags.len() >= 2 {
            self.element_blocks
                .insert(0, (1, 1, 1, vec![(1001, vec![tags[0], tags[1]])]));
            self.element_blocks
                .insert(0, (0, 1, 15, vec![(1000, vec![tags[0]])]));
        }
    }

    /// The first physical tag of an entity, 0 when it has none (as Gmsh writes 2.x).
    fn physical(&self, dim: i32, tag: i32) -> i32 {
        let e = self.entities.iter().find(|e| e.0 == dim && e.1 == tag);
        e.and_then(|e| e.3.first().copied()).unwrap_or(0)
    }

    fn nodes(&self) -> impl Iterator<Item = &(u64, [String; 3])> {
        self.node_blocks.iter().flat_map(|b| &b.2)
    }

    fn element_count(&self) -> usize {
        self.element_blocks.iter().map(|b| b.3.len()).sum()
    }

    fn v2_ascii(&self) -> Vec<u8> {
        let mut s = String::from("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
        s += &format!("$PhysicalNames\n{}\n", self.physical_names.len());
        for n in &self.physical_names {
            s += &format!("{n}\n");
        }
        s += &format!("$EndPhysicalNames\n$Nodes\n{}\n", self.nodes().count());
        for (tag, xyz) in self.nodes() {
            s += &format!("{tag} {}\n", xyz.join(" "));
        }
        s += &format!("$EndNodes\n$Elements\n{}\n", self.element_count());
        for (dim, tag, ty, elements) in &self.element_blocks {
            for (id, nodes) in elements {
                let nodes: Vec<String> = nodes.iter().map(u64::to_string).collect();
                let phys = self.physical(*dim, *tag);
                s += &format!("{id} {ty} 2 {phys} {tag} {}\n", nodes.join(" "));
            }
        }
        s += "$EndElements\n";
        s.into_bytes()
    }

    fn v2_binary(&self, big: bool) -> Out {
        let mut o = Out::new(big);
        o.text("$MeshFormat\n2.2 1 8\n");
        o.i32(1);
        o.text("\n$EndMeshFormat\n");
        o.text(&format!("$Nodes\n{}\n", self.nodes().count()));
        for (tag, xyz) in self.nodes() {
            o.i32(*tag as i32);
            xyz.iter().for_each(|c| o.f64(num(c)));
        }
        o.text(&format!("\n$EndNodes\n$Elements\n{}\n", self.element_count()));
        for (dim, tag, ty, elements) in &self.element_blocks {
            o.mark("type", *ty);
            o.i32(*ty);
            o.mark("follow", *ty);
            o.i32(elements.len() as i32);
            o.i32(2);
            for (id, nodes) in elements {
                o.i32(*id as i32);
                o.i32(self.physical(*dim, *tag));
                o.i32(*tag);
                o.mark("nodes", *ty);
                nodes.iter().for_each(|&n| o.i32(n as i32));
            }
        }
        o.text("\n$EndElements\n");
        o
    }

    fn v41_binary(&self, big: bool) -> Out {
        let mut o = Out::new(big);
        o.text("$MeshFormat\n4.1 1 8\n");
        o.i32(1);
        o.text("\n$EndMeshFormat\n");
        o.text(&format!("$PhysicalNames\n{}\n", self.physical_names.len()));
        for n in &self.physical_names {
            o.text(&format!("{n}\n"));
        }
        o.text("$EndPhysicalNames\n$Entities\n");
        for d in 0..4 {
            o.size(self.entities.iter().filter(|e| e.0 == d).count() as u64);
        }
        for (dim, tag, coords, phys, bounds) in &self.entities {
            o.i32(*tag);
            coords.iter().for_each(|&c| o.f64(c));
            o.size(phys.len() as u64);
            phys.iter().for_each(|&p| o.i32(p));
            if *dim > 0 {
                o.size(bounds.len() as u64);
                bounds.iter().for_each(|&b| o.i32(b));
            }
        }
        o.text("\n$EndEntities\n$Nodes\n");
        let tags: Vec<u64> = self.nodes().map(|n| n.0).collect();
        o.size(self.node_blocks.len() as u64);
        o.mark("total", 0);
        o.size(tags.len() as u64);
        o.size(tags.iter().copied().min().unwrap_or(0));
        o.size(tags.iter().copied().max().unwrap_or(0));
        for (dim, tag, nodes) in &self.node_blocks {
            o.i32(*dim);
            o.i32(*tag);
            o.i32(0);
            o.size(nodes.len() as u64);
            nodes.iter().for_each(|n| o.size(n.0));
            for (_, xyz) in nodes {
                xyz.iter().for_each(|c| o.f64(num(c)));
            }
        }
        o.text("\n$EndNodes\n$Elements\n");
        let tags: Vec<u64> = self
            .element_blocks
            .iter()
            .flat_map(|b| b.3.iter().map(|e| e.0))
            .collect();
        o.size(self.element_blocks.len() as u64);
        o.size(tags.len() as u64);
        o.size(tags.iter().copied().min().unwrap_or(0));
        o.size(tags.iter().copied().max().unwrap_or(0));
        for (dim, tag, ty, elements) in &self.element_blocks {
            o.i32(*dim);
            o.i32(*tag);
            o.mark("type", *ty);
            o.i32(*ty);
            o.mark("follow", *ty);
            o.size(elements.len() as u64);
            for (id, nodes) in elements {
                o.size(*id);
                o.mark("nodes", *ty);
                nodes.iter().for_each(|&n| o.size(n));
            }
        }
        o.text("\n$EndElements\n");
        o
    }
}

/// Bytes of a binary file in one byte order, with the offsets of marked fields.
struct Out {
    bytes: Vec<u8>,
    big: bool,
    marks: Vec<(&'static str, i32, usize)>,
}

impl Out {
    fn new(big: bool) -> Out {
        Out {
            bytes: vec![],
            big,
            marks: vec![],
        }
    }

    fn text(&mut self, s: &str) {
        self.bytes.extend_from_slice(s.as_bytes());
    }

    /// A value's little-endian bytes, in this file's byte order.
    fn put(&mut self, mut le: Vec<u8>) {
        if self.big {
            le.reverse();
        }
        self.bytes.extend_from_slice(&le);
    }

    fn i32(&mut self, v: i32) {
        self.put(v.to_le_bytes().to_vec());
    }

    fn size(&mut self, v: u64) {
        self.put(v.to_le_bytes().to_vec());
    }

    fn f64(&mut self, v: f64) {
        self.put(v.to_le_bytes().to_vec());
    }

    /// Notes where the next field goes, for a field of an element of type `ty`.
    fn mark(&mut self, what: &'static str, ty: i32) {
        self.marks.push((what, ty, self.bytes.len()));
    }

    /// The first marked offset of `what` for type `ty`.
    fn at(&self, what: &str, ty: i32) -> usize {
        self.marks
            .iter()
            .find(|m| m.0 == what && m.1 == ty)
            .expect("a mark")
            .2
    }

    /// The bytes with `field` written at `at` in this byte order.
    fn patched(&self, at: usize, field: &[u8]) -> Vec<u8> {
        let mut b = self.bytes.clone();
        let mut f = field.to_vec();
        if self.big {
            f.reverse();
        }
        b[at..at + f.len()].copy_from_slice(&f);
        b
    }
}

fn read(bytes: &[u8]) -> Result<VolumeMesh> {
    parse_msh(bytes, Path::new("f.msh"))
}

fn ascii41(mesh: &VolumeMesh) -> String {
    let mut bytes = Vec::new();
    write_msh_to(&mut bytes, mesh).unwrap();
    String::from_utf8(bytes).unwrap()
}

/// Every flavour of `mesh`'s 4.1 text reads as the same mesh as the text itself.
fn check_flavours(mesh: &VolumeMesh) {
    let text = ascii41(mesh);
    let want = read(text.as_bytes()).unwrap();
    let m = Msh41::parse(&text);
    let flavours = [
        ("2.2 ASCII", m.v2_ascii()),
        ("2.2 binary LE", m.v2_binary(false).bytes),
        ("2.2 binary BE", m.v2_binary(true).bytes),
        ("4.1 binary LE", m.v41_binary(false).bytes),
        ("4.1 binary BE", m.v41_binary(true).bytes),
    ];
    for (name, bytes) in flavours {
        assert_eq!(read(&bytes).unwrap(), want, "{name}");
        let (_, lines) = parse_msh_located(&bytes, Path::new("f.msh")).unwrap();
        let text_lines = if name.contains("ASCII") {
            want.tets.len()
        } else {
            0
        };
        assert_eq!(lines.len(), text_lines, "{name}");
    }
}

#[test]
fn flavours_of_the_sample_read_the_same() {
    let m = crate::medit::tests::sample();
    // The 4.1 text itself reads back as the mesh, up to element order (the tets are grouped by
    // ref), so every flavour does.
    let want = read(ascii41(&m).as_bytes()).unwrap();
    assert_eq!(want.points, m.points);
    assert_eq!(
        (want.tets.len(), want.triangles.len()),
        (m.tets.len(), m.triangles.len())
    );
    check_flavours(&m);
}

#[test]
fn flavours_of_a_surface_read_the_same() {
    check_flavours(&surface());
}

#[test]
fn flavours_of_the_gmsh_fixture_read_the_same() {
    check_flavours(&gmsh_fixture());
}

#[test]
fn flavours_of_points_only_read_the_same() {
    check_flavours(&VolumeMesh {
        points: vec![DVec3::ZERO, DVec3::ONE, DVec3::X],
        point_refs: vec![0; 3],
        ..Default::default()
    });
}

/// One tet, its four faces on two surfaces: a file small enough to cut at every byte.
fn tiny() -> VolumeMesh {
    VolumeMesh {
        points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.25, 0.5, 1.5)],
        point_refs: vec![0; 4],
        tets: vec![[0, 1, 2, 3]],
        tet_refs: vec![3],
        triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        tri_refs: vec![1, 1, 2, 2],
    }
}

#[test]
fn every_prefix_of_a_file_is_refused() {
    let text = ascii41(&tiny());
    let want = read(text.as_bytes()).unwrap();
    assert_eq!(want.tets.len(), 1);
    let m = Msh41::parse(&text);
    for (name, full) in [
        ("4.1 ASCII", text.clone().into_bytes()),
        ("2.2 ASCII", m.v2_ascii()),
        ("2.2 binary", m.v2_binary(false).bytes),
        ("2.2 binary BE", m.v2_binary(true).bytes),
        ("4.1 binary", m.v41_binary(false).bytes),
        ("4.1 binary BE", m.v41_binary(true).bytes),
    ] {
        for len in 0..full.len() {
            let got = read(&full[..len]);
            if full[len..].iter().all(u8::is_ascii_whitespace) {
                assert_eq!(got.unwrap(), want, "{name} cut at {len}");
            } else {
                assert!(got.is_err(), "{name} cut at {len} of {} reads", full.len());
            }
        }
    }
}

#[test]
fn byte_order_comes_from_the_int_one() {
    let m = Msh41::parse(&ascii41(&tiny()));
    let (le, be) = (m.v41_binary(false), m.v41_binary(true));
    assert_ne!(le.bytes, be.bytes);
    assert_eq!(read(&le.bytes).unwrap(), read(&be.bytes).unwrap());
    // "$MeshFormat\n4.1 1 8\n" is 20 bytes, then the int 1.
    assert_eq!(&be.bytes[20..24], &[0, 0, 0, 1]);
    for bad in [[2, 0, 0, 0], [0, 0, 1, 0], [1, 0, 0, 1]] {
        let mut b = le.bytes.clone();
        b[20..24].copy_from_slice(&bad);
        let e = read(&b).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Syntax {
                    at: Location::Byte(20),
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("big-endian"), "{e}");
    }
    // A file of one byte order read in the other would see absurd counts: refused, not
    // allocated for (the node count of the big-endian file has its 1s in the last byte).
    let mut swapped = be.bytes.clone();
    swapped[20..24].copy_from_slice(&[1, 0, 0, 0]);
    assert!(read(&swapped).is_err());
}

#[test]
fn counts_beyond_the_file_are_refused_where_they_are() {
    let m = Msh41::parse(&ascii41(&tiny()));
    for big in [false, true] {
        let o = m.v41_binary(big);
        let at = o.at("total", 0);
        let e = read(&o.patched(at, &(u64::MAX / 4).to_le_bytes())).unwrap_err();
        assert!(
            matches!(&e, Error::Truncated { at: Location::Byte(b), .. } if *b == at as u64),
            "{e:?}"
        );
        let at = o.at("follow", 4);
        let e = read(&o.patched(at, &(1u64 << 40).to_le_bytes())).unwrap_err();
        assert!(
            matches!(&e, Error::Truncated { at: Location::Byte(b), .. } if *b == at as u64),
            "{e:?}"
        );
        // Four elements declared where the file has one: the count is refused before reading.
        let o = m.v2_binary(big);
        let at = o.at("follow", 4);
        let e = read(&o.patched(at, &i32::MAX.to_le_bytes())).unwrap_err();
        assert!(
            matches!(e, Error::Count { .. } | Error::Truncated { .. }),
            "{e:?}"
        );
    }
    let o = m.v2_binary(false);
    let text = o.bytes.clone();
    let k = text.windows(9).position(|w| w == b"$Nodes\n4\n").unwrap();
    let mut huge = text[..k].to_vec();
    huge.extend_from_slice(b"$Nodes\n99999999999999\n");
    huge.extend_from_slice(&text[k + 9..]);
    let e = read(&huge).unwrap_err();
    assert!(
        matches!(e, Error::Truncated { at: Location::Byte(b), .. } if b == k as u64 + 7),
        "{e:?}"
    );
}

#[test]
fn bad_types_and_node_tags_name_their_byte() {
    let m = Msh41::parse(&ascii41(&tiny()));
    for o in [m.v41_binary(false), m.v2_binary(true)] {
        let at = o.at("type", 4);
        let e = read(&o.patched(at, &99i32.to_le_bytes())).unwrap_err();
        assert!(
            matches!(&e, Error::Syntax { at: Location::Byte(b), found, .. } if *b == at as u64 && found == "99"),
            "{e:?}"
        );
        let at = o.at("nodes", 4);
        let e = read(&o.patched(at, &77i32.to_le_bytes())).unwrap_err();
        assert!(
            matches!(&e, Error::IndexOutOfRange { at: Location::Byte(b), index: 77, .. } if *b == at as u64),
            "{e:?}"
        );
    }
    // A NaN coordinate: the first node's x follows its number (2.2) right after "$Nodes\n4\n".
    let o = m.v2_binary(false);
    let k = o.bytes.windows(9).position(|w| w == b"$Nodes\n4\n").unwrap() + 9 + 4;
    let e = read(&o.patched(k, &f64::NAN.to_le_bytes())).unwrap_err();
    assert!(
        matches!(e, Error::NonFinite { at: Location::Byte(b), .. } if b == k as u64),
        "{e:?}"
    );
}

#[test]
fn versions_other_than_2_and_4_1_are_refused() {
    let text = ascii41(&tiny());
    for v in ["1.0", "3.0", "4.0", "4", "4.2", "x"] {
        let e = read(text.replace("4.1 0 8", &format!("{v} 0 8")).as_bytes()).unwrap_err();
        assert!(matches!(e, Error::WrongFormat { .. }), "{v}: {e:?}");
        assert!(e.to_string().contains("reads MSH 2.x (2.2) and 4.1"), "{e}");
    }
    // A header line ending in " \r\n" (before the binary int 1) is read as well.
    let o = Msh41::parse(&text).v41_binary(true);
    let mut spaced = o.bytes.clone();
    spaced.splice(19..19, *b" \r");
    assert_eq!(read(&spaced).unwrap(), read(&o.bytes).unwrap());
    let e = read(text.replace("4.1 0 8", "4.1 2 8").as_bytes()).unwrap_err();
    assert!(e.to_string().contains("file type 2"), "{e}");
    let o = Msh41::parse(&text).v41_binary(false);
    let k = o.bytes.windows(7).position(|w| w == b"4.1 1 8").unwrap();
    let mut four = o.bytes.clone();
    four[k + 6] = b'4';
    assert!(read(&four).unwrap_err().to_string().contains("data size 4"));
}

#[test]
fn v2_ascii_refs_and_skipped_types() {
    let head =
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n5 0 1 0\n7 0 0 1\n$EndNodes\n";
    let with = |elements: &str| {
        format!(
            "{head}$Elements\n{}\n{elements}$EndElements\n",
            elements.lines().count()
        )
    };
    let m = read(
        with("1 15 2 0 1 1\n2 1 2 0 1 1 2\n3 2 2 0 5 1 2 5\n4 2 1 9 2 5 7\n5 2 0 1 5 7\n6 3 2 1 1 1 2 5 7\n7 4 3 8 2 6 1 2 5 7\n8 6 2 1 1 1 2 5 7 1 2\n")
            .as_bytes(),
    )
    .unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [1, 2, 3], [0, 2, 3]]);
    assert_eq!(m.tri_refs, vec![5, 9, 0]);
    assert_eq!((m.tets, m.tet_refs), (vec![[0, 1, 2, 3]], vec![8]));
    let (_, lines) = parse_msh_located(with("1 4 2 8 2 1 2 5 7\n").as_bytes(), Path::new("a")).unwrap();
    assert_eq!(lines, vec![13]);

    let ok = with("1 4 2 8 2 1 2 5 7\n");
    assert!(read(ok.as_bytes()).is_ok());
    // (replaced, by, the error's variant and where)
    for (from, to, want) in [
        (
            "1 2 5 7\n",
            "1 2 5 6\n",
            "IndexOutOfRange { .. at: Line(13), index: 6",
        ),
        ("1 4 2", "1 99 2", "Syntax { .. at: Line(13)"),
        ("2 1 0 0", "2 1 nan 0", "NonFinite { .. at: Line(7)"),
        ("5 0 1 0", "1 0 1 0", "Syntax { .. at: Line(8)"),
        ("$Nodes\n4", "$Nodes\n5", "Syntax { .. at: Line(10)"),
    ] {
        let e = read(ok.replace(from, to).as_bytes()).unwrap_err();
        let got = format!("{e:?}").replace("path: \"f.msh\", ", ".. ");
        assert!(got.starts_with(want), "{to}: {got}");
    }
    read_err(&ok[..ok.len() - 20], |e| matches!(e, Error::Truncated { .. }));
    read_err(
        head,
        |e| matches!(e, Error::Truncated { at: Location::End, expected, .. } if expected.contains("$Elements")),
    );
}

#[test]
fn mutated_binary_files_never_panic() {
    let m = Msh41::parse(&ascii41(&crate::medit::tests::sample()));
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut rand = move |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    let mut refused = 0;
    for good in [m.v41_binary(false).bytes, m.v2_binary(true).bytes] {
        for _ in 0..1000 {
            let mut b = good.clone();
            for _ in 0..1 + rand(3) {
                let i = rand(b.len());
                match rand(3) {
                    0 => b[i] = [0, 1, 0xff, 0x7f, b'\n', b'$'][rand(6)],
                    1 => b[i] ^= 0x80,
                    _ => {
                        b.remove(i);
                    }
                }
            }
            refused += usize::from(read(&b).is_err());
        }
    }
    // Most single-byte changes land in coordinates and still read; many must not.
    assert!((200..2000).contains(&refused), "{refused} of 2000 refused");
}
