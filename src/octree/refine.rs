//! Refinement to the size field: a leaf is split while its longest edge is
//! above the field's lower bound over the ball around it (centre, half
//! diagonal) times the field's leaf ratio, so the criterion is conservative near walls: the bound uses
//! the gradation to account for every point of the leaf, not just its
//! centre.
//!
//! Splitting emits the 8 children in Morton order, so the leaf list stays
//! sorted without a sort; the top levels of the recursion run in parallel.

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

fn refine_seq(
    tree: &Octree,
    field: &SizeField,
    max_level: u8,
    a: [u32; 3],
    l: u8,
    out: &mut Vec<(u64, u8)>,
) {
    if !needs_split(tree, field, max_level, a, l) {
        out.push((morton::encode(a), l));
        return;
    }
    let h = tree.level_units(l + 1);
    for c in 0..8 {
        refine_seq(tree, field, max_level, child_anchor(a, h, c), l + 1, out);
    }
}

fn refine_par(
    tree: &Octree,
    field: &SizeField,
    max_level: u8,
    a: [u32; 3],
    l: u8,
    par_until: u8,
) -> Vec<(u64, u8)> {
    if l >= par_until {
        let mut out = Vec::new();
        refine_seq(tree, field, max_level, a, l, &mut out);
        return out;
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
    let leaves: Vec<(u64, u8)> = tree
        .keys
        .iter()
        .copied()
        .zip(tree.levels.iter().copied())
        .collect();
    let t: &Octree = tree;
    let parts: Vec<Vec<(u64, u8)>> = leaves
        .par_iter()
        .map(|&(k, l)| refine_par(t, field, max_level, morton::decode(k), l, l + PAR_LEVELS))
        .collect();
    let total = parts.iter().map(Vec::len).sum();
    let mut keys = Vec::with_capacity(total);
    let mut levels = Vec::with_capacity(total);
    for p in parts {
        for (k, l) in p {
            keys.push(k);
            levels.push(l);
        }
    }
    tree.keys = keys;
    tree.levels = levels;
}
