//! The linear (Morton-ordered) octree: refine to the size field, balance
//! 2:1, classify against the region, carve for the cavity, emit hexahedra.
//!
//! Stages are plain functions over the plain [`Octree`] value:
//! [`build`] (roots → [`refine::refine`] → [`balance::balance`]),
//! [`classify::classify`], [`carve::carve`], [`emit::emit`]; all of them
//! for one region by [`stage::run`].

pub mod balance;
pub mod carve;
pub mod classify;
pub mod emit;
pub mod estimate;
pub mod morton;
pub mod refine;
pub mod stage;
pub mod tree;

pub use carve::{carve, Carved, GapStats};
pub use classify::{classify, LeafClass, Region, TriangleSet};
pub use emit::{emit, EmitParams, Emitted, ExposedFace};
pub use tree::{Octree, OctreeError, RootGrid};

use crate::sizing::SizeField;

/// Builds the 2:1-balanced octree over `grid` refined to `field`, no leaf
/// deeper than `max_level` (capped by the tree's depth).
pub fn build(grid: RootGrid, field: &SizeField, max_level: u8) -> Octree {
    let t0 = std::time::Instant::now();
    let mut t = Octree::roots(grid);
    refine::refine(&mut t, field, max_level);
    let t1 = std::time::Instant::now();
    let splits = balance::balance(&mut t);
    tracing::debug!(
        refine = ?t1 - t0,
        balance = ?t1.elapsed(),
        leaves = t.len(),
        splits,
        "octree build"
    );
    t
}
