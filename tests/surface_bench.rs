//! Reading speed of a ~20 MB ascii STL (ignored by default; run once with
//! `cargo test --release --test surface_bench -- --ignored --nocapture`).
//! The surface is a closed torus, so the test also checks what was read.

use glam::DVec3;
use hexdom::surface::read::{read_surface, write_stl_ascii};
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;
use std::f64::consts::PI;
use std::time::Instant;

/// A torus of radii `big`, `small` with `n × m` quads split in two.
fn torus(big: f64, small: f64, n: u32, m: u32) -> Surface {
    let mut s = Surface {
        patch_names: vec!["torus".into()],
        ..Default::default()
    };
    for i in 0..n {
        let u = 2.0 * PI * i as f64 / n as f64;
        for j in 0..m {
            let v = 2.0 * PI * j as f64 / m as f64;
            let r = big + small * v.cos();
            s.points
                .push(DVec3::new(r * u.cos(), r * u.sin(), small * v.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    for i in 0..n {
        for j in 0..m {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            s.triangles.push([a, b, c]);
            s.triangles.push([a, c, d]);
            s.patch.extend([0, 0]);
        }
    }
    s
}

/// Time this thread has spent on a CPU, in seconds, where Linux tells it
/// (`/proc/thread-self/schedstat`): on a loaded machine wall time says
/// more about the neighbours than about the reader.
fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

#[test]
#[ignore = "benchmark: run in release with --ignored --nocapture"]
fn read_20mb_ascii_stl() {
    let (n, m) = (200, 180);
    let s = torus(2.0, 0.5, n, m);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("torus.stl");
    write_stl_ascii(&s, &path).unwrap();
    let bytes = std::fs::metadata(&path).unwrap().len();
    assert!(bytes > 20_000_000, "only {bytes} bytes");
    // Warm the page cache so that the figure is parsing, not the disk.
    let _ = std::fs::read(&path).unwrap();
    let c0 = thread_cpu_seconds();
    let t0 = Instant::now();
    let (r, rep) = read_surface(&path).unwrap();
    let dt = t0.elapsed();
    let cpu = c0.and_then(|c0| Some(thread_cpu_seconds()? - c0));
    println!(
        "read {:.1} MB ascii STL, {} triangles, {} vertices merged to {}: {:.3} s wall, {} s on CPU",
        bytes as f64 / 1e6,
        rep.triangles_read,
        rep.vertices_read,
        r.points.len(),
        dt.as_secs_f64(),
        cpu.map_or("?".to_string(), |c| format!("{c:.3}"))
    );
    assert_eq!(r.triangles.len(), (2 * n * m) as usize);
    assert_eq!(r.points.len(), (n * m) as usize);
    let t1 = Instant::now();
    let topo = Topology::build(&r);
    println!("topology: {:.3} s", t1.elapsed().as_secs_f64());
    assert!(topo.is_closed_manifold());
    // The polyhedral torus encloses a little less than 2π²Rr².
    let exact = 2.0 * PI * PI * 2.0 * 0.25;
    let v = topo.shells[0].volume;
    assert!(v < exact && v > 0.999 * exact, "{v} vs {exact}");
    let t2 = Instant::now();
    let pairs = hexdom::surface::intersections::self_intersections(&r);
    println!("self-intersections: {:.3} s", t2.elapsed().as_secs_f64());
    assert!(pairs.is_empty());
}
