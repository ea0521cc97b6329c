//! Benchmark of the frontal mesher: fills one large slim cavity (a box of
//! small octant quads around a perturbed inner box front, two local sizes
//! away) and prints tetrahedra per second. Run: `cargo bench --bench tetra`
//! (`TETRA_BENCH_N` sets the cells per box side, default 60).

#[path = "../tests/tetra_util.rs"]
mod util;

use glam::DVec3;
use hexdom::tetra::{fill, TetParams};
use std::time::Instant;
use util::{Rng, Shell};

fn main() {
    let n: usize = std::env::var("TETRA_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    let h = 1.0 / n as f64;
    let mut rng = Rng(7);
    let mut outer = Shell::default();
    outer.box_faces(DVec3::ZERO, DVec3::ONE, [n; 3], true, &mut |i, j| {
        (i + j) % 2 == 0
    });
    let t = 2.0 * h;
    let h_in = 0.8 * h;
    let m = ((1.0 - 2.0 * t) / h_in).round() as usize;
    let mut inner = Shell::default();
    inner.box_faces(
        DVec3::splat(t),
        DVec3::splat(1.0 - t),
        [m; 3],
        false,
        &mut |_, _| rng.bool(),
    );
    for p in inner.points.iter_mut() {
        let a = 0.15 * h_in;
        *p += DVec3::new(rng.range(-a, a), rng.range(-a, a), rng.range(-a, a));
    }
    let mut s = Shell::default();
    for sh in [&outer, &inner] {
        for tri in &sh.tris {
            let [a, b, c] = tri.map(|i| sh.points[i as usize]);
            s.tri(a, b, c);
        }
    }
    let size = move |_p: DVec3| 0.9 * h;
    let params = TetParams {
        verify: false,
        ..TetParams::default()
    };
    let t0 = Instant::now();
    let f = fill(&s.points, &s.tris, &size, &params).expect("bench cavity must fill");
    let dt = t0.elapsed().as_secs_f64();
    let st = &f.stats;
    println!(
        "tetra bench: {} boundary triangles, {} tets, {} new points",
        s.tris.len(),
        f.tets.len(),
        f.new_points.len()
    );
    println!(
        "advance {:.3} s ({:.0} tets/s), quality pass {:.3} s, total {:.3} s ({:.0} tets/s, 1 thread)",
        st.time_advance,
        f.tets.len() as f64 / st.time_advance,
        st.time_improve,
        dt,
        f.tets.len() as f64 / dt
    );
    println!(
        "fallbacks {:?}; min mean ratio {:.3} -> {:.3}; max non-orthogonality {:.1} deg",
        st.fallbacks(),
        st.min_quality_before,
        st.min_quality_after,
        st.max_non_orthogonality
    );
}
