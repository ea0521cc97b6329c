//! Exact overlap test between a closed triangle and a closed axis-aligned box.
//!
//! The separating-axis theorem gives 13 candidate axes: the 3 box normals,
//! the triangle normal and the 9 cross products of triangle edges with the
//! box axes. The cross-product axes are not evaluated as floating-point
//! projections; instead we use that the axes `e × ê_k` are exactly the edge
//! normals of the 2D problem obtained by projecting along `ê_k`, and that
//! two disjoint convex polygons in the plane are always separated by a line
//! through an edge of one of them. So every test reduces to
//! - coordinate comparisons (box axes, and the rectangle edges in 2D), and
//! - signs of `orient3d` / `orient2d` on input points only (the triangle
//!   plane, and each projected triangle edge line against the projected box
//!   corners),
//!
//! all exact. The answer is therefore exact for the given `f64` input:
//! no false negatives and no false positives; touching counts as overlap.

use super::predicates::{orient2d_dropped, orient3d, sign};
use super::Aabb;
use glam::DVec3;

/// The 8 corners of a box, bit `k` of the index choosing `max` along axis `k`.
#[inline]
pub fn box_corners(b: &Aabb) -> [DVec3; 8] {
    let mut c = [DVec3::ZERO; 8];
    for (i, ci) in c.iter_mut().enumerate() {
        *ci = DVec3::new(
            if i & 1 != 0 { b.max.x } else { b.min.x },
            if i & 2 != 0 { b.max.y } else { b.min.y },
            if i & 4 != 0 { b.max.z } else { b.min.z },
        );
    }
    c
}

/// True when the closed triangle `t` and the closed box `b` share a point.
/// Exact (see the module doc). A degenerate triangle is treated as the
/// segment or point it is.
pub fn triangle_box_overlap(t: &[DVec3; 3], b: &Aabb) -> bool {
    // Box axes: compare the triangle's extent with the box's.
    let tmin = t[0].min(t[1]).min(t[2]);
    let tmax = t[0].max(t[1]).max(t[2]);
    if tmin.x > b.max.x
        || tmin.y > b.max.y
        || tmin.z > b.max.z
        || tmax.x < b.min.x
        || tmax.y < b.min.y
        || tmax.z < b.min.z
    {
        return false;
    }
    let corners = box_corners(b);
    // Triangle plane: separated when all corners lie strictly on one side.
    let s0 = sign(orient3d(t[0], t[1], t[2], corners[0]));
    if s0 != 0
        && corners[1..]
            .iter()
            .all(|&c| sign(orient3d(t[0], t[1], t[2], c)) == s0)
    {
        return false;
    }
    // Edge × box-axis: for each projection axis, each triangle edge line in
    // the projected plane; the projected box is the face rectangle whose 4
    // corners are those with bit `k` clear (the others project onto them).
    for k in 0..3 {
        let rect: [DVec3; 4] = {
            let mut r = [DVec3::ZERO; 4];
            let mut n = 0;
            for (i, c) in corners.iter().enumerate() {
                if i & (1 << k) == 0 {
                    r[n] = *c;
                    n += 1;
                }
            }
            r
        };
        for e in 0..3 {
            let (p, q, o) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
            let so = sign(orient2d_dropped(p, q, o, k));
            let s = sign(orient2d_dropped(p, q, rect[0], k));
            if s == 0 || (so != 0 && s == so) {
                continue;
            }
            // All rectangle corners strictly on the side opposite the third
            // vertex (or, for a projected segment, on one common side).
            if rect[1..]
                .iter()
                .all(|&c| sign(orient2d_dropped(p, q, c, k)) == s)
            {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb::new(DVec3::ZERO, DVec3::ONE)
    }

    /// Brute-force reference: dense sampling of the triangle, inside the box
    /// with a margin, decides only clear cases.
    fn sampled_distance(t: &[DVec3; 3], b: &Aabb) -> f64 {
        let n = 60;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let u = i as f64 / n as f64;
                let v = j as f64 / n as f64;
                let p = t[0] + u * (t[1] - t[0]) + v * (t[2] - t[0]);
                best = best.min(b.distance_squared(p).sqrt());
            }
        }
        best
    }

    #[test]
    fn touching_counts_as_overlap() {
        let b = unit_box();
        // Triangle in the plane x = 1 touching the face.
        let t = [
            DVec3::new(1.0, 0.5, 0.5),
            DVec3::new(1.0, 2.0, 0.5),
            DVec3::new(1.0, 0.5, 2.0),
        ];
        assert!(triangle_box_overlap(&t, &b));
        // Triangle touching only the corner (1,1,1) with a vertex.
        let t = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(2.0, 1.0, 3.0),
            DVec3::new(1.0, 3.0, 2.0),
        ];
        assert!(triangle_box_overlap(&t, &b));
        // The same triangle shifted by one ulp away in x.
        let d = DVec3::new(f64::EPSILON * 2.0, 0.0, 0.0);
        let t2 = [t[0] + d, t[1] + d, t[2] + d];
        assert!(!triangle_box_overlap(&t2, &b));
    }

    #[test]
    fn edge_axis_separation() {
        let b = unit_box();
        // A triangle near the (1,1,z) edge, cut off only by an edge × z axis:
        // its bounding box overlaps the box and its plane cuts the box.
        let t = [
            DVec3::new(1.6, 0.5, 0.0),
            DVec3::new(0.5, 1.6, 0.0),
            DVec3::new(1.6, 1.6, 1.0),
        ];
        assert!(!triangle_box_overlap(&t, &b));
        let t = [
            DVec3::new(1.4, 0.5, 0.0),
            DVec3::new(0.5, 1.4, 0.0),
            DVec3::new(1.6, 1.6, 1.0),
        ];
        assert!(triangle_box_overlap(&t, &b));
    }

    #[test]
    fn matches_sampling_on_random_triangles() {
        let b = Aabb::new(DVec3::new(-0.3, -0.2, -0.1), DVec3::new(0.4, 0.25, 0.3));
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut checked = 0;
        for _ in 0..3000 {
            let t = [
                DVec3::new(rnd(), rnd(), rnd()),
                DVec3::new(rnd(), rnd(), rnd()),
                DVec3::new(rnd(), rnd(), rnd()),
            ];
            let d = sampled_distance(&t, &b);
            let got = triangle_box_overlap(&t, &b);
            // Sampling finds a point inside: must overlap.
            if d == 0.0 {
                assert!(got, "{t:?}");
                checked += 1;
            }
            // Far from the box even allowing for the sampling step: disjoint.
            let edge = (t[1] - t[0])
                .length()
                .max((t[2] - t[0]).length())
                .max((t[2] - t[1]).length());
            if d > edge / 60.0 * 1.01 {
                assert!(!got, "{t:?}");
                checked += 1;
            }
        }
        assert!(checked > 2000);
    }
}
