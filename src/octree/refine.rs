//! Refinement to the size field: a leaf is split while its longest edge is
//! above the field's lower bound over the ball around it (centre, half
//! diagonal) times the field's leaf ratio, so the criterion is conservative near walls: the bound uses
//! the gradation to account for every point of the leaf, not just its
//! centre.
//!
//! Splitting emits the 8 children in Morton order, so the leaf list stays
//! sorted without a sort. Runs of roots are refined on all threads, each
//! run depth first into one list of its own; with few roots the top levels
//! of the recursion run in parallel instead.

use super::morton;
use super::tree::Octree;
use crate::sizing::SizeField;
use rayon::prelude::*;

/// Levels below the start level that spawn parallel tasks (8³ = 512).
const PAR_LEVELS: u8 = 3;

/// True when the cube at unit anchor `a` and level `l` must be split.
pub(super) fn needs_split(
    tree: &Octree,
    field: &SizeField,
    max_level: u8,
    a: [u32; 3],
    l: u8,
) -> bool {
    if l >= max_level.min(tree.depth) {
        return false;
    }
    let b = tree.cube_box(a, tree.level_units(l));
    let h = b.size().max_element();
    let r = 0.5 * b.diagonal();
    // A root grid fitted to a box at the largest size has edges a rounding
    // off it: a relative 1e-9 keeps such leaves from being split to half.
    field.below(b.center(), r, h * (1.0 - 1e-9) / field.leaf_ratio())
}

fn child_anchor(a: [u32; 3], h: u32, c: u32) -> [u32; 3] {
    [
        a[0] + (c & 1) * h,
        a[1] + ((c >> 1) & 1) * h,
        a[2] + ((c >> 2) & 1) * h,
    ]
}

/// The leaves the cube at unit anchor `a` and level `l` refines into,
/// appended to `out` (keys and levels) depth first, so in Morton order.
fn refine_seq(
    tree: &Octree,
    field: &SizeField,
    max_level: u8,
    a: [u32; 3],
    l: u8,
    out: &mut Leaves,
) {
    if !needs_split(tree, field, max_level, a, l) {
        out.keys.push(morton::encode(a));
        out.levels.push(l);
        return;
    }
    let h = tree.level_units(l + 1);
    for c in 0..8 {
        refine_seq(tree, field, max_level, child_anchor(a, h, c), l + 1, out);
    }
}

/// Leaves as parallel lists of keys and levels.
#[derive(Default)]
struct Leaves {
    keys: Vec<u64>,
    levels: Vec<u8>,
}

/// Roots per parallel task when there are many: enough work per task that
/// the task costs nothing, few enough that both threads get some.
const ROOTS_PER_TASK: usize = 32;

/// With fewer roots than this, the recursion itself is split across
/// threads ([`refine_par`]) instead of the runs of roots.
const FEW_ROOTS: usize = 64;

/// [`refine_seq`] with the levels above `par_until` split on all threads.
fn refine_par(
    tree: &Octree,
    field: &SizeField,
    max_level: u8,
    a: [u32; 3],
    l: u8,
    par_until: u8,
) -> Vec<(u64, u8)> {
    if l >= par_until {
        let mut out = Leaves::default();
        refine_seq(tree, field, max_level, a, l, &mut out);
        return out.keys.into_iter().zip(out.levels).collect();
    }
    if !needs_split(tree, field, max_level, a, l) {
        return vec![(morton::encode(a), l)];
    }
    let h = tree.level_units(l + 1);
    let parts: Vec<Vec<(u64, u8)>> = (0..8u32)
        .into_par_iter()
        .map(|c| {
            refine_par(
                tree,
                field,
                max_level,
                child_anchor(a, h, c),
                l + 1,
                par_until,
            )
        })
        .collect();
    parts.concat()
}

/// Splits the leaves of `tree` until every leaf's longest edge is at most
/// the size field's lower bound over it, or the leaf is at `max_level`
/// (capped by the tree's depth). Keeps the keys sorted.
pub fn refine(tree: &mut Octree, field: &SizeField, max_level: u8) {
    let t: &Octree = tree;
    let runs: Vec<Leaves> = if t.len() >= FEW_ROOTS {
        // Runs of leaves in order, each refined into one list of its own.
        (0..t.len())
            .into_par_iter()
            .chunks(ROOTS_PER_TASK)
            .map(|run| {
                let mut out = Leaves::default();
                for i in run {
                    let (a, l) = (t.anchor(i), t.levels[i]);
                    refine_seq(t, field, max_level, a, l, &mut out);
                }
                out
            })
            .collect()
    } else {
        (0..t.len())
            .into_par_iter()
            .map(|i| {
                let (a, l) = (t.anchor(i), t.levels[i]);
                let parts = refine_par(t, field, max_level, a, l, l + PAR_LEVELS);
                let mut out = Leaves::default();
                for (k, l) in parts {
                    out.keys.push(k);
                    out.levels.push(l);
                }
                out
            })
            .collect()
    };
    let total = runs.iter().map(|r| r.keys.len()).sum();
    let mut keys = Vec::with_capacity(total);
    let mut levels = Vec::with_capacity(total);
    for r in runs {
        keys.extend_from_slice(&r.keys);
        levels.extend_from_slice(&r.levels);
    }
    tree.keys = keys;
    tree.levels = levels;
}
