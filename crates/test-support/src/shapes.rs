//! Closed surface generators: subdivided boxes, icospheres and UV spheres,
//! tori, boxes with cavities, nested spheres, plates with square
//! through-holes (genus k), thin-walled boxes and boxes triangulated with
//! slivery fans. Quads are split into two triangles and every triangle is
//! oriented against the desired outward direction when generated, so the
//! outputs are consistently oriented by construction.

use crate::TriSurface;
use glam::DVec3;
use std::collections::HashMap;

/// Accumulates points (deduplicated by an integer key) and oriented triangles.
#[derive(Default)]
struct Builder {
    points: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    keys: HashMap<[i64; 4], u32>,
}

impl Builder {
    fn vert(&mut self, key: [i64; 4], p: impl FnOnce() -> DVec3) -> u32 {
        let n = self.points.len() as u32;
        *self.keys.entry(key).or_insert_with(|| {
            self.points.push(p());
            n
        })
    }

    /// Triangle `abc`, reversed if its normal points against `outward`.
    fn tri(&mut self, a: u32, b: u32, c: u32, outward: DVec3) {
        let p = |v: u32| self.points[v as usize];
        let n = (p(b) - p(a)).cross(p(c) - p(a));
        self.tris.push(if n.dot(outward) >= 0.0 {
            [a, b, c]
        } else {
            [a, c, b]
        });
    }

    /// Quad `abcd` (cyclic order), split along `ac`.
    fn quad(&mut self, q: [u32; 4], outward: DVec3) {
        self.tri(q[0], q[1], q[2], outward);
        self.tri(q[0], q[2], q[3], outward);
    }

    fn finish(self) -> TriSurface {
        (self.points, self.tris)
    }
}

/// The `i`-th of `n` subdivisions of `[lo, hi]`, exact at both ends.
fn lerp(lo: f64, hi: f64, i: i64, n: i64) -> f64 {
    if i == 0 {
        lo
    } else if i == n {
        hi
    } else {
        lo + (hi - lo) * (i as f64 / n as f64)
    }
}

fn unit(axis: usize) -> DVec3 {
    let mut e = DVec3::ZERO;
    e[axis] = 1.0;
    e
}

/// Axis-aligned box `[lo, hi]`, each face an `n × n` grid of quads split in
/// two, normals outwards.
pub fn box_mesh(lo: DVec3, hi: DVec3, n: usize) -> TriSurface {
    let n = n.max(1) as i64;
    let mut b = Builder::default();
    let at = |c: [i64; 3]| {
        DVec3::new(
            lerp(lo.x, hi.x, c[0], n),
            lerp(lo.y, hi.y, c[1], n),
            lerp(lo.z, hi.z, c[2], n),
        )
    };
    for a in 0..3 {
        let (u, w) = ((a + 1) % 3, (a + 2) % 3);
        for (side, sign) in [(0, -1.0), (n, 1.0)] {
            for i in 0..n {
                for j in 0..n {
                    let q = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)].map(|(x, y)| {
                        let mut c = [0; 3];
                        c[a] = side;
                        c[u] = x;
                        c[w] = y;
                        b.vert([c[0], c[1], c[2], 0], || at(c))
                    });
                    b.quad(q, unit(a) * sign);
                }
            }
        }
    }
    b.finish()
}

/// Reverse every triangle (turns an outward shell into a cavity boundary).
pub fn reversed(s: TriSurface) -> TriSurface {
    let (p, t) = s;
    (p, t.into_iter().map(|[a, b, c]| [a, c, b]).collect())
}

/// Both surfaces as one (indices of `b` shifted).
pub fn merge(a: TriSurface, b: TriSurface) -> TriSurface {
    let (mut p, mut t) = a;
    let off = p.len() as u32;
    p.extend(b.0);
    t.extend(b.1.into_iter().map(|tri| tri.map(|v| v + off)));
    (p, t)
}

/// Signed volume enclosed, `Σ a · (b × c) / 6`.
pub fn signed_volume(s: &TriSurface) -> f64 {
    s.1.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| s.0[v as usize]);
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        / 6.0
}

/// Icosphere: an icosahedron subdivided `level` times, vertices pushed to
/// the sphere. `outward = false` gives a cavity boundary (normals inwards).
pub fn icosphere(center: DVec3, radius: f64, level: u32, outward: bool) -> TriSurface {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pts: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let mut m = |x: u32, y: u32| {
                *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                    pts.push(((pts[x as usize] + pts[y as usize]) * 0.5).normalize());
                    pts.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    let mut b = Builder {
        points: pts.iter().map(|&p| center + p * radius).collect(),
        ..Default::default()
    };
    for [x, y, z] in tris {
        let out = (pts[x as usize] + pts[y as usize] + pts[z as usize]) * if outward { 1.0 } else { -1.0 };
        b.tri(x, y, z, out);
    }
    b.finish()
}

/// UV sphere: `n_lat` bands between the poles, `n_lon` segments around.
pub fn uv_sphere(center: DVec3, radius: f64, n_lat: usize, n_lon: usize, outward: bool) -> TriSurface {
    let (n_lat, n_lon) = (n_lat.max(2) as i64, n_lon.max(3) as i64);
    let mut b = Builder::default();
    let dir = |i: i64, j: i64| {
        let th = std::f64::consts::PI * i as f64 / n_lat as f64;
        let ph = std::f64::consts::TAU * j as f64 / n_lon as f64;
        DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())
    };
    let s = if outward { 1.0 } else { -1.0 };
    let v = |b: &mut Builder, i: i64, j: i64| {
        let key = if i == 0 || i == n_lat {
            [i, 0, 0, 0]
        } else {
            [i, j % n_lon, 0, 0]
        };
        b.vert(key, || center + dir(i, j) * radius)
    };
    for i in 0..n_lat {
        for j in 0..n_lon {
            let q = [
                v(&mut b, i, j),
                v(&mut b, i + 1, j),
                v(&mut b, i + 1, j + 1),
                v(&mut b, i, j + 1),
            ];
            let out = (dir(i, j) + dir(i + 1, j + 1)) * s;
            if i == 0 {
                b.tri(q[0], q[1], q[2], out);
            } else if i == n_lat - 1 {
                b.tri(q[0], q[1], q[3], out);
            } else {
                b.quad(q, out);
            }
        }
    }
    b.finish()
}

/// Torus around the z axis: tube centre radius `major`, tube radius `minor`.
pub fn torus(major: f64, minor: f64, n_major: usize, n_minor: usize) -> TriSurface {
    let (nu, nv) = (n_major.max(3) as i64, n_minor.max(3) as i64);
    let mut b = Builder::default();
    let ang = |i: i64, n: i64| std::f64::consts::TAU * i as f64 / n as f64;
    let at = |i: i64, j: i64| {
        let (t, p) = (ang(i, nu), ang(j, nv));
        DVec3::new(
            (major + minor * p.cos()) * t.cos(),
            (major + minor * p.cos()) * t.sin(),
            minor * p.sin(),
        )
    };
    for i in 0..nu {
        for j in 0..nv {
            let q = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                .map(|(x, y)| b.vert([x % nu, y % nv, 0, 0], || at(x, y)));
            let t = ang(2 * i + 1, 2 * nu);
            let ring = DVec3::new(major * t.cos(), major * t.sin(), 0.0);
            let out = (at(i, j) + at(i + 1, j + 1)) * 0.5 - ring;
            b.quad(q, out);
        }
    }
    b.finish()
}

/// A box `[lo, hi]` with a box cavity whose walls are `wall` thick (the
/// inner box reversed), both subdivided `n` per side.
pub fn hollow_box(lo: DVec3, hi: DVec3, wall: f64, n: usize) -> TriSurface {
    merge(box_mesh(lo, hi, n), reversed(box_mesh(lo + wall, hi - wall, n)))
}

/// Unit box with a centred box cavity `[0.3, 0.7]³`.
pub fn box_with_cavity(n: usize) -> TriSurface {
    hollow_box(DVec3::ZERO, DVec3::ONE, 0.3, n)
}

/// Unit box whose walls are 1/20 thick (a hollow box).
pub fn thin_walled_box(n: usize) -> TriSurface {
    hollow_box(DVec3::ZERO, DVec3::ONE, 1.0 / 20.0, n)
}

/// Sphere of radius 1 with an inclusion sphere of radius 0.5, both outward.
pub fn nested_spheres(level: u32) -> TriSurface {
    merge(
        icosphere(DVec3::ZERO, 1.0, level, true),
        icosphere(DVec3::ZERO, 0.5, level, true),
    )
}

/// A plate `(2k + 1) × 3 × thickness` (cells of size `cell`) with `k`
/// square through-holes of one cell each: a genus-`k` solid. Coordinates
/// are multiples of `cell`, exact when `cell` is a power of two.
pub fn plate_with_holes(k: usize, cell: f64, thickness: f64) -> TriSurface {
    let (nx, ny) = (2 * k as i64 + 1, 3i64);
    let solid = |i: i64, j: i64| (0..nx).contains(&i) && (0..ny).contains(&j) && !(j == 1 && i % 2 == 1);
    let mut b = Builder::default();
    let v = |b: &mut Builder, i: i64, j: i64, top: i64| {
        b.vert([i, j, top, 0], || {
            DVec3::new(i as f64 * cell, j as f64 * cell, top as f64 * thickness)
        })
    };
    for i in 0..nx {
        for j in 0..ny {
            if !solid(i, j) {
                continue;
            }
            for (top, s) in [(0, -1.0), (1, 1.0)] {
                let q = [
                    v(&mut b, i, j, top),
                    v(&mut b, i + 1, j, top),
                    v(&mut b, i + 1, j + 1, top),
                    v(&mut b, i, j + 1, top),
                ];
                b.quad(q, DVec3::Z * s);
            }
            // Walls towards non-solid neighbours: (di, dj, edge from, edge to).
            for (di, dj, (a0, b0), (a1, b1)) in [
                (1, 0, (1, 0), (1, 1)),
                (-1, 0, (0, 0), (0, 1)),
                (0, 1, (0, 1), (1, 1)),
                (0, -1, (0, 0), (1, 0)),
            ] {
                if solid(i + di, j + dj) {
                    continue;
                }
                let q = [
                    v(&mut b, i + a0, j + b0, 0),
                    v(&mut b, i + a1, j + b1, 0),
                    v(&mut b, i + a1, j + b1, 1),
                    v(&mut b, i + a0, j + b0, 1),
                ];
                b.quad(q, DVec3::new(di as f64, dj as f64, 0.0));
            }
        }
    }
    b.finish()
}

/// Unit box whose faces are fans of long thin triangles from the face centre
/// to `m` segments per box edge: for `m = 20` the fan angles are about 2–3°.
pub fn slivery_box(m: usize) -> TriSurface {
    let m = m.max(1) as i64;
    let mut b = Builder::default();
    let at = |c: [i64; 3]| c.map(|x| lerp(0.0, 1.0, x, m));
    for a in 0..3 {
        let (u, w) = ((a + 1) % 3, (a + 2) % 3);
        for (side, s) in [(0, -1.0), (m, 1.0)] {
            let mut centre = [0.5; 3];
            centre[a] = side as f64 / m as f64;
            let c = b.vert([a as i64, side, 0, 1], || DVec3::from_array(centre));
            // The face boundary, counter-clockwise in (u, w).
            let mut ring = Vec::new();
            ring.extend((0..m).map(|x| (x, 0)));
            ring.extend((0..m).map(|y| (m, y)));
            ring.extend((0..m).map(|x| (m - x, m)));
            ring.extend((0..m).map(|y| (0, m - y)));
            let ids: Vec<u32> = ring
                .iter()
                .map(|&(x, y)| {
                    let mut k = [0; 3];
                    k[a] = side;
                    k[u] = x;
                    k[w] = y;
                    b.vert([k[0], k[1], k[2], 0], || DVec3::from_array(at(k)))
                })
                .collect();
            for e in 0..ids.len() {
                b.tri(c, ids[e], ids[(e + 1) % ids.len()], unit(a) * s);
            }
        }
    }
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    /// Closed and consistently oriented: every directed edge once, its
    /// reverse once.
    fn check(s: &TriSurface, volume: f64, tol: f64) {
        let mut directed = HashSet::new();
        for t in &s.1 {
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
            for i in 0..3 {
                assert!(
                    directed.insert((t[i], t[(i + 1) % 3])),
                    "edge used twice in one direction"
                );
            }
        }
        for &(a, b) in &directed {
            assert!(directed.contains(&(b, a)), "open edge {a}-{b}");
        }
        let v = signed_volume(s);
        assert!((v - volume).abs() <= tol * volume.abs(), "volume {v} vs {volume}");
    }

    #[test]
    fn generators_are_closed_and_oriented() {
        check(&box_mesh(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0), 3), 6.0, 1e-12);
        check(
            &icosphere(DVec3::ONE, 1.0, 3, true),
            4.0 / 3.0 * std::f64::consts::PI,
            0.02,
        );
        check(
            &icosphere(DVec3::ZERO, 1.0, 2, false),
            -4.0 / 3.0 * std::f64::consts::PI,
            0.05,
        );
        check(
            &uv_sphere(DVec3::ZERO, 2.0, 16, 32, true),
            32.0 / 3.0 * std::f64::consts::PI,
            0.03,
        );
        let tor = 2.0 * std::f64::consts::PI.powi(2) * 1.0 * 0.35f64.powi(2);
        check(&torus(1.0, 0.35, 48, 24), tor, 0.02);
        check(&box_with_cavity(2), 1.0 - 0.4f64.powi(3), 1e-12);
        check(&thin_walled_box(2), 1.0 - 0.9f64.powi(3), 1e-12);
        check(
            &plate_with_holes(3, 0.25, 0.125),
            (7.0 * 3.0 - 3.0) * 0.0625 * 0.125,
            1e-12,
        );
        check(&slivery_box(20), 1.0, 1e-12);
        let ns = nested_spheres(2);
        assert_eq!(ns.1.len(), 2 * 320);
    }
}
