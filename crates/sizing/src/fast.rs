//! Faster evaluation of analytic fields, bit for bit equal to
//! [`Field::eval`]: a ramp by the distance to a union of many spheres or
//! points (the inclusions of a composite, refinement points) looks up the
//! few parts that can matter at `p` in a grid instead of measuring every
//! part.
//!
//! A ramp `H = min(h_max, h_min + slope min(d, d_max))` stops growing at a
//! *saturation distance* `S`: for every `d >= S` it gives `H(∞)` exactly, in
//! floating point too, since `+`, `*` and `min` by constants are monotone
//! under rounding. So only the parts that may come nearer than `S` change
//! `H`: the candidates of a grid cell are the parts whose lower bound of
//! the distance over the (slightly enlarged) cell is below `S` plus a
//! margin far above the rounding of any distance computation. The minimum
//! over the candidates is then the minimum over all parts whenever that is
//! below `S`, and at least `S` otherwise; either way `H` is the same value.
//! Points outside the grid, and NaN points, take the plain loop.
//!
//! Parts other than spheres and points are candidates everywhere (at most
//! eight of them); each sphere or point is tested only in the cells of its
//! reach, and a grid of more than 4M (cell, part) entries is not built
//! (the plain loop is then used).

use crate::field::{Field, Primitive};
use glam::DVec3;

/// Parts in a union below which the plain loop is as fast.
const MIN_PARTS: usize = 4;
/// Most grid cells along an axis.
const MAX_DIM: usize = 48;
/// Most parts other than spheres and points (candidates in every cell).
const MAX_ALWAYS: usize = 8;
/// Most (cell, part) entries of a grid: beyond it (thousands of parts, or
/// reaches spanning the whole grid) the plain loop is used.
const MAX_PAIRS: usize = 1 << 22;

/// A field prepared for fast evaluation (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) enum Compiled {
    /// Evaluated by [`Field::eval`].
    Plain(Field),
    /// A ramp by the distance to a union, through a candidate grid.
    RampUnion(Box<RampUnion>),
    /// [`Field::Min`].
    Min(Vec<Compiled>),
    /// [`Field::Max`].
    Max(Vec<Compiled>),
    /// [`Field::Scale`].
    Scale(f64, Box<Compiled>),
    /// [`Field::Affine`].
    Affine {
        scale: f64,
        offset: f64,
        field: Box<Compiled>,
    },
}

impl Compiled {
    /// Prepare `field`; subtrees without a large union stay plain.
    pub(crate) fn new(field: &Field) -> Compiled {
        if !has_large_union(field) {
            return Compiled::Plain(field.clone());
        }
        match field {
            Field::Ramp {
                from: Primitive::Union(parts),
                h_min,
                slope,
                h_max,
                d_max,
            } => match RampUnion::new(parts, *h_min, *slope, *h_max, *d_max) {
                Some(r) => Compiled::RampUnion(Box::new(r)),
                None => Compiled::Plain(field.clone()),
            },
            Field::Min(fs) => Compiled::Min(fs.iter().map(Compiled::new).collect()),
            Field::Max(fs) => Compiled::Max(fs.iter().map(Compiled::new).collect()),
            Field::Scale(k, f) => Compiled::Scale(*k, Box::new(Compiled::new(f))),
            Field::Affine { scale, offset, field } => Compiled::Affine {
                scale: *scale,
                offset: *offset,
                field: Box::new(Compiled::new(field)),
            },
            _ => Compiled::Plain(field.clone()),
        }
    }

    /// `H(p)`, equal to [`Field::eval`] of the field it was made from.
    pub(crate) fn eval(&self, p: DVec3) -> f64 {
        match self {
            Compiled::Plain(f) => f.eval(p),
            Compiled::RampUnion(r) => r.eval(p),
            Compiled::Min(fs) => fs.iter().map(|f| f.eval(p)).fold(f64::INFINITY, f64::min),
            Compiled::Max(fs) => fs.iter().map(|f| f.eval(p)).fold(f64::NEG_INFINITY, f64::max),
            Compiled::Scale(k, f) => k * f.eval(p),
            Compiled::Affine { scale, offset, field } => scale * field.eval(p) + offset,
        }
    }

    /// Number of ramps evaluated through a grid (for tests).
    #[cfg(test)]
    pub(crate) fn grids(&self) -> usize {
        match self {
            Compiled::Plain(_) => 0,
            Compiled::RampUnion(_) => 1,
            Compiled::Min(fs) | Compiled::Max(fs) => fs.iter().map(Compiled::grids).sum(),
            Compiled::Scale(_, f) | Compiled::Affine { field: f, .. } => f.grids(),
        }
    }
}

/// Whether `field` holds a ramp by a union of at least [`MIN_PARTS`] parts.
fn has_large_union(field: &Field) -> bool {
    match field {
        Field::Ramp {
            from: Primitive::Union(parts),
            ..
        } => parts.len() >= MIN_PARTS,
        Field::Min(fs) | Field::Max(fs) => fs.iter().any(has_large_union),
        Field::Scale(_, f) | Field::Affine { field: f, .. } => has_large_union(f),
        _ => false,
    }
}

/// A ramp by the distance to a union of parts, with a grid of candidates.
#[derive(Clone, Debug)]
pub(crate) struct RampUnion {
    h_min: f64,
    slope: f64,
    h_max: f64,
    d_max: f64,
    /// Every part, in the union's order (the plain loop).
    parts: Vec<Primitive>,
    /// Lower grid corner.
    lo: DVec3,
    inv_cell: f64,
    dims: [usize; 3],
    /// `dims` as floating point.
    top: DVec3,
    /// Candidates of cell `c`: `items[start[c]..start[c + 1]]`, indices
    /// into `parts`, increasing.
    start: Vec<u32>,
    items: Vec<u32>,
}

/// `(centre, radius)` of a sphere or point part.
fn ball(part: &Primitive) -> Option<(DVec3, f64)> {
    match part {
        Primitive::Sphere { centre, radius } => Some((DVec3::from_array(*centre), *radius)),
        Primitive::Point(c) => Some((DVec3::from_array(*c), 0.0)),
        _ => None,
    }
}

/// The ramp's value at distance `d`, as [`Field::eval`] computes it.
#[inline]
fn ramp(h_min: f64, slope: f64, h_max: f64, d_max: f64, d: f64) -> f64 {
    h_max.min(h_min + slope * d.min(d_max))
}

/// The smallest distance `S` found from which the ramp gives `H(∞)`
/// exactly, or `None` when it never saturates.
fn saturation(h_min: f64, slope: f64, h_max: f64, d_max: f64) -> Option<f64> {
    let far = ramp(h_min, slope, h_max, d_max, f64::INFINITY);
    // Growth stopped by d_max: min(d, d_max) is d_max itself for d >= d_max.
    let by_d_max = d_max.is_finite().then_some(d_max);
    // Growth capped by h_max.
    let by_h_max = if slope > 0.0 && h_max.is_finite() && far == h_max {
        let mut s = ((h_max - h_min) / slope).max(0.0);
        let mut steps = 0;
        while ramp(h_min, slope, h_max, d_max, s) != far {
            s = s * (1.0 + 1e-15) + f64::MIN_POSITIVE;
            steps += 1;
            if steps > 100 || !s.is_finite() {
                return by_d_max;
            }
        }
        Some(s)
    } else {
        None
    };
    match (by_d_max, by_h_max) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

impl RampUnion {
    fn new(parts: &[Primitive], h_min: f64, slope: f64, h_max: f64, d_max: f64) -> Option<RampUnion> {
        let s = saturation(h_min, slope, h_max, d_max)?;
        let balls: Vec<Option<(DVec3, f64)>> = parts.iter().map(ball).collect();
        // The grid spans the balls' reach: within S of a sphere's surface.
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        let mut reach_sum = 0.0;
        let mut n = 0usize;
        for (c, r) in balls.iter().flatten() {
            let reach = r + s;
            lo = lo.min(*c - DVec3::splat(reach));
            hi = hi.max(*c + DVec3::splat(reach));
            reach_sum += reach;
            n += 1;
        }
        if n < MIN_PARTS || !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        // Cells of half a typical reach, at most MAX_DIM along an axis.
        let ext = (hi - lo).max_element();
        if ext.is_nan() || ext <= 0.0 {
            return None;
        }
        let cell = (0.5 * reach_sum / n as f64).max(ext / MAX_DIM as f64);
        let inv_cell = 1.0 / cell;
        let dims = [0, 1, 2].map(|a| ((((hi[a] - lo[a]) * inv_cell) as usize) + 1).min(MAX_DIM));
        // Far above the rounding of the distances and of the cell lookup.
        let scale = lo.abs().max(hi.abs()).max_element() + ext + s;
        let margin = 1e-9 * scale;
        let pad = 1e-6 * cell + margin;
        // Parts without a ball are candidates in every cell: a few only.
        let always: Vec<u32> = (0..parts.len() as u32)
            .filter(|&k| balls[k as usize].is_none())
            .collect();
        if always.len() > MAX_ALWAYS {
            return None;
        }
        let ncell = dims[0] * dims[1] * dims[2];
        let cell_box = |x: usize, y: usize, z: usize| {
            let at = |i: usize, j: usize, k: usize| lo + DVec3::new(i as f64, j as f64, k as f64) * cell;
            (
                at(x, y, z) - DVec3::splat(pad),
                at(x + 1, y + 1, z + 1) + DVec3::splat(pad),
            )
        };
        // (cell, part) for every ball and the cells of its reach box (one
        // cell more each side for the rounding of the range), then the
        // parts without a ball in every cell; sorted into per-cell lists.
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for (k, b) in balls.iter().enumerate() {
            let Some((c, r)) = b else { continue };
            let reach = r + s + margin + pad;
            let range = |a: usize| {
                let from = ((c[a] - reach - lo[a]) * inv_cell).floor() - 1.0;
                let to = ((c[a] + reach - lo[a]) * inv_cell).floor() + 1.0;
                let top = dims[a] as f64 - 1.0;
                (from.clamp(0.0, top) as usize, to.clamp(0.0, top) as usize)
            };
            let [(x0, x1), (y0, y1), (z0, z1)] = [range(0), range(1), range(2)];
            if pairs.len() + (x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1) > MAX_PAIRS {
                return None;
            }
            for z in z0..=z1 {
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let (c0, c1) = cell_box(x, y, z);
                        let near = (c.clamp(c0, c1) - *c).length();
                        let far = (*c - c0).abs().max((c1 - *c).abs()).length();
                        if (near - r).max(r - far).max(0.0) <= s + margin {
                            pairs.push((((z * dims[1] + y) * dims[0] + x) as u32, k as u32));
                        }
                    }
                }
            }
        }
        if pairs.len() + ncell * always.len() > MAX_PAIRS {
            return None;
        }
        for c in 0..ncell as u32 {
            pairs.extend(always.iter().map(|&k| (c, k)));
        }
        // In the union's order within a cell (the minimum does not depend
        // on it; the order keeps the lists easy to check).
        pairs.sort_unstable();
        let mut start = vec![0u32; ncell + 1];
        for &(c, _) in &pairs {
            start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let items = pairs.into_iter().map(|(_, k)| k).collect();
        Some(RampUnion {
            h_min,
            slope,
            h_max,
            d_max,
            parts: parts.to_vec(),
            lo,
            inv_cell,
            dims,
            top: DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64),
            start,
            items,
        })
    }

    /// The grid cell of `p`, `None` outside the grid (or for NaN).
    #[inline]
    fn cell(&self, p: DVec3) -> Option<usize> {
        let rel = (p - self.lo) * self.inv_cell;
        let top = self.top;
        // Written so that a NaN fails. In range, `as u32` truncates: the
        // index is at most `dims - 1` (`top` is `dims` as f64).
        let inside =
            rel.x >= 0.0 && rel.y >= 0.0 && rel.z >= 0.0 && rel.x < top.x && rel.y < top.y && rel.z < top.z;
        if !inside {
            return None;
        }
        let [x, y, z] = [
            rel.x as u32 as usize,
            rel.y as u32 as usize,
            rel.z as u32 as usize,
        ];
        Some((z * self.dims[1] + y) * self.dims[0] + x)
    }

    #[inline]
    fn eval(&self, p: DVec3) -> f64 {
        let d = match self.cell(p) {
            Some(c) => {
                let range = self.start[c] as usize..self.start[c + 1] as usize;
                min_distance(self.items[range].iter().map(|&k| &self.parts[k as usize]), p)
            }
            None => min_distance(self.parts.iter(), p),
        };
        ramp(self.h_min, self.slope, self.h_max, self.d_max, d)
    }

    /// Mean number of candidates per cell (for tests).
    #[cfg(test)]
    fn mean_candidates(&self) -> f64 {
        self.items.len() as f64 / (self.start.len() - 1) as f64
    }
}

/// The smallest distance from `p` to `parts`: [`Primitive::distance`] of a
/// union (the same arithmetic: spheres inline, NaN parts skipped).
#[inline]
fn min_distance<'a>(parts: impl Iterator<Item = &'a Primitive>, p: DVec3) -> f64 {
    let mut best = f64::INFINITY;
    for q in parts {
        let d = match q {
            Primitive::Sphere { centre, radius } => {
                ((p - DVec3::from_array(*centre)).length() - radius).abs()
            }
            _ => q.distance(p),
        };
        best = if d < best { d } else { best };
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::examples;

    /// SplitMix64 in [0, 1).
    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Points for comparisons: uniform in a box around the unit cube, on
    /// and near the parts' reach (where the saturation decides), on grid
    /// cell borders, far away, and NaN.
    fn probes(r: &mut impl FnMut() -> f64, c: &Compiled) -> Vec<DVec3> {
        let mut ps: Vec<DVec3> = (0..20_000)
            .map(|_| DVec3::new(r(), r(), r()) * 1.6 - DVec3::splat(0.3))
            .collect();
        if let Some(ru) = first_grid(c) {
            let s = saturation(ru.h_min, ru.slope, ru.h_max, ru.d_max).unwrap();
            for part in &ru.parts {
                if let Some((centre, rad)) = ball(part) {
                    for _ in 0..2000 {
                        let u = (DVec3::new(r(), r(), r()) * 2.0 - DVec3::ONE).normalize_or(DVec3::X);
                        // Exactly at, and ulps around, the saturation shell.
                        let t = [rad + s, rad - s, rad][(r() * 3.0) as usize % 3];
                        let t = t * (1.0 + (r() - 0.5) * 1e-14);
                        ps.push(centre + u * t);
                    }
                }
            }
            let cell = 1.0 / ru.inv_cell;
            let dims = DVec3::new(ru.dims[0] as f64, ru.dims[1] as f64, ru.dims[2] as f64);
            for _ in 0..2000 {
                ps.push(ru.lo + (DVec3::new(r(), r(), r()) * dims).floor() * cell);
            }
            // In cells (all of them, or 3000 at random), the points nearest
            // to and farthest from each ball's centre: where a part left
            // out of a cell comes nearest to it.
            let n = ru.dims.iter().product::<usize>();
            let cells: Vec<DVec3> = if n <= 3000 {
                (0..n)
                    .map(|k| {
                        DVec3::new(
                            (k % ru.dims[0]) as f64,
                            (k / ru.dims[0] % ru.dims[1]) as f64,
                            (k / ru.dims[0] / ru.dims[1]) as f64,
                        )
                    })
                    .collect()
            } else {
                (0..3000)
                    .map(|_| (DVec3::new(r(), r(), r()) * dims).floor())
                    .collect()
            };
            let inset = DVec3::splat(1e-9 * cell);
            for i in cells {
                let (c0, c1) = (ru.lo + i * cell + inset, ru.lo + (i + DVec3::ONE) * cell - inset);
                for (centre, _) in ru.parts.iter().filter_map(ball) {
                    ps.push(centre.clamp(c0, c1));
                    ps.push(DVec3::select(centre.cmpgt((c0 + c1) * 0.5), c0, c1));
                }
            }
        }
        ps.extend([
            DVec3::splat(1e6),
            DVec3::splat(-1e6),
            DVec3::NAN,
            DVec3::new(0.5, f64::NAN, 0.5),
        ]);
        ps
    }

    /// The first ramp with a grid in `c`.
    fn first_grid(c: &Compiled) -> Option<&RampUnion> {
        match c {
            Compiled::Plain(_) => None,
            Compiled::RampUnion(r) => Some(r),
            Compiled::Min(fs) | Compiled::Max(fs) => fs.iter().find_map(first_grid),
            Compiled::Scale(_, f) | Compiled::Affine { field: f, .. } => first_grid(f),
        }
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn paper3_is_bit_identical_and_prunes() {
        let f = Field::from_ron(examples::PAPER3_INCLUSIONS).unwrap();
        let c = Compiled::new(&f);
        assert_eq!(c.grids(), 1);
        let ru = first_grid(&c).unwrap();
        // Nine spheres, at most two within reach of any cell.
        assert!(ru.mean_candidates() < 2.0, "{}", ru.mean_candidates());
        let mut r = rng(7);
        for p in probes(&mut r, &c) {
            assert!(
                same(c.eval(p), f.eval(p)),
                "at {p}: {} against {}",
                c.eval(p),
                f.eval(p)
            );
        }
    }

    /// Random unions of spheres, points and other parts under ramps capped
    /// by `h_max`, by `d_max`, by both or by neither, inside min/max/scale.
    #[test]
    fn random_fields_are_bit_identical() {
        let mut r = rng(11);
        let mut grids = 0;
        for case in 0..60 {
            let n = 3 + (r() * 12.0) as usize;
            let parts: Vec<Primitive> = (0..n)
                .map(|_| {
                    let c = [r(), r(), r()];
                    match (r() * 10.0) as u32 {
                        0 => Primitive::Point(c),
                        1 => Primitive::Segment {
                            a: c,
                            b: [r(), r(), r()],
                        },
                        2 => Primitive::Plane {
                            point: c,
                            normal: [r() - 0.5, r() - 0.5, 1.0],
                        },
                        _ => Primitive::Sphere {
                            centre: c,
                            radius: if r() < 0.1 { 0.0 } else { 0.2 * r() },
                        },
                    }
                })
                .collect();
            let h_min = 0.01 + 0.1 * r();
            let slope = [0.0, 0.3, 1.7, 10.0][case % 4] * r();
            let (h_max, d_max) = match (case / 4) % 4 {
                0 => (h_min + 0.2 * r(), f64::INFINITY),
                1 => (f64::INFINITY, 0.3 * r()),
                2 => (h_min + 0.2 * r(), 0.3 * r()),
                _ => (f64::INFINITY, f64::INFINITY),
            };
            let ramp = Field::Ramp {
                from: Primitive::Union(parts),
                h_min,
                slope,
                h_max,
                d_max,
            };
            let f = match case % 3 {
                0 => ramp,
                1 => Field::Min(vec![Field::Constant(0.5 * h_min + 0.1), ramp]),
                _ => Field::Scale(1.5, Box::new(Field::Max(vec![ramp, Field::Constant(h_min)]))),
            };
            f.validate().unwrap();
            let c = Compiled::new(&f);
            grids += c.grids();
            for p in probes(&mut r, &c).into_iter().step_by(3) {
                assert!(
                    same(c.eval(p), f.eval(p)),
                    "case {case} at {p}: {} against {}",
                    c.eval(p),
                    f.eval(p)
                );
            }
        }
        // Most cases saturate and have enough balls for a grid.
        assert!(grids > 20, "{grids} grids");
    }

    /// Thousands of small parts get a grid built from each part's reach,
    /// bit-identical to the plain loop (at random points and on the
    /// saturation shells of some parts); many parts that are neither
    /// spheres nor points keep the plain loop.
    #[test]
    fn large_unions_build_sparse_grids_or_stay_plain() {
        let mut r = rng(5);
        let centres: Vec<DVec3> = (0..5000).map(|_| DVec3::new(r(), r(), r())).collect();
        let f = Field::Ramp {
            from: Primitive::Union(centres.iter().map(|c| Primitive::Point(c.to_array())).collect()),
            h_min: 0.01,
            slope: 1.0,
            h_max: 0.03,
            d_max: f64::INFINITY,
        };
        let c = Compiled::new(&f);
        assert_eq!(c.grids(), 1);
        let ru = first_grid(&c).unwrap();
        assert!(ru.mean_candidates() < 20.0, "{}", ru.mean_candidates());
        let s = saturation(0.01, 1.0, 0.03, f64::INFINITY).unwrap();
        let mut ps: Vec<DVec3> = (0..20_000)
            .map(|_| DVec3::new(r(), r(), r()) * 1.2 - DVec3::splat(0.1))
            .collect();
        for centre in centres.iter().step_by(25) {
            for _ in 0..50 {
                let u = (DVec3::new(r(), r(), r()) * 2.0 - DVec3::ONE).normalize_or(DVec3::X);
                ps.push(*centre + u * s * (1.0 + (r() - 0.5) * 1e-14));
            }
        }
        for p in ps {
            assert!(same(c.eval(p), f.eval(p)), "at {p}");
        }
        let mut parts: Vec<Primitive> = (0..20)
            .map(|_| Primitive::Segment {
                a: [r(), r(), r()],
                b: [r(), r(), r()],
            })
            .collect();
        parts.extend((0..10).map(|_| Primitive::Point([r(), r(), r()])));
        let segments = Field::Ramp {
            from: Primitive::Union(parts),
            h_min: 0.01,
            slope: 1.0,
            h_max: 0.3,
            d_max: f64::INFINITY,
        };
        assert_eq!(Compiled::new(&segments).grids(), 0);
    }

    #[test]
    fn small_unions_and_other_fields_stay_plain() {
        let f = Field::from_ron(examples::PAPER1_CUBE).unwrap();
        assert_eq!(Compiled::new(&f).grids(), 0);
        let three = Field::Ramp {
            from: Primitive::Union(vec![Primitive::Point([0.0; 3]); 3]),
            h_min: 0.1,
            slope: 0.5,
            h_max: 1.0,
            d_max: f64::INFINITY,
        };
        assert_eq!(Compiled::new(&three).grids(), 0);
    }

    #[test]
    fn saturation_gives_the_far_value_from_there_on() {
        for (h_min, slope, h_max, d_max) in [
            (0.02, 0.9, 0.1, f64::INFINITY),
            (0.85, 0.3, f64::INFINITY, 1.0),
            (0.019, 0.19, 0.12, 0.3),
            (0.1, 3.0, 0.1, f64::INFINITY),
            (0.3, 0.7, 0.2, f64::INFINITY),
        ] {
            let s = saturation(h_min, slope, h_max, d_max).unwrap();
            let far = ramp(h_min, slope, h_max, d_max, f64::INFINITY);
            let mut d = s;
            while d < 10.0 {
                assert_eq!(
                    ramp(h_min, slope, h_max, d_max, d),
                    far,
                    "{h_min} {slope} {h_max} {d_max} at {d}"
                );
                d = d * 1.01 + 1e-300;
            }
            // And just below it, the value still changes (S is not far
            // beyond where it must be) when the ramp grows there.
            if s > 0.0 && slope > 0.0 {
                let below = s * (1.0 - 1e-6);
                assert!(ramp(h_min, slope, h_max, d_max, below) < far);
            }
        }
        assert_eq!(saturation(0.1, 0.5, f64::INFINITY, f64::INFINITY), None);
    }
}
