//! Benchmark: build and write a uniform hex mesh (1 M cells by default,
//! `HEXDOM_BENCH_N` cells per side to change it) and print cells/s for the
//! build and for the binary and ascii writes, and peak memory per cell.

use glam::DVec3;
use hexdom::io::openfoam::{write_case, Format, WriteOptions};
use hexdom::mesh::{build_polymesh, CellSoup, PatchKind, PatchSpec, NO_PATCH};
use std::time::Instant;

/// Peak resident set size (VmHWM) in bytes, from /proc/self/status.
fn peak_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[path = "common/cpu.rs"]
mod cpu;
use cpu::cpu_secs;

fn uniform_soup(n: usize) -> CellSoup {
    let mut soup = CellSoup::new();
    let id = |i: usize, j: usize, k: usize| (i + (n + 1) * (j + (n + 1) * k)) as u32;
    soup.points.reserve((n + 1).pow(3));
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                soup.add_point(DVec3::new(i as f64, j as f64, k as f64) / n as f64);
            }
        }
    }
    let nc = n * n * n;
    soup.face_verts.reserve(24 * nc);
    soup.face_start.reserve(6 * nc);
    soup.face_patch.reserve(6 * nc);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c: [u32; 8] =
                    std::array::from_fn(|b| id(i + (b & 1), j + ((b >> 1) & 1), k + (b >> 2)));
                let wall = |on: bool| if on { 0 } else { NO_PATCH };
                let faces: [([u32; 4], u32); 6] = [
                    ([c[0], c[4], c[6], c[2]], wall(i == 0)),
                    ([c[1], c[3], c[7], c[5]], wall(i == n - 1)),
                    ([c[0], c[1], c[5], c[4]], wall(j == 0)),
                    ([c[2], c[6], c[7], c[3]], wall(j == n - 1)),
                    ([c[0], c[2], c[3], c[1]], wall(k == 0)),
                    ([c[4], c[5], c[7], c[6]], wall(k == n - 1)),
                ];
                soup.add_cell(faces.iter().map(|(v, p)| (&v[..], *p)), 0);
            }
        }
    }
    soup
}

fn main() {
    // Builder phase timings with RUST_LOG=hexdom=debug.
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let n: usize = std::env::var("HEXDOM_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let cells = (n * n * n) as f64;
    let t = Instant::now();
    let soup = uniform_soup(n);
    let t_soup = t.elapsed().as_secs_f64();
    let after_soup = peak_bytes().unwrap_or(0);

    // Zipping a conforming mesh inserts nothing; this is its cost.
    let mut soup = soup;
    let t = Instant::now();
    let c0 = cpu_secs();
    let inserted = hexdom::mesh::zip::zip_soup(&mut soup);
    assert_eq!(inserted, 0);
    let (t_zip, cpu_zip) = (t.elapsed().as_secs_f64(), cpu_secs() - c0);

    let t = Instant::now();
    let c0 = cpu_secs();
    let mesh = build_polymesh(&soup, &[PatchSpec::new("walls", PatchKind::Wall)], &[])
        .expect("uniform mesh builds");
    let t_build = t.elapsed().as_secs_f64();
    let cpu_build = cpu_secs() - c0;
    let after_build = peak_bytes().unwrap_or(0);
    drop(soup);

    let dir = std::env::temp_dir().join(format!("hexdom-bench-{}", std::process::id()));
    let mut t_write = Vec::new();
    for format in [Format::Binary, Format::Ascii] {
        let case = dir.join(format!("{format:?}"));
        let t = Instant::now();
        let c0 = cpu_secs();
        write_case(
            &case,
            &mesh,
            &WriteOptions {
                format,
                overwrite: true,
                ..Default::default()
            },
        )
        .expect("case written");
        t_write.push((format, t.elapsed().as_secs_f64(), cpu_secs() - c0));
    }
    let _ = std::fs::remove_dir_all(&dir);
    let mesh_bytes = mesh.points.len() * 24
        + (mesh.face_offsets.len()
            + mesh.face_verts.len()
            + mesh.owner.len()
            + mesh.neighbour.len())
            * 4;

    println!(
        "uniform hex mesh: {} cells ({n}^3), {} faces",
        mesh.n_cells,
        mesh.n_faces()
    );
    println!("soup:   {:.3} s", t_soup);
    println!(
        "zip:    {:.3} s wall = {:.3e} cells/s; {:.3} s CPU (nothing to insert)",
        t_zip,
        cells / t_zip,
        cpu_zip
    );
    println!(
        "build:  {:.3} s wall = {:.3e} cells/s; {:.3} s CPU (all threads)",
        t_build,
        cells / t_build,
        cpu_build
    );
    for (f, s, cpu) in t_write {
        println!(
            "write {:?}: {:.3} s wall = {:.3e} cells/s; {:.3} s CPU",
            f,
            s,
            cells / s,
            cpu
        );
    }
    println!(
        "threads: {}; load average: {}",
        rayon::current_num_threads(),
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    println!(
        "memory: final mesh arrays {:.0} B/cell; peak RSS after soup {:.0} B/cell, after build {:.0} B/cell (soup + mesh + builder scratch)",
        mesh_bytes as f64 / cells,
        after_soup as f64 / cells,
        after_build as f64 / cells
    );
}
