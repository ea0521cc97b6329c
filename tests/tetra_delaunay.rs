//! The fill's Delaunay path on stored cavities: the Delaunay
//! tetrahedralization of the cavity's points with its boundary recovered
//! by flips, and what recovery leaves filled by the frontal advance. The
//! result must keep every boundary triangle as exactly one tet face and
//! fill the enclosed volume (1e-9 relative), like every fill.

#[path = "tetra_util.rs"]
mod util;

use hexdom::tetra::{fill, DelaunayUse, TetInput, TetParams};
use util::{check_fill, nearest_size, stored_cavity};

fn fills_by_delaunay(name: &str) {
    let c = stored_cavity(name);
    let size = nearest_size(&c.points, &c.sizes);
    let input = TetInput::new(&c.points, &c.boundary).with_outer_centres(&c.outer_centres);
    let params = TetParams {
        delaunay: DelaunayUse::First,
        ..TetParams::default()
    };
    let f = fill(&input, &size, &params).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!(
        "{name}: {} boundary triangles, {} tets, {} new points; fallbacks {:?}; max non-orthogonality {:.1} deg",
        c.boundary.len(),
        f.tets.len(),
        f.new_points.len(),
        f.stats.fallbacks(),
        f.stats.max_non_orthogonality
    );
    assert_eq!(
        f.stats.delaunay_fills, 1,
        "{name}: the Delaunay path was not taken"
    );
    check_fill(&c.points, &c.boundary, &f);
}

#[test]
fn flanged_ring_cavity_fills_by_delaunay_and_recovery() {
    fills_by_delaunay("cavity_ring.bin");
}

#[test]
fn slotted_box_cavity_fills_by_delaunay_and_recovery() {
    fills_by_delaunay("cavity_slotbox.bin");
}
