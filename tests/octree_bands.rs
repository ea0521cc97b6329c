//! The octree's level bands and the carved gap with the pipeline's
//! settings: `sizing.cells_between_levels` leaves of each edge along every
//! line leaving a wall, and a slim cavity (mean gap at most 1.2 leaf edges).

mod octree_util;

use hexdom::geom::{Aabb, DVec3};
use hexdom::octree::{self, carve, classify, Octree, Region, RootGrid, TriangleSet};
use hexdom::pipeline::params::{CARVE_DISTANCE, LEAF_RATIO};
use hexdom::sizing::{gradation_for_cells_between_levels, SizeField, SizingParams};
use hexdom::surface::Surface;
use octree_util::icosphere;

/// A square plate at z = 0 over the whole 8 × 8 floor of the domain.
fn floor_plate() -> Surface {
    let mut s = Surface::default();
    for (x, y) in [(0.0, 0.0), (8.0, 0.0), (8.0, 8.0), (0.0, 8.0)] {
        s.points.push(DVec3::new(x, y, 0.0));
    }
    s.triangles = vec![[0, 1, 2], [0, 2, 3]];
    s.patch = vec![0, 0];
    s.patch_names = vec!["floor".into()];
    s
}

fn pipeline_field(s: &Surface, wall: f64, max: f64, n: u32) -> SizeField {
    SizeField::new(
        s,
        &SizingParams {
            wall_size: vec![wall],
            max_size: max,
            gradation: gradation_for_cells_between_levels(n as f64, LEAF_RATIO),
            leaf_ratio: LEAF_RATIO,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Runs of equal leaf edge met going up the vertical line at (`x`, `y`),
/// as (edge, leaves in the run), from the floor to the top.
fn runs_up(t: &Octree, x: f64, y: f64, top: f64) -> Vec<(f64, usize)> {
    let mut runs: Vec<(f64, usize)> = Vec::new();
    let mut z = 1e-9;
    while z < top {
        let i = t
            .find_point(DVec3::new(x, y, z))
            .expect("a leaf on the line");
        let b = t.leaf_box(i);
        let h = t.leaf_edge(i);
        match runs.last_mut() {
            Some(r) if (r.0 - h).abs() < 1e-9 * h => r.1 += 1,
            _ => runs.push((h, 1)),
        }
        z = b.max.z + 1e-9;
    }
    runs
}

#[test]
fn each_level_keeps_cells_between_levels_leaves_off_a_wall() {
    let s = floor_plate();
    let domain = Aabb::new(DVec3::ZERO, DVec3::splat(8.0));
    for n in [2u32, 3, 4] {
        // Wall size 0.04: leaves of 1/32 (the level nearest in log scale)
        // at the wall, 1 at the top.
        let field = pipeline_field(&s, 0.04, 1.0, n);
        let t = octree::build(RootGrid::fit_box(domain, 1.0).unwrap(), &field, 30);
        let mut inner_runs = 0;
        let mut total = 0;
        for k in 0..40 {
            let x = 0.3 + 7.4 * ((k as f64) * 0.618).fract();
            let y = 0.3 + 7.4 * ((k as f64) * 0.377).fract();
            let runs = runs_up(&t, x, y, 8.0);
            assert!(
                (runs[0].0 - 1.0 / 32.0).abs() < 1e-12,
                "n = {n}: wall leaves {runs:?}"
            );
            assert_eq!(runs.last().unwrap().0, 1.0, "n = {n}: {runs:?}");
            // Each run one level coarser than the last: no level skipped.
            for w in runs.windows(2) {
                assert!((w[1].0 / w[0].0 - 2.0).abs() < 1e-9, "n = {n}: {runs:?}");
            }
            // Between the wall's level and the largest size every level
            // keeps at least n leaves, and not many more (lean bands).
            for &(h, count) in &runs[1..runs.len() - 1] {
                assert!(
                    count >= n as usize,
                    "n = {n}: {count} of edge {h} in {runs:?}"
                );
                assert!(
                    count <= n as usize + 2,
                    "n = {n}: {count} of edge {h} in {runs:?}"
                );
                inner_runs += 1;
                total += count;
            }
        }
        assert!(inner_runs >= 4 * 40, "n = {n}: {inner_runs}");
        let mean = total as f64 / inner_runs as f64;
        eprintln!("cells_between_levels {n}: mean run {mean:.2} leaves");
        assert!(mean < n as f64 + 1.2, "n = {n}: mean {mean}");
    }
}

#[test]
fn carved_gap_is_slim_with_the_default_carve_distance() {
    let centre = DVec3::new(0.1, 0.05, -0.02);
    let s = icosphere(centre, 0.7, 4);
    let field = pipeline_field(&s, 0.05, 0.4, 3);
    let grid = RootGrid::fit_box(Aabb::new(DVec3::splat(-1.6), DVec3::splat(1.6)), 0.4).unwrap();
    let t = octree::build(grid, &field, 30);
    let ids: Vec<u32> = (0..s.triangles.len() as u32).collect();
    // The region outside the sphere, carved against the wall itself.
    let region = Region {
        triangles: ids.clone(),
        seed: DVec3::splat(1.5),
    };
    let class = classify(&t, &s, &region).unwrap();
    let front = TriangleSet::new(&s, &ids).unwrap();
    let c = carve(&t, &class, &front, CARVE_DISTANCE).unwrap();
    eprintln!("carve distance {CARVE_DISTANCE}: gap {:?}", c.gap);
    assert!(c.gap.faces > 1000, "{:?}", c.gap);
    assert!(c.gap.min >= CARVE_DISTANCE - 1e-9, "{:?}", c.gap);
    assert!(c.gap.mean <= 1.2, "{:?}", c.gap);
    // The leaves facing the front are the wall's level (0.05 for a 0.05
    // wall size), not finer and not coarser.
    let kept_near: Vec<f64> = (0..t.len())
        .filter(|&i| c.kept[i])
        .filter(|&i| front.distance(t.leaf_box(i).center(), 0.1).is_some())
        .map(|i| t.leaf_edge(i))
        .collect();
    assert!(kept_near.len() > 500, "{}", kept_near.len());
    assert!(
        kept_near.iter().all(|&h| (h - 0.05).abs() < 1e-9),
        "leaf edges near the front {:?}",
        kept_near
            .iter()
            .fold((f64::MAX, 0.0f64), |a, &h| (a.0.min(h), a.1.max(h)))
    );
}
