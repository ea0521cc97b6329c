//! Point-in-shell on a real closed surface (OpenFOAM's blob): the exact
//! winding number agrees with an independent parity count along a fixed
//! direction, at grid points and at points a hair off every triangle.

use glam::DVec3;
use hexdom::geom::intersect::{segment_triangle, SegTri};
use hexdom::geom::predicates::orient3d;
use hexdom::surface::inside::{Shell, Winding};
use hexdom::surface::read::read_surface;
use hexdom::surface::regions::find_regions;
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;

/// The shared blob, read with the surface reader (which merges coincident
/// vertices). The shared geometry folder sits beside the repository (or
/// beside the worktrees folder).
fn read_blob() -> Surface {
    let root = env!("CARGO_MANIFEST_DIR");
    let path = ["../shared", "../../shared", "/work/shared"]
        .iter()
        .map(|d| {
            std::path::Path::new(root)
                .join(d)
                .join("geometry/blob.stl.gz")
        })
        .find(|p| p.exists())
        .expect("shared/geometry/blob.stl.gz not found beside the repository");
    read_surface(&path).expect("blob.stl.gz reads").0
}

/// Crossings of the segment `p → p + d` with all triangles, or `None` when
/// it grazes an edge, a vertex or a plane.
fn parity(s: &Surface, p: DVec3, d: DVec3) -> Option<usize> {
    let q = p + d;
    let mut n = 0;
    for t in 0..s.triangles.len() {
        let [a, b, c] = s.corners(t);
        match segment_triangle(p, q, a, b, c) {
            SegTri::Disjoint => {}
            SegTri::Proper => n += 1,
            SegTri::Touch | SegTri::Coplanar => return None,
        }
    }
    Some(n)
}

#[test]
fn blob_is_one_region_of_the_expected_volume() {
    let s = read_blob();
    assert_eq!(s.triangles.len(), 3072);
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 2);
    let r = set.bounded().next().unwrap();
    let v = set.regions[r].volume;
    assert!((v - 3.817).abs() < 0.001, "volume {v}");
    // The same number the surface diagnostics report for the shell.
    let topo = Topology::build(&s);
    assert_eq!(topo.shells.len(), 1);
    assert_eq!(v, topo.shells[0].volume);
}

#[test]
fn winding_agrees_with_parity_on_a_grid() {
    let s = read_blob();
    let shell = Shell::whole(&s);
    let lo = s.points.iter().fold(DVec3::INFINITY, |a, &p| a.min(p));
    let hi = s.points.iter().fold(DVec3::NEG_INFINITY, |a, &p| a.max(p));
    let reach = 4.0 * (hi - lo).length();
    // An axis direction: different from every direction `inside` uses.
    let dir = DVec3::new(0.0, 0.0, reach);
    let (mut inside, mut outside, mut skipped) = (0, 0, 0);
    let n = 14;
    for i in 0..=n {
        for j in 0..=n {
            for k in 0..=n {
                let f = DVec3::new(i as f64, j as f64, k as f64) / n as f64;
                let p = lo - 0.05 * (hi - lo) + f * 1.1 * (hi - lo);
                let Winding::Number(w) = shell.winding(&s, p).unwrap() else {
                    panic!("grid point {p} reported on the surface");
                };
                assert!(w == 0 || w == 1, "winding {w} at {p}");
                match parity(&s, p, dir) {
                    Some(c) => assert_eq!(c % 2, w as usize, "at {p}"),
                    None => skipped += 1,
                }
                if w == 1 {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
    }
    assert!(inside > 300 && outside > 300, "{inside} in, {outside} out");
    assert!(skipped < 20, "{skipped} grazing rays");
}

#[test]
fn winding_is_exact_a_hair_off_every_triangle() {
    let s = read_blob();
    let shell = Shell::whole(&s);
    for t in 0..s.triangles.len() {
        let [a, b, c] = s.corners(t);
        let n = (b - a).cross(c - a).normalize();
        let centre = (a + b + c) / 3.0;
        for off in [1e-9, -1e-9] {
            let p = centre + n * off;
            let side = orient3d(a, b, c, p);
            assert_ne!(side, 0.0);
            let want = if side < 0.0 { 1 } else { 0 };
            assert_eq!(
                shell.winding(&s, p).unwrap(),
                Winding::Number(want),
                "triangle {t}"
            );
        }
    }
    for &p in s.points.iter().step_by(17) {
        assert_eq!(shell.winding(&s, p).unwrap(), Winding::OnSurface);
    }
}
