//! The stored cavities of the CAD parts meshed with a first layer of 1e-3
//! of the wall size (`tests/data/cavity_*_thin.bin`, dumped by the
//! pipeline): needle front triangles beside the layer fans, on which the
//! frontal advance alone ends stuck, and flat quads of the front whose
//! diagonals are not the Delaunay ones. The Delaunay resort fills them. The fill must close them with every
//! boundary triangle kept as exactly one tet face and the tets' volume
//! equal to the enclosed volume (1e-9 relative).

#[path = "tetra_util.rs"]
mod util;

use hexdom::tetra::{fill, TetInput, TetParams};
use util::{check_fill, nearest_size, stored_cavity, tets_on_one_outer_cell_twice};

/// Fills the stored cavity `name`, checks the fill, and returns how many of
/// its tets lie on two faces of one outer cell.
fn fills(name: &str) -> usize {
    // `HEXDOM_LOG=hexdom=debug` shows the rescues' progress and the
    // pockets the carve gets.
    if let Ok(f) = tracing_subscriber::EnvFilter::try_from_env("HEXDOM_LOG") {
        let _ = tracing_subscriber::fmt()
            .with_env_filter(f)
            .with_writer(std::io::stderr)
            .try_init();
    }
    let c = stored_cavity(name);
    let size = nearest_size(&c.points, &c.sizes);
    let input = TetInput::new(&c.points, &c.boundary).with_outer_centres(&c.outer_centres);
    let t0 = std::time::Instant::now();
    let f = fill(&input, &size, &TetParams::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!(
        "{name}: {} boundary triangles, {} tets, {} new points in {:.1} s; fallbacks {:?}; max non-orthogonality {:.1} deg",
        c.boundary.len(),
        f.tets.len(),
        f.new_points.len(),
        t0.elapsed().as_secs_f64(),
        f.stats.fallbacks(),
        f.stats.max_non_orthogonality
    );
    check_fill(&c.points, &c.boundary, &f);
    tets_on_one_outer_cell_twice(&c, &f.tets)
}

/// The ring's advance sticks; the Delaunay resort of the pocket it leaves
/// (two rings of tets out round it) fills that pocket with no tet on two
/// faces of one outer cell. The whole cavity's resort, which it had
/// before, left 19 such tets (cells checkMesh flags as joined twice).
#[test]
fn thin_layer_ring_cavity_fills() {
    let twins = fills("cavity_ring_thin.bin");
    assert_eq!(twins, 0, "{twins} tets on two faces of one outer cell");
}

#[test]
fn thin_layer_slotted_box_cavity_fills() {
    // Its pocket's resort fails and the whole cavity's fills it, with 3
    // tets on two faces of one outer cell (owed by issue 15).
    fills("cavity_slotbox_thin.bin");
}
