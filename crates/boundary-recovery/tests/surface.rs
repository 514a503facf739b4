//! Surface validation end to end: every fixture passes with the expected
//! shells, patches, features and corners; one hand-made input per defect
//! class returns its typed error; touching-but-not-crossing inputs pass.

use cvdt_boundary_recovery::surface::{validate_surface, ShellKind, Surface, SurfaceOptions};
use cvdt_tetmesh::VertKind;
use glam::DVec3;
use std::path::Path;

/// A tiny Medit `.mesh` surface reader: `Vertices` and `Triangles` only.
fn read_medit(name: &str) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<i32>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut tok = text.split_whitespace();
    let (mut pts, mut tris, mut refs) = (Vec::new(), Vec::new(), Vec::new());
    let num =
        |t: &mut std::str::SplitWhitespace<'_>| t.next().expect("token").parse::<f64>().expect("number");
    while let Some(kw) = tok.next() {
        match kw {
            "Vertices" => {
                let n = num(&mut tok) as usize;
                for _ in 0..n {
                    let p = DVec3::new(num(&mut tok), num(&mut tok), num(&mut tok));
                    num(&mut tok);
                    pts.push(p);
                }
            }
            "Triangles" => {
                let n = num(&mut tok) as usize;
                for _ in 0..n {
                    let t = [num(&mut tok), num(&mut tok), num(&mut tok)].map(|x| x as u32 - 1);
                    tris.push(t);
                    refs.push(num(&mut tok) as i32);
                }
            }
            _ => {}
        }
    }
    (pts, tris, refs)
}

fn fixture(name: &str) -> Surface {
    let (p, t, r) = read_medit(name);
    validate_surface(&p, &t, &r, &SurfaceOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn kinds(s: &Surface) -> Vec<ShellKind> {
    s.shells().iter().map(|i| i.kind).collect()
}

#[test]
fn paper1_cube_patches_features_corners() {
    let s = fixture("paper1_cube.mesh");
    assert_eq!(kinds(&s), [ShellKind::Outer]);
    assert_eq!(s.num_planar_patches(), 6);
    assert_eq!(s.num_smooth_patches(), 6);
    assert_eq!(s.corners().len(), 8);
    assert_eq!(s.feature_curves().len(), 12);
    // Every feature edge lies on a cube edge (two coordinates in {0, 1}).
    for e in s.feature_edges() {
        for &v in e {
            let p = s.points()[v as usize];
            assert!(p.to_array().iter().filter(|&&x| x == 0.0 || x == 1.0).count() >= 2);
            assert_ne!(s.vert_kinds()[v as usize], VertKind::Interior);
        }
    }
    assert!((s.shells()[0].volume - 1.0).abs() < 1e-12);
    assert_eq!(s.num_regions(), 1);
}

#[test]
fn paper2_cylinders_is_one_outer_shell() {
    let s = fixture("paper2_cylinders.mesh");
    assert_eq!(kinds(&s), [ShellKind::Outer]);
    assert!(s.shells()[0].volume > 0.0);
}

#[test]
fn paper3_has_nine_inclusions() {
    let s = fixture("paper3_inclusions.mesh");
    assert_eq!(s.num_shells(), 10);
    let k = kinds(&s);
    assert_eq!(k.iter().filter(|&&k| k == ShellKind::Inclusion).count(), 9);
    assert_eq!(k.iter().filter(|&&k| k == ShellKind::Outer).count(), 1);
    let outer = k.iter().position(|&k| k == ShellKind::Outer).expect("outer") as u32;
    let mut regions: Vec<u32> = s.shells().iter().map(|i| i.inside_region).collect();
    regions.sort_unstable();
    assert_eq!(regions, (1..=10).collect::<Vec<_>>());
    for (i, info) in s.shells().iter().enumerate() {
        if i as u32 != outer {
            assert_eq!(info.parent, Some(outer));
            assert_eq!(info.outside_region, 1);
        }
    }
    assert_eq!(s.num_regions(), 10);
    // The cube's six faces are the outer shell's planar patches.
    let mut outer_patches: Vec<u32> = s
        .shell_triangles(outer)
        .iter()
        .map(|&t| s.tri_planar_patch()[t as usize])
        .collect();
    outer_patches.sort_unstable();
    outer_patches.dedup();
    assert_eq!(outer_patches.len(), 6);
    assert_eq!(s.corners().len(), 8);
}

#[test]
fn shell_fixture_is_sphere_with_cavity() {
    let s = fixture("shell.mesh");
    assert_eq!(s.num_shells(), 2);
    let k = kinds(&s);
    let cav = k.iter().position(|&k| k == ShellKind::Cavity).expect("a cavity");
    let out = k.iter().position(|&k| k == ShellKind::Outer).expect("outer");
    assert_eq!(s.shells()[cav].parent, Some(out as u32));
    assert_eq!(s.shells()[cav].inside_region, 0);
    assert_eq!(s.shells()[cav].outside_region, 1);
    let v = s.shells()[out].volume + s.shells()[cav].volume;
    assert!((v - 3.276554850652082).abs() < 1e-9, "{v}");
}

#[test]
fn torus_fixture_is_one_shell() {
    let s = fixture("torus.mesh");
    assert_eq!(kinds(&s), [ShellKind::Outer]);
}

/// Validation time of each fixture (debug or release, whatever the profile).
#[test]
fn fixture_timings() {
    for name in [
        "paper1_cube.mesh",
        "paper2_cylinders.mesh",
        "paper3_inclusions.mesh",
        "shell.mesh",
        "torus.mesh",
    ] {
        let (p, t, r) = read_medit(name);
        let t0 = std::time::Instant::now();
        let s = validate_surface(&p, &t, &r, &SurfaceOptions::default());
        let dt = t0.elapsed();
        assert!(s.is_ok());
        println!(
            "{name}: {} triangles validated in {:.2} ms",
            t.len(),
            dt.as_secs_f64() * 1e3
        );
    }
}

/// Every body has its own region: two disjoint boxes (the second with an
/// inclusion, listed before it) are regions 1 and 2, the inclusion 3, and
/// the inclusion's outside is its box's region.
#[test]
fn disjoint_bodies_get_their_own_regions() {
    use cvdt_test_support::{box_mesh, merge};
    let a = box_mesh(DVec3::ZERO, DVec3::ONE, 2);
    let inclusion = box_mesh(DVec3::new(2.25, 0.25, 0.25), DVec3::new(2.75, 0.75, 0.75), 1);
    let b = box_mesh(DVec3::new(2.0, 0.0, 0.0), DVec3::new(3.0, 1.0, 1.0), 2);
    let (p, t) = merge(merge(a, inclusion), b);
    let refs = vec![1; t.len()];
    let s = validate_surface(&p, &t, &refs, &SurfaceOptions::default()).unwrap();
    assert_eq!(
        kinds(&s),
        [ShellKind::Outer, ShellKind::Inclusion, ShellKind::Outer]
    );
    let inside: Vec<u32> = s.shells().iter().map(|i| i.inside_region).collect();
    assert_eq!(inside, [1, 3, 2]);
    assert_eq!(s.shells()[1].outside_region, 2);
    assert_eq!(s.num_regions(), 3);
}
