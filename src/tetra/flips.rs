//! The two elementary flips both quality passes try (`improve` by mean
//! ratio, `ortho` by non-orthogonality): which tets a 2-3 or 3-2 flip
//! would make, and whether it may be made at all. Each pass then judges
//! the made tets by its own measure.
//!
//! A flip is offered only if it keeps the tiling: the segment joining the
//! two apexes (2-3) or the edge's ends (3-2) crosses the shared triangle in
//! its interior (exact), and every new tet is positive by the exact
//! `orient3d`.

use super::adjacency::TetAdjacency;
use super::check::TET_FACES;
use crate::geom::intersect::{segment_triangle, SegTri};
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// Vertex opposite each face of `TET_FACES`.
pub const OPP: [usize; 4] = [3, 2, 0, 1];

fn positive(pts: &[DVec3], t: &[u32; 4]) -> bool {
    let [a, b, c, d] = t.map(|i| pts[i as usize]);
    orient3d(a, b, c, d) > 0.0
}

/// The 2-3 flip of face `k` of tet `t1`, shared with tet `t2`: the three
/// tets round the segment joining the two apexes, if the flip keeps the
/// tiling.
pub fn flip23(
    pts: &[DVec3],
    adj: &TetAdjacency,
    t1: u32,
    k: usize,
    t2: u32,
) -> Option<[[u32; 4]; 3]> {
    let tv = adj.tet(t1);
    let [a, b, c] = TET_FACES[k].map(|j| tv[j]);
    let d = tv[OPP[k]];
    let e = adj
        .tet(t2)
        .into_iter()
        .find(|&x| x != a && x != b && x != c)?;
    let p = |i: u32| pts[i as usize];
    if segment_triangle(p(d), p(e), p(a), p(b), p(c)) != SegTri::Proper {
        return None;
    }
    let new = [[a, b, e, d], [b, c, e, d], [c, a, e, d]];
    new.iter().all(|t| positive(pts, t)).then_some(new)
}

/// The 3-2 flip of edge `uw`: its closed ring of exactly three tets and the
/// two tets over the ring's other three corners (one with `u`, one with
/// `w`) that replace them, if the flip keeps the tiling. An open ring (an
/// edge on the boundary) has no flip.
pub fn flip32(
    pts: &[DVec3],
    adj: &TetAdjacency,
    u: u32,
    w: u32,
) -> Option<(Vec<u32>, [[u32; 4]; 2])> {
    let ring = adj.edge_ring(u, w);
    if ring.len() != 3 {
        return None;
    }
    let mut others: Vec<u32> = ring
        .iter()
        .flat_map(|&t| adj.tet(t))
        .filter(|&x| x != u && x != w)
        .collect();
    others.sort_unstable();
    others.dedup();
    let &[x, y, z] = others.as_slice() else {
        return None;
    };
    let p = |i: u32| pts[i as usize];
    if segment_triangle(p(u), p(w), p(x), p(y), p(z)) != SegTri::Proper {
        return None;
    }
    let new = if orient3d(p(x), p(y), p(z), p(u)) > 0.0 {
        [[x, y, z, u], [x, z, y, w]]
    } else {
        [[x, z, y, u], [x, y, z, w]]
    };
    new.iter().all(|t| positive(pts, t)).then_some((ring, new))
}
