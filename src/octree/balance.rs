//! 2:1 balance across faces, edges and corners.
//!
//! A leaf of level `l` needs every leaf touching it to be of level `l − 1`
//! or finer. Any leaf coarser than the same-size neighbour cube `Q` that
//! overlaps `Q` contains `Q`, hence `Q`'s anchor: one point location per
//! direction finds every violation. Violating leaves are split one level
//! per pass; only the new children and the leaves that asked for a split
//! can be in violation next pass (other leaves only saw neighbours get
//! finer), so each pass works on a shrinking front. Each pass is
//! `O(front · log n)` for the checks plus `O(n)` for the rebuild.

use super::morton;
use super::tree::{all_dirs, Octree};
use rayon::prelude::*;

/// Balances `tree` 2:1 across faces, edges and corners. Returns the
/// number of leaves split.
pub fn balance(tree: &mut Octree) -> usize {
    let dirs: Vec<[i32; 3]> = all_dirs().collect();
    let mut front: Vec<usize> = (0..tree.len()).collect();
    let mut splits = 0;
    loop {
        let t: &Octree = tree;
        // (leaf to split, leaf that asked) pairs.
        let mut found: Vec<(usize, usize)> = front
            .par_iter()
            .flat_map_iter(|&i| {
                let a = t.anchor(i);
                let s = t.size_units(i) as i64;
                let li = t.levels[i];
                dirs.iter().filter_map(move |d| {
                    let q = [
                        a[0] as i64 + d[0] as i64 * s,
                        a[1] as i64 + d[1] as i64 * s,
                        a[2] as i64 + d[2] as i64 * s,
                    ];
                    let j = t.find_signed(q)?;
                    (t.levels[j] + 1 < li).then_some((j, i))
                })
            })
            .collect();
        if found.is_empty() {
            return splits;
        }
        let mut split: Vec<usize> = found.iter().map(|&(j, _)| j).collect();
        split.par_sort_unstable();
        split.dedup();
        found.par_sort_unstable_by_key(|&(_, i)| i);
        found.dedup_by_key(|&mut (_, i)| i);
        let askers: Vec<(u64, u8)> = found
            .iter()
            .map(|&(_, i)| (t.keys[i], t.levels[i]))
            .collect();
        splits += split.len();
        let n_new = tree.len() + 7 * split.len();
        let mut keys = Vec::with_capacity(n_new);
        let mut levels = Vec::with_capacity(n_new);
        let mut children = Vec::with_capacity(8 * split.len());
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
                    children.push(keys.len());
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
        front = children;
        for (k, l) in askers {
            // An asker that was split itself in this pass has its children
            // in the front already; the level check skips it.
            if let Ok(i) = tree.keys.binary_search(&k) {
                if tree.levels[i] == l {
                    front.push(i);
                }
            }
        }
        front.sort_unstable();
        front.dedup();
    }
}
