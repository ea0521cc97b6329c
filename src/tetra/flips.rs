//! The two elementary flips both quality passes try (`improve` by mean
//! ratio, `ortho` by non-orthogonality): which tets a 2-3 or 3-2 flip
//! would make, and whether it may be made at all. Each pass then judges
//! the made tets by its own measure.
//!
//! A flip is offered only if it keeps the tiling: the segment joining the
//! two apexes (2-3) or the edge's ends (3-2) crosses the shared triangle in
//! its interior (exact), and every new tet is positive by the exact
//! `orient3d`.

use super::adjacency::{TetAdjacency, NONE};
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

/// The equator of the ring `ring` of tets round interior edge `uw` (as
/// `TetAdjacency::edge_ring` gives it): the ring's other corners as one
/// cycle, counter-clockwise seen from `u`; None where the ring is open (a
/// boundary edge) or not a simple cycle.
pub fn equator(
    pts: &[DVec3],
    adj: &TetAdjacency,
    u: u32,
    w: u32,
    ring: &[u32],
) -> Option<Vec<u32>> {
    let p = |i: u32| pts[i as usize];
    // Equator: each ring tet contributes the pair of its other corners;
    // chain the pairs into one cycle (an open chain is a boundary edge).
    let pairs: Vec<[u32; 2]> = ring
        .iter()
        .map(|&t| {
            let mut o = adj.tet(t).into_iter().filter(|&x| x != u && x != w);
            [o.next().unwrap_or(NONE), o.next().unwrap_or(NONE)]
        })
        .collect();
    let n = ring.len();
    let mut cyc = vec![pairs[0][0], pairs[0][1]];
    let mut used = vec![false; n];
    used[0] = true;
    while cyc.len() < n {
        let last = cyc[cyc.len() - 1];
        let j = (0..n).find(|&j| !used[j] && pairs[j].contains(&last))?;
        used[j] = true;
        cyc.push(if pairs[j][0] == last {
            pairs[j][1]
        } else {
            pairs[j][0]
        });
    }
    let closes =
        (0..n).any(|j| !used[j] && pairs[j].contains(&cyc[n - 1]) && pairs[j].contains(&cyc[0]));
    if !closes {
        return None;
    }
    let mut uniq = cyc.clone();
    uniq.sort_unstable();
    uniq.dedup();
    if uniq.len() != n {
        return None;
    }
    // Orient the cycle so that u sees it counter-clockwise.
    let (pu, pw) = (p(u), p(w));
    let axis = pw - pu;
    let c = cyc.iter().map(|&x| p(x)).sum::<DVec3>() / n as f64;
    let turn: f64 = (0..n)
        .map(|i| {
            let a = p(cyc[i]) - c;
            let b = p(cyc[(i + 1) % n]) - c;
            a.cross(b).dot(axis)
        })
        .sum();
    if turn > 0.0 {
        cyc.reverse();
    }
    Some(cyc)
}

/// All triangulations of a convex `n`-gon with corners `0..n`, as corner
/// triples (Catalan many: 5 for n = 5, 14 for n = 6).
pub fn polygon_triangulations(n: usize) -> Vec<Vec<[usize; 3]>> {
    fn rec(lo: usize, hi: usize) -> Vec<Vec<[usize; 3]>> {
        // Triangulations of the sub-polygon lo..=hi (edge lo-hi closes it).
        if hi < lo + 2 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for m in lo + 1..hi {
            for l in rec(lo, m) {
                for r in rec(m, hi) {
                    let mut t = l.clone();
                    t.extend_from_slice(&r);
                    t.push([lo, m, hi]);
                    out.push(t);
                }
            }
        }
        out
    }
    rec(0, n - 1)
}
