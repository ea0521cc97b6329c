//! Octree stage benchmark: build (refine), balance, classify, carve and
//! emit an octree of about 2 M leaves around a SUBOFF-like body (an
//! ellipsoid of length 4.356 m and diameter 0.508 m), printing leaves per
//! second per stage.
//! Run with `cargo bench --bench octree`; `HEXDOM_BENCH_WALL` overrides
//! the wall size (m).

use hexdom::geom::{Aabb, DVec3};
use hexdom::octree::{self, classify, RootGrid, TriangleSet};
use hexdom::sizing::{SizeField, SizingParams};
use hexdom::surface::Surface;
use std::time::Instant;

/// A unit icosphere subdivided `level` times, scaled to the ellipsoid.
fn ellipsoid(semi: DVec3, level: u32) -> Surface {
    let mut s = hexdom::surface::shapes::icosphere_levels(DVec3::ZERO, 1.0, level, "hull");
    for p in &mut s.points {
        *p *= semi;
    }
    s
}

/// CPU seconds used by this process so far (user + system, from
/// /proc/self/stat; clock ticks assumed 100 Hz), so rates can be given per
/// core-second even on a loaded machine.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are the
    // 14th and 15th fields overall.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

/// A stage's wall time and CPU time.
struct Clock(Instant, f64);

impl Clock {
    fn start() -> Clock {
        Clock(Instant::now(), cpu_seconds())
    }
    fn stop(&self) -> (f64, f64) {
        (self.0.elapsed().as_secs_f64(), cpu_seconds() - self.1)
    }
}

fn rate(n: usize, (wall, cpu): (f64, f64)) -> String {
    format!(
        "{:>10.0} leaves/s wall, {:>10.0} leaves per CPU-second",
        n as f64 / wall,
        n as f64 / cpu.max(0.01)
    )
}

fn main() {
    let wall: f64 = std::env::var("HEXDOM_BENCH_WALL")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.004);
    let hull = ellipsoid(DVec3::new(4.356 / 2.0, 0.254, 0.254), 6);
    let threads = rayon::current_num_threads();
    println!(
        "SUBOFF-like ellipsoid: {} triangles, wall size {wall} m, gradation 1.2, {threads} threads",
        hull.triangles.len()
    );
    let field = SizeField::new(
        &hull,
        &SizingParams {
            wall_size: vec![wall],
            gradation: 1.2,
            max_size: 0.5,
            ..Default::default()
        },
    )
    .expect("size field");
    // Size-field query rate (single thread, points along the hull).
    let nq = 1_000_000;
    let t0 = Instant::now();
    let mut acc = 0.0;
    for i in 0..nq {
        let f = i as f64 / nq as f64;
        let p = DVec3::new(
            -3.0 + 6.0 * f,
            0.3 * (f * 91.0).sin(),
            0.3 * (f * 57.0).cos(),
        );
        acc += field.min_in_ball(p, 0.01, 0.05);
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "size field:  {:>10.0} min_in_ball queries/s on one thread (checksum {acc:.3})",
        nq as f64 / dt
    );
    // The refinement query: "is the field below h over this ball?" for
    // leaf-like balls at several sizes and distances from the hull.
    let t0 = Instant::now();
    let mut yes = 0usize;
    for i in 0..nq {
        let f = i as f64 / nq as f64;
        let h = [0.008, 0.016, 0.03, 0.06, 0.12][i % 5];
        let p = DVec3::new(
            -3.0 + 6.0 * f,
            0.6 * (f * 91.0).sin(),
            0.6 * (f * 57.0).cos(),
        );
        yes += field.below(p, 0.87 * h, h) as usize;
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "size field:  {:>10.0} below (refine) queries/s on one thread ({yes} true)",
        nq as f64 / dt
    );

    let domain = Aabb::new(DVec3::new(-6.0, -3.0, -3.0), DVec3::new(10.0, 3.0, 3.0));
    let grid = RootGrid::fit_box(domain, 1.0).expect("grid");
    let c = Clock::start();
    let mut tree = octree::Octree::roots(grid);
    octree::refine::refine(&mut tree, &field, 30);
    let t_refine = c.stop();
    let n_refined = tree.len();
    let c = Clock::start();
    let splits = octree::balance::balance(&mut tree);
    let t_balance = c.stop();
    let n = tree.len();
    let ids: Vec<u32> = (0..hull.triangles.len() as u32).collect();
    let set = TriangleSet::new(&hull, &ids).expect("triangles");
    let c = Clock::start();
    let cut = classify::cut_leaves(&tree, &set);
    let t_cut = c.stop();
    let c = Clock::start();
    let class = classify::flood_fill(&tree, &cut, DVec3::new(0.0, 2.5, 2.5)).expect("seed");
    let t_flood = c.stop();
    let n_cut = cut.iter().filter(|&&c| c).count();
    let n_in = class
        .iter()
        .filter(|&&c| c == classify::LeafClass::Inside)
        .count();
    println!(
        "refine:      {} ({n_refined} leaves)",
        rate(n_refined, t_refine)
    );
    println!(
        "balance:     {} ({n} leaves, {splits} splits)",
        rate(n, t_balance)
    );
    println!("cut test:    {} ({n_cut} cut)", rate(n, t_cut));
    println!("flood fill:  {} ({n_in} fluid leaves)", rate(n, t_flood));
    // Carve against the hull itself (clearance 1 leaf edge), as the
    // pipeline does against the layer front.
    let c = Clock::start();
    let carved = octree::carve(&tree, &class, &set, 1.0).expect("carve");
    let t_carve = c.stop();
    let n_kept = carved.kept.iter().filter(|&&k| k).count();
    println!(
        "carve:       {} ({n_kept} kept, {} removed for manifoldness)",
        rate(n, t_carve),
        carved.removed_manifold
    );
    let c = Clock::start();
    let emitted = octree::emit(
        &tree,
        &carved.kept,
        &octree::EmitParams {
            domain_patches: [0; 6],
            exposed_patch: 1,
            zone: 0,
        },
    );
    let t_emit = c.stop();
    println!(
        "emit:        {} ({} cells, {} faces, {} points)",
        rate(n, t_emit),
        emitted.soup.n_cells(),
        emitted.soup.n_faces(),
        emitted.soup.points.len()
    );
    let total = (
        t_refine.0 + t_balance.0 + t_cut.0 + t_flood.0 + t_carve.0 + t_emit.0,
        t_refine.1 + t_balance.1 + t_cut.1 + t_flood.1 + t_carve.1 + t_emit.1,
    );
    println!("all stages:  {} (wall {:.3} s)", rate(n, total), total.0);
}
