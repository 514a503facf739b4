//! Triangles of one OBJ or OFF polygon face on its own corners. A fan from
//! the first corner when it is valid (every fan triangle turns like the
//! polygon: exactly the polygons star-shaped from that corner, which keeps
//! non-planar quads as they always were); otherwise the polygon is
//! ear-clipped in its plane like a `.poly` facet. A fan alone folded
//! non-convex faces (an L-shaped end of a prism) over themselves, and the
//! surface check then reported intersecting triangles that are not in the
//! file.

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Result};

/// The triangles of the face `corners` (0-based, at least 3) read on
/// `line` of `path`; `base` numbers vertices in messages as the file does.
pub(crate) fn triangles(
    points: &[DVec3],
    corners: &[u32],
    path: &Path,
    format: &'static str,
    line: usize,
    base: i64,
) -> Result<Vec<[u32; 3]>> {
    let p = |v: u32| points[v as usize];
    let fan: Vec<[u32; 3]> = (1..corners.len() - 1)
        .map(|j| [corners[0], corners[j], corners[j + 1]])
        .collect();
    if corners.len() == 3 {
        return Ok(fan);
    }
    let o = p(corners[0]);
    let normal: DVec3 = (1..corners.len() - 1)
        .map(|j| (p(corners[j]) - o).cross(p(corners[j + 1]) - o))
        .sum();
    let turns = |t: &[u32; 3]| (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).dot(normal);
    if fan.iter().all(|t| turns(t) > 0.0) {
        return Ok(fan);
    }
    crate::poly::facet::triangulate(points, &[corners], &[], base).map_err(|d| Error::WrongFormat {
        path: path.to_path_buf(),
        format,
        why: format!(
            "line {line}: the face of {} corners cannot be triangulated ({})",
            corners.len(),
            d.what.replace("polygon 1", "the face")
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(xy: &[(f64, f64)]) -> Vec<DVec3> {
        xy.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect()
    }

    fn area(points: &[DVec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| points[v as usize]);
                (b - a).cross(c - a).z / 2.0
            })
            .sum()
    }

    #[test]
    fn convex_faces_keep_the_fan() {
        let q = pts(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
        let t = triangles(&q, &[0, 1, 2, 3], Path::new("q.obj"), "OBJ", 1, 1).unwrap();
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn non_convex_faces_are_ear_clipped() {
        // An L starting at a corner that does not see the whole polygon: its
        // fan has a triangle outside the L, turning the wrong way.
        let l = pts(&[
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
            (0.0, 0.0),
        ]);
        let t = triangles(&l, &[0, 1, 2, 3, 4, 5], Path::new("l.obj"), "OBJ", 1, 1).unwrap();
        assert_eq!(t.len(), 4);
        assert!((area(&l, &t) - 3.0).abs() < 1e-12, "{t:?}");
        for tri in &t {
            assert!(area(&l, &[*tri]) > 0.0, "{t:?}");
        }
    }

    #[test]
    fn self_intersecting_faces_name_the_line() {
        let bow = pts(&[(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)]);
        let e = triangles(&bow, &[0, 1, 2, 3], Path::new("b.off"), "OFF", 7, 0).unwrap_err();
        let m = e.to_string();
        assert!(
            m.starts_with("b.off: not a valid OFF file: line 7: the face of 4 corners"),
            "{m}"
        );
    }
}
