//! Exact intersection tests between segments and triangles, built only on
//! the orientation predicates, so that the answer never flips with
//! round-off. Closed sets: touching counts as intersecting unless a function
//! says otherwise.

use super::dominant_axis;
use super::predicates::{orient2d_dropped, orient3d, sign};
use glam::DVec3;

/// How a segment meets a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegTri {
    /// No common point.
    Disjoint,
    /// The segment's interior crosses the triangle's interior.
    Proper,
    /// They meet, but only at a boundary of one of them (a segment end, or a
    /// triangle edge or vertex), not coplanar.
    Touch,
    /// Segment and triangle are coplanar and meet.
    Coplanar,
}

/// Exact classification of segment `pq` against triangle `abc`.
pub fn segment_triangle(p: DVec3, q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> SegTri {
    let sp = sign(orient3d(a, b, c, p));
    let sq = sign(orient3d(a, b, c, q));
    if sp == sq && sp != 0 {
        return SegTri::Disjoint;
    }
    if sp == 0 && sq == 0 {
        let n = (b - a).cross(c - a);
        let drop = dominant_axis(n);
        return if coplanar_segment_triangle(p, q, a, b, c, drop) {
            SegTri::Coplanar
        } else {
            SegTri::Disjoint
        };
    }
    // The line pq crosses the plane; it passes through the triangle iff the
    // three edge orientations about pq agree.
    let s1 = sign(orient3d(p, q, a, b));
    let s2 = sign(orient3d(p, q, b, c));
    let s3 = sign(orient3d(p, q, c, a));
    let pos = (s1 > 0) as i32 + (s2 > 0) as i32 + (s3 > 0) as i32;
    let neg = (s1 < 0) as i32 + (s2 < 0) as i32 + (s3 < 0) as i32;
    if pos > 0 && neg > 0 {
        return SegTri::Disjoint;
    }
    if sp != 0 && sq != 0 && (s1 != 0 && s2 != 0 && s3 != 0) {
        SegTri::Proper
    } else {
        SegTri::Touch
    }
}

/// Closed 2D test of coplanar segment `pq` against triangle `abc`, projected
/// by dropping axis `drop`.
fn coplanar_segment_triangle(
    p: DVec3,
    q: DVec3,
    a: DVec3,
    b: DVec3,
    c: DVec3,
    drop: usize,
) -> bool {
    let o = |x: DVec3, y: DVec3, z: DVec3| sign(orient2d_dropped(x, y, z, drop));
    let tri_o = o(a, b, c);
    if tri_o == 0 {
        // Degenerate triangle: treat as its three edges.
        return segments_meet_2d(p, q, a, b, drop)
            || segments_meet_2d(p, q, b, c, drop)
            || segments_meet_2d(p, q, c, a, drop);
    }
    let inside = |x: DVec3| {
        let s = [o(a, b, x), o(b, c, x), o(c, a, x)];
        s.iter().all(|&v| v == 0 || v == tri_o)
    };
    inside(p)
        || inside(q)
        || segments_meet_2d(p, q, a, b, drop)
        || segments_meet_2d(p, q, b, c, drop)
        || segments_meet_2d(p, q, c, a, drop)
}

/// Closed intersection of coplanar segments `ab` and `cd`, projected by
/// dropping axis `drop`.
fn segments_meet_2d(a: DVec3, b: DVec3, c: DVec3, d: DVec3, drop: usize) -> bool {
    let o = |x: DVec3, y: DVec3, z: DVec3| sign(orient2d_dropped(x, y, z, drop));
    let d1 = o(a, b, c);
    let d2 = o(a, b, d);
    let d3 = o(c, d, a);
    let d4 = o(c, d, b);
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    let on = |p: DVec3, q: DVec3, r: DVec3| {
        // r collinear with pq: within the box of pq.
        (0..3).filter(|&k| k != drop).all(|k| {
            let (lo, hi) = if p[k] <= q[k] {
                (p[k], q[k])
            } else {
                (q[k], p[k])
            };
            lo <= r[k] && r[k] <= hi
        })
    };
    (d1 == 0 && on(a, b, c))
        || (d2 == 0 && on(a, b, d))
        || (d3 == 0 && on(c, d, a))
        || (d4 == 0 && on(c, d, b))
}

/// Closed intersection test of triangles `t` and `u`, exact.
pub fn triangles_intersect(t: [DVec3; 3], u: [DVec3; 3]) -> bool {
    let su: [i32; 3] = std::array::from_fn(|i| sign(orient3d(t[0], t[1], t[2], u[i])));
    if su.iter().all(|&s| s > 0) || su.iter().all(|&s| s < 0) {
        return false;
    }
    let st: [i32; 3] = std::array::from_fn(|i| sign(orient3d(u[0], u[1], u[2], t[i])));
    if st.iter().all(|&s| s > 0) || st.iter().all(|&s| s < 0) {
        return false;
    }
    // Non-coplanar triangles meet iff an edge of one meets the other;
    // coplanar ones are covered by the same edge tests plus containment.
    for i in 0..3 {
        let j = (i + 1) % 3;
        if segment_triangle(t[i], t[j], u[0], u[1], u[2]) != SegTri::Disjoint {
            return true;
        }
        if segment_triangle(u[i], u[j], t[0], t[1], t[2]) != SegTri::Disjoint {
            return true;
        }
    }
    false
}

/// Whether triangles `t` and `u` (vertex ids) meet anywhere beyond the
/// vertices and edges they share. Exact.
pub fn triangles_clash(points: &[DVec3], t: [u32; 3], u: [u32; 3]) -> bool {
    triangles_clash_by(|v| points[v as usize], t, u)
}

/// [`triangles_clash`] with each vertex id's position given by `p` (for
/// triangles over points not yet in an array, as a pyramid's apex).
pub fn triangles_clash_by(p: impl Fn(u32) -> DVec3, t: [u32; 3], u: [u32; 3]) -> bool {
    let p = &p;
    let shared: Vec<u32> = t.iter().copied().filter(|v| u.contains(v)).collect();
    let tp = t.map(p);
    let up = u.map(p);
    match shared.len() {
        0 => triangles_intersect(tp, up),
        1 => {
            // The intersection, if more than the shared vertex, reaches the
            // edge opposite it in one of the two triangles.
            let s = shared[0];
            let opp = |x: [u32; 3]| {
                let k = x.iter().position(|&v| v == s).unwrap_or(0);
                (p(x[(k + 1) % 3]), p(x[(k + 2) % 3]))
            };
            let (a, b) = opp(t);
            let (c, d) = opp(u);
            segment_triangle(a, b, up[0], up[1], up[2]) != SegTri::Disjoint
                || segment_triangle(c, d, tp[0], tp[1], tp[2]) != SegTri::Disjoint
        }
        2 => {
            // Non-coplanar planes meet only along the shared edge; coplanar
            // triangles overlap when both lie on the same side of it.
            let (v, w) = (p(shared[0]), p(shared[1]));
            let a = p(*t.iter().find(|x| !shared.contains(x)).unwrap_or(&t[0]));
            let b = p(*u.iter().find(|x| !shared.contains(x)).unwrap_or(&u[0]));
            if orient3d(v, w, a, b) != 0.0 {
                return false;
            }
            (0..3).any(|d| {
                let sa = sign(orient2d_dropped(v, w, a, d));
                sa != 0 && sa == sign(orient2d_dropped(v, w, b, d))
            })
        }
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_through_triangle_is_proper() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let p = DVec3::new(0.2, 0.2, -1.0);
        let q = DVec3::new(0.2, 0.2, 1.0);
        assert_eq!(segment_triangle(p, q, a, b, c), SegTri::Proper);
        let q2 = DVec3::new(0.2, 0.2, 0.0);
        assert_eq!(segment_triangle(p, q2, a, b, c), SegTri::Touch);
        let p3 = DVec3::new(2.0, 2.0, -1.0);
        let q3 = DVec3::new(2.0, 2.0, 1.0);
        assert_eq!(segment_triangle(p3, q3, a, b, c), SegTri::Disjoint);
        // Through an edge.
        let p4 = DVec3::new(0.5, 0.0, -1.0);
        let q4 = DVec3::new(0.5, 0.0, 1.0);
        assert_eq!(segment_triangle(p4, q4, a, b, c), SegTri::Touch);
    }

    #[test]
    fn coplanar_cases() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let p = DVec3::new(-1.0, 0.25, 0.0);
        let q = DVec3::new(2.0, 0.25, 0.0);
        assert_eq!(segment_triangle(p, q, a, b, c), SegTri::Coplanar);
        let p2 = DVec3::new(-1.0, 2.0, 0.0);
        let q2 = DVec3::new(2.0, 2.0, 0.0);
        assert_eq!(segment_triangle(p2, q2, a, b, c), SegTri::Disjoint);
    }

    #[test]
    fn triangle_pairs() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let u = [
            DVec3::new(0.2, 0.2, -1.0),
            DVec3::new(0.2, 0.2, 1.0),
            DVec3::new(3.0, 3.0, 0.0),
        ];
        assert!(triangles_intersect(t, u));
        let v = [
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        assert!(!triangles_intersect(t, v));
        // Sharing only a vertex counts (closed sets).
        let w = [
            DVec3::ZERO,
            DVec3::new(-1.0, 0.0, 1.0),
            DVec3::new(0.0, -1.0, 1.0),
        ];
        assert!(triangles_intersect(t, w));
    }
}
