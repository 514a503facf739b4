//! The sizing fields of the three examples of Du–Wang 2003 (§6), as RON
//! [`Field`](crate::Field) descriptions, transcribed exactly from the
//! formulas in `fixtures/paper{1,2,3}_*.json`. The tests below compare them
//! with the formulas written out by hand.

/// Paper case 1, the unit cube graded from the edge `x = y = 0`:
/// `min(0.12, 0.019 + 0.19 sqrt(x² + y²))`.
pub const PAPER1_CUBE: &str = r#"Ramp(
    from: Line(point: (0.0, 0.0, 0.0), direction: (0.0, 0.0, 1.0)),
    h_min: 0.019,
    slope: 0.19,
    h_max: 0.12,
)"#;

/// Paper case 2, three fused tubes: `0.082 (0.85 + 0.3 min(|p|, 1))`.
pub const PAPER2_CYLINDERS: &str = r#"Scale(0.082, Ramp(
    from: Point((0.0, 0.0, 0.0)),
    h_min: 0.85,
    slope: 0.3,
    d_max: 1.0,
))"#;

/// Paper case 3, nine spherical inclusions of radius 0.08 (centre and the
/// eight points `(0.25 | 0.75)³`):
/// `min(0.1, 0.02 + 0.9 min_i | |p - c_i| - 0.08 |)`.
pub const PAPER3_INCLUSIONS: &str = r#"Ramp(
    from: Union([
        Sphere(centre: (0.5, 0.5, 0.5), radius: 0.08),
        Sphere(centre: (0.25, 0.25, 0.25), radius: 0.08),
        Sphere(centre: (0.25, 0.25, 0.75), radius: 0.08),
        Sphere(centre: (0.25, 0.75, 0.25), radius: 0.08),
        Sphere(centre: (0.25, 0.75, 0.75), radius: 0.08),
        Sphere(centre: (0.75, 0.25, 0.25), radius: 0.08),
        Sphere(centre: (0.75, 0.25, 0.75), radius: 0.08),
        Sphere(centre: (0.75, 0.75, 0.25), radius: 0.08),
        Sphere(centre: (0.75, 0.75, 0.75), radius: 0.08),
    ]),
    h_min: 0.02,
    slope: 0.9,
    h_max: 0.1,
)"#;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Field, SizingSpec};
    use glam::DVec3;

    fn paper1(p: DVec3) -> f64 {
        let (x, y) = (p.x, p.y);
        0.12f64.min(0.019 + 0.19 * (x * x + y * y).sqrt())
    }

    fn paper2(p: DVec3) -> f64 {
        let (x, y, z) = (p.x, p.y, p.z);
        0.082 * (0.85 + 0.3 * (x * x + y * y + z * z).sqrt().min(1.0))
    }

    fn paper3(p: DVec3) -> f64 {
        let (x, y, z) = (p.x, p.y, p.z);
        let s = |cx: f64, cy: f64, cz: f64| {
            (((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz)).sqrt() - 0.08).abs()
        };
        let mut d = s(0.5, 0.5, 0.5);
        for cx in [0.25, 0.75] {
            for cy in [0.25, 0.75] {
                for cz in [0.25, 0.75] {
                    d = d.min(s(cx, cy, cz));
                }
            }
        }
        0.1f64.min(0.02 + 0.9 * d)
    }

    fn check(ron_text: &str, formula: fn(DVec3) -> f64, lo: f64, hi: f64, seed: u64) {
        let f = Field::from_ron(ron_text).unwrap();
        let mut s = seed;
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut lowest, mut highest) = (f64::INFINITY, 0.0f64);
        for _ in 0..20_000 {
            let p = DVec3::new(r(), r(), r()) * (hi - lo) + DVec3::splat(lo);
            let (want, got) = (formula(p), f.eval(p));
            // Same operations in the same order: bit-for-bit equal.
            assert_eq!(got, want, "at {p}");
            lowest = lowest.min(got);
            highest = highest.max(got);
        }
        // The samples reach both ends of the range (the formulas' caps).
        assert!(highest > lowest * 1.2, "{lowest} .. {highest}");
        // Wrapped as a case-file spec it is the same field.
        let spec = SizingSpec::from_ron(&format!("Analytic({ron_text})")).unwrap();
        assert_eq!(spec, SizingSpec::Analytic(f));
    }

    #[test]
    fn paper1_matches_its_formula() {
        check(PAPER1_CUBE, paper1, -0.2, 1.2, 1);
        let f = Field::from_ron(PAPER1_CUBE).unwrap();
        assert_eq!(f.eval(DVec3::new(0.0, 0.0, 0.4)), 0.019);
        assert_eq!(f.eval(DVec3::new(1.0, 1.0, 0.4)), 0.12);
    }

    #[test]
    fn paper2_matches_its_formula() {
        check(PAPER2_CYLINDERS, paper2, -1.3, 1.3, 2);
        let f = Field::from_ron(PAPER2_CYLINDERS).unwrap();
        assert!((f.eval(DVec3::ZERO) - 0.0697).abs() < 1e-15);
        assert!((f.eval(DVec3::new(0.0, 2.0, 0.0)) - 0.0943).abs() < 1e-15);
    }

    #[test]
    fn paper3_matches_its_formula() {
        check(PAPER3_INCLUSIONS, paper3, -0.1, 1.1, 3);
        let f = Field::from_ron(PAPER3_INCLUSIONS).unwrap();
        assert!((f.eval(DVec3::new(0.33, 0.25, 0.25)) - 0.02).abs() < 1e-15);
        assert_eq!(f.eval(DVec3::new(0.0, 0.5, 0.0)), 0.1);
    }

    /// Vertices of a Medit `.mesh` and values of its `.sol`, read plainly.
    fn fixture(name: &str) -> (Vec<DVec3>, Vec<f64>) {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/");
        let mesh = std::fs::read_to_string(format!("{dir}{name}.mesh")).unwrap();
        let sol = std::fs::read_to_string(format!("{dir}{name}.sol")).unwrap();
        let after = |text: &str, key: &str| -> Vec<f64> {
            let mut it = text.split_whitespace().skip_while(|w| *w != key).skip(1);
            let n: usize = it.next().unwrap().parse().unwrap();
            let per = if key == "Vertices" { 4 } else { 1 };
            let skip = if key == "Vertices" { 0 } else { 2 }; // "1 1": one scalar
            it.skip(skip).take(n * per).map(|w| w.parse().unwrap()).collect()
        };
        let xyz = after(&mesh, "Vertices");
        let pts = xyz.chunks(4).map(|c| DVec3::new(c[0], c[1], c[2])).collect();
        (pts, after(&sol, "SolAtVertices"))
    }

    #[test]
    fn fixture_sizes_are_these_fields_at_the_surface_vertices() {
        for (name, text) in [
            ("paper1_cube", PAPER1_CUBE),
            ("paper2_cylinders", PAPER2_CYLINDERS),
            ("paper3_inclusions", PAPER3_INCLUSIONS),
        ] {
            let (pts, sol) = fixture(name);
            assert_eq!(pts.len(), sol.len(), "{name}");
            let f = Field::from_ron(text).unwrap();
            for (p, h) in pts.iter().zip(&sol) {
                // The .sol files are written with limited precision.
                let e = (f.eval(*p) - h).abs();
                assert!(e <= 1e-6 * h, "{name} at {p}: {} vs {h}", f.eval(*p));
            }
        }
    }

    #[test]
    fn crate_docs_show_these_exact_texts() {
        let lib = include_str!("lib.rs");
        let doc: String = lib
            .lines()
            .filter_map(|l| l.strip_prefix("//! ").or(l.strip_prefix("//!")))
            .collect::<Vec<_>>()
            .join("\n");
        for text in [PAPER1_CUBE, PAPER2_CYLINDERS, PAPER3_INCLUSIONS] {
            assert!(doc.contains(text), "crate docs lack:\n{text}");
        }
    }
}
