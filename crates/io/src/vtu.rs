//! VTK XML `.vtu` writer (VTK file formats, "UnstructuredGrid"): tetrahedra (cell type 10), or
//! triangles (type 5) for a mesh without tets; a `region` cell array from the refs plus the
//! caller's named cell and point arrays; all arrays in one raw appended block, little-endian,
//! each preceded by a UInt64 byte count (`header_type="UInt64"`).

use std::borrow::Cow;
use std::io::{self, Write};
use std::path::Path;

use crate::error::Result;
use crate::{Fields, Values, VolumeMesh};

/// Plain numbers stored little-endian in the appended block.
trait Le: bytemuck::Pod {
    const VTK: &'static str;
    fn to_le(self) -> Self;
}

impl Le for f64 {
    const VTK: &'static str = "Float64";
    fn to_le(self) -> Self {
        f64::from_bits(self.to_bits().to_le())
    }
}
impl Le for i64 {
    const VTK: &'static str = "Int64";
    fn to_le(self) -> Self {
        i64::to_le(self)
    }
}
impl Le for i32 {
    const VTK: &'static str = "Int32";
    fn to_le(self) -> Self {
        i32::to_le(self)
    }
}
impl Le for u8 {
    const VTK: &'static str = "UInt8";
    fn to_le(self) -> Self {
        self
    }
}

/// One appended array: its XML attributes and its little-endian bytes.
struct Block<'a> {
    vtk_type: &'static str,
    name: String,
    components: usize,
    bytes: Cow<'a, [u8]>,
}

fn block<'a, T: Le>(name: &str, components: usize, data: Cow<'a, [T]>) -> Block<'a> {
    let bytes = if cfg!(target_endian = "little") {
        match data {
            Cow::Borrowed(d) => Cow::Borrowed(bytemuck::cast_slice(d)),
            Cow::Owned(d) => Cow::Owned(bytemuck::cast_slice(&d).to_vec()),
        }
    } else {
        let swapped: Vec<T> = data.iter().map(|x| x.to_le()).collect();
        Cow::Owned(bytemuck::cast_slice(&swapped).to_vec())
    };
    Block {
        vtk_type: T::VTK,
        name: name.to_string(),
        components,
        bytes,
    }
}

fn field_block<'a>(name: &str, v: Values<'a>) -> Block<'a> {
    match v {
        Values::F64(d) => block(name, 1, Cow::Borrowed(d)),
        Values::I32(d) => block(name, 1, Cow::Borrowed(d)),
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes a `.vtu` file atomically. Each cell field must have one value per tet (per triangle
/// when the mesh has no tets), each point field one per point.
pub fn write_vtu(path: &Path, mesh: &VolumeMesh, fields: &Fields<'_>) -> Result<()> {
    crate::invalid(path, mesh.validate())?;
    let n_cells = if mesh.tets.is_empty() {
        mesh.triangles.len()
    } else {
        mesh.tets.len()
    };
    crate::check_fields(path, fields.cells, n_cells, "cell")?;
    crate::check_fields(path, fields.points, mesh.points.len(), "point")?;
    crate::atomic::write_atomic(path, |w| write_vtu_to(w, mesh, fields))
}

/// Writes `.vtu` bytes (inputs as [`write_vtu`] checks them).
pub fn write_vtu_to(w: &mut dyn Write, mesh: &VolumeMesh, fields: &Fields<'_>) -> io::Result<()> {
    let tets = !mesh.tets.is_empty();
    let (conn, per, vtk_type, refs): (Vec<i64>, usize, u8, &[i32]) = if tets {
        (
            mesh.tets.iter().flatten().map(|&v| v as i64).collect(),
            4,
            10,
            &mesh.tet_refs,
        )
    } else {
        (
            mesh.triangles.iter().flatten().map(|&v| v as i64).collect(),
            3,
            5,
            &mesh.tri_refs,
        )
    };
    let n_cells = conn.len() / per;
    let coords: Vec<f64> = mesh.points.iter().flat_map(|p| p.to_array()).collect();
    let offsets: Vec<i64> = (1..=n_cells as i64).map(|i| i * per as i64).collect();
    let points = [block("Points", 3, Cow::Owned(coords))];
    let cells = [
        block("connectivity", 1, Cow::Owned(conn)),
        block("offsets", 1, Cow::Owned(offsets)),
        block("types", 1, Cow::Owned(vec![vtk_type; n_cells])),
    ];
    let mut cell_data = vec![block("region", 1, Cow::Borrowed(refs))];
    cell_data.extend(fields.cells.iter().map(|f| field_block(f.name, f.values)));
    let point_data: Vec<Block<'_>> = fields
        .points
        .iter()
        .map(|f| field_block(f.name, f.values))
        .collect();

    let mut offset = 0u64;
    let mut xml = String::new();
    let mut arrays = |xml: &mut String, blocks: &[Block<'_>], indent: &str| {
        for b in blocks {
            xml.push_str(&format!(
                "{indent}<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" \
                 offset=\"{offset}\"/>\n",
                b.vtk_type,
                escape(&b.name),
                b.components
            ));
            offset += 8 + b.bytes.len() as u64;
        }
    };
    xml.push_str(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n",
    );
    xml.push_str(&format!(
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{n_cells}\">\n",
        mesh.points.len()
    ));
    xml.push_str("      <Points>\n");
    arrays(&mut xml, &points, "        ");
    xml.push_str("      </Points>\n      <Cells>\n");
    arrays(&mut xml, &cells, "        ");
    xml.push_str("      </Cells>\n      <CellData Scalars=\"region\">\n");
    arrays(&mut xml, &cell_data, "        ");
    xml.push_str("      </CellData>\n      <PointData>\n");
    arrays(&mut xml, &point_data, "        ");
    xml.push_str(
        "      </PointData>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _",
    );
    w.write_all(xml.as_bytes())?;
    for b in points.iter().chain(&cells).chain(&cell_data).chain(&point_data) {
        w.write_all(&(b.bytes.len() as u64).to_le_bytes())?;
        w.write_all(&b.bytes)?;
    }
    w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Error, Field};

    /// Attribute `key="value"` of an XML tag.
    fn attr<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
        let start = tag.find(&format!(" {key}=\""))? + key.len() + 3;
        let len = tag.get(start..)?.find('"')?;
        tag.get(start..start + len)
    }

    /// Name, type, components and offset of one DataArray.
    type Array = (String, String, usize, usize);

    /// Every DataArray, and the appended bytes after `_`.
    fn parse(bytes: &[u8]) -> (Vec<Array>, Vec<u8>) {
        let marker = b"<AppendedData encoding=\"raw\">";
        let start = bytes.windows(marker.len()).position(|w| w == marker).unwrap();
        let us = start + bytes[start..].iter().position(|&b| b == b'_').unwrap();
        let head = std::str::from_utf8(&bytes[..us]).unwrap();
        assert!(head.starts_with("<?xml"));
        assert!(head.contains("header_type=\"UInt64\"") && head.contains("byte_order=\"LittleEndian\""));
        let arrays = head
            .split("<DataArray")
            .skip(1)
            .map(|t| {
                let tag = &t[..t.find("/>").unwrap()];
                assert_eq!(attr(tag, "format"), Some("appended"));
                (
                    attr(tag, "Name").unwrap().to_string(),
                    attr(tag, "type").unwrap().to_string(),
                    attr(tag, "NumberOfComponents").unwrap().parse().unwrap(),
                    attr(tag, "offset").unwrap().parse().unwrap(),
                )
            })
            .collect();
        let tail = b"\n  </AppendedData>\n</VTKFile>\n";
        assert!(bytes.ends_with(tail));
        (arrays, bytes[us + 1..bytes.len() - tail.len()].to_vec())
    }

    fn size_of(ty: &str) -> usize {
        match ty {
            "Float64" | "Int64" => 8,
            "Int32" => 4,
            "UInt8" => 1,
            _ => panic!("type {ty}"),
        }
    }

    #[test]
    fn appended_offsets_and_sizes_match() {
        let m = crate::medit::tests::sample();
        let q = [0.5, 0.25];
        let h: Vec<f64> = (0..m.points.len()).map(|i| i as f64).collect();
        let cells = [Field {
            name: "quality",
            values: Values::F64(&q),
        }];
        let points = [Field {
            name: "H",
            values: Values::F64(&h),
        }];
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.vtu");
        write_vtu(
            &p,
            &m,
            &Fields {
                cells: &cells,
                points: &points,
            },
        )
        .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let head = String::from_utf8_lossy(&bytes[..200]).to_string();
        assert!(
            head.contains("NumberOfPoints=\"5\" NumberOfCells=\"2\""),
            "{head}"
        );
        let (arrays, data) = parse(&bytes);
        let names: Vec<&str> = arrays.iter().map(|a| a.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "Points",
                "connectivity",
                "offsets",
                "types",
                "region",
                "quality",
                "H"
            ]
        );
        let expect_len = [5, 8, 2, 2, 2, 2, 5];
        let mut next = 0;
        for (&(ref name, ref ty, comps, offset), n) in arrays.iter().zip(expect_len) {
            assert_eq!(offset, next, "{name}");
            let len = u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
            assert_eq!(len, n * comps * size_of(ty), "{name}");
            next = offset + 8 + len;
        }
        assert_eq!(next, data.len());
        let block = |i: usize| &data[arrays[i].3 + 8..];
        let x: Vec<f64> = block(0)
            .chunks(8)
            .take(15)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(x[9], 0.1);
        assert_eq!(x[10], 1.0 / 3.0);
        let conn: Vec<i64> = block(1)
            .chunks(8)
            .take(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(conn, [0, 1, 2, 3, 1, 0, 2, 4]);
        assert_eq!(&block(3)[..2], &[10, 10]);
        let region: Vec<i32> = block(4)
            .chunks(4)
            .take(2)
            .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(region, [1, 7]);
    }

    #[test]
    fn surface_mesh_writes_triangles() {
        let m = VolumeMesh {
            tets: vec![],
            tet_refs: vec![],
            ..crate::medit::tests::sample()
        };
        let mut bytes = Vec::new();
        write_vtu_to(&mut bytes, &m, &Fields::default()).unwrap();
        let (arrays, data) = parse(&bytes);
        let types = &data[arrays[3].3 + 8..arrays[3].3 + 12];
        assert_eq!(types, &[5, 5, 5, 5]);
    }

    #[test]
    fn wrong_field_length_writes_nothing() {
        let m = crate::medit::tests::sample();
        let q = [0.5];
        let cells = [Field {
            name: "quality",
            values: Values::F64(&q),
        }];
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.vtu");
        let r = write_vtu(
            &p,
            &m,
            &Fields {
                cells: &cells,
                points: &[],
            },
        );
        assert!(matches!(r, Err(Error::InvalidData { .. })));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
