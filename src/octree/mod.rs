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
    build_timed(grid, field, max_level).0
}

/// What [`build_timed`] measured: seconds of the refinement and of the
/// balance, and the leaves after the refinement.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildTiming {
    pub refine: f64,
    pub balance: f64,
    pub refined_leaves: usize,
}

/// [`build`], with the time of each half.
pub fn build_timed(grid: RootGrid, field: &SizeField, max_level: u8) -> (Octree, BuildTiming) {
    let t0 = std::time::Instant::now();
    let mut t = Octree::roots(grid);
    refine::refine(&mut t, field, max_level);
    let t1 = std::time::Instant::now();
    let refined_leaves = t.len();
    let splits = balance::balance(&mut t);
    let timing = BuildTiming {
        refine: (t1 - t0).as_secs_f64(),
        balance: t1.elapsed().as_secs_f64(),
        refined_leaves,
    };
    tracing::debug!(
        refine = timing.refine,
        balance = timing.balance,
        leaves = t.len(),
        splits,
        "octree build"
    );
    (t, timing)
}
