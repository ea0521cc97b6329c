//! Benchmark of the frontal mesher: fills one large slim cavity (a box of
//! small octant quads around a perturbed inner box front, two local sizes
//! away) and prints tetrahedra per second. Run: `cargo bench --bench tetra`
//! (`TETRA_BENCH_N` sets the cells per box side, default 60).
//! `TETRA_BENCH_CAVITY=file` fills a cavity dumped by the pipeline instead
//! (`HEXDOM_TETRA_DUMP=dir hexdom mesh ...`), its size field taken from the
//! nearest dumped point. `TETRA_BENCH_TRACE=1` logs the fill's progress
//! (open faces after each rescue) to stderr.

#[path = "../tests/tetra_util.rs"]
mod util;

use glam::DVec3;
use hexdom::tetra::{fill, TetInput, TetParams};
use std::time::Instant;
use util::{nearest_size, Rng, Shell};

fn main() {
    if std::env::var_os("TETRA_BENCH_TRACE").is_some() {
        // The fill's progress (open faces after each rescue) on stderr.
        tracing_subscriber::fmt()
            .with_env_filter("hexdom::tetra=debug")
            .with_writer(std::io::stderr)
            .init();
    }
    if let Some(path) = std::env::var_os("TETRA_BENCH_CAVITY") {
        let c = hexdom::tetra::dump::read_cavity(std::path::Path::new(&path))
            .expect("readable cavity dump");
        let size = nearest_size(&c.points, &c.sizes);
        let outer = if std::env::var_os("TETRA_BENCH_NO_OUTER").is_some() {
            &[][..]
        } else {
            &c.outer_centres[..]
        };
        report(
            &TetInput::new(&c.points, &c.boundary).with_outer_centres(outer),
            &size,
        );
        return;
    }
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
    report(&TetInput::new(&s.points, &s.tris), &size);
}

/// Fill one cavity and print speed and quality.
fn report(input: &TetInput, size: &(dyn Fn(DVec3) -> f64 + Sync)) {
    let (points, tris) = (input.points, input.boundary);
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u32>().ok());
    let mut params = TetParams {
        verify: false,
        ..TetParams::default()
    };
    if let Some(r) = env("TETRA_BENCH_RESTARTS") {
        params.max_restarts = r;
    }
    if let Some(r) = env("TETRA_BENCH_RELAXED") {
        params.relaxed_rounds = r;
    }
    if let Some(o) = env("TETRA_BENCH_ORTHO") {
        params.ortho_repair = o != 0;
    }
    let t0 = Instant::now();
    let f = match fill(input, size, &params) {
        Ok(f) => f,
        Err(e) => {
            let path = std::env::temp_dir().join("tetra_bench_stuck.vtk");
            if let Ok(true) = e.write_stuck_front(&path) {
                eprintln!("open front written to {}", path.display());
            }
            if let hexdom::tetra::TetraError::Stuck { faces, .. } = &e {
                for t in faces {
                    eprintln!("open face {:?}", t.map(|p| p.to_array()));
                }
            }
            panic!("bench cavity must fill: {e}");
        }
    };
    let dt = t0.elapsed().as_secs_f64();
    let st = &f.stats;
    println!(
        "tetra bench: {} boundary triangles, {} tets, {} new points",
        tris.len(),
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
    let mut pts = points.to_vec();
    pts.extend_from_slice(&f.new_points);
    let mut hist = [0usize; 5];
    for t in &f.tets {
        let q = hexdom::tetra::quality::tet_quality(&pts, *t);
        if q < 0.05 && std::env::var_os("TETRA_BENCH_WORST").is_some() {
            let nb = t.iter().filter(|&&i| (i as usize) < points.len()).count();
            println!(
                "worst tet {t:?} q {q:.4}, {nb} boundary points, at {}",
                pts[t[0] as usize]
            );
        }
        hist[[0.05, 0.1, 0.2, 0.4, f64::INFINITY]
            .iter()
            .position(|&b| q < b)
            .unwrap_or(4)] += 1;
    }
    if std::env::var_os("TETRA_BENCH_WORST").is_some() {
        worst_faces(&pts, points.len(), tris, &f.tets);
        worst_boundary_faces(&pts, input, &f.tets);
    }
    println!("mean ratio histogram <0.05 / <0.1 / <0.2 / <0.4 / rest: {hist:?}");
    println!(
        "ortho repair: {} flips, {} moves, {} inserted",
        st.ortho_flips, st.ortho_moves, st.ortho_inserted
    );
    println!(
        "fallbacks {:?}; min mean ratio {:.3} -> {:.3}; max non-orthogonality {:.1} deg",
        st.fallbacks(),
        st.min_quality_before,
        st.min_quality_after,
        st.max_non_orthogonality
    );
}

/// Print the worst faces between two tets: angle, both tets' mean ratio,
/// boundary points and boundary faces of each.
fn worst_faces(pts: &[DVec3], n_fixed: usize, tris: &[[u32; 3]], tets: &[[u32; 4]]) {
    use hexdom::tetra::quality::{non_orthogonality_deg, tet_quality};
    let key = |mut v: [u32; 3]| {
        v.sort_unstable();
        v
    };
    let bset: std::collections::HashSet<[u32; 3]> = tris.iter().map(|t| key(*t)).collect();
    let mut faces: std::collections::HashMap<[u32; 3], Vec<usize>> = Default::default();
    for (i, t) in tets.iter().enumerate() {
        for k in 0..4 {
            let f = [t[k], t[(k + 1) % 4], t[(k + 2) % 4]];
            faces.entry(key(f)).or_default().push(i);
        }
    }
    let mut bad = Vec::new();
    for (f, ts) in &faces {
        if ts.len() == 2 {
            let d = tets[ts[0]].iter().find(|x| !f.contains(x)).unwrap();
            let e = tets[ts[1]].iter().find(|x| !f.contains(x)).unwrap();
            let [a, b, c] = f.map(|i| pts[i as usize]);
            let ang = non_orthogonality_deg(a, b, c, pts[*d as usize], pts[*e as usize]);
            bad.push((ang, ts[0], ts[1], *f));
        }
    }
    bad.sort_by(|x, y| y.0.total_cmp(&x.0));
    let n65 = bad.iter().filter(|b| b.0 > 65.0).count();
    println!("faces > 65 deg: {n65}");
    let desc = |t: usize| {
        let tv = tets[t];
        let nb = tv.iter().filter(|&&i| (i as usize) < n_fixed).count();
        let nf = (0..4)
            .filter(|&k| bset.contains(&key([tv[k], tv[(k + 1) % 4], tv[(k + 2) % 4]])))
            .count();
        format!("q {:.3} fixed {nb} bfaces {nf}", tet_quality(pts, tv))
    };
    for (ang, t1, t2, f) in bad.iter().take(15) {
        let nfix = f.iter().filter(|&&i| (i as usize) < n_fixed).count();
        println!(
            "face {ang:.1} deg (fixed {nfix}) at {:.3}: [{}] [{}]",
            pts[f[0] as usize],
            desc(*t1),
            desc(*t2)
        );
    }
}

/// Print the worst boundary faces against their outer cells: angle, the
/// tet's mean ratio and how many of its faces are on the boundary.
fn worst_boundary_faces(pts: &[DVec3], input: &TetInput, tets: &[[u32; 4]]) {
    use hexdom::tetra::ortho::{boundary_cos, OuterCells};
    use hexdom::tetra::quality::tet_quality;
    let key = |mut v: [u32; 3]| {
        v.sort_unstable();
        v
    };
    let outer = OuterCells::new(input.points, input.boundary, input.outer_centres);
    let mut tet_of: std::collections::HashMap<[u32; 3], usize> = Default::default();
    for (i, t) in tets.iter().enumerate() {
        for k in 0..4 {
            tet_of.insert(key([t[k], t[(k + 1) % 4], t[(k + 2) % 4]]), i);
        }
    }
    let mut bad = Vec::new();
    for (k, o, n) in outer.iter() {
        if let Some(&t) = tet_of.get(&k) {
            let c = tets[t].iter().map(|&i| pts[i as usize]).sum::<DVec3>() / 4.0;
            bad.push((boundary_cos(n, o, c).acos().to_degrees(), t, k));
        }
    }
    bad.sort_by(|x, y| y.0.total_cmp(&x.0));
    let n65 = bad.iter().filter(|b| b.0 > 65.0).count();
    println!(
        "boundary faces with an outer cell: {}, > 65 deg: {n65}",
        bad.len()
    );
    for (ang, t, k) in bad.iter().take(10) {
        let tv = tets[*t];
        let nb = (0..4)
            .filter(|&j| {
                outer
                    .get(&key([tv[j], tv[(j + 1) % 4], tv[(j + 2) % 4]]))
                    .is_some()
            })
            .count();
        println!(
            "boundary face {ang:.1} deg at {:.3}: tet q {:.3}, {nb} faces on the boundary",
            pts[k[0] as usize],
            tet_quality(pts, tv)
        );
    }
}
