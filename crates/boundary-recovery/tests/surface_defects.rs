//! One hand-made input per defect class of surface validation, checking the
//! typed error and the place it names; and touching-but-not-crossing inputs
//! that must pass.

use cvdt_boundary_recovery::surface::{validate_surface, ShellKind, Surface, SurfaceError, SurfaceOptions};
use cvdt_predicates::CoordinateError;
use cvdt_test_support::{box_mesh, box_with_cavity, merge, reversed, TriSurface};
use glam::DVec3;

fn validate(s: &TriSurface) -> Result<Surface, SurfaceError> {
    validate_surface(&s.0, &s.1, &vec![1; s.1.len()], &SurfaceOptions::default())
}

fn cube() -> TriSurface {
    box_mesh(DVec3::ZERO, DVec3::ONE, 1)
}

/// A positively oriented tetrahedron surface with corner `o` and edge `h`.
fn tet(o: DVec3, h: f64) -> TriSurface {
    let p = vec![o, o + DVec3::X * h, o + DVec3::Y * h, o + DVec3::Z * h];
    (p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
}

#[test]
fn tetrahedron_and_cube_pass() {
    let s = validate(&tet(DVec3::ZERO, 1.0)).expect("tet");
    assert!((s.shells()[0].volume - 1.0 / 6.0).abs() < 1e-15);
    let s = validate(&cube()).expect("cube");
    assert_eq!(s.num_planar_patches(), 6);
    assert_eq!(s.corners().len(), 8);
    assert_eq!(s.feature_edges().len(), 12);
}

#[test]
fn ref_count_and_empty() {
    let c = cube();
    let e = validate_surface(&c.0, &c.1, &[1, 2], &SurfaceOptions::default()).unwrap_err();
    assert_eq!(
        e,
        SurfaceError::RefCount {
            triangles: 12,
            refs: 2
        }
    );
    let e = validate_surface(&c.0, &[], &[], &SurfaceOptions::default()).unwrap_err();
    assert_eq!(e, SurfaceError::Empty);
}

#[test]
fn bad_coordinates() {
    let mut c = cube();
    c.0[5].y = f64::NAN;
    assert!(matches!(
        validate(&c),
        Err(SurfaceError::Coordinate(CoordinateError::NotFinite {
            point: 5,
            axis: 1,
            ..
        }))
    ));
    let mut c = cube();
    c.0[3].z = 1e50;
    assert!(matches!(
        validate(&c),
        Err(SurfaceError::Coordinate(CoordinateError::OutOfRange {
            point: 3,
            axis: 2,
            ..
        }))
    ));
}

#[test]
fn index_out_of_range() {
    let mut c = cube();
    c.1[4][2] = 8;
    assert_eq!(
        validate(&c).unwrap_err(),
        SurfaceError::IndexOutOfRange {
            triangle: 4,
            vertex: 8,
            num_points: 8
        }
    );
}

#[test]
fn zero_area_triangles() {
    let mut c = cube();
    c.1[2] = [c.1[2][0], c.1[2][0], c.1[2][1]];
    assert!(matches!(
        validate(&c),
        Err(SurfaceError::ZeroArea { triangle: 2, .. })
    ));
    // Three exactly collinear points, not axis-aligned.
    let p = vec![
        DVec3::ZERO,
        DVec3::new(1.0, 2.0, 3.0),
        DVec3::new(0.5, 1.0, 1.5),
        DVec3::new(0.0, 0.0, 1.0),
    ];
    let e = validate(&(p, vec![[0, 1, 3], [0, 3, 2], [1, 0, 2]])).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::ZeroArea {
                triangle: 2,
                verts: [1, 0, 2],
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn duplicate_triangle() {
    let mut c = cube();
    c.1.push(c.1[7]);
    assert!(matches!(
        validate(&c),
        Err(SurfaceError::DuplicateTriangle {
            first: 7,
            second: 12,
            ..
        })
    ));
    // Same vertex set, opposite orientation.
    let mut c = cube();
    let [a, b, d] = c.1[3];
    c.1.push([a, d, b]);
    assert!(matches!(
        validate(&c),
        Err(SurfaceError::DuplicateTriangle {
            first: 3,
            second: 12,
            ..
        })
    ));
}

#[test]
fn open_cube() {
    let mut c = cube();
    let removed = c.1.remove(5);
    let e = validate(&c).unwrap_err();
    let SurfaceError::OpenEdge { edge, .. } = e else {
        panic!("{e}")
    };
    assert!(
        edge.iter().all(|v| removed.contains(v)),
        "{edge:?} of {removed:?}"
    );
}

/// A cube whose triangles use two copies of one corner, 1e-12 apart (an
/// STL seam with rounding noise: exact welding leaves it open): the open
/// edge is reported with that pair as the likely cause. A cube opened by a
/// missing triangle, whose vertices are all far apart, is only open.
#[test]
fn open_cube_with_nearly_coincident_vertices_names_them() {
    let mut c = cube();
    let corner = c.1[0][0];
    let copy = c.0.len() as u32;
    c.0.push(c.0[corner as usize] + DVec3::new(1e-12, 0.0, 0.0));
    let t = c.1.iter().rposition(|t| t.contains(&corner)).unwrap();
    for v in &mut c.1[t] {
        if *v == corner {
            *v = copy;
        }
    }
    let e = validate(&c).unwrap_err();
    let SurfaceError::NearDuplicateVertices {
        defect,
        first,
        second,
        distance,
        pairs,
        ..
    } = &e
    else {
        panic!("{e}")
    };
    assert!(matches!(**defect, SurfaceError::OpenEdge { .. }), "{defect}");
    assert_eq!((*first, *second, *pairs), (corner, copy, 1));
    assert!((distance - 1e-12).abs() < 1e-15, "{distance}");
    let msg = e.to_string();
    assert!(
        msg.contains("the surface is open; vertices ")
            && msg.contains("are only 1.0e-12 apart: copies of one vertex")
            && msg.contains("merge vertices closer than 1.7e-6"),
        "{msg}"
    );
    // Farther than the tolerance (1e-6 of the diagonal): only open.
    c.0[copy as usize] = c.0[corner as usize] + DVec3::new(1e-5, 0.0, 0.0);
    assert!(matches!(validate(&c), Err(SurfaceError::OpenEdge { .. })));
}

#[test]
fn flipped_triangle() {
    let mut c = cube();
    c.1[6].swap(1, 2);
    let e = validate(&c).unwrap_err();
    let SurfaceError::InconsistentOrientation { first, second, .. } = e else {
        panic!("{e}")
    };
    assert!(first == 6 || second == 6, "{e}");
}

#[test]
fn non_manifold_edge() {
    // Two tetrahedra sharing the edge 0-1 (vertex ids shared, geometry apart).
    let (mut p, mut t) = tet(DVec3::ZERO, 1.0);
    p.push(DVec3::new(0.3, -1.0, -0.2));
    p.push(DVec3::new(0.3, -0.2, -1.0));
    // Tetrahedron 0, 1, 4, 5 oriented like the first.
    for tri in [[0, 4, 1], [0, 1, 5], [0, 5, 4], [1, 4, 5]] {
        t.push(tri);
    }
    let e = validate(&(p, t)).unwrap_err();
    assert!(
        matches!(&e, SurfaceError::NonManifoldEdge { edge: [0, 1], triangles, .. } if triangles.len() == 4),
        "{e}"
    );
}

#[test]
fn bow_tie_vertex() {
    // Two tetrahedra sharing only vertex 0.
    let a = tet(DVec3::ZERO, 1.0);
    let mut b = tet(DVec3::ZERO, -1.0);
    b.1.iter_mut().for_each(|t| t.swap(1, 2));
    let (mut p, mut t) = merge(a, b);
    // Weld the second apex (index 4) onto vertex 0.
    for tri in t.iter_mut().skip(4) {
        for v in tri.iter_mut() {
            if *v == 4 {
                *v = 0;
            }
        }
    }
    p[4] = DVec3::splat(7.0); // now unused
    let e = validate(&(p, t)).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::NonManifoldVertex {
                vertex: 0,
                fans: 2,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn intersecting_tetrahedra() {
    let s = merge(tet(DVec3::ZERO, 1.0), tet(DVec3::splat(0.2), 1.0));
    let e = validate(&s).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::ShellsIntersect {
                first_shell: 0,
                second_shell: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn touching_shells_are_an_intersection() {
    // Corner to corner, with distinct vertex ids.
    let s = merge(tet(DVec3::ZERO, 1.0), tet(DVec3::new(1.0, 0.0, 0.0), 1.0));
    assert!(matches!(validate(&s), Err(SurfaceError::ShellsIntersect { .. })));
    // Face to face, coplanar overlap.
    let s = merge(
        cube(),
        box_mesh(DVec3::new(1.0, 0.25, 0.25), DVec3::new(2.0, 0.75, 0.75), 1),
    );
    assert!(matches!(validate(&s), Err(SurfaceError::ShellsIntersect { .. })));
}

#[test]
fn self_intersecting_box() {
    // Push the centre of the top face through the bottom face.
    let (mut p, t) = box_mesh(DVec3::ZERO, DVec3::ONE, 2);
    let top = p
        .iter()
        .position(|q| *q == DVec3::new(0.5, 0.5, 1.0))
        .expect("top centre");
    p[top].z = -0.5;
    let e = validate(&(p, t)).unwrap_err();
    assert!(
        matches!(e, SurfaceError::SelfIntersection { shell: 0, .. }),
        "{e}"
    );
    // Fold flat: the top centre exactly onto the bottom centre's plane, inside it.
    let (mut p, t) = box_mesh(DVec3::ZERO, DVec3::ONE, 2);
    p[top].z = 0.0;
    assert!(matches!(
        validate(&(p, t)),
        Err(SurfaceError::SelfIntersection { .. })
    ));
}

#[test]
fn inverted_outer_shell() {
    let e = validate(&reversed(cube())).unwrap_err();
    assert!(
        matches!(e, SurfaceError::InvertedOuterShell { shell: 0, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("reverse the orientation"));
}

#[test]
fn cavity_in_cavity() {
    let s = merge(
        box_with_cavity(1),
        reversed(box_mesh(DVec3::splat(0.4), DVec3::splat(0.6), 1)),
    );
    let e = validate(&s).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::CavityInCavity {
                shell: 2,
                parent: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn island_in_a_cavity() {
    let s = merge(
        box_with_cavity(1),
        box_mesh(DVec3::splat(0.4), DVec3::splat(0.6), 1),
    );
    let s = validate(&s).expect("valid");
    let k: Vec<_> = s
        .shells()
        .iter()
        .map(|i| (i.kind, i.parent, i.inside_region, i.outside_region))
        .collect();
    assert_eq!(
        k,
        [
            (ShellKind::Outer, None, 1, 0),
            (ShellKind::Cavity, Some(0), 0, 1),
            (ShellKind::Island, Some(1), 2, 0)
        ]
    );
}

#[test]
fn close_but_not_touching_passes() {
    // A cavity 1e-12 inside the outer wall.
    let s = merge(
        cube(),
        reversed(box_mesh(DVec3::splat(1e-12), DVec3::splat(1.0 - 1e-12), 3)),
    );
    let s = validate(&s).expect("valid");
    assert_eq!(s.shells()[1].kind, ShellKind::Cavity);
    // Two tetrahedra 1e-15 apart along x.
    // (Two bodies: two regions.)
    let s = merge(tet(DVec3::ZERO, 1.0), tet(DVec3::new(1.0 + 1e-15, 0.0, 0.0), 1.0));
    assert_eq!(validate(&s).expect("valid").num_regions(), 2);
}

#[test]
fn ray_through_diagonals_is_decided() {
    // The inner box's vertices sit exactly on the lines of the outer box's
    // face diagonals seen along x: the perturbed ray still decides.
    let s = validate(&box_with_cavity(1)).expect("valid");
    assert_eq!(s.shells()[1].kind, ShellKind::Cavity);
    assert_eq!(s.shells()[1].parent, Some(0));
    let s = merge(cube(), box_mesh(DVec3::splat(0.25), DVec3::splat(0.75), 1));
    let s = validate(&s).expect("valid");
    assert_eq!(s.shells()[1].kind, ShellKind::Inclusion);
    assert_eq!(s.triangle_regions(s.shell_triangles(1)[0]), [2, 1]);
}

/// An unwelded seam: a vertex copied and one triangle moved onto the copy.
/// Reported as the duplicate it is (not as the open edges it causes); an
/// unused copy is harmless.
#[test]
fn duplicate_vertex() {
    let (mut p, mut t) = cube();
    let copy = p.len() as u32;
    p.push(p[1]);
    let unused = (p.clone(), t.clone());
    validate(&unused).expect("an unused duplicate is ignored");
    let (k, i) = t
        .iter()
        .enumerate()
        .find_map(|(k, tri)| tri.iter().position(|&v| v == 1).map(|i| (k, i)))
        .unwrap();
    t[k][i] = copy;
    let first_user = t.iter().position(|tri| tri.contains(&1)).unwrap();
    assert_eq!(
        validate(&(p.clone(), t)).unwrap_err(),
        SurfaceError::DuplicateVertex {
            first: 1,
            second: copy,
            coords: p[1].to_array(),
            first_triangle: first_user,
            second_triangle: k,
        }
    );
}
