//! Carving the cavity out of a region's leaves.
//!
//! First every leaf that is not inside, or whose box could be closer to the
//! front (the boundary-layer front, or the bare wall) than `clearance ×`
//! its own edge, is removed. The test uses the centre distance minus the
//! half diagonal, a lower bound of the box's distance, on the box and, where
//! that cannot tell, on its eighths and their eighths, so every kept leaf is
//! provably at least `clearance · h` from the front and at most about
//! `0.1 h` further than it needs to be.
//!
//! Then leaves are removed until the boundary of the kept set is a
//! 2-manifold. At a grid point `v` the 8 octants around it are either kept
//! or not (outside the grid counts as not kept). The boundary is manifold
//! at `v` and along the 6 half-axes leaving `v` iff (a) around no half-axis
//! the 4 octants alternate kept / removed (an edge shared by two kept leaves
//! only), and (b) the kept octants and the removed octants are each
//! face-connected (otherwise two sheets of boundary meet only at `v`). Every
//! place where the pattern changes is a corner of a kept leaf or lies on a
//! kept leaf's edge between corners and midpoint, so corners and edge
//! midpoints of kept leaves are the points checked. At a bad point the
//! finest kept leaf there is removed; passes repeat on the points near the
//! removed leaves until none is bad (the kept set shrinks, so it ends).

use super::classify::{LeafClass, TriangleSet};
use super::tree::{all_dirs, LinearPack, Octree, OctreeError, FACE_DIRS};
use crate::geom::{Aabb, DVec3};
use rayon::prelude::*;

/// How thick the carved gap is, in units of the local leaf edge, measured
/// from the centres of exposed kept faces to the front.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GapStats {
    pub min: f64,
    pub mean: f64,
    pub max: f64,
    /// Number of exposed faces measured.
    pub faces: usize,
}

/// The carved region: which leaves are kept, and what was removed why.
#[derive(Clone, Debug)]
pub struct Carved {
    pub kept: Vec<bool>,
    /// Leaves removed as cut, outside, or too close to the front.
    pub removed_clearance: usize,
    /// Leaves removed afterwards to make the kept boundary manifold.
    pub removed_manifold: usize,
    pub gap: GapStats,
}

/// Carves the leaves classified `class` against the `front` triangles,
/// keeping inside leaves at least `clearance` times their edge away from
/// it, then making the kept boundary manifold. `clearance` is typically
/// 1.0 to 1.5.
pub fn carve(
    tree: &Octree,
    class: &[LeafClass],
    front: &TriangleSet,
    clearance: f64,
) -> Result<Carved, OctreeError> {
    if class.len() != tree.len() {
        return Err(OctreeError::LengthMismatch {
            what: "leaf classes",
            got: class.len(),
            leaves: tree.len(),
        });
    }
    let t0 = std::time::Instant::now();
    let mut kept: Vec<bool> = (0..tree.len())
        .into_par_iter()
        .map(|i| {
            if class[i] != LeafClass::Inside {
                return false;
            }
            clear_of(
                front,
                &tree.leaf_box(i),
                clearance * tree.leaf_edge(i),
                CLEAR_DEPTH,
            )
        })
        .collect();
    let removed_clearance = tree.len() - kept.iter().filter(|&&k| k).count();
    let t1 = std::time::Instant::now();
    let (removed_manifold, border) = manifold_border(tree, &mut kept);
    let t2 = std::time::Instant::now();
    let gap = gap_stats(tree, &kept, &border, front);
    tracing::debug!(
        clearance = ?t1 - t0,
        manifold = ?t2 - t1,
        gap = ?t2.elapsed(),
        "octree carve"
    );
    Ok(Carved {
        kept,
        removed_clearance,
        removed_manifold,
        gap,
    })
}

/// Halvings of a leaf's box the clearance test may go through: each one
/// halves the slack of the ball bound (half diagonal minus half edge,
/// 0.37 edges for the whole box), so a kept leaf is within about 0.09 of its
/// edge of the distance it must keep.
const CLEAR_DEPTH: u32 = 2;

/// True when every point of box `b` is at least `need` from `front`,
/// proved by ball bounds (centre distance minus half diagonal) on the box
/// or, down to `depth` halvings, on each of its eighths; false when the
/// bounds cannot prove it (a box's centre closer than `need` never is).
fn clear_of(front: &TriangleSet, b: &Aabb, need: f64, depth: u32) -> bool {
    let r = 0.5 * b.diagonal();
    let c = b.center();
    let Some(d) = front.distance(c, need + r) else {
        return true;
    };
    if d - r >= need {
        return true;
    }
    if d < need || depth == 0 {
        return false;
    }
    (0..8).all(|k| {
        let lo = DVec3::new(
            if k & 1 == 0 { b.min.x } else { c.x },
            if k & 2 == 0 { b.min.y } else { c.y },
            if k & 4 == 0 { b.min.z } else { c.z },
        );
        clear_of(
            front,
            &Aabb::new(lo, lo + 0.5 * (b.max - b.min)),
            need,
            depth - 1,
        )
    })
}

/// Corners and edge midpoints of leaf `i`, in finest units.
fn check_points(tree: &Octree, i: usize, out: &mut Vec<[u32; 3]>) {
    let a = tree.anchor(i);
    let s = tree.size_units(i);
    let h = s / 2;
    for x in 0..3u32 {
        for y in 0..3u32 {
            for z in 0..3u32 {
                let mids = (x == 1) as u32 + (y == 1) as u32 + (z == 1) as u32;
                if mids > 1 || (mids == 1 && h == 0) {
                    continue;
                }
                out.push([a[0] + x * h, a[1] + y * h, a[2] + z * h]);
            }
        }
    }
}

/// The leaf in each octant around `v` (bit `k` set = positive side on
/// axis `k`), searched from leaf `hint` (any leaf; a near one is faster).
/// Octants inside `hint` itself need no search.
fn octants(tree: &Octree, v: [u32; 3], hint: usize) -> [Option<usize>; 8] {
    let a = tree.anchor(hint);
    let s = tree.size_units(hint);
    let mut o = [None; 8];
    for (c, oc) in o.iter_mut().enumerate() {
        let p = [
            v[0] as i64 - 1 + (c & 1) as i64,
            v[1] as i64 - 1 + ((c >> 1) & 1) as i64,
            v[2] as i64 - 1 + ((c >> 2) & 1) as i64,
        ];
        if p.iter().all(|&x| x >= 0) {
            let p = [p[0] as u32, p[1] as u32, p[2] as u32];
            *oc = if (0..3).all(|k| p[k] >= a[k] && p[k] < a[k] + s) {
                Some(hint)
            } else {
                tree.find_near(p, hint)
            };
        }
    }
    o
}

/// The octants face-adjacent to some octant of `mask` (across each axis,
/// octant `c` to `c ^ (1 << k)`).
const fn face_step(m: u8) -> u8 {
    ((m & 0x55) << 1)
        | ((m & 0xaa) >> 1)
        | ((m & 0x33) << 2)
        | ((m & 0xcc) >> 2)
        | ((m & 0x0f) << 4)
        | ((m & 0xf0) >> 4)
}

/// Whether the octants in `mask` are face-connected (empty counts as yes).
const fn connected(mask: u8) -> bool {
    if mask == 0 {
        return true;
    }
    let mut seen = mask & mask.wrapping_neg();
    loop {
        let grown = seen | (face_step(seen) & mask);
        if grown == seen {
            return seen == mask;
        }
        seen = grown;
    }
}

/// Whether octant `o` is in `mask`.
const fn kept_at(mask: u8, o: u8) -> bool {
    mask & (1 << o) != 0
}

/// True when the kept-octant `mask` makes the boundary non-manifold at the
/// point or along a half-axis leaving it.
pub const fn pattern_is_bad(mask: u8) -> bool {
    if mask == 0 || mask == 0xff {
        return false;
    }
    let mut a = 0;
    while a < 3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        let mut side = 0u8;
        while side < 2 {
            let k00 = kept_at(mask, side << a);
            let k10 = kept_at(mask, (side << a) | (1 << b));
            let k11 = kept_at(mask, (side << a) | (1 << b) | (1 << c));
            let k01 = kept_at(mask, (side << a) | (1 << c));
            if k00 == k11 && k10 == k01 && k00 != k10 {
                return true;
            }
            side += 1;
        }
        a += 1;
    }
    !connected(mask) || !connected(!mask)
}

/// [`pattern_is_bad`] of every mask.
const BAD_PATTERNS: [bool; 256] = {
    let mut t = [false; 256];
    let mut m = 0;
    while m < 256 {
        t[m] = pattern_is_bad(m as u8);
        m += 1;
    }
    t
};

/// The leaf to remove at `v`, if the kept pattern there is bad.
fn fix_at(tree: &Octree, kept: &[bool], v: [u32; 3], hint: usize) -> Option<usize> {
    let o = octants(tree, v, hint);
    let mut mask = 0u8;
    for (c, l) in o.iter().enumerate() {
        if l.is_some_and(|j| kept[j]) {
            mask |= 1 << c;
        }
    }
    if !BAD_PATTERNS[mask as usize] {
        return None;
    }
    o.iter()
        .flatten()
        .copied()
        .filter(|&j| kept[j])
        .max_by_key(|&j| (tree.levels[j], std::cmp::Reverse(j)))
}

/// Kept leaves touching a non-kept leaf or the grid's boundary: only
/// their check points can see a removed octant, every other check point
/// has all 8 octants kept and is fine.
fn border_leaves(tree: &Octree, kept: &[bool]) -> Vec<usize> {
    let n = tree.n_units;
    let mut out: Vec<usize> = (0..tree.len())
        .into_par_iter()
        .fold(
            || (Vec::new(), Vec::with_capacity(16)),
            |(mut acc, mut nb): (Vec<usize>, Vec<usize>), i| {
                if kept[i] {
                    let a = tree.anchor(i);
                    let s = tree.size_units(i);
                    if (0..3).any(|k| a[k] == 0 || a[k] + s >= n[k]) {
                        acc.push(i);
                    }
                } else {
                    for d in all_dirs() {
                        nb.clear();
                        tree.neighbours(i, d, &mut nb);
                        acc.extend(nb.iter().copied().filter(|&j| kept[j]));
                    }
                }
                (acc, nb)
            },
        )
        .map(|(acc, _)| acc)
        .flatten_iter()
        .collect();
    out.par_sort_unstable();
    out.dedup();
    out
}

/// Leaves per parallel task of a manifold repair pass.
const MANIFOLD_CHUNK: usize = 256;

/// Removes leaves until the kept boundary is manifold; returns how many.
pub fn make_manifold(tree: &Octree, kept: &mut [bool]) -> usize {
    manifold_border(tree, kept).0
}

/// [`make_manifold`], also returning every leaf whose check points it
/// looked at (sorted, once each): a superset of the kept leaves with a face
/// against a non-kept leaf, as each of those touches a leaf that was not
/// kept from the start or was removed here.
fn manifold_border(tree: &Octree, kept: &mut [bool]) -> (usize, Vec<usize>) {
    let mut leaves = border_leaves(tree, kept);
    let mut seen = leaves.clone();
    let mut removed = 0;
    loop {
        let k: &[bool] = kept;
        let lin = LinearPack::new(tree);
        // Runs of leaves on all threads, each asking about its check
        // points once (a point shared by two runs is asked twice, which
        // gives the same answer: `bad` is deduplicated below).
        let mut bad: Vec<usize> = leaves
            .par_chunks(MANIFOLD_CHUNK)
            .flat_map_iter(|run| {
                // (packed point, a leaf having it as a check point: a hint).
                let mut pts: Vec<(u64, u32)> = Vec::with_capacity(27 * run.len());
                let mut tmp = Vec::with_capacity(27);
                for &i in run {
                    if k[i] {
                        tmp.clear();
                        check_points(tree, i, &mut tmp);
                        pts.extend(tmp.iter().map(|&p| (lin.pack(p), i as u32)));
                    }
                }
                pts.sort_unstable_by_key(|&(p, _)| p);
                pts.dedup_by_key(|&mut (p, _)| p);
                pts.into_iter()
                    .filter_map(|(v, hint)| fix_at(tree, k, lin.unpack(v), hint as usize))
            })
            .collect();
        if bad.is_empty() {
            seen.sort_unstable();
            seen.dedup();
            return (removed, seen);
        }
        bad.par_sort_unstable();
        bad.dedup();
        removed += bad.len();
        tracing::debug!(
            leaves = leaves.len(),
            removed = bad.len(),
            "manifold repair pass"
        );
        for &j in &bad {
            kept[j] = false;
        }
        // Only points of kept leaves touching a removed one can have changed.
        let mut nb = Vec::new();
        let mut next = Vec::new();
        for &j in &bad {
            for d in all_dirs() {
                nb.clear();
                tree.neighbours(j, d, &mut nb);
                next.extend(nb.iter().copied().filter(|&n| kept[n]));
            }
        }
        next.sort_unstable();
        next.dedup();
        seen.extend_from_slice(&next);
        leaves = next;
    }
}

/// Fills `nb` with the non-kept leaves across face `f` of leaf `i` (none
/// where the face is on the grid boundary).
pub fn exposed_squares(tree: &Octree, kept: &[bool], i: usize, f: usize, nb: &mut Vec<usize>) {
    nb.clear();
    tree.neighbours(i, FACE_DIRS[f], nb);
    nb.retain(|&j| !kept[j]);
}

/// The gap from the centres of the kept leaves' exposed squares to the
/// front; `border` (sorted) holds every kept leaf that has such a square.
fn gap_stats(tree: &Octree, kept: &[bool], border: &[usize], front: &TriangleSet) -> GapStats {
    let per_leaf: Vec<(f64, f64, f64, usize)> = border
        .par_iter()
        .copied()
        .filter(|&i| kept[i])
        .map(|i| {
            let mut nb = Vec::new();
            let mut acc = (f64::INFINITY, 0.0, 0.0f64, 0usize);
            let h = tree.leaf_edge(i);
            let a = tree.anchor(i);
            let s = tree.size_units(i);
            for f in 0..6 {
                exposed_squares(tree, kept, i, f, &mut nb);
                for &j in nb.iter() {
                    // The shared square is the smaller leaf's face.
                    let (qa, qs) = if tree.size_units(j) < s {
                        (tree.anchor(j), tree.size_units(j))
                    } else {
                        (a, s)
                    };
                    let axis = f / 2;
                    let plane = if f % 2 == 1 { a[axis] + s } else { a[axis] };
                    let mut lo = qa;
                    lo[axis] = plane;
                    let mut hi = [qa[0] + qs, qa[1] + qs, qa[2] + qs];
                    hi[axis] = plane;
                    let c = 0.5 * (tree.coord(lo) + tree.coord(hi));
                    if let Some(d) = front.distance(c, 1e3 * h) {
                        let g = d / h;
                        acc.0 = acc.0.min(g);
                        acc.1 += g;
                        acc.2 = acc.2.max(g);
                        acc.3 += 1;
                    }
                }
            }
            acc
        })
        .collect();
    let mut g = GapStats {
        min: f64::INFINITY,
        ..Default::default()
    };
    let mut sum = 0.0;
    for (mn, s, mx, n) in per_leaf {
        if n > 0 {
            g.min = g.min.min(mn);
            g.max = g.max.max(mx);
            sum += s;
            g.faces += n;
        }
    }
    if g.faces == 0 {
        g.min = 0.0;
    } else {
        g.mean = sum / g.faces as f64;
    }
    g
}

/// Keeps only the largest face-connected set of kept leaves: small islands
/// of octants cut off by the carving (in a layer band, between close
/// walls) would be bodies inside the cavity that the tetrahedra must wrap
/// in a thin shell; the cavity is better off without them. Of sets of
/// equal size, the one whose first leaf comes last is kept. Returns the
/// number of leaves removed.
///
/// The sets are [`Octree::face_sets`]' (found on all threads), whose roots
/// are the sets' first leaves whatever the order of the joins.
pub fn drop_islands(tree: &Octree, kept: &mut [bool]) -> usize {
    let n = tree.len();
    let k: &[bool] = kept;
    let mut sets = tree.face_sets(|i| k[i]);
    // Set sizes by root (a set's first leaf).
    let mut size = vec![0u32; n];
    for i in 0..n {
        if kept[i] {
            size[sets.find(i)] += 1;
        }
    }
    let Some(big) = (0..n).filter(|&r| size[r] > 0).max_by_key(|&r| size[r]) else {
        return 0;
    };
    let mut removed = 0;
    for (i, k) in kept.iter_mut().enumerate() {
        if *k && sets.find(i) != big {
            *k = false;
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns() {
        // One octant, a half space, a quarter: manifold.
        assert!(!pattern_is_bad(0b0000_0001));
        assert!(!pattern_is_bad(0b0101_0101));
        assert!(!pattern_is_bad(0b0000_0011));
        // Two octants sharing only an edge, or only the point.
        assert!(pattern_is_bad(0b0000_1001));
        assert!(pattern_is_bad(0b1000_0001));
        // Complement of a corner-only pair.
        assert!(pattern_is_bad(!0b1000_0001));
        // Seven octants (an inner corner) are fine.
        assert!(!pattern_is_bad(0b0111_1111));
    }
}
