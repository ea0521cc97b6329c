//! How many leaves the refinement would make, found before it runs and
//! without holding them: the refinement's own split test is applied to a
//! budget of cubes, always to the open cubes that could hold the most
//! leaves (by the field's lower bound over them) first, counting the leaves
//! it settles; each cube still open at the end is counted as if the field
//! were uniform over it at its centre value. So a size field asking for
//! 10¹³ cells is found out in well under a second, and a small case is
//! counted exactly (before the 2:1 balance, which adds a few percent).

use super::morton;
use super::refine::needs_split;
use super::tree::{Octree, RootGrid};
use crate::geom::DVec3;
use crate::sizing::SizeField;
use rayon::prelude::*;

/// Cubes the split test is applied to before the count turns into an
/// estimate.
pub const DEFAULT_BUDGET: usize = 1 << 19;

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

/// A cube still to split: where it is, and its leaves bounded above (the
/// field's lower bound over it everywhere) and estimated (the field's
/// value at its centre everywhere).
#[derive(Clone, Copy, Debug)]
struct Open {
    a: [u32; 3],
    l: u8,
    upper: f64,
    mid: f64,
    centre: DVec3,
}

impl PartialEq for Open {
    fn eq(&self, o: &Self) -> bool {
        self.upper.total_cmp(&o.upper).is_eq()
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.upper.total_cmp(&o.upper)
    }
}

/// Cubes split at once from the top of the queue (in parallel).
const BATCH: usize = 512;

/// Estimates the leaves [`super::refine::refine`] makes on the roots of
/// `grid` for `field` down to `max_level`, applying its split test to at
/// most about `budget` cubes: always splitting next the open cubes that
/// could hold the most leaves, so the count is exact where it is cheap and
/// the estimate is spent where the uncertainty is largest.
///
/// It stops as soon as the leaves are proven to be at most `limit`: the
/// settled leaves plus each open cube's upper bound (the leaves it would
/// make were the field everywhere its lower bound over the cube) are under
/// it. The estimate returned is then under `limit` too; a count over
/// `limit` goes on to the end (the same as with a limit of 0), so the
/// estimate of a refusal is the same. A limit a case is far from costs one
/// round of split tests over the roots instead of all of them.
pub fn estimate_leaves_within(
    grid: RootGrid,
    field: &SizeField,
    max_level: u8,
    budget: usize,
    limit: f64,
) -> LeafEstimate {
    let n_roots: f64 = grid.dims.iter().map(|&d| d as f64).product();
    if n_roots > (budget as f64).max(MAX_HELD_ROOTS) {
        return sample_roots(grid, field, max_level, budget);
    }
    let tree = Octree::roots(grid);
    let deepest = max_level.min(tree.depth);
    let mut out = LeafEstimate::default();
    // Classifies cubes: settled leaves are counted, the others queued.
    let open = |cubes: Vec<([u32; 3], u8)>| -> (u64, Vec<Open>) {
        let v: Vec<Option<Open>> = cubes
            .into_par_iter()
            .map(|(a, l)| {
                if !needs_split(&tree, field, max_level, a, l) {
                    return None;
                }
                let b = tree.cube_box(a, tree.level_units(l));
                let (c, h, r) = (b.center(), b.size().max_element(), 0.5 * b.diagonal());
                let levels = deepest - l;
                let upper = uniform_leaves(h, field.min_in_ball(c, r, h), levels).max(8.0);
                let mid = uniform_leaves(h, field.size_at(c), levels).clamp(8.0, upper);
                Some(Open {
                    a,
                    l,
                    upper,
                    mid,
                    centre: c,
                })
            })
            .collect();
        let settled = v.iter().filter(|o| o.is_none()).count() as u64;
        (settled, v.into_iter().flatten().collect())
    };
    let roots: Vec<([u32; 3], u8)> = tree
        .keys
        .iter()
        .zip(&tree.levels)
        .map(|(&k, &l)| (morton::decode(k), l))
        .collect();
    let mut visited = roots.len();
    let (settled, first) = open(roots);
    out.counted += settled;
    // The open cubes' upper bounds are powers of 8 up to 8^MAX_BITS: their
    // sum is kept exactly, as an integer.
    let upper_sum = |v: &[Open]| v.iter().map(|o| o.upper as u128).sum::<u128>();
    let mut open_upper = upper_sum(&first);
    let proven = |counted: u64, open_upper: u128| (counted as u128 + open_upper) as f64 <= limit;
    let mut queue: std::collections::BinaryHeap<Open> = first.into();
    while visited < budget && !queue.is_empty() && !proven(out.counted, open_upper) {
        let mut batch = Vec::with_capacity(8 * BATCH);
        while batch.len() < 8 * BATCH {
            let Some(o) = queue.pop() else { break };
            open_upper -= o.upper as u128;
            batch.extend(children(&tree, o.a, o.l));
        }
        visited += batch.len();
        let (settled, more) = open(batch);
        out.counted += settled;
        open_upper += upper_sum(&more);
        queue.extend(more);
    }
    out.pending = queue.into_iter().map(|o| (o.centre, o.mid)).collect();
    out
}

/// Root grids with more roots than this are sampled, not held.
const MAX_HELD_ROOTS: f64 = 4.0e6;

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

/// The estimate with no early stop (a limit of 0), for the tests.
#[cfg(test)]
fn estimate_leaves(
    grid: RootGrid,
    field: &SizeField,
    max_level: u8,
    budget: usize,
) -> LeafEstimate {
    estimate_leaves_within(grid, field, max_level, budget, 0.0)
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

    /// A sphere's graded field in a box 4 wide at roots of 0.5, and the
    /// octree it refines to.
    fn graded_sphere_tree() -> (SizeField, RootGrid, Octree) {
        let sphere =
            crate::surface::shapes::icosphere(DVec3::ZERO, 0.5, 0.02, "s").expect("sphere");
        let params = SizingParams {
            wall_size: vec![0.02],
            gradation: 1.2,
            max_size: 0.5,
            ..Default::default()
        };
        let f = SizeField::new(&sphere, &params).unwrap();
        let b = Aabb::new(DVec3::splat(-2.0), DVec3::splat(2.0));
        let grid = RootGrid::fit_box(b, 0.5).unwrap();
        let mut t = Octree::roots(grid);
        super::super::refine::refine(&mut t, &f, 20);
        (f, grid, t)
    }

    #[test]
    fn a_graded_field_is_estimated_close_to_the_refinement() {
        let (f, grid, t) = graded_sphere_tree();
        let exact = estimate_leaves(grid, &f, 20, usize::MAX);
        assert_eq!(exact.counted as usize, t.len());
        // A budget of a tenth of the leaves lands within 25% (0.87 here).
        let est = estimate_leaves(grid, &f, 20, t.len() / 10);
        assert!(!est.pending.is_empty());
        let ratio = est.total() / t.len() as f64;
        assert!(
            (0.75..1.25).contains(&ratio),
            "{} vs {}",
            est.total(),
            t.len()
        );
    }

    #[test]
    fn a_count_proven_under_the_limit_stops_early_and_holds() {
        let (f, grid, t) = graded_sphere_tree();
        let leaves = t.len() as f64;
        let full = estimate_leaves(grid, &f, 20, usize::MAX);
        let mut stopped = 0;
        for m in [0.5, 0.99, 1.0, 1.5, 3.0, 10.0, 1e3] {
            let limit = m * leaves;
            let est = estimate_leaves_within(grid, &f, 20, usize::MAX, limit);
            if est.counted < full.counted {
                // Stopped early: the refinement really is under the limit.
                stopped += 1;
                assert!(leaves <= limit, "{leaves} leaves, limit {limit}");
                assert!(est.total() <= limit, "{} over {limit}", est.total());
            } else {
                assert_eq!(est.total(), full.total());
            }
        }
        assert!(
            stopped > 0,
            "a limit of 1000 times the leaves is proven early"
        );
        let under = estimate_leaves_within(grid, &f, 20, usize::MAX, 0.5 * leaves);
        assert_eq!(under.counted, full.counted);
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
