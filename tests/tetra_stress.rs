//! Stress test: many random slim cavities (fixed seeds). Each is a small box
//! of unit cubes (octant faces cut into triangles along random diagonals)
//! around an inner box-shaped front with its own spacing and randomly
//! perturbed points, one to two local sizes away. Every fill must pass all
//! the checks of `check_fill`; the fallbacks used are summed and printed.

#[path = "tetra_util.rs"]
mod util;

use glam::DVec3;
use hexdom::tetra::{fill, TetInput, TetParams};
use util::{check_fill, Rng, Shell};

/// One random cavity from `seed`; returns the shell and its local size.
fn cavity(seed: u64) -> (Shell, f64, f64) {
    let mut rng = Rng(seed);
    let dims = [0, 1, 2].map(|_| if rng.bool() { 2usize } else { 3 });
    let hi = DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64);
    let mut outer = Shell::default();
    let mut r2 = Rng(seed ^ 0xABCD);
    outer.box_faces(DVec3::ZERO, hi, dims.map(|d| 2 * d), true, &mut |_, _| {
        r2.bool()
    });
    let h_out = 0.5;
    let h_in = rng.range(0.3, 0.75);
    let h = 0.5 * (h_in + h_out);
    let min_dim = dims.iter().copied().min().unwrap_or(2) as f64;
    let t = (rng.range(1.0, 2.0) * h).min(0.5 * (min_dim - 0.5));
    let (ilo, ihi) = (DVec3::splat(t), hi - DVec3::splat(t));
    let n_in = [0, 1, 2].map(|k| (((ihi[k] - ilo[k]) / h_in).round() as usize).max(1));
    let mut inner = Shell::default();
    let mut r3 = Rng(seed ^ 0x1234);
    inner.box_faces(ilo, ihi, n_in, false, &mut |_, _| r3.bool());
    // Perturb the inner front.
    let amp = 0.2 * h_in;
    for p in inner.points.iter_mut() {
        *p += DVec3::new(
            rng.range(-amp, amp),
            rng.range(-amp, amp),
            rng.range(-amp, amp),
        );
    }
    // Merge into one point list.
    let mut s = Shell::default();
    for sh in [&outer, &inner] {
        for tri in &sh.tris {
            let [a, b, c] = tri.map(|i| sh.points[i as usize]);
            s.tri(a, b, c);
        }
    }
    (s, h_in, h_out)
}

#[test]
fn thousand_random_slim_cavities() {
    let n: u64 = std::env::var("TETRA_STRESS_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let params = TetParams::default();
    let mut totals = vec![0usize; hexdom::tetra::TetStats::default().fallbacks().len()];
    let (mut tets, mut worst_q, mut worst_no) = (0usize, 1.0f64, 0.0f64);
    let only: Option<u64> = std::env::var("TETRA_STRESS_SEED")
        .ok()
        .and_then(|v| v.parse().ok());
    let mut failed = Vec::new();
    for seed in 0..n {
        if only.is_some_and(|o| o != seed) {
            continue;
        }
        let (s, h_in, h_out) = cavity(seed);
        // Size grades from the inner front's spacing to the octants'.
        let size = move |_p: DVec3| 0.5 * (h_in + h_out);
        let f = match fill(&TetInput::new(&s.points, &s.tris), &size, &params) {
            Ok(f) => f,
            Err(e) => {
                let path = std::env::temp_dir().join(format!("tetra_stress_{seed}.vtk"));
                let _ = e.write_stuck_front(&path);
                println!("seed {seed}: {e} (front in {})", path.display());
                failed.push(seed);
                continue;
            }
        };
        check_fill(&s.points, &s.tris, &f);
        for (k, (_, c)) in f.stats.fallbacks().iter().enumerate() {
            totals[k] += c;
        }
        tets += f.tets.len();
        worst_q = worst_q.min(f.stats.min_quality_after);
        worst_no = worst_no.max(f.stats.max_non_orthogonality);
    }
    let names: Vec<_> = hexdom::tetra::TetStats::default()
        .fallbacks()
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let n = if only.is_some() { 1 } else { n };
    println!("{n} cavities, {tets} tets, worst mean ratio {worst_q:.3}, worst non-orthogonality {worst_no:.1} deg");
    for (name, c) in names.iter().zip(&totals) {
        println!("fallback {name}: {c}");
    }
    assert!(
        failed.is_empty(),
        "{} cavities failed: seeds {failed:?}",
        failed.len()
    );
}
