//! Interior Delaunay refinement (Du–Wang 2003 §2.2, after George–Borouchaki
//! 1998 and the paper's ref [10]): points generated on the interior edges
//! of the current mesh at spacing H (the edge divided so that consecutive
//! points follow the sizes at its ends: a geometric progression from H(a)
//! to H(b)), filtered so that no two points are closer than
//! `filter · H` (a hashed grid as a pre-filter, then exactly against the
//! vertices of the candidate's Delaunay conflict region, which hold its
//! nearest vertex), inserted by constrained Delaunay insertion
//! (cavities never cross a recovered surface triangle) with the kernel of
//! `cvdt-delaunay3d`; repeated until no point is generated.

use cvdt_delaunay3d::{sort::hilbert_sort, Delaunay, Inserted, Location};
use cvdt_tetmesh::{edge_key, TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// The height of a regular tetrahedron over its edge length.
const SQRT_2_3: f64 = 0.816_496_580_927_726;

/// Options of the interior refinement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RefineConfig {
    /// A candidate is rejected when an existing or accepted point is closer
    /// than `filter · H(candidate)`. Default 0.7, chosen so that the mesh
    /// follows H: the final meshes of the paper1, paper2, torus and shell
    /// fixtures then have volume edges of mean length 1.03-1.06 H (stats
    /// key `edge_h_volume`), like their surface edges (0.95-0.98 H). With
    /// 0.9 the interior is about 1.25-1.3 H, coarser than the surface, and
    /// the tetrahedra touching the surface are stretched: mean Q of the
    /// default output 0.741 / 0.717 / 0.778 / 0.773 at 0.9 against 0.775 /
    /// 0.768 / 0.793 / 0.776 at 0.7, for 1.4-1.6 times the elements
    /// (`cvdt mesh fixtures/NAME.ron`, the filter set in a copy of the case).
    /// The paper cases' files set 0.9, which lands near the paper's element
    /// counts (and Gmsh's for the same sizing).
    pub filter: f64,
    /// An edge is divided when it is longer than `split · H` (default 1.4).
    pub split: f64,
    /// Stop after this many rounds (default 30).
    pub max_rounds: usize,
    /// Boundary-layer seeding: before the first round, every recovered
    /// surface triangle proposes, on each side that is domain, the apex of
    /// a tetrahedron standing on it at height `offset` times its mean edge
    /// length (sqrt(2/3) ~ 0.816 is the regular tetrahedron's); the
    /// candidates go through the same filter as the others. 0 turns it off
    /// (the paper's §2.2 generates points on interior edges only). Default
    /// sqrt(2/3): measured with `cvdt mesh fixtures/NAME.ron`, CCVDT + Local
    /// mean Q / Q_min off -> on: paper1 0.727 / 0.394 -> 0.733 / 0.308,
    /// paper2 0.710 / 0.296 -> 0.714 / 0.239, paper3 0.629 / 0.108 -> 0.630
    /// / 0.167, torus 0.763 / 0.346 -> 0.765 / 0.201, shell 0.762 / 0.161 ->
    /// 0.761 / 0.284 (CCVDT alone: +0.002 to +0.008 on every case).
    pub offset: f64,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            filter: 0.7,
            split: 1.4,
            max_rounds: 30,
            offset: SQRT_2_3,
        }
    }
}

/// What the refinement did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RefineReport {
    /// Rounds of generation and insertion.
    pub rounds: usize,
    /// Interior points inserted.
    pub inserted: usize,
    /// Candidates outside the domain.
    pub rejected_outside: usize,
    /// Candidates closer than `filter · H` to a vertex.
    pub rejected_close: usize,
    /// Candidates the kernel refused (no valid, Delaunay constrained star).
    pub rejected_blocked: usize,
}

/// A grid of points with a fixed cell size: a cheap pre-filter of the
/// candidates (only the 27 cells around a query are searched; the exact
/// test against the mesh follows at insertion). Dense over the box it is
/// made for (each cell's points chained from its last one), hashed outside
/// it (candidates beyond the mesh's box, such as far circumcentres) and
/// everywhere when the box would take more than [`MAX_DENSE`] cells.
struct Grid {
    cell: f64,
    /// Cell coordinates of the dense box's first cell, and its size in
    /// cells (zero: no dense part).
    lo: [i64; 3],
    dims: [i64; 3],
    /// Per dense cell, its last point (`u32::MAX`: none).
    head: Vec<u32>,
    /// The dense cells' points, and for each the one before it in its cell.
    points: Vec<DVec3>,
    next: Vec<u32>,
    /// The cells outside the dense box.
    sparse: HashMap<u64, Vec<DVec3>, BuildHasherDefault<CellHasher>>,
}

/// Most cells of a grid's dense part (16 MiB of heads).
const MAX_DENSE: i64 = 1 << 22;

/// A multiplicative hasher for packed cell keys (no DoS concern here).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x100_0000_01B3);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (x ^ (x >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

impl Grid {
    /// A grid of cells of size `cell`, dense over the box `lo..=hi`.
    fn new(cell: f64, lo: DVec3, hi: DVec3) -> Grid {
        let mut grid = Grid {
            cell,
            lo: [0; 3],
            dims: [0; 3],
            head: Vec::new(),
            points: Vec::new(),
            next: Vec::new(),
            sparse: HashMap::default(),
        };
        let (a, b) = (grid.coords(lo), grid.coords(hi));
        let dims = [0, 1, 2].map(|k| b[k].saturating_sub(a[k]).saturating_add(1).max(0));
        let cells = dims
            .iter()
            .try_fold(1i64, |n, &d| n.checked_mul(d))
            .filter(|&n| n <= MAX_DENSE);
        if let Some(n) = cells {
            grid.lo = a;
            grid.dims = dims;
            grid.head = vec![u32::MAX; n as usize];
        }
        grid
    }

    fn coords(&self, p: DVec3) -> [i64; 3] {
        let q = (p / self.cell).floor();
        [q.x as i64, q.y as i64, q.z as i64]
    }

    fn key(c: [i64; 3]) -> u64 {
        let m = (1u64 << 21) - 1;
        ((c[0] as u64) & m) | (((c[1] as u64) & m) << 21) | (((c[2] as u64) & m) << 42)
    }

    /// The dense cell at coordinates `c`, if in the dense box.
    fn dense(&self, c: [i64; 3]) -> Option<usize> {
        let mut index = 0i64;
        for k in (0..3).rev() {
            let x = c[k].checked_sub(self.lo[k])?;
            if x < 0 || x >= self.dims[k] {
                return None;
            }
            index = index * self.dims[k] + x;
        }
        Some(index as usize)
    }

    fn insert(&mut self, p: DVec3) {
        let c = self.coords(p);
        match self.dense(c) {
            Some(i) => {
                self.next.push(self.head[i]);
                self.head[i] = self.points.len() as u32;
                self.points.push(p);
            }
            None => self.sparse.entry(Grid::key(c)).or_default().push(p),
        }
    }

    /// True if some point of the 27 cells around `p` is closer than `r`.
    fn any_near(&self, p: DVec3, r: f64) -> bool {
        let c = self.coords(p);
        let r2 = r * r;
        let near = |q: &DVec3| (*q - p).length_squared() < r2;
        for x in -1..=1 {
            for y in -1..=1 {
                for z in -1..=1 {
                    let n = [c[0] + x, c[1] + y, c[2] + z];
                    match self.dense(n) {
                        Some(i) => {
                            let mut k = self.head[i];
                            while k != u32::MAX {
                                if near(&self.points[k as usize]) {
                                    return true;
                                }
                                k = self.next[k as usize];
                            }
                        }
                        None => {
                            if self.sparse.get(&Grid::key(n)).is_some_and(|v| v.iter().any(near)) {
                                return true;
                            }
                        }
                    }
                }
            }
        }
        false
    }
}

/// Refine the interior of the domain (tetrahedra whose region is not
/// [`EXTERIOR`]) of `d` to the sizing `h`. New vertices are
/// [`VertKind::Interior`]. The mesh stays constrained Delaunay.
pub fn refine_interior(
    d: &mut Delaunay,
    h: &(dyn Fn(DVec3) -> f64 + Sync),
    cfg: &RefineConfig,
) -> RefineReport {
    let mut report = RefineReport::default();
    let mut size: Vec<f64> = d.mesh().points().iter().map(|&p| h(p)).collect();
    let h_min = size.iter().copied().fold(f64::INFINITY, f64::min).max(1e-300);
    let (lo, hi) = d.mesh().extent();
    let mut grid = Grid::new(h_min * cfg.filter.max(0.1), lo, hi);
    for &p in d.mesh().points() {
        grid.insert(p);
    }
    // Edges of the recovered surface are never divided: their points would
    // lie on the surface, not in the interior. As sorted edge keys.
    let mut surface_edges: Vec<u64> = Vec::new();
    {
        let mesh = d.mesh();
        for t in mesh.live_tets() {
            for i in 0..4 {
                if mesh.is_constrained(t, i) {
                    let f = mesh.face_verts(t, i);
                    for k in 0..3 {
                        surface_edges.push(edge_key(f[k], f[(k + 1) % 3]));
                    }
                }
            }
        }
    }
    surface_edges.sort_unstable();
    surface_edges.dedup();
    for round in 0..cfg.max_rounds {
        report.rounds += 1;
        let mesh = d.mesh();
        // (point, region it must fall in); u32::MAX: any domain region.
        let mut candidates: Vec<(DVec3, u32)> = Vec::new();
        if round == 0 && cfg.offset > 0.0 {
            for (p, r) in offset_candidates(d.mesh(), cfg.offset, &h) {
                if !grid.any_near(p, cfg.filter * h(p)) {
                    grid.insert(p);
                    candidates.push((p, r));
                }
            }
        }
        // Unique interior edges of domain tetrahedra, in a fixed order (by
        // their end vertices), less the surface's.
        let mut edges: Vec<u64> = Vec::new();
        for t in mesh.domain_tets() {
            let v = mesh.tet(t);
            for a in 0..4 {
                for b in a + 1..4 {
                    edges.push(edge_key(v[a], v[b]));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut surface = surface_edges.iter().peekable();
        edges.retain(|&e| {
            while surface.next_if(|&&s| s < e).is_some() {}
            surface.peek() != Some(&&e)
        });
        for &e in &edges {
            let (a, b) = ((e >> 32) as u32, e as u32);
            let (pa, pb) = (mesh.point(VertId(a)), mesh.point(VertId(b)));
            let (ha, hb) = (size[a as usize], size[b as usize]);
            let len = (pb - pa).length();
            let hm = 0.5 * (ha + hb);
            if len <= cfg.split * hm {
                continue;
            }
            for t in edge_division(len, ha, hb) {
                let p = pa + (pb - pa) * t;
                let hp = h(p);
                if !grid.any_near(p, cfg.filter * hp) {
                    grid.insert(p);
                    candidates.push((p, u32::MAX));
                }
            }
        }
        // Circumcentres of tetrahedra much larger than the size asks for
        // (Delaunay refinement, Shewchuk 1998): they reach the middle of
        // regions that edge division cannot enter, such as the inside of a
        // small sphere whose surface points are all cospherical and whose
        // chords give only points next to the surface.
        for t in mesh.domain_tets() {
            let v = mesh.tet(t).map(|w| mesh.point(w));
            let Some(c) = cvdt_quality::tet::circumcentre(&v).filter(|c| c.is_finite()) else {
                continue;
            };
            let r = (v[0] - c).length();
            let hc = h(c);
            if r > cfg.split * hc && !grid.any_near(c, cfg.filter * hc) {
                grid.insert(c);
                candidates.push((c, u32::MAX));
            }
        }
        if candidates.is_empty() {
            report.rounds -= 1;
            break;
        }
        // Insert in Hilbert order for short walks.
        let points: Vec<DVec3> = candidates.iter().map(|c| c.0).collect();
        let mut order: Vec<u32> = (0..candidates.len() as u32).collect();
        hilbert_sort(&points, &mut order);
        let mut hint = TetId::NONE;
        let mut added = 0;
        for &i in &order {
            let (p, want) = candidates[i as usize];
            // Only points inside the domain (and, for a surface offset
            // point, inside the region on its side of the surface).
            let loc = d.locate(p, hint);
            let inside = matches!(loc, Location::Inside(t)
                if d.mesh().region(t) != EXTERIOR && (want == u32::MAX || d.mesh().region(t) == want));
            if !inside {
                report.rejected_outside += 1;
                continue;
            }
            // The exact distance filter, on the insertion's own cavity: its
            // vertices are p's Delaunay neighbours-to-be, so they hold p's
            // nearest vertex. Whether the cavity reaches the surface does
            // not matter: the kernel's constrained insertion refuses points
            // without a valid, Delaunay star, so the mesh stays constrained
            // Delaunay.
            let r2 = (cfg.filter * h(p)).powi(2);
            let too_close = |mesh: &TetMesh, cavity: &[TetId]| {
                cavity.iter().any(|&t| {
                    mesh.tet(t)
                        .iter()
                        .any(|&w| !w.is_infinite() && (mesh.point(w) - p).length_squared() < r2)
                })
            };
            match d.insert_unless(p, VertKind::Interior, loc.tet(), &too_close) {
                Ok(None) => report.rejected_close += 1,
                Ok(Some(Inserted::New(v))) => {
                    hint = d.mesh().vert_tet(v);
                    size.push(h(p));
                    added += 1;
                }
                Ok(Some(Inserted::Duplicate(_))) => report.rejected_close += 1,
                Err(_) => report.rejected_blocked += 1,
            }
        }
        report.inserted += added;
        if added == 0 {
            break;
        }
    }
    report
}

/// The boundary-layer candidates of [`RefineConfig::offset`]: for each side
/// of a constrained face that is domain, the point at `offset` times the
/// face's mean edge length from its centroid along its normal into that
/// side, with the side's region. In mesh order (deterministic).
///
/// A face more than twice the size `h` at its centroid (a surface kept
/// coarser than the size, `--keep-surface`) takes `offset · h` instead:
/// its apex starts the interior there. (A single coarse tetrahedron kept
/// as it is had no interior edge to divide, and its mesh stayed that one
/// element at any size.)
fn offset_candidates(
    mesh: &cvdt_tetmesh::TetMesh,
    offset: f64,
    h: &dyn Fn(DVec3) -> f64,
) -> Vec<(DVec3, u32)> {
    let mut out = Vec::new();
    for t in mesh.domain_tets() {
        for i in 0..4 {
            if !mesh.is_constrained(t, i) {
                continue;
            }
            // FACE_VERTS order is counter-clockwise seen from vertex i, so
            // the right-hand normal points into t.
            let [a, b, c] = mesh.face_verts(t, i).map(|w| mesh.point(w));
            let n = (b - a).cross(c - a);
            let len = n.length();
            if len.is_nan() || len <= 0.0 {
                continue;
            }
            let mean = ((b - a).length() + (c - b).length() + (a - c).length()) / 3.0;
            let centroid = (a + b + c) / 3.0;
            let size = h(centroid);
            let height = if mean > 2.0 * size { size } else { mean };
            let p = centroid + n * (offset * height / len);
            out.push((p, mesh.region(t)));
        }
    }
    out
}

/// Parameters in (0, 1) of the points dividing an edge of length `len`
/// whose ends want sizes `ha` and `hb`: the step grows geometrically from
/// `ha` to `hb` (uniform when they are equal), and the count is the
/// rounded length of the edge in the metric of the sizes.
fn edge_division(len: f64, ha: f64, hb: f64) -> Vec<f64> {
    // Length in the metric 1/H with H linear along the edge.
    let metric_len = if (hb - ha).abs() < 1e-12 * ha {
        len / ha
    } else {
        len * (hb / ha).ln() / (hb - ha)
    };
    let n = metric_len.round() as usize;
    if n < 2 {
        return Vec::new();
    }
    // Steps h_k = ha * r^k, sum = len, with r = (hb/ha)^(1/(n-1)).
    let r = if n > 1 {
        (hb / ha).powf(1.0 / (n as f64 - 1.0))
    } else {
        1.0
    };
    let steps: Vec<f64> = (0..n).map(|k| ha * r.powi(k as i32)).collect();
    let total: f64 = steps.iter().sum();
    let mut out = Vec::with_capacity(n - 1);
    let mut acc = 0.0;
    for s in &steps[..n - 1] {
        acc += s;
        out.push(acc / total);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `any_near` against brute force: some inserted point closer than `r`
    /// in the 27 cells around the query, on a grid whose dense box holds
    /// part of the points (the others hashed, some far away) and on one with
    /// no dense part (its box too large).
    #[test]
    fn grid_queries_equal_brute_force_in_and_out_of_the_dense_box() {
        let mut rng = cvdt_test_support::SplitMix64::new(3);
        let mut point =
            |lo: f64, hi: f64| DVec3::new(rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi));
        // Several points per cell (four on average in the dense box).
        let cell = 0.2;
        let points: Vec<DVec3> = (0..600)
            .map(|k| match k % 4 {
                // Around the dense box's sides, and far off.
                3 => point(-0.3, 1.3) * if k % 8 == 3 { 1e3 } else { 1.0 },
                _ => point(0.0, 1.0),
            })
            .collect();
        // Half of them next to a point (of every kind above).
        let queries: Vec<(DVec3, f64)> = (0..400)
            .map(|k| {
                let q = if k % 2 == 0 {
                    points[(k * 7) % points.len()] + point(-0.1, 0.1)
                } else {
                    point(-0.4, 1.4)
                };
                (q, [0.03, 0.1, 0.3][k % 3])
            })
            .collect();
        for huge in [false, true] {
            let hi = if huge { DVec3::splat(1e9) } else { DVec3::ONE };
            let mut grid = Grid::new(cell, DVec3::ZERO, hi);
            assert_eq!(grid.head.is_empty(), huge);
            let (mut hits, mut misses, mut outside) = (0, 0, 0);
            for (k, &p) in points.iter().enumerate() {
                grid.insert(p);
                let inserted = &points[..=k];
                for &(q, r) in &queries[k % 7..][..20] {
                    let c = grid.coords(q);
                    let expected = inserted.iter().any(|&x| {
                        let cx = grid.coords(x);
                        (0..3).all(|a| (cx[a] - c[a]).abs() <= 1) && (x - q).length_squared() < r * r
                    });
                    assert_eq!(grid.any_near(q, r), expected, "query {q} radius {r}");
                    if expected {
                        hits += 1;
                        outside += usize::from(grid.dense(c).is_none());
                    } else {
                        misses += 1;
                    }
                }
            }
            assert!(
                hits > 100 && misses > 100 && outside > 20,
                "{hits} hits ({outside} outside the dense box), {misses} misses"
            );
        }
    }

    #[test]
    fn uniform_division_is_even() {
        let t = edge_division(1.0, 0.25, 0.25);
        assert_eq!(t.len(), 3);
        for (k, x) in t.iter().enumerate() {
            assert!((x - (k + 1) as f64 * 0.25).abs() < 1e-12);
        }
    }

    #[test]
    fn graded_division_grows_monotonically() {
        let t = edge_division(1.0, 0.05, 0.2);
        assert!(t.len() >= 5);
        let mut prev = 0.0;
        let mut last_step = 0.0;
        for &x in &t {
            let step = x - prev;
            assert!(step > last_step, "steps grow from the small end");
            last_step = step;
            prev = x;
        }
        assert!(*t.last().unwrap() < 1.0);
    }

    /// Boundary-layer seeding on a unit cube (3×3 quads per face, H = 0.2):
    /// the seeded mesh is valid and constrained Delaunay (the pipeline
    /// verifies it) with volume 1, and some of its interior vertices are
    /// apexes of its surface triangles (the refinement never splits those,
    /// so they are the triangles that were seeded); without seeding none
    /// is.
    #[test]
    fn offset_seeding_puts_apexes_on_the_surface_triangles() {
        let (points, triangles) = cvdt_test_support::box_mesh(DVec3::ZERO, DVec3::ONE, 3);
        let input = crate::Input {
            tri_refs: vec![1; triangles.len()],
            points,
            triangles,
            point_sizes: None,
            faces: None,
        };
        let run = |offset: f64| {
            let config = crate::Config {
                sizing: Some(cvdt_sizing::SizingSpec::Constant(0.2)),
                until: crate::Stage::Initial,
                refine: RefineConfig {
                    offset,
                    ..RefineConfig::default()
                },
                ..crate::Config::default()
            };
            let mesh = crate::run(&input, &config, &mut |_| {}).unwrap().initial.mesh;
            let vol: f64 = mesh.domain_tets().map(|t| mesh.volume(t)).sum();
            assert!((vol - 1.0).abs() < 1e-12, "volume {vol}");
            let apexes = offset_candidates(&mesh, 0.8, &|_| 0.2);
            assert!(apexes
                .iter()
                .all(|(p, r)| *r == 1 && p.cmpgt(DVec3::ZERO).all() && p.cmplt(DVec3::ONE).all()));
            (0..mesh.num_points() as u32)
                .map(VertId)
                .filter(|&v| mesh.vert_kind(v) == VertKind::Interior)
                .filter(|&v| apexes.iter().any(|(p, _)| (*p - mesh.point(v)).length() < 1e-12))
                .count()
        };
        let seeded = run(0.8);
        assert!(seeded > 10, "{seeded} apexes");
        assert_eq!(run(0.0), 0, "no apex without seeding");
    }

    /// A single coarse tetrahedron kept as it is (`surface_refine: None`):
    /// no interior edge to divide, but the apexes of its faces at the size's
    /// height start the interior, which then follows H (it stayed one
    /// element at any size).
    #[test]
    fn a_coarse_tetrahedron_kept_as_it_is_gets_an_interior() {
        let input = crate::Input {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
            tri_refs: vec![1; 4],
            point_sizes: None,
            faces: None,
        };
        let config = crate::Config {
            sizing: Some(cvdt_sizing::SizingSpec::Constant(0.1)),
            until: crate::Stage::Initial,
            surface_refine: None,
            ..crate::Config::default()
        };
        let mesh = crate::run(&input, &config, &mut |_| {}).unwrap().initial.mesh;
        let interior = (0..mesh.num_points() as u32)
            .filter(|&v| mesh.vert_kind(VertId(v)) == VertKind::Interior)
            .count();
        // A volume of 1/6 at spacing 0.1: some two hundred points.
        assert!(interior > 100, "{interior} interior vertices");
        let vol: f64 = mesh.domain_tets().map(|t| mesh.volume(t)).sum();
        assert!((vol - 1.0 / 6.0).abs() < 1e-15, "volume {vol}");
    }

    #[test]
    fn short_edges_are_not_divided() {
        assert!(edge_division(0.1, 0.1, 0.1).is_empty());
    }
}
