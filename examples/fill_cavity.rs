//! Fill a cavity dumped with `HEXDOM_TETRA_DUMP` (the whole tetra stage:
//! advance, quality pass, non-orthogonality repair) and print one line of
//! figures; with `--out STEM` also write the tets as `STEM.node` and
//! `STEM.ele` (TetGen's formats, 0-based), which
//! `../shared/tools/tet_nonortho.py` measures like a TetGen result.
//! `--scale S` shrinks the size field by `S` first (the same cavity at
//! about `S³` times the tets). Used by `bench/tetra`.
//!
//! `HEXDOM_LOG=hexdom=debug` shows the fill's log on stderr.
//!
//! usage: cargo run --release --example fill_cavity -- CAVITY.bin [--scale S] [--out STEM]

#[path = "../tests/tetra_util.rs"]
mod util;

use hexdom::tetra::{dump, fill, TetInput, TetParams};
use std::io::Write;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The fill's own log, as `hexdom` gives it (HEXDOM_LOG=hexdom=debug).
    if let Ok(filter) = tracing_subscriber::EnvFilter::try_from_env("HEXDOM_LOG") {
        tracing_subscriber::fmt()
            .with_env_filter(filter)
            .with_writer(std::io::stderr)
            .init();
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        return Err("usage: fill_cavity CAVITY.bin [--scale S] [--out STEM]".into());
    };
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
    };
    let scale: f64 = opt("--scale").map_or(Ok(1.0), |s| s.parse())?;
    let c = dump::read_cavity(Path::new(path)).map_err(|e| format!("{path}: {e}"))?;
    let size = util::nearest_size(&c.points, &c.sizes);
    let size = move |p| size(p) / scale;
    let input = TetInput::new(&c.points, &c.boundary).with_outer_centres(&c.outer_centres);
    let t0 = std::time::Instant::now();
    let f = fill(&input, &size, &TetParams::default()).map_err(|e| format!("{path}: {e}"))?;
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "boundary {} tets {} time {:.3} advance {:.3} improve {:.3} max_non_ortho {:.2} fallbacks {}",
        c.boundary.len(),
        f.tets.len(),
        dt,
        f.stats.time_advance,
        f.stats.time_improve,
        f.stats.max_non_orthogonality,
        f.stats.fallback_total()
    );
    let doubled = util::tets_on_one_outer_cell_twice(&c, &f.tets);
    if doubled > 0 {
        println!("{doubled} tets have two faces on one outer cell (checkMesh refuses them)");
    }
    if let Some(stem) = opt("--out") {
        let mut w = std::io::BufWriter::new(std::fs::File::create(format!("{stem}.node"))?);
        let n = c.points.len() + f.new_points.len();
        writeln!(w, "{n} 3 0 0")?;
        for (i, p) in c.points.iter().chain(&f.new_points).enumerate() {
            writeln!(w, "{i} {} {} {}", p.x, p.y, p.z)?;
        }
        let mut w = std::io::BufWriter::new(std::fs::File::create(format!("{stem}.ele"))?);
        writeln!(w, "{} 4 0", f.tets.len())?;
        for (i, t) in f.tets.iter().enumerate() {
            writeln!(w, "{i} {} {} {} {}", t[0], t[1], t[2], t[3])?;
        }
    }
    Ok(())
}
