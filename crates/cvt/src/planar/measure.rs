//! Measurements of a planar CVDT against the theory it should obey
//! (Du–Wang 2003 §3.6): Gersho's conjecture, proved in the plane, says the
//! cells of a CVT become regular hexagons, so interior generators have six
//! Delaunay neighbours and triangles are near-equilateral; the equidistribution
//! of cost `ρ h⁴ ≈ const` gives a spacing `h ∝ ρ^(-1/4)` (the 2D counterpart
//! of `ρ = H^-5` in 3D, §4.1).
//!
//! "Interior" means at least `margin` from the boundary: a generator whose
//! distance to the domain boundary is `>= margin`, and a triangle whose three
//! vertices are all interior.

use glam::DVec2;

use super::{Density, Domain, PlanarCvt};

/// Hexagon count and angles away from the boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InteriorQuality {
    /// Generators at least `margin` from the boundary.
    pub interior_generators: usize,
    /// Of those, how many have exactly 6 Delaunay neighbours.
    pub hexagons: usize,
    /// `hexagons / interior_generators` (0 when there are none).
    pub hexagon_fraction: f64,
    /// Triangles with all three vertices interior.
    pub interior_triangles: usize,
    /// Smallest angle of those triangles, degrees (180 when there are none).
    pub min_angle_deg: f64,
    /// Largest angle of those triangles, degrees (0 when there are none).
    pub max_angle_deg: f64,
}

fn angles_deg(a: DVec2, b: DVec2, c: DVec2) -> [f64; 3] {
    let ang = |p: DVec2, q: DVec2, r: DVec2| (q - p).angle_to(r - p).abs().to_degrees();
    [ang(a, b, c), ang(b, c, a), ang(c, a, b)]
}

fn degrees(cvt: &PlanarCvt) -> Vec<u32> {
    let mut deg = vec![0u32; cvt.generators().len()];
    for [a, b] in cvt.edges() {
        deg[a as usize] += 1;
        deg[b as usize] += 1;
    }
    deg
}

/// Hexagon fraction and angle range of the generators and triangles at least
/// `margin` from the boundary.
pub fn interior_quality(cvt: &PlanarCvt, domain: &Domain, margin: f64) -> InteriorQuality {
    let z = cvt.generators();
    let inside: Vec<bool> = z
        .iter()
        .map(|&p| domain.distance_to_boundary(p) >= margin)
        .collect();
    let deg = degrees(cvt);
    let interior_generators = inside.iter().filter(|&&b| b).count();
    let hexagons = (0..z.len()).filter(|&i| inside[i] && deg[i] == 6).count();
    let mut q = InteriorQuality {
        interior_generators,
        hexagons,
        hexagon_fraction: if interior_generators > 0 {
            hexagons as f64 / interior_generators as f64
        } else {
            0.0
        },
        interior_triangles: 0,
        min_angle_deg: 180.0,
        max_angle_deg: 0.0,
    };
    for t in cvt.triangles() {
        if t.iter().all(|&v| inside[v as usize]) {
            q.interior_triangles += 1;
            for a in angles_deg(z[t[0] as usize], z[t[1] as usize], z[t[2] as usize]) {
                q.min_angle_deg = q.min_angle_deg.min(a);
                q.max_angle_deg = q.max_angle_deg.max(a);
            }
        }
    }
    q
}

/// How well the local spacing follows `ρ^(-1/4)`.
///
/// For every generator at least `margin` from the boundary, `l_i` is the mean
/// length of its Delaunay edges and `s_i = l_i ρ(z_i)^(1/4)`, which the law
/// says is constant; `C` is the mean of the `s_i` and `e_i = s_i / C - 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equidistribution {
    /// Generators measured.
    pub samples: usize,
    /// `max |e_i|`.
    pub max_rel_error: f64,
    /// `(mean e_i²)^(1/2)`.
    pub rms_rel_error: f64,
    /// The generators are put in 8 bins of equal width in `log ρ`; the largest
    /// `|mean of s_i in a bin / C - 1|` over non-empty bins.
    pub binned_max_rel_error: f64,
    /// Range of `ρ` over the measured generators, `max / min`.
    pub density_ratio: f64,
}

/// Measures the spacing law `h ∝ ρ^(-1/4)` away from the boundary.
pub fn equidistribution<D: Density + ?Sized>(
    cvt: &PlanarCvt,
    domain: &Domain,
    density: &D,
    margin: f64,
) -> Equidistribution {
    let z = cvt.generators();
    let mut sum = vec![0.0; z.len()];
    let mut cnt = vec![0u32; z.len()];
    for [a, b] in cvt.edges() {
        let l = z[a as usize].distance(z[b as usize]);
        for v in [a as usize, b as usize] {
            sum[v] += l;
            cnt[v] += 1;
        }
    }
    let mut s = Vec::new();
    let mut logr = Vec::new();
    for i in 0..z.len() {
        if cnt[i] > 0 && domain.distance_to_boundary(z[i]) >= margin {
            let r = density.rho(z[i]);
            s.push(sum[i] / cnt[i] as f64 * r.powf(0.25));
            logr.push(r.ln());
        }
    }
    let mut out = Equidistribution {
        samples: s.len(),
        max_rel_error: 0.0,
        rms_rel_error: 0.0,
        binned_max_rel_error: 0.0,
        density_ratio: 1.0,
    };
    if s.is_empty() {
        return out;
    }
    let c = s.iter().sum::<f64>() / s.len() as f64;
    let (lo, hi) = logr
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    out.density_ratio = (hi - lo).exp();
    const BINS: usize = 8;
    let mut bin_sum = [0.0; BINS];
    let mut bin_cnt = [0usize; BINS];
    let mut sq = 0.0;
    for (k, &si) in s.iter().enumerate() {
        let e = si / c - 1.0;
        out.max_rel_error = out.max_rel_error.max(e.abs());
        sq += e * e;
        let b = if hi > lo {
            (((logr[k] - lo) / (hi - lo) * BINS as f64) as usize).min(BINS - 1)
        } else {
            0
        };
        bin_sum[b] += si;
        bin_cnt[b] += 1;
    }
    out.rms_rel_error = (sq / s.len() as f64).sqrt();
    for b in 0..BINS {
        if bin_cnt[b] > 0 {
            let e = (bin_sum[b] / bin_cnt[b] as f64 / c - 1.0).abs();
            out.binned_max_rel_error = out.binned_max_rel_error.max(e);
        }
    }
    out
}
