//! End to end on CAD-like parts (sharp convex and concave edges,
//! through-holes, chamfers): a flanged ring with four bolt holes and a box
//! with a through-slot and a groove, each meshed with the default layer
//! settings (fans at sharp convex edges on, wall quads on: hexahedral
//! columns on the flat faces, prisms at the fans) and with a first layer of
//! 1e-3 of the wall size. The cavity fill must close every cavity: the run
//! succeeds, conserves the volume, and passes checkMesh (with the thin
//! first layer, all but its aspect-ratio check: see
//! `assert_valid_but_for_aspect`). Hexahedral columns beside the fans
//! failed checkMesh on the ring (a face of skewness 5.0); the layers now
//! keep prisms there (`layers::quads::kept_faces`). Both stacks' last
//! layers are thinner than `QuadParams::min_top_ratio` of the size, so
//! only the smaller squares of the default stack become hexahedra.

mod cad_parts;
mod common;

use cad_parts::Part;
use common::{assert_mesh_ok, check_mesh, figure_after, mesh_case};
use hexdom::layers::QuadParams;
use hexdom::mesh::quality::{cell_geometry, face_geometry};
use std::path::Path;

const SIZE: f64 = 0.1;
/// The layers' growth ratio (three layers).
const GROWTH: f64 = 1.2;

fn case_text(stl: &Path, name: &str, first_height: f64, lo: [f64; 3], hi: [f64; 3]) -> String {
    format!(
        r#"
[[geometry]]
file = "{}"

[patches.{name}]
type = "wall"
size = {SIZE}
layers = {{ count = 3, first_height = {first_height}, growth = {GROWTH} }}

[domain]
min = {lo:?}
max = {hi:?}
default = {{ name = "box", type = "patch" }}

[sizing]
max_size = 0.4

[[regions]]
name = "fluid"
point = [{}, {}, {}]
"#,
        stl.display(),
        lo[0] + 0.05,
        lo[1] + 0.05,
        lo[2] + 0.05,
    )
}

/// Mesh `part` in the box `[lo, hi]` and check the result.
fn mesh_part(part: &Part, name: &str, first_height: f64, lo: [f64; 3], hi: [f64; 3]) {
    assert!(part.is_closed_and_oriented(), "{name}: generated surface");
    let v_part = part.volume();
    assert!(v_part > 0.0);
    let dir = tempfile::tempdir().unwrap();
    let stl = part.write_stl(dir.path(), name);
    let t0 = std::time::Instant::now();
    let s = mesh_case(&case_text(&stl, name, first_height, lo, hi), dir.path());
    eprintln!(
        "{name} (first height {first_height}): {} cells in {:.1} s; {}",
        s.mesh.n_cells,
        t0.elapsed().as_secs_f64(),
        s.regions
            .iter()
            .flat_map(|r| r.lines.iter())
            .filter(|l| l.contains("tetra"))
            .cloned()
            .collect::<Vec<_>>()
            .join("; ")
    );
    let (fc, fa) = face_geometry(&s.mesh);
    let (_, vols) = cell_geometry(&s.mesh, &fc, &fa);
    let total: f64 = vols.iter().sum();
    let want = (0..3).map(|k| hi[k] - lo[k]).product::<f64>() - v_part;
    assert!(
        ((total - want) / want).abs() < 1e-9,
        "{name}: volume {total} vs {want}"
    );
    assert!(s.quality.shapes.tet > 0, "{name}: no tetrahedra");
    // The default quads are in use: the flat faces off the sharp edges carry
    // hexahedral columns, whose bottoms are the wall's quad faces, where
    // the last layer is at least `QuadParams::min_top_ratio` of the top's
    // mean edge: with the default stack (a last layer of 0.144 of the
    // size) on some squares (measured 369 on the ring, 43 on the box),
    // with the thin one (0.00144) under pyramids.
    let m = &s.mesh;
    let wall = m.patches.iter().find(|p| p.name == name).unwrap();
    let wall_quads = (wall.start..wall.start + wall.size)
        .filter(|&f| m.face(f).len() == 4)
        .count();
    let last = first_height * GROWTH * GROWTH;
    assert!(last < QuadParams::default().min_top_ratio * SIZE);
    if first_height >= 1e-2 * SIZE {
        assert!(wall_quads > 0, "{name}: no wall quads");
        assert_mesh_ok(&dir.path().join("case"), &[]);
    } else {
        // Under the thin last layer the quads' hexahedra carry pyramids
        // (`layers.pyramids`): one per wall quad, none split.
        let pyramids = s.quality.shapes.pyramid;
        assert_eq!(wall_quads, pyramids, "{name}: wall quads without a pyramid");
        assert_valid_but_for_aspect(&dir.path().join("case"), name);
    }
}

/// With a first layer of 1e-3 of the wall size the layer cells themselves
/// are 1000 long to one high, OpenFOAM's aspect-ratio limit: checkMesh may
/// fail that check, and no other (non-orthogonality under 90 degrees,
/// skewness, face pyramids and volumes all OK).
fn assert_valid_but_for_aspect(case: &Path, name: &str) {
    let out = check_mesh(case, &[]);
    let failed: Vec<&str> = out
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("***"))
        .collect();
    assert!(
        failed.iter().all(|l| l.contains("aspect ratio")),
        "{name}: checkMesh fails more than the aspect ratio:\n{out}"
    );
    assert!(
        out.contains("Mesh OK") || out.contains("Failed 1 mesh checks"),
        "{name}: checkMesh:\n{out}"
    );
    println!(
        "{name}: checkMesh fails only {:?}; max non-orthogonality {:?}, max skewness {:?}",
        failed,
        figure_after(&out, "Mesh non-orthogonality Max:"),
        figure_after(&out, "Max skewness =")
    );
}

const RING_LO: [f64; 3] = [-1.5, -1.5, -0.5];
const RING_HI: [f64; 3] = [1.5, 1.5, 1.1];
const BOX_LO: [f64; 3] = [-0.5, -0.5, -0.4];
const BOX_HI: [f64; 3] = [1.7, 1.3, 0.8];

#[test]
fn flanged_ring_with_bolt_holes_fills() {
    mesh_part(&cad_parts::flanged_ring(), "ring", 0.01, RING_LO, RING_HI);
}

#[test]
fn flanged_ring_with_thin_first_layer_fills() {
    mesh_part(
        &cad_parts::flanged_ring(),
        "ring",
        1e-3 * SIZE,
        RING_LO,
        RING_HI,
    );
}

#[test]
fn slotted_box_fills() {
    mesh_part(&cad_parts::slotted_box(), "slotbox", 0.01, BOX_LO, BOX_HI);
}

#[test]
fn slotted_box_with_thin_first_layer_fills() {
    mesh_part(
        &cad_parts::slotted_box(),
        "slotbox",
        1e-3 * SIZE,
        BOX_LO,
        BOX_HI,
    );
}
