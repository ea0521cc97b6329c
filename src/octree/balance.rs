//! 2:1 balance across faces, edges and corners.
//!
//! A leaf `L` of level `l` is balanced when every leaf touching it is of
//! level `l − 1` or finer. The check is done once per *family* (the parent
//! cube `P` of level `l − 1` of a leaf) instead of once per leaf: a leaf
//! `N` of level `≤ l − 2` touching a child of `P` from outside `P` is at
//! least twice `P`'s size, so it contains the whole `P`-sized neighbour
//! cube of `P` on that side, hence that cube's anchor; conversely such an
//! `N` touches some descendant of `P`. So one point location per direction
//! and per family finds every violation, and none of the directions that
//! stay inside `P` (siblings are never coarser) needs a look. Nor do the
//! directions from `P` into its own parent `G`: a leaf there lies inside
//! `G`, which holds `P`'s leaves, so it is no coarser than `P`. That leaves
//! 19 of the 26 directions.
//!
//! Violating leaves are split one level per pass. Only the families of the
//! new children and the families that asked for a split can be in
//! violation next pass (everywhere else neighbours only got finer), so each
//! pass works on a shrinking front: `O(front · log n)` for the checks plus
//! `O(n)` to rebuild the sorted leaf list.

use super::morton;
use super::tree::{all_dirs, Octree};
use rayon::prelude::*;

/// Balances `tree` 2:1 across faces, edges and corners. Returns the
/// number of leaves split.
pub fn balance(tree: &mut Octree) -> usize {
    let dirs: Vec<[i32; 3]> = all_dirs().collect();
    // Families as (parent key, parent level) with a leaf near them (a
    // search hint); roots' families (parent level 0) cannot have a coarser
    // neighbour. A family's leaves mostly come in one run, so repeats next
    // to each other go before the sort.
    let mut front: Vec<(u64, u8, u32)> = {
        let t: &Octree = tree;
        let mut f: Vec<(u64, u8, u32)> = (0..t.len())
            .into_par_iter()
            .chunks(FAMILY_CHUNK)
            .flat_map_iter(|run| {
                let mut v: Vec<(u64, u8, u32)> = Vec::with_capacity(run.len() / 4 + 1);
                for i in run {
                    if t.levels[i] >= 2 {
                        let (k, lp) = parent_of(t, i);
                        if v.last().is_none_or(|&(pk, pl, _)| (pk, pl) != (k, lp)) {
                            v.push((k, lp, i as u32));
                        }
                    }
                }
                v
            })
            .collect();
        f.par_sort_unstable_by_key(|&(k, lp, _)| (k, lp));
        f.dedup_by_key(|&mut (k, lp, _)| (k, lp));
        f
    };
    let mut hinted = true;
    let mut splits = 0;
    loop {
        let t: &Octree = tree;
        // (leaf to split, family that asked).
        let found: Vec<(usize, (u64, u8))> = front
            .par_iter()
            .flat_map_iter(|&(k, lp, near)| {
                let a = morton::decode(k);
                let s = t.level_units(lp);
                // A neighbour inside the family's own parent (a sibling
                // cube) holds leaves no coarser than the family: skip it.
                let up = [a[0] & s != 0, a[1] & s != 0, a[2] & s != 0];
                let s = s as i64;
                // Neighbours are near the family's leaves in key order.
                let hint = if hinted {
                    near as usize
                } else {
                    t.keys.partition_point(|&x| x < k)
                };
                dirs.iter().filter_map(move |d| {
                    let outside = (0..3).any(|m| (d[m] == 1 && up[m]) || (d[m] == -1 && !up[m]));
                    if !outside {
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
                    (t.levels[j] < lp).then_some((j, (k, lp)))
                })
            })
            .collect();
        if found.is_empty() {
            return splits;
        }
        let mut split: Vec<usize> = found.iter().map(|&(j, _)| j).collect();
        split.par_sort_unstable();
        split.dedup();
        let mut next: Vec<(u64, u8)> = found.iter().map(|&(_, f)| f).collect();
        // The split leaves become families of their own.
        next.extend(
            split
                .iter()
                .filter(|&&j| t.levels[j] >= 1)
                .map(|&j| (t.keys[j], t.levels[j])),
        );
        next.par_sort_unstable();
        next.dedup();
        splits += split.len();
        split_leaves(tree, &split);
        // The leaf indices changed: later passes search for their hints.
        front = next.into_iter().map(|(k, lp)| (k, lp, 0)).collect();
        hinted = false;
    }
}

/// Leaves per parallel task when the families are gathered.
const FAMILY_CHUNK: usize = 4096;

/// The family (parent cube key and level) of leaf `i`; `levels[i] ≥ 1`.
fn parent_of(t: &Octree, i: usize) -> (u64, u8) {
    let lp = t.levels[i] - 1;
    let s = t.level_units(lp);
    let a = t.anchor(i).map(|c| c & !(s - 1));
    (morton::encode(a), lp)
}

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
