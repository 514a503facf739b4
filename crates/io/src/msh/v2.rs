//! Gmsh MSH 2.x ASCII reader (Gmsh reference manual, "MSH file format version 2 (Legacy)"):
//! `$Nodes` as a count and `id x y z` lines, `$Elements` as a count and
//! `id type ntags tag... node...` lines. The ref of an element is its first tag, the physical
//! one, as Gmsh takes it; when that is 0 (no physical group, as Gmsh writes with `SaveAll`) its
//! second tag, the elementary entity, as the 4.1 reader falls back to the entity tag.

use glam::DVec3;

use super::{ascii_element, ascii_sections, element_type, Builder, Seen};
use crate::error::Result;
use crate::text::Lexer;

/// The ref of a 2.x element from its `ntags` tags, each read by `next`.
pub(super) fn reference(ntags: usize, mut next: impl FnMut() -> Result<i32>) -> Result<i32> {
    let (mut physical, mut elementary) = (0, 0);
    for k in 0..ntags {
        let tag = next()?;
        match k {
            0 => physical = tag,
            1 => elementary = tag,
            _ => {}
        }
    }
    Ok(if physical != 0 { physical } else { elementary })
}

/// The sections of a 2.x ASCII file after `$MeshFormat`.
pub(super) fn read_ascii(lx: &mut Lexer<'_>, b: &mut Builder, seen: &mut Seen) -> Result<()> {
    let src_len = lx.src_len();
    ascii_sections(lx, |lx, name| {
        match name {
            "Nodes" => {
                seen.nodes = true;
                let n = lx.count("the number of nodes")?;
                b.mesh.points.reserve(crate::text::capacity(n, src_len));
                for _ in 0..n {
                    let t = lx.expect("a node number")?;
                    let tag = t.text.parse::<i64>().map_err(|_| lx.syntax(t, "a node number"))?;
                    if !b.tag(tag) {
                        return Err(lx.syntax(t, "a node number not used before"));
                    }
                    b.mesh
                        .points
                        .push(DVec3::new(lx.f64("x")?, lx.f64("y")?, lx.f64("z")?));
                }
            }
            "Elements" => {
                seen.elements = true;
                let mut nodes = Vec::new();
                for _ in 0..lx.count("the number of elements")? {
                    lx.int("an element number")?;
                    let ty = element_type(lx)?;
                    let ntags = lx.count("the number of tags")?;
                    let reference = reference(ntags, || lx.i32("a tag"))?;
                    ascii_element(lx, b, ty, reference, &mut nodes)?;
                }
            }
            _ => return Ok(false),
        }
        Ok(true)
    })
}
