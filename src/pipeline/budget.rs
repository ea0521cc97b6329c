//! The cell budget: before the octree is refined (and the surface
//! remeshed, and a built-in shape triangulated), the counts they would make
//! are estimated from the size field (or the shape's area) and checked
//! against a limit, so a setting that asks for 10¹³ cells stops
//! the run at once with the estimate and the setting that drives it,
//! instead of growing until the allocator aborts.
//!
//! The limit is `octree.max_cells` (or `hexdom mesh --max-cells`); by
//! default it is what the machine's available memory holds at
//! [`BYTES_PER_CELL`].

use crate::config::{GeometrySource, LoadedCase, ShapeKind};
use crate::octree::estimate::{estimate_leaves_within, DEFAULT_BUDGET};
use crate::octree::RootGrid;
use crate::sizing::{SizeField, SizeSource};
use crate::surface::Surface;
use anyhow::bail;

/// Peak resident bytes per octree leaf of a whole run, with the layers,
/// tetrahedra, assembly and writers that come with the leaves: measured
/// 1.1 KB on the sphere example (90 MB, 84 814 leaves) and 1.6 KB on SUBOFF
/// (218 MB, 135 658 leaves); 0.65 KB for 3.3 M leaves alone (octree.only).
/// Rounded up.
pub const BYTES_PER_CELL: u64 = 2048;

/// When the machine's memory cannot be read.
const FALLBACK_MAX_CELLS: u64 = 20_000_000;

/// The available memory (`MemAvailable` of /proc/meminfo), in bytes.
fn available_memory() -> Option<u64> {
    crate::summary::memory::proc_bytes("/proc/meminfo", "MemAvailable:")
}

/// The default limit: the available memory over [`BYTES_PER_CELL`].
pub fn default_max_cells() -> u64 {
    available_memory().map_or(FALLBACK_MAX_CELLS, |b| (b / BYTES_PER_CELL).max(1000))
}

/// The limit and where it comes from, for messages.
fn limit(lc: &LoadedCase) -> (u64, String) {
    match lc.case.octree.max_cells {
        Some(m) => (m, "octree.max_cells (or --max-cells)".into()),
        None => {
            let m = default_max_cells();
            let what = match available_memory() {
                Some(b) => format!(
                    "{:.1} GB of available memory at {} KB a cell",
                    b as f64 / 1e9,
                    BYTES_PER_CELL / 1024
                ),
                None => "a default (the machine's memory is unknown)".into(),
            };
            (m, what)
        }
    }
}

/// Stops the run when the octree of region `region` would have more
/// leaves than the limit; the error gives the estimate and the setting
/// behind most of the cells.
pub fn check_octree(
    lc: &LoadedCase,
    region: &str,
    grid: RootGrid,
    field: &SizeField,
    wall_sizes: &[f64],
    max_level: u8,
) -> anyhow::Result<()> {
    let (max, why) = limit(lc);
    let t = std::time::Instant::now();
    let est = estimate_leaves_within(grid, field, max_level, DEFAULT_BUDGET, max as f64);
    let total = est.total();
    tracing::debug!(
        estimate = total,
        counted = est.counted,
        seconds = t.elapsed().as_secs_f64(),
        "octree size estimate"
    );
    if total <= max as f64 {
        return Ok(());
    }
    let mut by: Vec<(SizeSource, f64)> = Vec::new();
    for &(p, n) in &est.pending {
        let s = field.source_at(p);
        match by.iter_mut().find(|b| b.0 == s) {
            Some(b) => b.1 += n,
            None => by.push((s, n)),
        }
    }
    by.sort_by(|a, b| b.1.total_cmp(&a.1));
    let driver = match by.first() {
        Some(&(s, n)) => format!(
            "; {:.0}% of them come from {}",
            100.0 * n / total,
            describe(lc, field, wall_sizes, s)
        ),
        None => " (counted exactly)".into(),
    };
    bail!(
        "{}: the octree of region `{region}` would have about {total:.2e} cells, over the limit of {max} (from {why}){driver}. \
         Nothing was meshed; coarsen that setting, or raise the limit with --max-cells if the machine can hold it",
        lc.path.display()
    )
}

/// The setting behind a size source, in the case file's words.
fn describe(lc: &LoadedCase, field: &SizeField, wall_sizes: &[f64], s: SizeSource) -> String {
    let min_wall = wall_sizes.iter().copied().fold(f64::INFINITY, f64::min);
    match s {
        SizeSource::MaxSize => {
            let m = field.max_size();
            let key = if lc.case.sizing.max_size.is_some() {
                "sizing.max_size"
            } else {
                "the default max size (a tenth of the domain)"
            };
            if min_wall.is_finite() && m <= min_wall {
                format!(
                    "{key} = {m}, which is not above the wall size ({min_wall}), so every cell is that small"
                )
            } else {
                format!("{key} = {m}, the cell size far from the walls")
            }
        }
        SizeSource::Zone(i) => match lc.case.refinement.get(i) {
            Some(z) => {
                use crate::config::RefinementZone as Z;
                let (size, what) = match z {
                    Z::Box { min, max, size } => (
                        *size,
                        format!(
                            "its box of {:.3} x {:.3} x {:.3}",
                            max[0] - min[0],
                            max[1] - min[1],
                            max[2] - min[2]
                        ),
                    ),
                    Z::Sphere { radius, size, .. } => {
                        (*size, format!("its sphere of radius {radius}"))
                    }
                    Z::Cylinder { radius, size, .. } => {
                        (*size, format!("its cylinder of radius {radius}"))
                    }
                };
                format!("refinement[{i}] (size {size} over {what})")
            }
            None => format!("refinement zone {i}"),
        },
        SizeSource::Wall => {
            let g = super::params::gradation(&lc.case);
            format!(
                "the wall sizes (the smallest is {min_wall}; patches.NAME.size, sizing.default_size) graded at a gradation of {g:.3} (sizing.gradation or sizing.cells_between_levels)"
            )
        }
    }
}

/// Stops the run when remeshing would make more triangles than the limit:
/// a patch's triangles at target size `h` number about its area over
/// `√3/4 · h²`.
pub fn check_remesh(
    lc: &LoadedCase,
    surface: &Surface,
    targets: &[Option<f64>],
) -> anyhow::Result<()> {
    let (max, why) = limit(lc);
    let mut area = vec![0.0f64; surface.patch_names.len()];
    for (t, &p) in surface.patch.iter().enumerate() {
        let [a, b, c] = surface.corners(t);
        area[p as usize] += 0.5 * (b - a).cross(c - a).length();
    }
    let mut total = 0.0;
    let mut worst: Option<(usize, f64)> = None;
    for (p, t) in targets.iter().enumerate() {
        let Some(h) = *t else { continue };
        let n = area[p] / (0.25 * 3f64.sqrt() * h * h);
        total += n;
        if worst.is_none_or(|w| n > w.1) {
            worst = Some((p, n));
        }
    }
    if total <= max as f64 {
        return Ok(());
    }
    let (p, n) = worst.expect("a remeshed patch");
    let name = &surface.patch_names[p];
    bail!(
        "{}: remeshing would make about {total:.2e} triangles, over the limit of {max} (from {why}); \
         {:.0}% of them on patch `{name}` (area {:.4}, patches.{name}.size = {}). \
         Nothing was meshed; raise that size, or raise the limit with --max-cells if the machine can hold it",
        lc.path.display(),
        100.0 * n / total,
        area[p],
        targets[p].unwrap_or(0.0)
    )
}

/// Stops the run when built-in shape `geometry[i]` at triangle size `size`
/// would have more triangles than the limit (its area over `√3/4 · size²`).
pub fn check_shape(lc: &LoadedCase, i: usize, g: &GeometrySource, size: f64) -> anyhow::Result<()> {
    use std::f64::consts::PI;
    let Some(shape) = g.shape else {
        return Ok(());
    };
    let v = |a: Option<[f64; 3]>| a.unwrap_or([0.0; 3]);
    let area = match shape {
        ShapeKind::Sphere => 4.0 * PI * g.radius.unwrap_or(0.0).powi(2),
        ShapeKind::Ellipsoid => {
            // Thomsen's approximation (within about 1%).
            let [a, b, c] = v(g.semi_axes).map(f64::abs);
            let p = 1.6075;
            let m = ((a * b).powf(p) + (a * c).powf(p) + (b * c).powf(p)) / 3.0;
            4.0 * PI * m.powf(1.0 / p)
        }
        ShapeKind::Box => {
            let (lo, hi) = (v(g.min), v(g.max));
            let [x, y, z] = [0, 1, 2].map(|k| (hi[k] - lo[k]).abs());
            2.0 * (x * y + y * z + z * x)
        }
        ShapeKind::Cylinder => {
            let (a, b) = (v(g.p0), v(g.p1));
            let len = ((0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>()).sqrt();
            let r = g.radius.unwrap_or(0.0);
            2.0 * PI * r * (r + len)
        }
        // The model-scale hull (4.356 m long, 0.508 m across): about 6 m².
        ShapeKind::Suboff => 6.0,
    };
    let n = area / (0.25 * 3f64.sqrt() * size * size);
    let (max, why) = limit(lc);
    if n <= max as f64 {
        return Ok(());
    }
    bail!(
        "{}: geometry[{i}]: the {shape:?} (area {area:.4}) at triangle size {size} would have about {n:.2e} triangles, over the limit of {max} (from {why}). \
         Nothing was meshed; raise its size (geometry[{i}].size or its patch's size), or raise the limit with --max-cells if the machine can hold it",
        lc.path.display()
    )
}
