//! Hand-made cavities filled by the frontal mesher: a whole cube, a thin
//! slab with different spacings on its two sides, the gap between a sphere
//! and a cube of small quads, and a shell with a hanging-node quad.

#[path = "tetra_util.rs"]
mod util;

use glam::DVec3;
use hexdom::tetra::{fill, TetInput, TetParams};
use util::{check_fill, icosphere, Shell};

fn run(name: &str, s: &Shell, size: &(dyn Fn(DVec3) -> f64 + Sync)) {
    let r = fill(
        &TetInput::new(&s.points, &s.tris),
        size,
        &TetParams::default(),
    );
    let f = match r {
        Ok(f) => f,
        Err(e) => {
            let path = std::env::temp_dir().join(format!("tetra_{name}_stuck.vtk"));
            let _ = e.write_stuck_front(&path);
            panic!("{name}: {e} (front written to {})", path.display());
        }
    };
    check_fill(&s.points, &s.tris, &f);
    println!("{name}: {:?}", f.stats);
}

#[test]
fn cube_shell() {
    let mut s = Shell::default();
    s.box_faces(DVec3::ZERO, DVec3::ONE, [4, 4, 4], true, &mut |i, j| {
        (i + j) % 2 == 0
    });
    run("cube", &s, &|_| 0.25);
}

/// Slab 0 ≤ z ≤ t: bottom spacing 1/6, top 1/4, side walls zipped between.
#[test]
fn thin_slab_two_spacings() {
    let (nb, nt, t) = (12usize, 8usize, 0.25);
    let w = 2.0;
    let mut s = Shell::default();
    // Bottom (normal +z) and top (normal -z).
    s.grid(
        DVec3::ZERO,
        DVec3::X * w,
        DVec3::Y * w,
        nb,
        nb,
        &mut |_, _| true,
    );
    s.grid(
        DVec3::Z * t,
        DVec3::Y * w,
        DVec3::X * w,
        nt,
        nt,
        &mut |i, j| (i + j) % 2 == 0,
    );
    // Side walls: a strip between the bottom polyline (nb) and the top (nt).
    let corners = [
        DVec3::ZERO,
        DVec3::X * w,
        DVec3::new(w, w, 0.0),
        DVec3::Y * w,
    ];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let bot: Vec<DVec3> = (0..=nb)
            .map(|i| a + (b - a) * (i as f64 / nb as f64))
            .collect();
        let top: Vec<DVec3> = (0..=nt)
            .map(|i| a + (b - a) * (i as f64 / nt as f64) + DVec3::Z * t)
            .collect();
        // Normal into the slab: walking a -> b along the wall (corners go
        // counter-clockwise seen from above) the inside is on the left.
        let (mut i, mut j) = (0, 0);
        while i < nb || j < nt {
            let adv_bot = j == nt
                || (i < nb && (bot[i + 1] - top[j]).length() <= (top[j + 1] - bot[i]).length());
            if adv_bot {
                s.tri(bot[i], top[j], bot[i + 1]);
                i += 1;
            } else {
                s.tri(bot[i], top[j], top[j + 1]);
                j += 1;
            }
        }
    }
    run("slab", &s, &|p: DVec3| {
        1.0 / 6.0 + (0.25 - 1.0 / 6.0) * (p.z / t)
    });
}

/// The region between a sphere (icosphere, normals outward) and a cube of
/// small quads (normals inward), like a carved octree around a sphere.
#[test]
fn sphere_in_carved_cube() {
    let mut s = Shell::default();
    let h = 1.6;
    s.box_faces(
        DVec3::splat(-h),
        DVec3::splat(h),
        [8, 8, 8],
        true,
        &mut |i, j| (i + j) % 2 == 0,
    );
    icosphere(&mut s, DVec3::ZERO, 1.1, 2);
    run("sphere", &s, &|p: DVec3| {
        let r = p.length();
        (0.3 + (r - 1.1).max(0.0) * 0.2).min(0.4)
    });
}

/// Box [0,2]×[0,1]×[0,1] gridded at 1/2, except that the left half of the
/// bottom is one coarse quad whose four edges each carry a hanging
/// mid-point from the finer neighbours: it is cut into a diamond of two
/// triangles and four corner triangles (no slivers, no new points).
#[test]
fn hanging_node_quad() {
    let mut s = Shell::default();
    let lo = DVec3::ZERO;
    let hi = DVec3::new(2.0, 1.0, 1.0);
    let mut all = Shell::default();
    all.box_faces(lo, hi, [4, 2, 2], true, &mut |i, j| (i + j) % 2 == 0);
    // Keep every triangle except the four bottom quads of the left half.
    for t in &all.tris {
        let [a, b, c] = t.map(|i| all.points[i as usize]);
        let on_left_bottom =
            a.z == 0.0 && b.z == 0.0 && c.z == 0.0 && a.x <= 1.0 && b.x <= 1.0 && c.x <= 1.0;
        if !on_left_bottom {
            s.tri(a, b, c);
        }
    }
    let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
    // Normal +z: counter-clockwise seen from above.
    let (c00, c10, c11, c01) = (p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0));
    let (ms, me, mn, mw) = (p(0.5, 0.0), p(1.0, 0.5), p(0.5, 1.0), p(0.0, 0.5));
    s.tri(c00, ms, mw);
    s.tri(ms, c10, me);
    s.tri(me, c11, mn);
    s.tri(mn, c01, mw);
    s.tri(ms, me, mw);
    s.tri(me, mn, mw);
    run("hanging", &s, &|_| 0.5);
}
