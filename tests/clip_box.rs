//! Clipping closed bodies to the domain box: the rim lies exactly on the
//! box planes, the clipped surface stays watertight apart from that rim,
//! and volume and area split exactly between the two sides of a plane.

use glam::DVec3;
use hexdom::surface::clip::{clip_to_box, ClipError, ClipResult};
use hexdom::surface::shapes::{box_surface, combine, icosphere, suboff};
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;
use proptest::prelude::*;
use std::collections::HashMap;

/// Σ (a−o)·((b−o)×(c−o))/6: the volume enclosed by the surface together
/// with any planes through `o` (which contribute nothing about `o`).
fn volume_about(s: &Surface, o: DVec3) -> f64 {
    (0..s.triangles.len())
        .map(|t| {
            let [a, b, c] = s.corners(t).map(|p| p - o);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

fn area(s: &Surface) -> f64 {
    (0..s.triangles.len())
        .map(|t| {
            let [a, b, c] = s.corners(t);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}

fn on_box_plane(p: DVec3, q: DVec3, min: DVec3, max: DVec3) -> bool {
    (0..3).any(|k| (p[k] == min[k] && q[k] == min[k]) || (p[k] == max[k] && q[k] == max[k]))
}

/// Checks the clipped surface: consistently oriented and manifold, every
/// open edge has both ends exactly on one box plane, every point inside the
/// closed box, and the open edges form `loops` closed loops (any number
/// when `None`). Returns the number of open edges.
fn check_rim(r: &ClipResult, min: DVec3, max: DVec3, loops: impl Into<Option<usize>>) -> usize {
    let s = &r.surface;
    for p in &s.points {
        assert!(p.cmpge(min).all() && p.cmple(max).all(), "{p:?} outside");
    }
    let topo = Topology::build(s);
    assert!(topo.non_manifold_edges.is_empty());
    assert!(topo.inconsistent_edges.is_empty());
    let mut adj: HashMap<u32, Vec<u32>> = HashMap::new();
    for &e in &topo.open_edges {
        let [p, q] = topo.edge_points(s, e);
        assert!(
            on_box_plane(p, q, min, max),
            "open edge {p:?}-{q:?} off the box planes"
        );
        let (a, b) = topo.edges.ends[e as usize];
        adj.entry(a).or_default().push(b);
        adj.entry(b).or_default().push(a);
    }
    assert_eq!(r.rim_edges, topo.open_edges.len());
    assert_eq!(r.other_open_edges, 0);
    // Every rim vertex has two rim edges, so the rim is a union of closed
    // loops; count them.
    for (v, n) in &adj {
        assert_eq!(n.len(), 2, "rim vertex {v} has {} rim edges", n.len());
    }
    let mut seen: HashMap<u32, bool> = HashMap::new();
    let mut n_loops = 0;
    for &start in adj.keys() {
        if seen.contains_key(&start) {
            continue;
        }
        n_loops += 1;
        let mut stack = vec![start];
        while let Some(v) = stack.pop() {
            if seen.insert(v, true).is_some() {
                continue;
            }
            stack.extend(adj[&v].iter().copied());
        }
    }
    if let Some(l) = loops.into() {
        assert_eq!(n_loops, l);
    }
    topo.open_edges.len()
}

fn far() -> (DVec3, DVec3) {
    (DVec3::splat(-100.0), DVec3::splat(100.0))
}

/// Clips at y = 0 from both sides; checks both halves and that volume and
/// area add up to the whole body's to round-off.
fn halves_at_y0(body: &Surface) -> (ClipResult, ClipResult) {
    let (lo, hi) = far();
    let up = clip_to_box(body, DVec3::new(lo.x, 0.0, lo.z), hi).unwrap();
    let down = clip_to_box(body, lo, DVec3::new(hi.x, 0.0, hi.z)).unwrap();
    check_rim(&up, DVec3::new(lo.x, 0.0, lo.z), hi, 1);
    check_rim(&down, lo, DVec3::new(hi.x, 0.0, hi.z), 1);
    assert_eq!(up.rim_faces, [false, false, true, false, false, false]);
    assert_eq!(down.rim_faces, [false, false, false, true, false, false]);
    // The rims of both halves are the same polygon.
    assert_eq!(up.rim_edges, down.rim_edges);
    let o = DVec3::ZERO;
    let (v, vu, vd) = (
        volume_about(body, o),
        volume_about(&up.surface, o),
        volume_about(&down.surface, o),
    );
    assert!(((vu + vd) - v).abs() <= 1e-12 * v, "{vu} + {vd} != {v}");
    let (a, au, ad) = (area(body), area(&up.surface), area(&down.surface));
    assert!(((au + ad) - a).abs() <= 1e-12 * a, "{au} + {ad} != {a}");
    (up, down)
}

#[test]
fn sphere_cut_at_y0_is_a_closed_hemisphere_rim() {
    let r = 1.0;
    // Off-centre a little so the plane cuts through triangles, not only
    // along vertices.
    for cy in [0.0, 0.0123, -0.31] {
        let s = icosphere(DVec3::new(0.0, cy, 0.0), r, 0.1, "ball").unwrap();
        let (up, down) = halves_at_y0(&s);
        assert!(up.clipped > 0 && down.clipped > 0);
        // Against the exact spherical cap volumes, within discretisation.
        let cap = |h: f64| std::f64::consts::PI * h * h * (3.0 * r - h) / 3.0;
        let (vu, vd) = (
            volume_about(&up.surface, DVec3::ZERO),
            volume_about(&down.surface, DVec3::ZERO),
        );
        let (eu, ed) = (cap(r + cy), cap(r - cy));
        assert!((vu - eu).abs() < 0.01 * eu, "upper {vu} vs {eu}");
        assert!((vd - ed).abs() < 0.01 * ed, "lower {vd} vs {ed}");
        // Cap area 2πrh.
        let au = area(&up.surface);
        let e = 2.0 * std::f64::consts::PI * r * (r + cy);
        assert!((au - e).abs() < 0.01 * e, "upper area {au} vs {e}");
        // Patch kept.
        assert!(up.surface.patch.iter().all(|&p| p == 0));
        assert_eq!(up.surface.patch_names, vec!["ball".to_string()]);
        // Triangle counts add up.
        assert_eq!(up.kept + up.clipped + up.dropped, s.triangles.len());
        // No zero-area piece.
        for t in 0..up.surface.triangles.len() {
            let [a, b, c] = up.surface.corners(t);
            assert!((b - a).cross(c - a).length() > 0.0);
        }
    }
}

#[test]
fn suboff_cut_at_centre_plane() {
    let s = suboff(0.04, "hull").unwrap();
    let (up, down) = halves_at_y0(&s);
    let v = volume_about(&s, DVec3::ZERO);
    for h in [&up, &down] {
        let vh = volume_about(&h.surface, DVec3::ZERO);
        assert!((vh - 0.5 * v).abs() < 0.01 * v, "half {vh} of {v}");
    }
}

#[test]
fn box_across_a_domain_corner() {
    let body = box_surface(DVec3::splat(-1.0), DVec3::splat(1.0), 0.3, "cube").unwrap();
    let min = DVec3::new(-0.5, -0.5, -5.0);
    let max = DVec3::splat(5.0);
    let r = clip_to_box(&body, min, max).unwrap();
    check_rim(&r, min, max, 1);
    assert_eq!(r.rim_faces, [true, false, true, false, false, false]);
    // Kept part: [-0.5, 1] × [-0.5, 1] × [-1, 1]; about a point on both
    // cut planes the planes add no volume.
    let vol = volume_about(&r.surface, DVec3::new(-0.5, -0.5, 0.0));
    assert!((vol - 4.5).abs() < 1e-12, "{vol}");
    let a = area(&r.surface);
    assert!((a - (3.0 + 3.0 + 2.0 * 2.25)).abs() < 1e-12, "{a}");
    // The two faces at x = -1 and y = -1 are wholly outside.
    assert!(r.dropped > 0 && r.clipped > 0);
}

#[test]
fn plane_along_grid_lines_cuts_no_triangle() {
    // Grid lines at -1, -0.5, 0, 0.5, 1: the plane x = 0 passes through
    // vertices and along edges only.
    let body = box_surface(DVec3::splat(-1.0), DVec3::splat(1.0), 0.5, "cube").unwrap();
    let (_, hi) = far();
    let min = DVec3::new(0.0, -100.0, -100.0);
    let r = clip_to_box(&body, min, hi).unwrap();
    check_rim(&r, min, hi, 1);
    assert_eq!(r.clipped, 0);
    assert_eq!(r.rim_edges, 16);
    let vol = volume_about(&r.surface, DVec3::ZERO);
    assert!((vol - 4.0).abs() < 1e-12);
    assert_eq!(r.kept + r.dropped, body.triangles.len());
}

#[test]
fn face_lying_in_the_plane_is_dropped() {
    let body = box_surface(DVec3::splat(-1.0), DVec3::splat(1.0), 0.5, "cube").unwrap();
    let (_, hi) = far();
    let min = DVec3::new(-1.0, -100.0, -100.0);
    let r = clip_to_box(&body, min, hi).unwrap();
    check_rim(&r, min, hi, 1);
    // 4 × 4 cells of two triangles on the x = -1 face.
    assert_eq!(r.dropped, 32);
    assert_eq!(r.clipped, 0);
    assert_eq!(r.surface.triangles.len(), body.triangles.len() - 32);
    let vol = volume_about(&r.surface, DVec3::new(-1.0, 0.0, 0.0));
    assert!((vol - 8.0).abs() < 1e-12);
}

#[test]
fn body_inside_is_unchanged() {
    let s = icosphere(DVec3::new(0.3, -0.2, 0.1), 1.0, 0.2, "ball").unwrap();
    let (lo, hi) = far();
    let r = clip_to_box(&s, lo, hi).unwrap();
    assert_eq!(r.surface.points, s.points);
    assert_eq!(r.surface.triangles, s.triangles);
    assert_eq!(r.surface.patch, s.patch);
    assert_eq!((r.clipped, r.dropped, r.snapped, r.rim_edges), (0, 0, 0, 0));
    assert_eq!(r.kept, s.triangles.len());
}

#[test]
fn body_touching_a_plane_from_inside_is_kept_whole() {
    // The box plane passes through the sphere's lowest vertex: that vertex
    // is on the plane, every other one inside, so nothing is cut.
    let s = icosphere(DVec3::ZERO, 1.0, 0.2, "ball").unwrap();
    let ymin = s.points.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let (lo, hi) = far();
    let r = clip_to_box(&s, DVec3::new(lo.x, ymin, lo.z), hi).unwrap();
    assert_eq!(r.surface.triangles, s.triangles);
    assert_eq!(r.rim_edges, 0);
}

#[test]
fn body_outside_is_an_error_naming_it() {
    let ball = icosphere(DVec3::ZERO, 1.0, 0.3, "ball").unwrap();
    let buoy = icosphere(DVec3::new(50.0, 0.0, 0.0), 1.0, 0.3, "buoy").unwrap();
    let both = combine(&[ball, buoy]);
    let e = clip_to_box(&both, DVec3::splat(-10.0), DVec3::splat(10.0)).unwrap_err();
    assert!(matches!(e, ClipError::Outside { shell: 1, .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("buoy") && !msg.contains("ball"), "{msg}");
    // A body only touching the box from outside is outside too.
    let cube = box_surface(DVec3::splat(-1.0), DVec3::ZERO, 0.5, "block").unwrap();
    let e = clip_to_box(&cube, DVec3::ZERO, DVec3::splat(1.0)).unwrap_err();
    assert!(e.to_string().contains("block"), "{e}");
}

#[test]
fn bad_input_is_an_error() {
    let mut s = icosphere(DVec3::ZERO, 1.0, 0.5, "ball").unwrap();
    let (lo, hi) = far();
    assert!(matches!(
        clip_to_box(&s, hi, lo),
        Err(ClipError::BadBox { .. })
    ));
    s.points[3].x = f64::NAN;
    assert!(matches!(
        clip_to_box(&s, lo, hi),
        Err(ClipError::NonFinite { vertex: 3, .. })
    ));
    s.points[3].x = 0.0;
    s.triangles[2][1] = 10_000;
    assert!(matches!(
        clip_to_box(&s, lo, hi),
        Err(ClipError::BadIndex { triangle: 2, .. })
    ));
}

#[test]
fn sphere_cut_into_three_slabs_adds_up() {
    // Two planes x = -0.4 and x = 0.25 cut the sphere into three pieces;
    // the middle one has a rim loop on each plane. Area adds up exactly.
    let s = icosphere(DVec3::ZERO, 1.0, 0.1, "ball").unwrap();
    let (lo, hi) = far();
    let cut = |a: f64, b: f64| {
        let min = DVec3::new(a, lo.y, lo.z);
        let max = DVec3::new(b, hi.y, hi.z);
        (clip_to_box(&s, min, max).unwrap(), min, max)
    };
    let (r0, min0, max0) = cut(lo.x, -0.4);
    let (r1, min1, max1) = cut(-0.4, 0.25);
    let (r2, min2, max2) = cut(0.25, hi.x);
    check_rim(&r0, min0, max0, 1);
    check_rim(&r1, min1, max1, 2);
    check_rim(&r2, min2, max2, 1);
    assert_eq!(r1.rim_faces, [true, true, false, false, false, false]);
    let a = area(&r0.surface) + area(&r1.surface) + area(&r2.surface);
    assert!((a - area(&s)).abs() < 1e-12 * a);
    // Volume splits exactly at x = -0.4 when taken about a point on it.
    let v = volume_about(&s, DVec3::ZERO);
    let v0 = volume_about(&r0.surface, DVec3::new(-0.4, 0.0, 0.0));
    let (r12, _, _) = cut(-0.4, hi.x);
    let v12 = volume_about(&r12.surface, DVec3::new(-0.4, 0.0, 0.0));
    assert!((v0 + v12 - v).abs() < 1e-12 * v);
}

#[test]
fn sphere_octants_meet_at_a_domain_corner() {
    // Each octant box has its corner at the sphere's centre: three planes
    // cut, the rim is one loop of three arcs, and the eight octants add up
    // to the sphere in volume (about the shared corner) and area.
    let r = 1.0;
    let s = icosphere(DVec3::new(0.01, -0.02, 0.03), r, 0.1, "ball").unwrap();
    let (lo, hi) = far();
    let o = DVec3::ZERO;
    let (mut vol, mut ar) = (0.0, 0.0);
    for k in 0..8 {
        let mut min = lo;
        let mut max = hi;
        for a in 0..3 {
            if k >> a & 1 == 1 {
                min[a] = 0.0;
            } else {
                max[a] = 0.0;
            }
        }
        let c = clip_to_box(&s, min, max).unwrap();
        check_rim(&c, min, max, 1);
        assert_eq!(c.rim_faces.iter().filter(|&&f| f).count(), 3);
        let v = volume_about(&c.surface, o);
        let eighth = std::f64::consts::PI * r.powi(3) / 6.0;
        assert!(
            (v - eighth).abs() < 0.1 * eighth,
            "octant {k}: {v} vs {eighth}"
        );
        vol += v;
        ar += area(&c.surface);
    }
    let v = volume_about(&s, o);
    assert!((vol - v).abs() < 1e-12 * v, "{vol} vs {v}");
    assert!((ar - area(&s)).abs() < 1e-12 * ar);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Any box against a sphere: either the sphere is wholly outside (an
    /// error), or the result is manifold and consistently oriented with its
    /// open edges exactly on the box planes, and what is cut away plus what
    /// is kept is the whole area.
    #[test]
    fn random_boxes_clip_cleanly(
        c in prop::array::uniform3(-0.5f64..0.5),
        lo in prop::array::uniform3(-1.5f64..0.3),
        ext in prop::array::uniform3(0.05f64..2.5),
    ) {
        let s = icosphere(DVec3::from(c), 1.0, 0.15, "ball").unwrap();
        let min = DVec3::from(lo);
        let max = min + DVec3::from(ext);
        match clip_to_box(&s, min, max) {
            Ok(r) => {
                check_rim(&r, min, max, None);
                prop_assert_eq!(r.kept + r.clipped + r.dropped, s.triangles.len());
                prop_assert_eq!(r.degenerate, 0);
                prop_assert!(area(&r.surface) <= area(&s) * (1.0 + 1e-12));
            }
            Err(ClipError::Outside { .. }) => {
                // No vertex strictly inside the box.
                let inside = s.points.iter().any(|p| p.cmpgt(min).all() && p.cmplt(max).all());
                prop_assert!(!inside);
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}
