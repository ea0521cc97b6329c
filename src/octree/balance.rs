//! 2:1 balance across faces, edges and corners.
//!
//! A leaf `L` of level `l` is balanced when every leaf touching it is of
//! level `l − 1` or finer. The check is done once per *family* (the parent
//! cube `P` of level `l − 1` of a leaf) instead of once per leaf: a leaf
//! `N` of level `≤ l − 2` touching a child of `P` from outside `P` is at
//! least twice `P`'s size, so it contains the whole `P`-sized neighbour
//! cube of `P` on that side, hence that cube's anchor; conversely such an
//! `N` touches some descendant of `P`. Neighbours inside `P`'s own parent
//! `G` (siblings of `P`) are never coarser than `P`, so only directions
//! leaving `G` matter, and an `N` that coarse is at least `G`'s size: it
//! holds the whole `G`-sized neighbour cube of `G` on that side. So one
//! point location per side of `G` (26 at most) answers for all of `G`'s
//! families at once: the leaf at that neighbour cube's anchor is too coarse
//! exactly when it is no finer than `G`, and then every family of `G`
//! touching that side asks for it to be split.
//!
//! Violating leaves are split one level per pass. Only the families of the
//! new children and the families that asked for a split can be in
//! violation next pass (everywhere else neighbours only got finer), so each
//! pass works on a shrinking front: `O(front · log n)` for the checks plus
//! `O(n)` to rebuild the sorted leaf list.

use super::morton;
use super::tree::{all_dirs, Octree};
use rayon::prelude::*;

/// Families grouped by grandparent: the grandparent cube's key and level,
/// the child slots of it that are families (bit `c` for child `c`), and a
/// leaf index near it (a search hint).
#[derive(Clone, Copy, Debug)]
struct Grand {
    key: u64,
    level: u8,
    families: u8,
    near: u32,
}

/// Key-range length of a level-`l` cube in a tree of `depth`.
#[inline]
fn span(depth: u8, l: u8) -> u64 {
    1u64 << (3 * (depth - l) as u32)
}

/// The children of a cube touching its side `d` (bit `c` for child `c`):
/// along each axis where `d` is `+1` the child's bit is set, where `−1`
/// clear.
fn side_children(d: [i32; 3]) -> u8 {
    (0..8u32)
        .filter(|&c| {
            (0..3).all(|k| match d[k] {
                1 => c >> k & 1 == 1,
                -1 => c >> k & 1 == 0,
                _ => true,
            })
        })
        .fold(0, |m, c| m | 1 << c)
}

/// Sorts `g` by grandparent and merges the entries of one grandparent
/// (their family bits joined).
fn merge_grands(g: &mut Vec<Grand>) {
    g.par_sort_unstable_by_key(|e| (e.key, e.level));
    g.dedup_by(|e, kept| {
        let same = (e.key, e.level) == (kept.key, kept.level);
        if same {
            kept.families |= e.families;
            kept.near = kept.near.min(e.near);
        }
        same
    });
}

/// The grandparent entry of the family `(k, lp)` (parent key and level,
/// `lp ≥ 1`).
#[inline]
fn grand_of(depth: u8, k: u64, lp: u8, near: u32) -> Grand {
    let lg = lp - 1;
    Grand {
        key: k & !(span(depth, lg) - 1),
        level: lg,
        families: 1 << ((k >> (3 * (depth - lp) as u32)) & 7),
        near,
    }
}

/// Balances `tree` 2:1 across faces, edges and corners. Returns the
/// number of leaves split.
pub fn balance(tree: &mut Octree) -> usize {
    let sides: Vec<([i32; 3], u8)> = all_dirs().map(|d| (d, side_children(d))).collect();
    let depth = tree.depth;
    // Every family with its grandparent, from the leaves of level 2 and
    // finer (a root's family cannot have a coarser neighbour). A family's
    // leaves mostly come in one run, and so do a grandparent's families:
    // repeats next to each other are merged before the sort.
    let mut front: Vec<Grand> = {
        let t: &Octree = tree;
        let mut f: Vec<Grand> = (0..t.len())
            .into_par_iter()
            .chunks(FAMILY_CHUNK)
            .flat_map_iter(|run| {
                let mut v: Vec<Grand> = Vec::with_capacity(run.len() / 16 + 1);
                for i in run {
                    let l = t.levels[i];
                    if l >= 2 {
                        let g = grand_of(depth, t.keys[i], l - 1, i as u32);
                        match v.last_mut() {
                            Some(e) if (e.key, e.level) == (g.key, g.level) => {
                                e.families |= g.families;
                            }
                            _ => v.push(g),
                        }
                    }
                }
                v
            })
            .collect();
        merge_grands(&mut f);
        f
    };
    let mut hinted = true;
    let mut splits = 0;
    loop {
        let t: &Octree = tree;
        // (leaf to split, grandparent's entry, the families that asked).
        let found: Vec<(usize, u64, u8, u8)> = front
            .par_iter()
            .flat_map_iter(|g| {
                let a = morton::decode(g.key);
                let s = t.level_units(g.level) as i64;
                // Neighbours are near the family's leaves in key order.
                let hint = if hinted {
                    g.near as usize
                } else {
                    t.keys.partition_point(|&x| x < g.key)
                };
                sides.iter().filter_map(move |&(d, touch)| {
                    let asking = g.families & touch;
                    if asking == 0 {
                        return None;
                    }
                    let q = [
                        a[0] as i64 + d[0] as i64 * s,
                        a[1] as i64 + d[1] as i64 * s,
                        a[2] as i64 + d[2] as i64 * s,
                    ];
                    if q.iter().any(|&c| c < 0) {
                        return None;
                    }
                    let j = t.find_near([q[0] as u32, q[1] as u32, q[2] as u32], hint)?;
                    (t.levels[j] <= g.level).then_some((j, g.key, g.level, asking))
                })
            })
            .collect();
        if found.is_empty() {
            return splits;
        }
        let mut split: Vec<usize> = found.iter().map(|&(j, ..)| j).collect();
        split.par_sort_unstable();
        split.dedup();
        // The families that asked keep their grandparent.
        let mut next: Vec<Grand> = found
            .iter()
            .map(|&(_, key, level, families)| Grand {
                key,
                level,
                families,
                near: 0,
            })
            .collect();
        // The split leaves become families of their own.
        next.extend(
            split
                .iter()
                .filter(|&&j| t.levels[j] >= 1)
                .map(|&j| grand_of(depth, t.keys[j], t.levels[j], 0)),
        );
        merge_grands(&mut next);
        splits += split.len();
        split_leaves(tree, &split);
        // The leaf indices changed: later passes search for their hints.
        front = next;
        hinted = false;
    }
}

/// Leaves per parallel task when the families are gathered.
const FAMILY_CHUNK: usize = 4096;

/// Replaces each leaf in `split` (sorted, unique) by its 8 children, in
/// place in Morton order.
pub fn split_leaves(tree: &mut Octree, split: &[usize]) {
    let n_new = tree.len() + 7 * split.len();
    let mut keys = Vec::with_capacity(n_new);
    let mut levels = Vec::with_capacity(n_new);
    let mut si = 0;
    for i in 0..tree.len() {
        if si < split.len() && split[si] == i {
            si += 1;
            let a = tree.anchor(i);
            let l = tree.levels[i] + 1;
            let h = tree.level_units(l);
            for c in 0..8u32 {
                let ca = [
                    a[0] + (c & 1) * h,
                    a[1] + ((c >> 1) & 1) * h,
                    a[2] + ((c >> 2) & 1) * h,
                ];
                keys.push(morton::encode(ca));
                levels.push(l);
            }
        } else {
            keys.push(tree.keys[i]);
            levels.push(tree.levels[i]);
        }
    }
    tree.keys = keys;
    tree.levels = levels;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Aabb, DVec3};
    use crate::octree::RootGrid;

    /// Splits every leaf with a face, edge or corner neighbour two or more
    /// levels finer, until there is none: the plain fixed point.
    fn balance_leaf_by_leaf(t: &mut Octree) {
        let mut nb = Vec::new();
        loop {
            let mut split = vec![];
            for i in 0..t.len() {
                for d in all_dirs() {
                    nb.clear();
                    t.neighbours(i, d, &mut nb);
                    split.extend(nb.iter().filter(|&&j| t.levels[j] + 1 < t.levels[i]));
                }
            }
            if split.is_empty() {
                return;
            }
            split.sort_unstable();
            split.dedup();
            split_leaves(t, &split);
        }
    }

    #[test]
    fn same_leaves_as_leaf_by_leaf_balance() {
        let grid =
            RootGrid::fit_box(Aabb::new(DVec3::ZERO, DVec3::new(3.0, 2.0, 2.0)), 1.0).unwrap();
        let mut r = crate::geom::pseudo_random::uniform(11);
        for round in 0..6 {
            let mut t = Octree::roots(grid);
            // Deep splits at a few places, so whole chains need balancing.
            for _ in 0..5 + round {
                let mut p = [0u32; 3];
                for (k, pk) in p.iter_mut().enumerate() {
                    *pk = (r() * t.n_units[k] as f64) as u32;
                }
                for _ in 0..4 + round % 3 {
                    let i = t.find(p).unwrap();
                    split_leaves(&mut t, &[i]);
                }
            }
            let mut want = t.clone();
            balance_leaf_by_leaf(&mut want);
            let splits = balance(&mut t);
            assert!(splits > 0);
            assert_eq!(t.keys, want.keys, "round {round}");
            assert_eq!(t.levels, want.levels, "round {round}");
        }
    }
}
