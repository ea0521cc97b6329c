//! The fill's Delaunay path on stored cavities: the Delaunay
//! tetrahedralization of the cavity's points with its boundary recovered
//! by flips, and what recovery leaves filled by the frontal advance. The
//! result must keep every boundary triangle as exactly one tet face and
//! fill the enclosed volume (1e-9 relative), like every fill.

#[path = "tetra_util.rs"]
mod util;

use hexdom::tetra::{fill, DelaunayUse, TetInput, TetParams};
use util::{check_fill, nearest_size, stored_cavity};

/// The default fill parameters with the Delaunay fill first.
fn delaunay_first() -> TetParams {
    TetParams {
        delaunay: DelaunayUse::First,
        ..TetParams::default()
    }
}

/// Where recovery leaves boundary triangles missing (the flanged ring's
/// cavity: 24; the slotted box's: 2; sharp edges, fans), the
/// Delaunay-first fill hands the cavity to the advance at
/// once: no Delaunay fill is kept or guarded, and the fill is the
/// advance's (as the `Resort` setting gives it) with its worst spots
/// re-filled where better, so never worse than that.
fn handed_to_the_advance(name: &str) {
    let c = stored_cavity(name);
    let size = nearest_size(&c.points, &c.sizes);
    let input = TetInput::new(&c.points, &c.boundary).with_outer_centres(&c.outer_centres);
    let f = fill(&input, &size, &delaunay_first()).unwrap_or_else(|e| panic!("first: {e}"));
    let resort = TetParams {
        delaunay: DelaunayUse::Resort,
        ..TetParams::default()
    };
    let r = fill(&input, &size, &resort).unwrap_or_else(|e| panic!("resort: {e}"));
    eprintln!(
        "{name}: delaunay-first {} tets, {:.2} deg; resort {} tets, {:.2} deg",
        f.tets.len(),
        f.stats.max_non_orthogonality,
        r.tets.len(),
        r.stats.max_non_orthogonality
    );
    assert_eq!(f.stats.delaunay_fills, 0, "{:?}", f.stats.fallbacks());
    assert_eq!(f.stats.delaunay_guarded, 0, "{:?}", f.stats.fallbacks());
    // The advance's fill, its worst spots re-filled only where better.
    assert!(
        f.stats.max_non_orthogonality <= r.stats.max_non_orthogonality,
        "{} > {}",
        f.stats.max_non_orthogonality,
        r.stats.max_non_orthogonality
    );
    check_fill(&c.points, &c.boundary, &f);
}

#[test]
fn flanged_ring_cavity_goes_to_the_advance() {
    handed_to_the_advance("cavity_ring.bin");
}

#[test]
fn slotted_box_cavity_goes_to_the_advance() {
    handed_to_the_advance("cavity_slotbox.bin");
}

/// The Delaunay path triangulates the boundary's own points only: a point
/// of the caller's array that no boundary triangle uses (here one inside
/// the cavity, as the whole mesh's points are handed in by the pipeline)
/// is no corner of any tet, and the tetrahedron cavity stays one tet.
#[test]
fn delaunay_fill_ignores_points_off_the_boundary() {
    use glam::DVec3;
    let points = [
        DVec3::new(0.1, 0.0, 0.0),
        DVec3::new(1.0, 0.05, 0.0),
        DVec3::new(0.0, 1.0, 0.1),
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(0.25, 0.25, 0.25),
    ];
    // Normals into the tet 0-1-2-3 (positively oriented).
    let boundary = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]];
    let input = TetInput::new(&points, &boundary);
    let params = TetParams {
        delaunay: DelaunayUse::First,
        ortho_repair: false,
        ..TetParams::default()
    };
    let f = fill(&input, &|_| 1.0, &params).expect("one tet fills it");
    assert_eq!(f.stats.delaunay_fills, 1);
    assert_eq!(f.tets.len(), 1, "tets {:?}", f.tets);
    assert!(f.tets.iter().flatten().all(|&v| v != 4), "{:?}", f.tets);
    check_fill(&points, &boundary, &f);
}

/// The refill on the half SUBOFF's cavity (stored from
/// examples/suboff_half.toml): after the Delaunay fill, its quality pass
/// and its repair, the faces at the stern's tip (where the layers' fronts
/// close round the axis) stay at 63.6 degrees; the holes round them,
/// filled anew by the advance, bring the worst face under 57 (55.1
/// measured), every boundary face kept.
#[test]
fn suboff_half_stern_holes_are_refilled_by_the_advance() {
    let c = stored_cavity("cavity_suboff_half.bin");
    let size = nearest_size(&c.points, &c.sizes);
    let input = TetInput::new(&c.points, &c.boundary).with_outer_centres(&c.outer_centres);
    let f = fill(&input, &size, &delaunay_first()).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "suboff_half: {} tets, {} holes refilled, {:.2} deg",
        f.tets.len(),
        f.stats.refilled_holes,
        f.stats.max_non_orthogonality
    );
    assert_eq!(f.stats.delaunay_fills, 1, "{:?}", f.stats.fallbacks());
    assert!(f.stats.refilled_holes >= 1);
    assert!(
        f.stats.max_non_orthogonality < 57.0,
        "{}",
        f.stats.max_non_orthogonality
    );
    check_fill(&c.points, &c.boundary, &f);
}

/// The wing's cavity (stored from tests/e2e_wing.rs's trailing edge
/// between the two domain planes): the pocket the Delaunay-first fill
/// leaves round its flat tets was closed by a tet over both halves of a
/// layer cell's split side (mean ratio 0.004), which joins the two cells
/// by two faces and failed checkMesh on its aspect ratio (5,584). No flip
/// takes it apart there, so the guard holds the fill against the
/// advance's: what is returned has no such tet, every boundary face kept.
#[test]
fn wing_fill_never_joins_one_outer_cell_by_two_faces() {
    let c = stored_cavity("cavity_wing_te.bin");
    let size = nearest_size(&c.points, &c.sizes);
    let input = TetInput::new(&c.points, &c.boundary).with_outer_centres(&c.outer_centres);
    for params in [delaunay_first(), TetParams::default()] {
        let f = fill(&input, &size, &params).unwrap_or_else(|e| panic!("{e}"));
        let twins = util::tets_on_one_outer_cell_twice(&c, &f.tets);
        assert_eq!(twins, 0, "{:?}: {:?}", params.delaunay, f.stats.fallbacks());
        check_fill(&c.points, &c.boundary, &f);
    }
}
