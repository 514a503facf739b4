//! Surface refinement to the sizing field: the refined surface is a valid
//! closed surface covering exactly the input (area and enclosed volume per
//! surface id, every new vertex on its input triangle), its edges follow
//! `H`, its triangles are well shaped, the input's vertices stay first, and
//! a surface already at the size is left alone.

use cvdt_boundary_recovery::surface::{validate_surface, Surface};
use cvdt_boundary_recovery::{
    classify_regions, open_folds, recover, refine_surface, RecoveryOptions, RefineSurfaceError,
    RefinedSurface, SurfaceRefineOptions,
};
use cvdt_test_support as shapes;
use cvdt_test_support::TriSurface;
use glam::{DMat3, DVec3};

fn surface(s: &TriSurface, refs: &[i32]) -> Surface {
    validate_surface(&s.0, &s.1, refs, &Default::default()).expect("valid input")
}

fn area(p: [DVec3; 3]) -> f64 {
    (p[1] - p[0]).cross(p[2] - p[0]).length() / 2.0
}

/// Signed volume enclosed by the triangles with surface id `r`.
fn volume(points: &[DVec3], tris: &[[u32; 3]], refs: &[i32], r: i32) -> f64 {
    tris.iter()
        .zip(refs)
        .filter(|(_, &x)| x == r)
        .map(|(t, _)| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

fn total_area(points: &[DVec3], tris: &[[u32; 3]], refs: &[i32], r: i32) -> f64 {
    tris.iter()
        .zip(refs)
        .filter(|(_, &x)| x == r)
        .map(|(t, _)| area(t.map(|v| points[v as usize])))
        .sum()
}

/// Every property of a refined surface against its input, at size `h`.
fn check(
    name: &str,
    input: &TriSurface,
    refs: &[i32],
    h: f64,
    (longest_allowed, smallest_angle): (f64, f64),
    out: &RefinedSurface,
) {
    let (points, tris) = input;
    assert_eq!(
        &out.points[..points.len()],
        &points[..],
        "{name}: input points first"
    );
    assert_eq!(out.points.len(), points.len() + out.parents.len(), "{name}");
    // A valid closed surface (validation: closed, manifold, oriented, no
    // self-intersection).
    let refined = validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default())
        .unwrap_or_else(|e| panic!("{name}: refined surface invalid: {e}"));
    assert_eq!(
        refined.num_regions(),
        surface(input, refs).num_regions(),
        "{name}"
    );
    // Same area and enclosed volume per surface id.
    let mut ids: Vec<i32> = refs.to_vec();
    ids.sort_unstable();
    ids.dedup();
    for &r in &ids {
        let (a0, a1) = (
            total_area(points, tris, refs, r),
            total_area(&out.points, &out.triangles, &out.tri_refs, r),
        );
        assert!(
            (a0 - a1).abs() <= 1e-12 * a0,
            "{name}: area of id {r}: {a0} -> {a1}"
        );
        let (v0, v1) = (
            volume(points, tris, refs, r),
            volume(&out.points, &out.triangles, &out.tri_refs, r),
        );
        assert!(
            (v0 - v1).abs() <= 1e-12 * v0.abs().max(1.0),
            "{name}: volume of id {r}: {v0} -> {v1}"
        );
    }
    // Every new vertex on its input triangle.
    for (k, &(t, w)) in out.parents.iter().enumerate() {
        let p = out.points[points.len() + k];
        let c = tris[t as usize].map(|v| points[v as usize]);
        let q = c[0] * w[0] + c[1] * w[1] + c[2] * w[2];
        let scale = c.iter().map(|x| x.abs().max_element()).fold(1.0, f64::max);
        assert!(
            w.iter().all(|&x| x > -1e-9),
            "{name}: vertex {k} outside triangle {t}: {w:?}"
        );
        assert!(
            p.distance(q) <= 1e-12 * scale,
            "{name}: vertex {k} off triangle {t}"
        );
    }
    // Edges follow H: none longer than `longest_allowed` H, mean near H;
    // smallest angle.
    let (mut longest, mut sum, mut n, mut min_angle) = (0.0f64, 0.0, 0, f64::INFINITY);
    for t in &out.triangles {
        let p = t.map(|v| out.points[v as usize]);
        for i in 0..3 {
            let (a, b, c) = (p[i], p[(i + 1) % 3], p[(i + 2) % 3]);
            let e = a.distance(b) / h;
            longest = longest.max(e);
            sum += e;
            n += 1;
            min_angle = min_angle.min((b - a).angle_between(c - a).to_degrees());
        }
    }
    let mean = sum / n as f64;
    assert!(longest <= longest_allowed, "{name}: an edge of {longest} H");
    assert!((0.75..=1.15).contains(&mean), "{name}: mean edge {mean} H");
    assert!(
        min_angle >= smallest_angle,
        "{name}: a triangle angle of {min_angle}°"
    );
}

fn refine(s: &TriSurface, refs: &[i32], h: f64) -> Result<Option<RefinedSurface>, RefineSurfaceError> {
    refine_surface(&surface(s, refs), &|_, _| h, &SurfaceRefineOptions::default())
}

#[test]
fn a_coarse_cube_is_refined_to_the_size_and_keeps_its_geometry() {
    let cube = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
    let refs = vec![1; cube.1.len()];
    let out = refine(&cube, &refs, 0.1).unwrap().expect("refined");
    check("cube", &cube, &refs, 0.1, (1.6, 20.0), &out);
    // The 12 cube edges; the faces' diagonals vanish in the retriangulation.
    assert_eq!(out.split_edges, 12);
    assert_eq!(out.patches, 6);
    // On an axis-aligned face the constant coordinate is exact.
    for p in &out.points {
        assert!(
            p.to_array().iter().any(|&x| x == 0.0 || x == 1.0),
            "{p} off the faces"
        );
    }
}

/// A box rotated off the axes, 12 triangles.
fn tilted_box(hi: DVec3) -> TriSurface {
    let (points, tris) = shapes::box_mesh(DVec3::ZERO, hi, 1);
    let rot = DMat3::from_euler(glam::EulerRot::XYZ, 0.3, -0.5, 0.9);
    (
        points.iter().map(|&p| rot * p + DVec3::splat(2.5)).collect(),
        tris,
    )
}

/// The refined surface recovered and classified, its folds opened: the
/// number opened, the domain's volume and the smallest `6 V / L^3` (`L`
/// the longest edge) of its tetrahedra on the boundary (with a constrained
/// face). Flat tetrahedra of four nearly coplanar and cocircular points
/// inside the domain are left: the symmetry of these inputs makes them (a
/// rectangle through the middle of the icosahedron), and interior points
/// inserted later take their place.
fn mesh_refined(out: &RefinedSurface) -> (usize, f64, f64) {
    let s = validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default()).unwrap();
    let mut rec = recover(&s, &RecoveryOptions::default()).unwrap();
    classify_regions(&mut rec, &s);
    let opened = open_folds(&mut rec, &out.tri_patch);
    let mesh = rec.delaunay.mesh();
    // Still valid, and Delaunay: only regions and constraint marks changed.
    mesh.check(cvdt_tetmesh::CheckOptions::delaunay())
        .unwrap_or_else(|e| panic!("invalid mesh after opening folds: {e}"));
    let (mut volume, mut flattest) = (0.0, f64::INFINITY);
    for t in mesh.finite_tets() {
        if mesh.region(t) == cvdt_tetmesh::EXTERIOR {
            continue;
        }
        let p = mesh.tet(t).map(|v| mesh.point(v));
        let l = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| p[i].distance(p[j]))
            .fold(0.0, f64::max);
        volume += mesh.volume(t);
        if (0..4).any(|i| mesh.is_constrained(t, i)) {
            flattest = flattest.min(6.0 * mesh.volume(t) / l.powi(3));
        }
    }
    (opened, volume, flattest)
}

#[test]
fn tilted_and_curved_outer_surfaces_are_refined_without_flat_tetrahedra() {
    // A rotated box: its faces are refined in their (tilted) planes, new
    // vertices within rounding of them.
    let tilted = tilted_box(DVec3::new(1.0, 0.7, 0.4));
    let refs = vec![7; tilted.1.len()];
    let out = refine(&tilted, &refs, 0.08).unwrap().expect("refined");
    // Rounding makes each face two patches, the halves of a rectangle
    // (the input's angles go down to atan(0.4) = 21.8°).
    check("tilted box", &tilted, &refs, 0.08, (1.6, 15.0), &out);
    assert!(off_plane(&tilted, &out) <= 4.0 * f64::EPSILON * 3.5);
    // A coarse sphere (icosahedron): every triangle its own patch.
    let ico = shapes::icosphere(DVec3::new(0.3, -0.2, 0.1), 1.0, 0, true);
    let ico_refs = vec![1; ico.1.len()];
    let ico_out = refine(&ico, &ico_refs, 0.1).unwrap().expect("refined");
    check("icosahedron", &ico, &ico_refs, 0.1, (1.6, 20.0), &ico_out);
    // Meshed: no flat tetrahedron between two faces of one patch (the
    // symmetric new vertices are shifted off their cocircular positions),
    // and the volume is the input's.
    for (name, input, out) in [("tilted box", &tilted, &out), ("icosahedron", &ico, &ico_out)] {
        let (_, volume, flattest) = mesh_refined(out);
        let v0 = volume_of(input);
        assert!(
            (volume - v0).abs() <= 1e-12 * v0,
            "{name}: volume {volume} for {v0}"
        );
        assert!(
            flattest > 1e-6,
            "{name}: a flat tetrahedron ({flattest}) on the boundary"
        );
    }
}

#[test]
fn folds_of_nearly_coplanar_faces_are_opened() {
    // Rotated 12-triangle cubes, not refined: rounding puts the four
    // corners of a face (cocircular) off one plane, and the Delaunay
    // tetrahedralization of the corners may hold the flat tetrahedron of
    // a face on the inside of its two triangles. `open_folds` moves every
    // such one out.
    let mut opened = 0;
    for k in 0..40 {
        let (points, tris) = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
        let a = k as f64 * 0.37;
        let rot = DMat3::from_euler(glam::EulerRot::XYZ, a, 0.5 * a + 0.1, 0.3 * a - 0.2);
        let cube: TriSurface = (points.iter().map(|&p| rot * p).collect(), tris);
        let refs = vec![1; cube.1.len()];
        let s = surface(&cube, &refs);
        let (patches, _) = cvdt_boundary_recovery::refine_surface::flat_patches(&s);
        let out = RefinedSurface {
            points: cube.0.clone(),
            triangles: cube.1.clone(),
            tri_refs: refs,
            tri_patch: patches,
            parents: Vec::new(),
            split_edges: 0,
            patches: 0,
            kept_degenerate: Vec::new(),
        };
        let (n, volume, flattest) = mesh_refined(&out);
        opened += n;
        assert!((volume - 1.0).abs() <= 1e-12, "rotation {k}: volume {volume}");
        assert!(
            flattest > 1e-6,
            "rotation {k}: a flat tetrahedron ({flattest}) on the boundary"
        );
    }
    assert!(opened > 0, "no fold to open: the test no longer tests it");
}

#[test]
fn a_tilted_interface_is_refined_and_keeps_its_two_regions() {
    // A rotated unit box inside an axis-aligned one, two regions: both
    // surfaces are refined, and the mesh has both regions with their
    // volumes and no flat tetrahedron at either surface.
    let outer = shapes::box_mesh(DVec3::ZERO, DVec3::splat(5.0), 1);
    let inner = tilted_box(DVec3::ONE);
    let (n_outer, n_inner) = (outer.1.len(), inner.1.len());
    let nested = shapes::merge(outer, inner);
    let refs: Vec<i32> = (0..n_outer).map(|_| 1).chain((0..n_inner).map(|_| 2)).collect();
    let out = refine(&nested, &refs, 0.25).unwrap().expect("refined");
    check("tilted inclusion", &nested, &refs, 0.25, (1.6, 20.0), &out);
    let inner_refined = out.tri_refs.iter().filter(|&&r| r == 2).count();
    assert!(
        inner_refined > 8 * n_inner,
        "{inner_refined} triangles on the inclusion"
    );
    let s = validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default()).unwrap();
    let mut rec = recover(&s, &RecoveryOptions::default()).unwrap();
    let report = classify_regions(&mut rec, &s);
    open_folds(&mut rec, &out.tri_patch);
    assert_eq!(report.regions.len(), 2, "{report:?}");
    let mesh = rec.delaunay.mesh();
    let mut volumes = std::collections::BTreeMap::new();
    for t in mesh.domain_tets() {
        *volumes.entry(mesh.region(t)).or_insert(0.0) += mesh.volume(t);
        if (0..4).any(|i| mesh.is_constrained(t, i)) {
            let p = mesh.tet(t).map(|v| mesh.point(v));
            let l = (1..4).map(|i| p[0].distance(p[i])).fold(0.0, f64::max);
            assert!(
                mesh.volume(t) > 1e-9 * l.powi(3),
                "a flat tetrahedron at a surface"
            );
        }
    }
    let v: Vec<f64> = volumes.values().copied().collect();
    let (big, small) = (v[0].max(v[1]), v[0].min(v[1]));
    assert!(
        (small - 1.0).abs() < 1e-12 && (big - 124.0).abs() < 1e-10,
        "{volumes:?}"
    );
}

/// Volume enclosed by a closed surface.
fn volume_of(s: &TriSurface) -> f64 {
    s.1.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| s.0[v as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[test]
fn a_plate_with_holes_and_an_inclusion_keep_their_ids_and_regions() {
    // Planar patches with holes (the plate's faces around the through-holes).
    let plate = shapes::plate_with_holes(2, 0.25, 0.125);
    let refs = vec![1; plate.1.len()];
    let out = refine(&plate, &refs, 0.04).unwrap().expect("refined");
    check("plate", &plate, &refs, 0.04, (1.6, 20.0), &out);
    // A box in a box, the inner one an interface with its own id.
    let outer = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
    let inner = shapes::box_mesh(DVec3::splat(0.25), DVec3::splat(0.75), 1);
    let (n_outer, n_inner) = (outer.1.len(), inner.1.len());
    let nested = shapes::merge(outer, inner);
    let refs: Vec<i32> = (0..n_outer).map(|_| 1).chain((0..n_inner).map(|_| 2)).collect();
    let out = refine(&nested, &refs, 0.1).unwrap().expect("refined");
    check("nested boxes", &nested, &refs, 0.1, (1.6, 20.0), &out);
    // And it meshes: recovery of the refined surface, two regions.
    let s = validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default()).unwrap();
    let mut rec = recover(&s, &RecoveryOptions::default()).unwrap();
    let report = classify_regions(&mut rec, &s);
    assert_eq!(report.regions.len(), 2, "{report:?}");
}

#[test]
fn a_graded_size_grades_the_surface() {
    let cube = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
    let refs = vec![1; cube.1.len()];
    let h = |p: DVec3| 0.04 + 0.2 * p.x;
    let out = refine_surface(
        &surface(&cube, &refs),
        &|_, p| h(p),
        &SurfaceRefineOptions::default(),
    )
    .unwrap()
    .expect("refined");
    // Edges near x = 0 are about five times shorter than near x = 1.
    let mean_len = |lo: f64, hi: f64| {
        let (mut s, mut n) = (0.0, 0);
        for t in &out.triangles {
            let p = t.map(|v| out.points[v as usize]);
            for i in 0..3 {
                let m = 0.5 * (p[i] + p[(i + 1) % 3]);
                if (lo..hi).contains(&m.x) {
                    s += p[i].distance(p[(i + 1) % 3]) / h(m);
                    n += 1;
                }
            }
        }
        s / n as f64
    };
    for (lo, hi) in [(0.0, 0.2), (0.8, 1.0)] {
        let m = mean_len(lo, hi);
        assert!((0.7..=1.2).contains(&m), "edges in x in [{lo}, {hi}): {m} H");
    }
}

#[test]
fn a_surface_at_the_size_is_kept_and_bad_sizes_are_refused() {
    let cube = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 10);
    let refs = vec![1; cube.1.len()];
    assert_eq!(refine(&cube, &refs, 0.1).unwrap(), None);
    let e = refine(&cube, &refs, f64::NAN).unwrap_err();
    assert!(matches!(e, RefineSurfaceError::BadSize { .. }), "{e}");
    let e = refine(&cube, &refs, -1.0).unwrap_err();
    assert!(e.to_string().contains("must be finite and > 0"), "{e}");
}

#[test]
fn refinement_is_deterministic_and_bounded() {
    let cube = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
    let refs = vec![1; cube.1.len()];
    assert_eq!(
        refine(&cube, &refs, 0.07).unwrap(),
        refine(&cube, &refs, 0.07).unwrap()
    );
    let opts = SurfaceRefineOptions {
        max_vertices: 100,
        ..SurfaceRefineOptions::default()
    };
    let e = refine_surface(&surface(&cube, &refs), &|_, _| 0.01, &opts).unwrap_err();
    assert_eq!(e, RefineSurfaceError::TooManyVertices { limit: 100 });
}

/// Largest distance of a new vertex from the plane of its input triangle.
fn off_plane(input: &TriSurface, out: &RefinedSurface) -> f64 {
    let (points, tris) = input;
    let mut worst = 0.0f64;
    for (k, &(t, _)) in out.parents.iter().enumerate() {
        let p = out.points[points.len() + k];
        let [a, b, c] = tris[t as usize].map(|v| points[v as usize]);
        let n = (b - a).cross(c - a).normalize();
        worst = worst.max((p - a).dot(n).abs());
    }
    worst
}

#[test]
fn a_box_far_from_the_origin_keeps_its_planes_exactly() {
    // Lifting a point onto its plane is exact on an axis-aligned patch,
    // at 1e6 too (through `n · x = n · origin` it would cancel).
    let (points, tris) = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
    let shift = DVec3::new(1e6, -1e6, 1e6);
    let input = (points.iter().map(|&p| p + shift).collect::<Vec<_>>(), tris);
    let refs = vec![1; input.1.len()];
    let out = refine(&input, &refs, 0.1).unwrap().expect("refined");
    assert_eq!(off_plane(&input, &out), 0.0);
    let o = input.0[0];
    let rel = |ps: &[DVec3]| ps.iter().map(|&p| p - o).collect::<Vec<_>>();
    let (v0, v1) = (
        volume(&rel(&input.0), &input.1, &refs, 1),
        volume(&rel(&out.points), &out.triangles, &out.tri_refs, 1),
    );
    assert!((v0 - v1).abs() <= 1e-12, "volume {v0} -> {v1}");
}

#[test]
fn tiny_coordinates_stay_in_the_predicates_range() {
    // A box [-s, s]^3: circumcentres on its symmetry planes came out at
    // 1e-41 (refused by the surface validation: the pipeline failed on a
    // valid input) or below 2e-43 (refused by spade: the whole surface was
    // left unrefined); such rounding noise is now 0.
    for s in [1e-25, 1e-27, 1e-30] {
        let (points, tris) = shapes::box_mesh(DVec3::splat(-s), DVec3::splat(s), 1);
        let refs = vec![1; tris.len()];
        let input = (points, tris);
        let out = refine(&input, &refs, 0.3 * s)
            .unwrap_or_else(|e| panic!("{s}: {e}"))
            .expect("refined");
        validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default())
            .unwrap_or_else(|e| panic!("{s}: refined surface invalid: {e}"));
        let v = volume(&out.points, &out.triangles, &out.tri_refs, 1);
        assert!((v / (8.0 * s * s * s) - 1.0).abs() < 1e-12, "{s}: volume {v}");
    }
}

#[test]
fn a_large_fine_patch_with_a_coarse_part_is_refined_and_parents_hold_their_points() {
    // One face of a box much finer than the rest (the parent lookup used to
    // scan the whole patch for every face in every round).
    let fine = shapes::box_mesh(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.25), 40);
    let (mut points, tris) = fine;
    // Stretch the part x > 0.5 to x in (0.5, 10.5]: its triangles become
    // 0.5 long, 5 H.
    for p in &mut points {
        if p.x > 0.5 {
            p.x = 0.5 + (p.x - 0.5) * 20.0;
        }
    }
    let input = (points, tris);
    let refs = vec![1; input.1.len()];
    let out = refine(&input, &refs, 0.1).unwrap().expect("refined");
    let (points, tris) = &input;
    for (k, &(t, w)) in out.parents.iter().enumerate() {
        let p = out.points[points.len() + k];
        let c = tris[t as usize].map(|v| points[v as usize]);
        assert!(
            w.iter().all(|&x| x > -1e-9),
            "vertex {k} outside triangle {t}: {w:?}"
        );
        assert!(p.distance(c[0] * w[0] + c[1] * w[1] + c[2] * w[2]) < 1e-12);
    }
    validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default()).unwrap();
}

/// A rotated wedge whose two caps are fans of long thin triangles from one
/// apex, the first of each fan 4 long and 1e-4 wide (2.5e-5 rad), at 20 rotations: the plane
/// of a patch is taken from its best-shaped triangle, so its new vertices
/// are within rounding of the input plane. (From the first triangle, whose
/// normal is off by rounding over its small angle, they were up to 1.3e-12
/// off it, 4 from the apex.)
#[test]
fn a_fan_of_thin_triangles_is_refined_on_its_plane() {
    let ys = [-0.3, -0.3 + 1e-4, -0.3 + 2e-4, 0.0, 0.3 - 1e-4, 0.3];
    for k in 0..20 {
        let a = k as f64;
        let rot = DMat3::from_euler(
            glam::EulerRot::XYZ,
            0.7 + 0.31 * a,
            -0.4 + 0.17 * a,
            1.1 - 0.23 * a,
        );
        let mut cap = vec![DVec3::ZERO];
        cap.extend(ys.iter().map(|&y| DVec3::new(4.0, y, 0.0)));
        let n = cap.len() as u32;
        let points: Vec<DVec3> = cap
            .iter()
            .chain(
                cap.iter()
                    .map(|p| *p + DVec3::new(0.0, 0.0, 0.5))
                    .collect::<Vec<_>>()
                    .iter(),
            )
            .map(|&p| rot * p)
            .collect();
        let mut tris = Vec::new();
        for k in 1..n - 1 {
            tris.push([0, k + 1, k]);
            tris.push([n, n + k, n + k + 1]);
        }
        for k in 0..n {
            let k1 = (k + 1) % n;
            tris.push([k, k1, n + k1]);
            tris.push([k, n + k1, n + k]);
        }
        let input = (points, tris);
        let refs = vec![1; input.1.len()];
        let out = refine(&input, &refs, 0.1).unwrap().expect("refined");
        // The caps' planes, from the rotation (not from any input triangle).
        let normal = rot * DVec3::Z;
        let mut worst = 0.0f64;
        for (k, &(t, _)) in out.parents.iter().enumerate() {
            let p = out.points[input.0.len() + k];
            let a = input.0[input.1[t as usize][0] as usize];
            if t < 2 * (n - 2) {
                worst = worst.max((p - a).dot(normal).abs());
            }
        }
        assert!(
            worst < 1e-14,
            "rotation {k}: new cap vertices {worst:e} off their plane"
        );
        validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default())
            .expect("the refined surface is valid");
    }
}

#[test]
fn a_patch_that_cannot_be_retriangulated_is_kept_and_the_rest_refined() {
    // A unit cube beside a triangular prism 1e-13 thick: the prism's faces
    // are all within rounding of one plane, so they make one flat patch,
    // which folds onto itself in 2D and cannot be retriangulated. It keeps
    // its triangles; the cube is refined.
    let cube = shapes::box_mesh(DVec3::ZERO, DVec3::ONE, 1);
    let t = 1e-13;
    let prism: TriSurface = (
        vec![
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(4.0, 0.0, 0.0),
            DVec3::new(3.0, 1.0, 0.0),
            DVec3::new(3.0, 0.0, t),
            DVec3::new(4.0, 0.0, t),
            DVec3::new(3.0, 1.0, t),
        ],
        vec![
            [0, 2, 1],
            [3, 4, 5],
            [0, 1, 4],
            [0, 4, 3],
            [0, 3, 5],
            [0, 5, 2],
            [1, 2, 5],
            [1, 5, 4],
        ],
    );
    let n_cube = cube.1.len();
    let both = shapes::merge(cube, prism.clone());
    let refs = vec![1; both.1.len()];
    let out = refine(&both, &refs, 0.2).unwrap().expect("refined");
    assert_eq!(out.kept_degenerate.len(), 1, "{:?}", out.kept_degenerate);
    assert!(out.kept_degenerate[0] >= n_cube, "{:?}", out.kept_degenerate);
    // Two such prisms: both kept (found in one pass).
    let second = (
        prism.0.iter().map(|&p| p + DVec3::new(0.0, 3.0, 0.0)).collect(),
        prism.1.clone(),
    );
    let three = shapes::merge(both.clone(), second);
    let out3 = refine(&three, &vec![1; three.1.len()], 0.2)
        .unwrap()
        .expect("refined");
    assert_eq!(out3.kept_degenerate.len(), 2, "{:?}", out3.kept_degenerate);
    // The prism's triangles are kept as they are; the cube is refined.
    // The merge puts the cube's 8 points first.
    let shift = (both.0.len() - prism.0.len()) as u32;
    let mut kept: Vec<[u32; 3]> = prism.1.iter().map(|t| t.map(|v| v + shift)).collect();
    let mut got: Vec<[u32; 3]> = out
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&v| v >= shift && v < shift + 6))
        .collect();
    for t in kept.iter_mut().chain(got.iter_mut()) {
        let k = (0..3).min_by_key(|&i| t[i]).unwrap();
        t.rotate_left(k);
    }
    kept.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, kept);
    assert!(out.triangles.len() > both.1.len() + 100, "the cube is refined");
    validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default()).unwrap();
}

#[test]
fn a_curved_surface_with_a_few_long_edges_gets_no_sliver_triangle() {
    // The shell fixture at its own sizes: three edges are longer than
    // 1.6 H, so the six curved triangles around them (each its own patch)
    // are retriangulated. A refinement point at the midpoint of a patch's
    // boundary edge, moved off it by rounding or the shift of a tilted
    // patch, made triangles 1e-8 high there, on both sides of the edge.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let mesh = cvdt_io::read_surface(&dir.join("shell.mesh")).unwrap();
    let sizes = cvdt_io::sol::read_sol(&dir.join("shell.sol")).unwrap();
    let s = validate_surface(&mesh.points, &mesh.triangles, &mesh.tri_refs, &Default::default()).unwrap();
    let size = |t: usize, p: DVec3| {
        let tri = mesh.triangles[t];
        let w = cvdt_boundary_recovery::refine_surface::barycentric(tri.map(|v| mesh.points[v as usize]), p);
        (0..3).map(|k| w[k] * sizes[tri[k] as usize]).sum::<f64>()
    };
    let out = refine_surface(&s, &size, &SurfaceRefineOptions::default())
        .unwrap()
        .expect("refined");
    let smallest_angle = |points: &[DVec3], tris: &[[u32; 3]]| {
        tris.iter()
            .flat_map(|t| {
                let p = t.map(|v| points[v as usize]);
                (0..3).map(move |i| {
                    (p[(i + 1) % 3] - p[i])
                        .angle_between(p[(i + 2) % 3] - p[i])
                        .to_degrees()
                })
            })
            .fold(f64::INFINITY, f64::min)
    };
    let before = smallest_angle(&mesh.points, &mesh.triangles);
    let after = smallest_angle(&out.points, &out.triangles);
    assert!(!out.parents.is_empty());
    assert!(
        after >= 0.5 * before.min(30.0),
        "smallest angle {before}° -> {after}°"
    );
}

#[test]
fn a_vertex_just_off_an_edge_needs_no_steiner_point() {
    // A rotated unit cube whose face has a vertex 1e-9 from an edge (a
    // sliver triangle, as exporters make; a reviewer's generated input).
    // The split points of the long edge beside it were shifted along it by
    // up to 1e-7 (the shift against cocircular points on tilted patches),
    // and recovery needed 59 Steiner points there, with four times the bad
    // elements in the end; next to a sliver they are now shifted by less.
    let points: Vec<DVec3> = [
        [0.8498518099010419, -0.12821973329784786, -0.10635601158821337],
        [0.12685542673032318, -0.7037140850736394, -0.48856339115619196],
        [-0.3492974359116175, -0.6894618208780181, 0.3906836300859522],
        [0.3736989472591012, -0.11396746910222655, 0.7728910096539308],
        [0.3492974359116175, 0.6894618208780181, -0.3906836300859522],
        [-0.3736989472591012, 0.11396746910222655, -0.7728910096539308],
        [-0.8498518099010419, 0.12821973329784786, 0.10635601158821337],
        [-0.12685542673032318, 0.7037140850736394, 0.48856339115619196],
        [0.4883536178395297, -0.4159669091714914, -0.2974597004929556],
    ]
    .map(DVec3::from_array)
    .to_vec();
    let tris: Vec<[u32; 3]> = [
        [1, 9, 2],
        [1, 3, 9],
        [9, 3, 2],
        [1, 4, 3],
        [5, 6, 7],
        [5, 7, 8],
        [1, 2, 6],
        [1, 6, 5],
        [3, 4, 8],
        [3, 8, 7],
        [2, 3, 7],
        [2, 7, 6],
        [4, 1, 5],
        [4, 5, 8],
    ]
    .map(|t| t.map(|v| v - 1))
    .to_vec();
    let cube: TriSurface = (points, tris);
    let refs = vec![1; cube.1.len()];
    assert!((volume_of(&cube) - 1.0).abs() < 1e-9, "a closed outward cube");
    let out = refine(&cube, &refs, 0.1).unwrap().expect("refined");
    let s = validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default()).unwrap();
    let rec = recover(&s, &RecoveryOptions::default()).unwrap();
    let steiner = rec.steiner_edge + rec.steiner_face;
    assert!(steiner <= 5, "{steiner} Steiner points");
}

/// The torus fixture (input edges 0.059-0.122) at a constant size below
/// its own: the edges longer than 1.6 H are split, and so is every input
/// edge left whole that is the side opposite an angle above 100° of a new
/// triangle. Without that rule, input edges of 1.5-1.6 H left whole
/// between split triangles were the long sides of obtuse triangles (up to
/// 144.6° at H = 0.055, smallest angle 13.7°), and two of those across a
/// bent edge made flat tetrahedra that no flip removes.
#[test]
fn edges_just_under_the_limit_are_split_beside_split_ones() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let mesh = cvdt_io::read_surface(&dir.join("torus.mesh")).unwrap();
    let input: TriSurface = (mesh.points.clone(), mesh.triangles.clone());
    for h in [0.055, 0.06] {
        let out = refine(&input, &mesh.tri_refs, h).unwrap().expect("refined");
        // At 0.055 every edge is refined (the mean edge follows H); at 0.06
        // the edges under 1.6 H beside no split one are kept.
        if h == 0.055 {
            check("torus", &input, &mesh.tri_refs, h, (1.6, 25.0), &out);
        }
        validate_surface(&out.points, &out.triangles, &out.tri_refs, &Default::default()).unwrap();
        let angles: Vec<f64> = out
            .triangles
            .iter()
            .flat_map(|t| {
                let p = t.map(|v| out.points[v as usize]);
                (0..3).map(move |i| {
                    (p[(i + 1) % 3] - p[i])
                        .angle_between(p[(i + 2) % 3] - p[i])
                        .to_degrees()
                })
            })
            .collect();
        let largest = angles.iter().copied().fold(0.0, f64::max);
        let smallest = angles.iter().copied().fold(180.0, f64::min);
        assert!(largest <= 121.0, "H = {h}: a triangle angle of {largest}°");
        assert!(smallest >= 25.0, "H = {h}: a triangle angle of {smallest}°");
    }
}
