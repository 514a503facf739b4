//! `cargo xtask fig1`: the planar CVDTs of Du–Wang 2003 Figure 1 (§3.3) —
//! Lloyd's iteration with boundary projection (§3.4, approach 2) in the unit
//! square, once under a uniform density and once under a density with a 100:1
//! range concentrated along a circle — written as hand-made SVG to
//! `docs/fig1-uniform.svg` and `docs/fig1-nonuniform.svg` (Delaunay
//! triangulation over the clipped Voronoi cells), with the figures the tests
//! check printed beside them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cvdt_cvt::planar::{
    equidistribution, interior_quality, lloyd, random_generators, voronoi_cells, BoundaryMode, Density,
    Domain, LloydConfig, PlanarCvt, Uniform,
};
use glam::DVec2;

/// `1 + 99 exp(-(d / 0.1)²)` with `d` the distance to the circle of radius 0.3
/// about the centre: 100 on the circle, 1 far from it.
fn ring(p: DVec2) -> f64 {
    let d = (p.distance(DVec2::splat(0.5)) - 0.3).abs();
    1.0 + 99.0 * (-(d / 0.1).powi(2)).exp()
}

pub(crate) fn run() -> Result<()> {
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs");
    std::fs::create_dir_all(&docs).context("creating docs/")?;
    let domain = Domain::unit_square();
    one(
        &docs.join("fig1-uniform.svg"),
        &domain,
        &Uniform,
        500,
        1,
        "uniform density",
    )?;
    one(
        &docs.join("fig1-nonuniform.svg"),
        &domain,
        &ring,
        1000,
        2,
        "rho = 1 + 99 exp(-(d/0.1)^2), d = distance to circle r = 0.3",
    )?;
    Ok(())
}

fn one<D: Density>(
    path: &PathBuf,
    domain: &Domain,
    density: &D,
    n: usize,
    seed: u64,
    title: &str,
) -> Result<()> {
    let z0 = random_generators(domain, density, n, seed)?;
    let config = LloydConfig {
        max_iters: 400,
        tol: 1e-8,
        boundary: BoundaryMode::Project,
    };
    let start = std::time::Instant::now();
    let cvt = lloyd(&z0, domain, density, &config)?;
    let seconds = start.elapsed().as_secs_f64();
    let h = (domain.area() / cvt.generators().len() as f64).sqrt();
    let q = interior_quality(&cvt, domain, 2.0 * h);
    let e = equidistribution(&cvt, domain, density, 2.0 * h);
    let first = cvt.records()[0];
    let last = *cvt.records().last().expect("at least one record");
    let summary = format!(
        "{} generators, {} Lloyd moves ({:.2} s), F {:.4e} -> {:.4e}, D/(n h^2) = {:.1e}; \
         interior (>= 2h from the boundary): {:.1}% hexagons ({}/{}), angles {:.1}-{:.1} deg; \
         spacing vs rho^-1/4: max {:.1}%, rms {:.1}%, binned {:.1}%",
        cvt.generators().len(),
        cvt.iterations(),
        seconds,
        first.energy,
        last.energy,
        last.displacement,
        100.0 * q.hexagon_fraction,
        q.hexagons,
        q.interior_generators,
        q.min_angle_deg,
        q.max_angle_deg,
        100.0 * e.max_rel_error,
        100.0 * e.rms_rel_error,
        100.0 * e.binned_max_rel_error,
    );
    let cells = voronoi_cells(cvt.generators(), domain)?;
    std::fs::write(path, svg(domain, &cvt, &cells, title, &summary))
        .with_context(|| format!("writing {}", path.display()))?;
    println!("{}: {summary}", path.display());
    Ok(())
}

fn svg(domain: &Domain, cvt: &PlanarCvt, cells: &[Vec<DVec2>], title: &str, summary: &str) -> String {
    const SIZE: f64 = 760.0;
    const PAD: f64 = 20.0;
    const TEXT: f64 = 56.0;
    let (lo, hi) = domain.bounding_box();
    let scale = SIZE / (hi - lo).max_element();
    let map = |p: DVec2| {
        let q = (p - lo) * scale;
        (PAD + q.x, PAD + TEXT + SIZE - q.y)
    };
    let poly = |pts: &[DVec2]| {
        pts.iter()
            .map(|&p| {
                let (x, y) = map(p);
                format!("{x:.2},{y:.2}")
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let (w, hgt) = (SIZE + 2.0 * PAD, SIZE + 2.0 * PAD + TEXT);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{hgt}" viewBox="0 0 {w} {hgt}">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{PAD}" y="22" font-family="sans-serif" font-size="14">CVDT (Du-Wang 2003 Fig. 1, boundary projection): {}</text>"#,
        escape(title)
    );
    // The summary is long; split it at the semicolons over two lines.
    let (a, b) = summary.split_once("; interior").unwrap_or((summary, ""));
    let _ = writeln!(
        s,
        r#"<text x="{PAD}" y="40" font-family="sans-serif" font-size="10">{}</text>"#,
        escape(a)
    );
    let _ = writeln!(
        s,
        r#"<text x="{PAD}" y="54" font-family="sans-serif" font-size="10">interior{}</text>"#,
        escape(b)
    );
    let _ = writeln!(s, r##"<g fill="#eef3fb" stroke="#8fb0e0" stroke-width="0.6">"##);
    for c in cells {
        let _ = writeln!(s, r#"<polygon points="{}"/>"#, poly(c));
    }
    let _ = writeln!(s, "</g>");
    let z = cvt.generators();
    let _ = writeln!(s, r##"<g stroke="#202020" stroke-width="0.7">"##);
    for [a, b] in cvt.edges() {
        let (x1, y1) = map(z[a as usize]);
        let (x2, y2) = map(z[b as usize]);
        let _ = writeln!(
            s,
            r#"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}"/>"#
        );
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        r#"<polygon points="{}" fill="none" stroke="black" stroke-width="1.5"/>"#,
        poly(domain.vertices())
    );
    let _ = writeln!(s, r##"<g fill="#c0392b">"##);
    for (i, &p) in z.iter().enumerate() {
        if !cvt.movable()[i] || domain.distance_to_boundary(p) < 1e-12 {
            let (x, y) = map(p);
            let _ = writeln!(s, r#"<circle cx="{x:.2}" cy="{y:.2}" r="2"/>"#);
        }
    }
    let _ = writeln!(s, "</g>\n</svg>");
    s
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
