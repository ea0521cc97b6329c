//! How many leaves the refinement would make, found before it runs and
//! without holding them: the refinement's own split test is applied level
//! by level, counting the leaves it settles, until the next level would
//! hold more than a budget of cubes; each cube still to split is then
//! counted as if the field were uniform over each of its eight children
//! (at the value at the child's centre). So a size field asking for 10¹³
//! cells is found out in well under a second, and a case within budget is
//! counted exactly (before the 2:1 balance, which adds a few percent).

use super::morton;
use super::refine::needs_split;
use super::tree::{Octree, RootGrid};
use crate::geom::DVec3;
use crate::sizing::SizeField;
use rayon::prelude::*;

/// Cubes a level may hold before the count turns into an estimate.
pub const DEFAULT_BUDGET: usize = 1 << 17;

/// The outcome of [`estimate_leaves`].
#[derive(Clone, Debug, Default)]
pub struct LeafEstimate {
    /// Leaves the refinement settles within the budget (exact).
    pub counted: u64,
    /// Where the count stopped: a sample point and the leaves estimated
    /// around it (the child cubes of the cubes still to split).
    pub pending: Vec<(DVec3, f64)>,
}

impl LeafEstimate {
    /// Counted plus estimated leaves.
    pub fn total(&self) -> f64 {
        self.counted as f64 + self.pending.iter().map(|p| p.1).sum::<f64>()
    }
}

/// Estimates the leaves [`super::refine::refine`] makes on the roots of
/// `grid` for `field` down to `max_level`, visiting at most about
/// `budget` cubes per level.
pub fn estimate_leaves(
    grid: RootGrid,
    field: &SizeField,
    max_level: u8,
    budget: usize,
) -> LeafEstimate {
    let n_roots: f64 = grid.dims.iter().map(|&d| d as f64).product();
    if n_roots > budget as f64 {
        return sample_roots(grid, field, max_level, budget);
    }
    let tree = Octree::roots(grid);
    let deepest = max_level.min(tree.depth);
    let mut frontier: Vec<([u32; 3], u8)> = tree
        .keys
        .iter()
        .zip(&tree.levels)
        .map(|(&k, &l)| (morton::decode(k), l))
        .collect();
    let mut out = LeafEstimate::default();
    while !frontier.is_empty() {
        let split: Vec<([u32; 3], u8)> = frontier
            .par_iter()
            .copied()
            .filter(|&(a, l)| needs_split(&tree, field, max_level, a, l))
            .collect();
        out.counted += (frontier.len() - split.len()) as u64;
        if split.len().saturating_mul(8) > budget.max(8) {
            out.pending = split
                .par_iter()
                .flat_map_iter(|&(a, l)| children(&tree, a, l))
                .map(|(a, l)| {
                    let b = tree.cube_box(a, tree.level_units(l));
                    let c = b.center();
                    (
                        c,
                        uniform_leaves(b.size().max_element(), field.size_at(c), deepest - l),
                    )
                })
                .collect();
            return out;
        }
        frontier = split
            .iter()
            .flat_map(|&(a, l)| children(&tree, a, l))
            .collect();
    }
    out
}

/// A root grid too large to hold: every `stride`-th root per axis stands
/// for the `stride³` around it, each counted as uniform at its centre.
fn sample_roots(grid: RootGrid, field: &SizeField, max_level: u8, budget: usize) -> LeafEstimate {
    let d = grid.dims.map(|d| d as f64);
    let stride = ((d[0] * d[1] * d[2] / budget.max(1) as f64).cbrt().ceil()).max(1.0);
    let m = grid.dims.iter().copied().max().unwrap_or(1).max(1);
    let depth = (morton::MAX_BITS - (32 - (m - 1).leading_zeros())) as u8;
    let levels = max_level.min(depth);
    let edge = (grid.hi - grid.lo) / DVec3::from_array(d);
    let count = |n: f64| (n / stride).ceil() as u32;
    let (cx, cy, cz) = (count(d[0]), count(d[1]), count(d[2]));
    let pending = (0..cz)
        .into_par_iter()
        .flat_map_iter(|k| (0..cy).flat_map(move |j| (0..cx).map(move |i| [i, j, k])))
        .map(|ijk| {
            // The block of roots this sample stands for (cut at the grid's end).
            let mut w = 1.0;
            let mut c = DVec3::ZERO;
            for a in 0..3 {
                let from = ijk[a] as f64 * stride;
                let to = (from + stride).min(d[a]);
                w *= to - from;
                c[a] = grid.lo[a] + 0.5 * (from + to) * edge[a];
            }
            let n = uniform_leaves(edge.max_element(), field.size_at(c), levels);
            (c, w * n)
        })
        .collect();
    LeafEstimate {
        counted: 0,
        pending,
    }
}

fn children(tree: &Octree, a: [u32; 3], l: u8) -> impl Iterator<Item = ([u32; 3], u8)> {
    let h = tree.level_units(l + 1);
    (0..8u32).map(move |c| {
        (
            [
                a[0] + (c & 1) * h,
                a[1] + ((c >> 1) & 1) * h,
                a[2] + ((c >> 2) & 1) * h,
            ],
            l + 1,
        )
    })
}

/// Leaves of a cube of edge `edge` refined to a uniform size `size`, at
/// most `levels` levels down: halved until the edge is at most the size.
fn uniform_leaves(edge: f64, size: f64, levels: u8) -> f64 {
    if size.is_nan() || size <= 0.0 || edge <= size {
        return 1.0;
    }
    let k = ((edge / size).log2().ceil() as i32).clamp(0, levels as i32);
    8f64.powi(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Aabb;
    use crate::sizing::{SizeField, SizingParams};
    use crate::surface::Surface;

    fn field(max_size: f64) -> SizeField {
        let params = SizingParams {
            max_size,
            ..Default::default()
        };
        SizeField::new(&Surface::default(), &params).unwrap()
    }

    #[test]
    fn uniform_field_is_counted_exactly_or_estimated_the_same() {
        let b = Aabb::new(DVec3::ZERO, DVec3::splat(1.0));
        let grid = RootGrid::fit_box(b, 1.0).unwrap();
        let f = field(1.0 / 32.0);
        let exact = estimate_leaves(grid, &f, 20, usize::MAX);
        assert_eq!(exact.counted, 32 * 32 * 32);
        assert!(exact.pending.is_empty());
        let est = estimate_leaves(grid, &f, 20, 1000);
        assert!(!est.pending.is_empty());
        assert_eq!(est.total(), (32 * 32 * 32) as f64);
        let mut t = Octree::roots(grid);
        super::super::refine::refine(&mut t, &f, 20);
        assert_eq!(t.len(), 32 * 32 * 32);
    }

    #[test]
    fn a_root_grid_too_large_to_hold_is_sampled() {
        // 8 x 4 x 4 at roots of 2⁻¹¹: 1.1e12 roots, never allocated.
        let h = 0.5f64.powi(11);
        let b = Aabb::new(DVec3::ZERO, DVec3::new(8.0, 4.0, 4.0));
        let grid = RootGrid::fit_box(b, h).unwrap();
        let est = estimate_leaves(grid, &field(h), 20, DEFAULT_BUDGET);
        let want = 8.0 * 4.0 * 4.0 / (h * h * h);
        assert!((est.total() / want - 1.0).abs() < 1e-9, "{}", est.total());
    }

    #[test]
    fn huge_requests_are_estimated_quickly() {
        let b = Aabb::new(DVec3::ZERO, DVec3::splat(10.0));
        let grid = RootGrid::fit_box(b, 10.0).unwrap();
        let f = field(1e-4);
        let t = std::time::Instant::now();
        let est = estimate_leaves(grid, &f, 20, DEFAULT_BUDGET);
        assert!(est.total() > 1e14, "{}", est.total());
        assert!(t.elapsed().as_secs_f64() < 5.0);
    }
}
