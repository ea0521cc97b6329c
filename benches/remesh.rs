//! Benchmark of the surface remesher: remeshes the blob (and a box) to a
//! fine target and prints output triangles per minute on one thread.
//! Run: `cargo bench --bench remesh` (`REMESH_BENCH_TRIS` sets the
//! approximate output size, default 500 000).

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

fn run(name: &str, s: &Surface, n_tris: f64) {
    // An equilateral triangle of side L has area √3/4·L².
    let target = (area(s) / n_tris / (3f64.sqrt() / 4.0)).sqrt();
    let params = RemeshParams::uniform(s, target);
    let t0 = Instant::now();
    let (out, rep) = remesh(s, &params).expect("remesh");
    let secs = t0.elapsed().as_secs_f64();
    println!("{name}: target {target:.4e}\n{rep}");
    println!(
        "{name}: {} output triangles in {secs:.2} s (with report): {:.2} M triangles/minute on one thread",
        out.triangles.len(),
        out.triangles.len() as f64 / secs * 60.0 / 1e6
    );
}

fn main() {
    let n: f64 = std::env::var("REMESH_BENCH_TRIS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500_000.0);
    // The remesher is sequential; the report's distances use rayon, so pin
    // the pool to one thread for a per-core figure.
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .ok();
    let blob = read_surface(Path::new("/work/shared/geometry/blob.stl.gz"))
        .expect("blob")
        .0;
    run("blob", &blob, n);
    let bx = box_surface(DVec3::ZERO, DVec3::new(1.0, 0.7, 0.5), 0.25, "box").expect("box");
    run("box", &bx, n);
}
