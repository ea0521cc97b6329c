//! Exact self-intersection test of a cavity boundary: a front triangle that
//! pokes through an octant face (or any two boundary triangles that meet
//! other than along their shared vertices and edges) makes a cavity that no
//! tetrahedral mesh can fill, although it may be topologically closed.

use glam::DVec3;
use rayon::prelude::*;

use crate::geom::intersect::triangles_clash;
use crate::geom::{Aabb, Bvh};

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
