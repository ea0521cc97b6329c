//! Exact self-intersection test of a cavity boundary: a front triangle that
//! pokes through an octant face (or any two boundary triangles that meet
//! other than along their shared vertices and edges) makes a cavity that no
//! tetrahedral mesh can fill, although it may be topologically closed.

use glam::DVec3;
use rayon::prelude::*;

use crate::geom::intersect::{segment_triangle, triangles_intersect, SegTri};
use crate::geom::predicates::{orient2d_dropped, orient3d, sign};
use crate::geom::{Aabb, Bvh};

/// Whether triangles `t` and `u` (vertex ids) meet anywhere beyond the
/// vertices and edges they share. Exact.
pub fn triangles_clash(points: &[DVec3], t: [u32; 3], u: [u32; 3]) -> bool {
    let p = |v: u32| points[v as usize];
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

/// Pairs `(i, j)`, `i < j`, of triangles of `tris` that clash (see
/// [`triangles_clash`]), at most `limit` of them, sorted. With `group`
/// given (one label per triangle), only pairs from different groups are
/// tested: the front against the octant faces and caps, which is where a
/// carving error shows, at a fraction of the cost of a full self-test.
pub fn find_clashes(
    points: &[DVec3],
    tris: &[[u32; 3]],
    group: Option<&[u8]>,
    limit: usize,
) -> Vec<(u32, u32)> {
    let boxes: Vec<Aabb> = tris
        .iter()
        .map(|t| Aabb::from_points(t.iter().map(|&v| &points[v as usize])))
        .collect();
    // The largest group queries a tree of the others; the others also
    // query it among themselves (j > i).
    let (indexed, big): (Vec<u32>, Option<u8>) = match group {
        None => ((0..tris.len() as u32).collect(), None),
        Some(g) => {
            let mut count = [0usize; 256];
            for &x in g {
                count[x as usize] += 1;
            }
            let big = (0..=255u8).max_by_key(|&x| count[x as usize]).unwrap_or(0);
            (
                (0..tris.len() as u32)
                    .filter(|&i| g[i as usize] != big)
                    .collect(),
                Some(big),
            )
        }
    };
    let tree_boxes: Vec<Aabb> = indexed.iter().map(|&i| boxes[i as usize]).collect();
    let bvh = Bvh::build(&tree_boxes);
    let differs = |i: u32, j: u32| group.is_none_or(|g| g[i as usize] != g[j as usize]);
    let mut pairs: Vec<(u32, u32)> = (0..tris.len() as u32)
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut hits = Vec::new();
            let from_big = big.is_some_and(|b| group.is_some_and(|g| g[i as usize] == b));
            bvh.query_box(&boxes[i as usize], |k| {
                let j = indexed[k as usize];
                if (from_big || j > i)
                    && differs(i, j)
                    && triangles_clash(points, tris[i as usize], tris[j as usize])
                {
                    hits.push((i.min(j), i.max(j)));
                }
            });
            hits
        })
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs.truncate(limit);
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fan_neighbours_do_not_clash_but_folds_and_crossings_do() {
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::new(0.2, 0.2, -1.0),
            DVec3::new(0.2, 0.2, 1.0),
        ];
        // Edge neighbours in one plane, on opposite sides: fine.
        assert!(!triangles_clash(&p, [0, 1, 2], [0, 2, 3]));
        // Folded onto each other across edge 0-2: clash.
        assert!(triangles_clash(&p, [0, 1, 2], [2, 0, 4]));
        // Sharing vertex 0 only, the other pokes through: clash.
        assert!(triangles_clash(&p, [0, 1, 2], [0, 5, 6]));
        let tris = [[0, 1, 2], [0, 2, 3], [2, 0, 4]];
        assert_eq!(find_clashes(&p, &tris, None, 10), vec![(0, 2)]);
        // Grouped: 0 and 2 in one group are not tested against each other.
        assert_eq!(find_clashes(&p, &tris, Some(&[0, 1, 0]), 10), vec![]);
        assert_eq!(find_clashes(&p, &tris, Some(&[0, 1, 1]), 10), vec![(0, 2)]);
    }
}
