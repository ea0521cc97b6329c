//! Exact point-in-shell on the worst case for ray casting: a structured box
//! and query points on a lattice aligned with its faces, edges and
//! vertices, so that many points lie on the surface or in the planes of its
//! triangles. The answer must match the box's analytic membership exactly.

use glam::DVec3;
use hexdom::surface::inside::{Shell, Winding};
use hexdom::surface::regions::{find_regions, RegionLocator};
use hexdom::surface::shapes::box_surface;
use proptest::prelude::*;

/// Analytic membership of the closed box [lo, hi]: on its boundary, inside,
/// or outside.
fn box_answer(p: DVec3, lo: DVec3, hi: DVec3) -> Winding {
    let closed = p.cmpge(lo).all() && p.cmple(hi).all();
    let open = p.cmpgt(lo).all() && p.cmplt(hi).all();
    if open {
        Winding::Number(1)
    } else if closed {
        Winding::OnSurface
    } else {
        Winding::Number(0)
    }
}

#[test]
fn lattice_points_around_a_structured_box() {
    let (lo, hi) = (DVec3::ZERO, DVec3::new(1.0, 0.5, 0.75));
    let s = box_surface(lo, hi, 0.25, "box").unwrap();
    let shell = Shell::whole(&s);
    let (mut on, mut inside) = (0, 0);
    for i in -2..=10 {
        for j in -2..=6 {
            for k in -2..=8 {
                let p = DVec3::new(i as f64, j as f64, k as f64) * 0.125;
                let want = box_answer(p, lo, hi);
                assert_eq!(shell.winding(&s, p).unwrap(), want, "at {p}");
                on += (want == Winding::OnSurface) as usize;
                inside += (want == Winding::Number(1)) as usize;
            }
        }
    }
    assert!(on > 200 && inside > 100, "{on} on, {inside} inside");
}

#[test]
fn lattice_points_locate_in_a_box() {
    let (lo, hi) = (DVec3::new(-1.0, -1.0, -1.0), DVec3::new(1.0, 1.0, 1.0));
    let s = box_surface(lo, hi, 0.5, "box").unwrap();
    let set = find_regions(&s).unwrap();
    let loc = RegionLocator::new(&set, &s);
    let inside = set.bounded().next().unwrap();
    for i in -6..=6 {
        for j in -6..=6 {
            for k in -6..=6 {
                let p = DVec3::new(i as f64, j as f64, k as f64) * 0.25;
                let want = match box_answer(p, lo, hi) {
                    Winding::OnSurface => None,
                    Winding::Number(1) => Some(inside),
                    _ => Some(set.outside()),
                };
                assert_eq!(loc.locate(&s, p).unwrap(), want, "at {p}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random boxes and random dyadic points on their face planes or off
    /// them: the winding number is the analytic membership, exactly.
    #[test]
    fn random_boxes_and_points(
        lo in prop::array::uniform3(-8i32..0),
        ext in prop::array::uniform3(1i32..8),
        cells in 1usize..5,
        pts in prop::collection::vec(prop::array::uniform3(-40i32..40), 40),
    ) {
        let lo = DVec3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64);
        let hi = lo + DVec3::new(ext[0] as f64, ext[1] as f64, ext[2] as f64);
        let size = ext.iter().copied().max().unwrap() as f64 / cells as f64;
        let s = box_surface(lo, hi, size, "box").unwrap();
        let shell = Shell::whole(&s);
        for q in pts {
            // Quarter-unit lattice: lands on faces, edges and vertices often.
            let p = DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) * 0.25;
            prop_assert_eq!(shell.winding(&s, p).unwrap(), box_answer(p, lo, hi), "at {}", p);
        }
    }
}
