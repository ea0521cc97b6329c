//! Benchmark of the surface remesher: an open plate of two triangles, the
//! blob and the building, each at three sizes (about n/16, n/4 and n
//! output triangles, to show the work grows as n log n, not faster), a
//! box at n, and the building at its case's 0.01 with the feature-size
//! cap; prints output triangles per second and per minute on one thread,
//! by wall clock and by the process's CPU time (the fair figure on a
//! shared machine), and per shape how the time per triangle grows from
//! size to size. Run: `cargo bench --bench remesh` (`REMESH_BENCH_TRIS`
//! sets n, default 400 000).

use glam::DVec3;
use hexdom::surface::read::read_surface;
use hexdom::surface::remesh::{remesh, RemeshParams};
use hexdom::surface::shapes::box_surface;
use hexdom::surface::Surface;
use std::path::Path;
use std::time::Instant;

fn area(s: &Surface) -> f64 {
    (0..s.triangles.len())
        .map(|t| {
            let [a, b, c] = s.corners(t);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}

/// CPU seconds used by this process so far (user + system, all threads),
/// from /proc/self/stat; `None` where that is not available.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    // Linux reports in USER_HZ, 100 on every mainstream configuration.
    Some(ticks / 100.0)
}

/// Remeshes `s`, prints the figures; returns the output triangle count
/// and the CPU seconds (wall seconds where CPU time is unavailable).
fn run(name: &str, s: &Surface, params: &RemeshParams) -> (f64, f64) {
    let (t0, c0) = (Instant::now(), cpu_seconds());
    let (out, rep) = remesh(s, params).expect("remesh");
    let secs = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(c0).map(|(c1, c0)| c1 - c0);
    println!("{name}:\n{rep}");
    let n = out.triangles.len() as f64;
    let per_min = |t: f64| n / t * 60.0 / 1e6;
    println!(
        "{name}: {} output triangles ({:.2}x the {:.0} estimated) in {secs:.2} s wall (with report): {:.0} triangles/s, {:.2} M triangles/minute by wall clock, {} by CPU time, one thread",
        out.triangles.len(),
        n / rep.estimated_triangles,
        rep.estimated_triangles,
        n / secs,
        per_min(secs),
        cpu.map_or("n/a".into(), |c| format!(
            "{:.0} triangles/s, {:.2} M/min ({c:.2} s)",
            n / c,
            per_min(c)
        ))
    );
    // The work itself: operations per output triangle stay flat as n
    // grows (the rounds grow as log n); time per operation grows with
    // the cache misses of a larger mesh.
    let ops = (rep.splits + rep.collapses + rep.flips + rep.moves) as f64;
    println!(
        "{name}: {} rounds, {:.2} operations per output triangle, {:.2} µs CPU per operation",
        rep.rounds,
        ops / n,
        cpu.map_or(f64::NAN, |c| c / ops * 1e6)
    );
    (n, cpu.unwrap_or(secs))
}

/// An open flat plate `w × h` (a baffle) of two triangles.
fn plate(w: f64, h: f64) -> Surface {
    Surface {
        points: vec![
            DVec3::ZERO,
            DVec3::new(w, 0.0, 0.0),
            DVec3::new(w, h, 0.0),
            DVec3::new(0.0, h, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        patch: vec![0, 0],
        patch_names: vec!["plate".into()],
    }
}

/// Uniform parameters giving about `n_tris` equilateral output triangles.
fn sized(s: &Surface, n_tris: f64) -> RemeshParams {
    // An equilateral triangle of side L has area √3/4·L².
    let target = (area(s) / n_tris / (3f64.sqrt() / 4.0)).sqrt();
    println!("target {target:.4e} for about {n_tris} triangles");
    RemeshParams::uniform(s, target)
}

/// Runs `s` at three uniform targets, each giving about 4× the triangles
/// of the last (`n / 16`, `n / 4`, `n`), and prints the scaling: the CPU
/// time per output triangle grows by about log 4 / log n per step for
/// O(n log n) work, by 4× for O(n²).
fn three_sizes(name: &str, s: &Surface, n: f64, cap: bool) {
    let mut rows = Vec::new();
    for k in [16.0, 4.0, 1.0] {
        let mut p = sized(s, n / k);
        p.cap_by_feature_size = cap;
        rows.push(run(&format!("{name}, about {:.0}", n / k), s, &p));
    }
    println!("{name}: scaling (output triangles, triangles/s by CPU time, µs per triangle):");
    for (i, &(tris, secs)) in rows.iter().enumerate() {
        let growth = if i == 0 {
            String::new()
        } else {
            let (t0, s0) = rows[i - 1];
            format!(
                ", time per triangle {:.2}x the last's for {:.2}x the triangles",
                (secs / tris) / (s0 / t0),
                tris / t0
            )
        };
        println!(
            "  {tris:>9.0} triangles: {:>9.0} triangles/s, {:.2} µs per triangle{growth}",
            tris / secs,
            secs / tris * 1e6
        );
    }
}

fn main() {
    let n: f64 = std::env::var("REMESH_BENCH_TRIS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(400_000.0);
    // The remesher is sequential; the report's distances use rayon, so pin
    // the pool to one thread for a per-core figure.
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .ok();
    let pl = plate(0.2, 0.1);
    three_sizes("plate of 2 triangles", &pl, n, false);
    let blob = read_surface(Path::new("/work/shared/geometry/blob.stl.gz"))
        .expect("blob")
        .0;
    three_sizes("blob", &blob, n, false);
    let building = read_surface(Path::new("/work/shared/geometry/building_wtc2.obj.gz"))
        .expect("building")
        .0;
    three_sizes("building", &building, n, false);
    let bx = box_surface(DVec3::ZERO, DVec3::new(1.0, 0.7, 0.5), 0.25, "box").expect("box");
    run("box", &bx, &sized(&bx, n));
    let mut params = RemeshParams::uniform(&building, 0.01);
    params.cap_by_feature_size = true;
    run(
        "building (target 0.01, feature-size cap)",
        &building,
        &params,
    );
}
