//! Rough surfaces: a sphere with strong random vertex noise must still get
//! only exactly positive prisms, a closed front and a consistent report.

mod layers_common;

use glam::DVec3;
use hexdom::layers::{grow, LayerParams, LayerSpec, Shortfall};
use hexdom::mesh::cells::NO_PATCH;
use layers_common::*;

/// Deterministic noise in [-1, 1).
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn noisy_spheres_never_invert() {
    for (seed, amp, shortfall) in [
        (1u64, 0.3, Shortfall::KeepFirstHeight),
        (2, 0.5, Shortfall::ScaleAll),
        (3, 0.8, Shortfall::KeepFirstHeight),
    ] {
        let mut s = icosphere(3, 1.0, DVec3::ZERO, 0);
        let edge = 0.08;
        let mut st = seed;
        for p in &mut s.points {
            let n = DVec3::new(lcg(&mut st), lcg(&mut st), lcg(&mut st));
            *p += n * amp * edge;
        }
        let mut spec = LayerSpec::geometric(8, 0.004, 1.2);
        spec.shortfall = shortfall;
        let layers = grow(&s, &LayerParams::all_faces(&s, spec)).expect("layers");
        check_layers(&layers, NO_PATCH);
        let r = &layers.report[0];
        println!("seed {seed} amplitude {amp}: {r}");
        assert_eq!(r.faces_requested, s.triangles.len());
        assert_eq!(r.faces_requested - r.faces_extruded, layers.bare_wall.len());
        // The front is closed: every edge used twice, opposite ways.
        let mut edges: rustc_hash::FxHashMap<(u32, u32), i32> = Default::default();
        for t in &layers.front {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
        }
        assert!(edges.values().all(|&x| x == 0), "front not closed");
    }
}
