//! The paper's Fig. 1: a sphere of radius 0.5 inside an ellipsoid with
//! semi-axes 4, 2, 2, both at the origin. Two bounded regions and the
//! outside; volumes exact to the triangles and near the analytic ones;
//! point location agrees with the analytic shapes away from the walls.

use glam::DVec3;
use hexdom::surface::regions::{find_regions, RegionLocator, Side};
use hexdom::surface::shapes::{combine, ellipsoid, icosphere};
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;
use std::f64::consts::PI;

fn fig1() -> (Surface, usize) {
    let outer = ellipsoid(DVec3::ZERO, DVec3::new(4.0, 2.0, 2.0), 0.3, "ellipsoid").unwrap();
    let inner = icosphere(DVec3::ZERO, 0.5, 0.08, "sphere").unwrap();
    let n_outer = outer.triangles.len();
    (combine(&[outer, inner]), n_outer)
}

#[test]
fn sphere_in_ellipsoid_gives_two_regions() {
    let (s, n_outer) = fig1();
    let n = s.triangles.len();
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 3);
    let bounded: Vec<usize> = set.bounded().collect();
    assert_eq!(bounded.len(), 2);
    assert!(!set.regions[set.outside()].bounded);

    let ball = set.region_of(n_outer as u32, Side::Back);
    let shell = set.region_of(0, Side::Back);
    assert_ne!(ball, shell);
    assert!(bounded.contains(&ball) && bounded.contains(&shell));
    // Every triangle separates the expected pair of regions.
    for t in 0..n as u32 {
        let (front, back) = (set.region_of(t, Side::Front), set.region_of(t, Side::Back));
        if (t as usize) < n_outer {
            assert_eq!((front, back), (set.outside(), shell));
        } else {
            assert_eq!((front, back), (shell, ball));
        }
    }
    assert!(set.regions.iter().all(|r| r.baffle_triangles.is_empty()));
    assert_eq!(set.regions[ball].depth, 1);
    assert_eq!(set.regions[shell].depth, 0);

    // The surface diagnostics' shell volumes: the same formula over the
    // same triangles.
    let topo = Topology::build(&s);
    let v_sphere = topo.shells[topo.shell_of[n_outer] as usize].volume;
    let v_ell = topo.shells[topo.shell_of[0] as usize].volume;
    let v_ball = set.regions[ball].volume;
    let v_shell = set.regions[shell].volume;
    // Same triangles, same formula, same order: bit-identical for the ball;
    // the shell differs from V_E - V_S only by round-off (another reference
    // point and order of summation).
    assert_eq!(v_ball, v_sphere);
    assert!(
        (v_shell - (v_ell - v_sphere)).abs() <= 1e-12 * v_ell,
        "{v_shell}"
    );
    let exact_ball = 4.0 / 3.0 * PI * 0.125;
    let exact_ell = 4.0 / 3.0 * PI * 16.0;
    assert!(
        (v_ball - exact_ball).abs() / exact_ball < 0.01,
        "ball {v_ball}"
    );
    assert!(
        (v_shell - (exact_ell - exact_ball)).abs() / exact_ell < 0.01,
        "shell {v_shell}"
    );
}

#[test]
fn locate_agrees_with_the_analytic_shapes() {
    let (s, n_outer) = fig1();
    let set = find_regions(&s).unwrap();
    let ball = set.region_of(n_outer as u32, Side::Back);
    let shell = set.region_of(0, Side::Back);
    let loc = RegionLocator::new(&set, &s);
    let mut checked = 0;
    // Grids that pass through the centre and the axes, where rays from the
    // points meet vertices and edges of the triangulations most often: a
    // coarse one over everything and a fine one around the sphere.
    let coarse = (-12..=12).flat_map(|i| {
        (-6..=6).flat_map(move |j| {
            (-6..=6).map(move |k| DVec3::new(i as f64, j as f64, k as f64) * 0.4)
        })
    });
    let fine = (-8..=8).flat_map(|i| {
        (-8..=8).flat_map(move |j| {
            (-8..=8).map(move |k| DVec3::new(i as f64, j as f64, k as f64) * 0.08)
        })
    });
    let mut in_ball = 0;
    for p in coarse.chain(fine) {
        let ell = (p / DVec3::new(4.0, 2.0, 2.0)).length();
        let r = p.length();
        // Skip the band where the chords of the triangulation and
        // the analytic surface disagree.
        if (ell - 1.0).abs() < 0.02 || (r - 0.5).abs() < 0.01 {
            continue;
        }
        let want = if r < 0.5 {
            in_ball += 1;
            ball
        } else if ell < 1.0 {
            shell
        } else {
            set.outside()
        };
        assert_eq!(loc.locate(&s, p).unwrap(), Some(want), "at {p}");
        checked += 1;
    }
    assert!(checked > 8000 && in_ball > 200, "{checked} {in_ball}");
    // Points close inside each wall, and a vertex of each surface.
    assert_eq!(
        loc.locate(&s, DVec3::new(0.45, 0.0, 0.0)).unwrap(),
        Some(ball)
    );
    assert_eq!(
        loc.locate(&s, DVec3::new(0.0, 0.0, 1.9)).unwrap(),
        Some(shell)
    );
    assert_eq!(loc.locate(&s, s.points[0]).unwrap(), None);
    assert_eq!(loc.locate(&s, s.points[s.points.len() - 1]).unwrap(), None);
    // The verified interior points lie in their regions.
    for (r, region) in set.regions.iter().enumerate() {
        if let Some(p) = region.interior_point {
            assert_eq!(loc.locate(&s, p).unwrap(), Some(r));
        }
    }
}
