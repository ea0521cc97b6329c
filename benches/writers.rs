//! Benchmark: the two mesh writers on one real mesh. Meshes a case
//! (`HEXDOM_BENCH_CASE`, default `examples/sphere.toml`) once, then writes
//! its mesh `HEXDOM_BENCH_REPEATS` times (default 5) with each writer —
//! binary and ascii polyMesh, the VTU's cell arrays, the VTU in base64 and
//! raw — and prints the median wall seconds, the mean CPU seconds (all
//! threads; steadier than wall time on a loaded machine), MB/s, and the
//! VTU (arrays included) over the binary polyMesh, by wall time; then the
//! pipeline's pair, the binary polyMesh and the raw VTU with its arrays,
//! written in turns (the order swapped each round) so that both see the
//! same load, with the median of each and of their ratio per round. Run
//! it on a quiet machine, and say the load with the figures.
//!
//! `cargo bench --bench writers` (or `HEXDOM_BENCH_CASE=examples/suboff.toml`).

use hexdom::config::LoadedCase;
use hexdom::io::openfoam::{write_polymesh, Format};
use hexdom::io::vtu::{standard_cell_arrays, write_vtu, Encoding};
use hexdom::pipeline::{run, RunOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[path = "common/cpu.rs"]
mod cpu;
use cpu::cpu_secs;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let case: PathBuf = std::env::var_os("HEXDOM_BENCH_CASE")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("examples/sphere.toml"));
    let repeats: usize = std::env::var("HEXDOM_BENCH_REPEATS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5)
        .max(1);
    let work = std::env::temp_dir().join(format!("hexdom-bench-writers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let lc = LoadedCase::load(&case).unwrap_or_else(|e| panic!("{}: {e}", case.display()));
    let summary = run(
        &lc,
        &RunOptions {
            output_dir: Some(work.join("meshed")),
            quiet: true,
            force: true,
        },
    )
    .unwrap_or_else(|e| panic!("meshing {}: {e:#}", case.display()));
    let (mesh, quality) = (&summary.mesh, &summary.quality);
    println!(
        "{}: {} cells, {} faces, {} points; {} repeats",
        case.display(),
        mesh.n_cells,
        mesh.n_faces(),
        mesh.points.len(),
        repeats
    );

    // Per writer: median wall seconds, mean CPU seconds, bytes.
    let mut rows: Vec<(&str, f64, f64, u64)> = vec![];
    for (name, format) in [
        ("polyMesh binary", Format::Binary),
        ("polyMesh ascii", Format::Ascii),
    ] {
        let dir = work.join(name.replace(' ', "_"));
        let mut secs = vec![];
        let mut bytes = 0;
        let c0 = cpu_secs();
        for _ in 0..repeats {
            let f = write_polymesh(&dir, mesh, format).expect("write polyMesh");
            secs.push(f.seconds);
            bytes = f.bytes;
        }
        let cpu = (cpu_secs() - c0) / repeats as f64;
        rows.push((name, median(secs), cpu, bytes));
    }
    let mut secs = vec![];
    let mut arrays = vec![];
    let c0 = cpu_secs();
    for _ in 0..repeats {
        let t0 = Instant::now();
        arrays = standard_cell_arrays(mesh, quality);
        secs.push(t0.elapsed().as_secs_f64());
    }
    let t_arrays = median(secs);
    rows.push((
        "vtu cell arrays",
        t_arrays,
        (cpu_secs() - c0) / repeats as f64,
        0,
    ));
    for (name, enc) in [("vtu base64", Encoding::Base64), ("vtu raw", Encoding::Raw)] {
        let path = work.join(format!("{}.vtu", name.replace(' ', "_")));
        let mut secs = vec![];
        let mut bytes = 0;
        let c0 = cpu_secs();
        for _ in 0..repeats {
            let f = write_vtu(&path, mesh, &arrays, enc).expect("write vtu");
            secs.push(f.seconds);
            bytes = f.bytes;
        }
        let cpu = (cpu_secs() - c0) / repeats as f64;
        rows.push((name, median(secs), cpu, bytes));
    }
    println!(
        "{:<18} {:>9} {:>9} {:>9} {:>8}",
        "writer", "wall s", "CPU s", "MB", "MB/s"
    );
    for (name, s, cpu, b) in &rows {
        let mb = *b as f64 / 1e6;
        if *b > 0 {
            println!("{name:<18} {s:>9.4} {cpu:>9.4} {mb:>9.2} {:>8.0}", mb / s);
        } else {
            println!("{name:<18} {s:>9.4} {cpu:>9.4}");
        }
    }
    let poly = rows[0].1;
    let vtu = rows[3].1 + t_arrays;
    println!(
        "vtu base64 with its arrays / polyMesh binary: {:.2}",
        vtu / poly
    );

    // The pair in turns: each round's ratio is of two writes a moment
    // apart, steadier on a loaded machine than the medians of two series.
    let (mut poly, mut vtu, mut ratio) = (vec![], vec![], vec![]);
    let dir = work.join("paired_polyMesh");
    let path = work.join("paired.vtu");
    for round in 0..repeats {
        let write_poly = || {
            write_polymesh(&dir, mesh, Format::Binary)
                .expect("write polyMesh")
                .seconds
        };
        let write_vtu_raw = || {
            let t0 = Instant::now();
            let arrays = standard_cell_arrays(mesh, quality);
            write_vtu(&path, mesh, &arrays, Encoding::Raw).expect("write vtu");
            t0.elapsed().as_secs_f64()
        };
        let (p, v) = if round % 2 == 0 {
            let p = write_poly();
            (p, write_vtu_raw())
        } else {
            let v = write_vtu_raw();
            (write_poly(), v)
        };
        poly.push(p);
        vtu.push(v);
        ratio.push(v / p);
    }
    println!(
        "in turns, {repeats} rounds: polyMesh binary {:.4} s, vtu raw with its arrays {:.4} s, \
         ratio per round (median) {:.2}",
        median(poly),
        median(vtu),
        median(ratio)
    );
    let _ = std::fs::remove_dir_all(&work);
}
