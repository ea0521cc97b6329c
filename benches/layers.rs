//! Layer benchmark: prisms per second for 10 layers on a sphere of about a
//! million triangles. Run with `cargo bench --bench layers`.

use glam::DVec3;
use hexdom::layers::{grow, LayerParams, LayerSpec};
use hexdom::surface::shapes::icosphere;
use std::time::Instant;

fn main() {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let size: f64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(0.0049);
    let s = icosphere(DVec3::ZERO, 1.0, size, "sphere").expect("sphere");
    let params = LayerParams::all_faces(&s, LayerSpec::geometric(10, 1e-4, 1.2));
    let t0 = Instant::now();
    let layers = grow(&s, &params).expect("layers");
    let dt = t0.elapsed().as_secs_f64();
    let n = layers.cells.n_cells();
    println!(
        "layers: {} triangles, {} prisms, {} points in {:.2} s = {:.3e} prisms/s ({} threads)",
        s.triangles.len(),
        n,
        layers.cells.points.len(),
        dt,
        n as f64 / dt,
        rayon::current_num_threads()
    );
    for r in &layers.report {
        println!("{r}");
    }
}
