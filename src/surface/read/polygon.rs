//! Triangulation of the planar (or nearly planar) polygons of OBJ faces by
//! ear clipping in the polygon's dominant projection. Convexity and
//! containment are decided with the exact 2D orientation predicate; the
//! projection plane is chosen from the polygon's Newell normal.

use crate::geom::polygon::{dominant_axis, newell_normal};
use crate::geom::predicates::{orient2d_dropped, sign};
use glam::DVec3;

/// Triangulates polygon `poly` (vertex ids into `points`, in order) and
/// appends the triangles, keeping the polygon's orientation. Polygons with
/// no clear plane (zero Newell normal) are fanned from their first vertex.
pub(super) fn triangulate(poly: &[u32], points: &[DVec3], out: &mut Vec<[u32; 3]>) {
    let n = poly.len();
    if n < 3 {
        return;
    }
    if n == 3 {
        out.push([poly[0], poly[1], poly[2]]);
        return;
    }
    let p = |i: u32| points[i as usize];
    let normal = newell_normal(n, |k| p(poly[k]));
    let drop = dominant_axis(normal);
    // The projection keeps a right-handed frame, so the polygon runs
    // counter-clockwise in it when its normal points along +axis.
    let orientation = sign(normal[drop]);
    if orientation == 0 {
        fan(poly, out);
        return;
    }
    let o = |a: u32, b: u32, c: u32| sign(orient2d_dropped(p(a), p(b), p(c), drop)) * orientation;
    let mut ring: Vec<u32> = poly.to_vec();
    while ring.len() > 3 {
        let m = ring.len();
        let mut clipped = false;
        for i in 0..m {
            let (a, b, c) = (ring[(i + m - 1) % m], ring[i], ring[(i + 1) % m]);
            if o(a, b, c) <= 0 {
                continue; // reflex or flat corner: not an ear
            }
            let blocked = ring.iter().any(|&q| {
                if q == a || q == b || q == c {
                    return false;
                }
                let pq = p(q);
                if pq == p(a) || pq == p(b) || pq == p(c) {
                    return false;
                }
                o(a, b, q) >= 0 && o(b, c, q) >= 0 && o(c, a, q) >= 0
            });
            if blocked {
                continue;
            }
            out.push([a, b, c]);
            ring.remove(i);
            clipped = true;
            break;
        }
        if !clipped {
            // Self-overlapping or degenerate remainder: fan it rather than
            // lose faces; repair and diagnostics will show what it gives.
            fan(&ring, out);
            return;
        }
    }
    out.push([ring[0], ring[1], ring[2]]);
}

fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..poly.len() - 1 {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(tris: &[[u32; 3]], pts: &[DVec3]) -> DVec3 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pts[i as usize]);
                0.5 * (b - a).cross(c - a)
            })
            .sum()
    }

    #[test]
    fn concave_polygon_keeps_area_and_orientation() {
        // An L shape in the plane z = 1, counter-clockwise seen from +z.
        let pts: Vec<DVec3> = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .iter()
        .map(|&(x, y)| DVec3::new(x, y, 1.0))
        .collect();
        let poly: Vec<u32> = (0..6).collect();
        let mut out = vec![];
        triangulate(&poly, &pts, &mut out);
        assert_eq!(out.len(), 4);
        let a = area(&out, &pts);
        assert!((a - DVec3::new(0.0, 0.0, 3.0)).length() < 1e-12);
        // Every triangle is counter-clockwise (none folded over).
        for t in &out {
            let [a, b, c] = t.map(|i| pts[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0);
        }
        // A fan from vertex 0 would have put a triangle outside the L.
        let mut rev: Vec<u32> = poly.clone();
        rev.reverse();
        let mut out2 = vec![];
        triangulate(&rev, &pts, &mut out2);
        assert!((area(&out2, &pts) + DVec3::new(0.0, 0.0, 3.0)).length() < 1e-12);
    }
}
