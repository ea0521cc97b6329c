//! Self-intersections of a surface: candidate pairs from a BVH over the
//! triangle boxes, each decided exactly. Triangles that share a vertex or an
//! edge always touch there; such pairs count only when they meet elsewhere
//! (a fold, an overlap, an edge passing through the other triangle).

use super::Surface;
use crate::geom::intersect::{segment_triangle, triangles_intersect, SegTri};
use crate::geom::predicates::{orient2d_dropped, orient3d, sign};
use crate::geom::{dominant_axis, Aabb, Bvh};
use glam::DVec3;
use rayon::prelude::*;

/// All pairs `(i, j)`, `i < j`, of triangles of `surface` that intersect
/// other than along the vertices and edges they share. Sorted. Assumes the
/// surface is repaired (shared corners are shared vertex ids, no
/// degenerate triangles); unmerged coincident corners count as touching.
pub fn self_intersections(surface: &Surface) -> Vec<(u32, u32)> {
    let n = surface.triangles.len();
    let boxes: Vec<Aabb> = (0..n)
        .map(|t| Aabb::from_points(&surface.corners(t)))
        .collect();
    let bvh = Bvh::build(&boxes);
    let mut pairs: Vec<(u32, u32)> = (0..n as u32)
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut found = Vec::new();
            bvh.query_box(&boxes[i as usize], |j| {
                if j > i && pair_intersects(surface, i as usize, j as usize) {
                    found.push((i, j));
                }
            });
            found
        })
        .collect();
    pairs.sort_unstable();
    pairs
}

/// Exact test of triangles `i` and `j`, ignoring their shared elements.
pub fn pair_intersects(surface: &Surface, i: usize, j: usize) -> bool {
    let ti = surface.triangles[i];
    let tj = surface.triangles[j];
    let pi = surface.corners(i);
    let pj = surface.corners(j);
    // Which corners of i appear in j (and where).
    let mut shared = [(0usize, 0usize); 3];
    let mut n_shared = 0;
    for (a, va) in ti.iter().enumerate() {
        if let Some(b) = tj.iter().position(|vb| vb == va) {
            shared[n_shared] = (a, b);
            n_shared += 1;
        }
    }
    match n_shared {
        0 => triangles_intersect(pi, pj),
        1 => {
            // Sharing vertex v: they meet elsewhere iff the edge opposite v
            // in one meets the other triangle (closed tests).
            let (a, b) = shared[0];
            let (i1, i2) = ((a + 1) % 3, (a + 2) % 3);
            let (j1, j2) = ((b + 1) % 3, (b + 2) % 3);
            // Quick exact reject: the far edge of one strictly on one side
            // of the other's plane touches that plane only at v.
            let side = |t: &[DVec3; 3], p: DVec3| sign(orient3d(t[0], t[1], t[2], p));
            let (s1, s2) = (side(&pi, pj[j1]), side(&pi, pj[j2]));
            if s1 != 0 && s1 == s2 {
                return false;
            }
            let (s1, s2) = (side(&pj, pi[i1]), side(&pj, pi[i2]));
            if s1 != 0 && s1 == s2 {
                return false;
            }
            segment_triangle(pi[i1], pi[i2], pj[0], pj[1], pj[2]) != SegTri::Disjoint
                || segment_triangle(pj[j1], pj[j2], pi[0], pi[1], pi[2]) != SegTri::Disjoint
        }
        2 => {
            // Sharing edge pq: in different planes they meet only on pq;
            // coplanar, they overlap iff the far corners lie on the same
            // side of pq (a fold onto each other).
            let p = pi[shared[0].0];
            let q = pi[shared[1].0];
            let r = pi[3 - shared[0].0 - shared[1].0];
            let s = pj[3 - shared[0].1 - shared[1].1];
            if orient3d(p, q, r, s) != 0.0 {
                return false;
            }
            let drop = dominant_axis((q - p).cross(r - p));
            let sr = sign(orient2d_dropped(p, q, r, drop));
            let ss = sign(orient2d_dropped(p, q, s, drop));
            sr != 0 && sr == ss
        }
        // The same three vertices: a duplicated triangle.
        _ => true,
    }
}

/// A point where triangles `i` and `j` meet, for messages (the crossing
/// of an edge of one with the other, in floating point; the pair must
/// intersect, as [`pair_intersects`] says). Edges through a shared vertex
/// are tried last: they meet the other triangle there anyway.
pub fn meeting_point(surface: &Surface, i: usize, j: usize) -> DVec3 {
    let (ti, tj) = (surface.triangles[i], surface.triangles[j]);
    let (pi, pj) = (surface.corners(i), surface.corners(j));
    let mut tries: Vec<(bool, [DVec3; 2], [DVec3; 3])> = Vec::with_capacity(6);
    for (t, p, other, po) in [(ti, pi, tj, pj), (tj, pj, ti, pi)] {
        for k in 0..3 {
            let shared = other.contains(&t[k]) || other.contains(&t[(k + 1) % 3]);
            tries.push((shared, [p[k], p[(k + 1) % 3]], po));
        }
    }
    tries.sort_by_key(|x| x.0);
    for (_, [p, q], [a, b, c]) in tries {
        if segment_triangle(p, q, a, b, c) == SegTri::Disjoint {
            continue;
        }
        let n = (b - a).cross(c - a);
        let (d0, d1) = (n.dot(p - a), n.dot(q - a));
        if d0 != d1 {
            return p + (q - p) * (d0 / (d0 - d1)).clamp(0.0, 1.0);
        }
        return 0.5 * (p + q);
    }
    (pi[0] + pi[1] + pi[2]) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surf(points: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Surface {
        Surface::one_patch(points, triangles, "p")
    }

    #[test]
    fn edge_neighbours_touch_only_unless_folded() {
        let pts = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(0.5, -1.0, 0.0),
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::new(0.5, -1.0, 1.0),
        ];
        // Flat neighbours, bent neighbours: fine. Folded back: intersects.
        let s = surf(pts, vec![[0, 1, 2], [1, 0, 3], [1, 0, 5], [1, 0, 4]]);
        assert!(!pair_intersects(&s, 0, 1));
        assert!(!pair_intersects(&s, 0, 2));
        assert!(pair_intersects(&s, 0, 3));
        assert_eq!(self_intersections(&s), vec![(0, 3)]);
    }

    #[test]
    fn vertex_neighbours() {
        let pts = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(0.3, 0.3, -1.0),
            DVec3::new(0.3, 0.3, 1.0),
        ];
        // Opposite quadrants sharing the origin: only the vertex.
        let s = surf(pts.clone(), vec![[0, 1, 2], [0, 3, 4]]);
        assert!(!pair_intersects(&s, 0, 1));
        // A triangle from the origin whose far edge pierces the first.
        let s = surf(pts, vec![[0, 1, 2], [0, 5, 6]]);
        assert!(pair_intersects(&s, 0, 1));
    }

    #[test]
    fn coplanar_vertex_neighbours() {
        let pts = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(1.0, 0.5, 0.0),
            DVec3::new(0.5, 1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
        ];
        // Overlapping wedges from the shared origin.
        let s = surf(pts.clone(), vec![[0, 1, 2], [0, 3, 4]]);
        assert!(pair_intersects(&s, 0, 1));
        // Sharing the origin and overlapping along the x axis from it: the
        // common part is a segment, not the vertex alone.
        let s = surf(pts, vec![[0, 1, 2], [0, 6, 5]]);
        assert!(pair_intersects(&s, 0, 1));
    }
}
