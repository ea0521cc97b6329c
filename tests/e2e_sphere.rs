//! End to end: the sphere in a box — castellated octree alone, and the full
//! HexDom mesh (layers, octree, cavity tetrahedra) — checked by OpenFOAM's
//! checkMesh and by conservation of volume.

mod common;

use common::{assert_mesh_ok, figure_after, mesh_case, total_volume, SPHERE};

#[test]
fn castellated_sphere_passes_checkmesh() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{SPHERE}\n[octree]\nonly = true\n");
    let s = mesh_case(&text, dir.path());
    let q = &s.quality;
    // Only hexahedra (some with split faces, as polyhedra).
    assert_eq!(q.shapes.prism + q.shapes.tet + q.shapes.pyramid, 0);
    assert!(q.shapes.hex > 0);
    let out = assert_mesh_ok(&dir.path().join("case"), &[]);
    let cells = figure_after(&out, "cells:").unwrap();
    assert_eq!(cells as usize, s.mesh.n_cells);
}

/// Over triangles (`layers.quads = false`): the wall is exactly the
/// triangulated sphere, so the volume is exact to round-off and every wall
/// triangle carries its own prisms (tests/layers_quads.rs covers quads).
#[test]
fn full_sphere_mesh_conserves_volume_and_passes_checkmesh() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(&format!("{SPHERE}\n[layers]\nquads = false\n"), dir.path());
    let q = &s.quality;
    assert!(q.shapes.prism > 0 && q.shapes.tet > 0, "{:?}", q.shapes);
    // Every wall triangle carries the full stack: 4 prisms each.
    let wall = s.mesh.patches.iter().find(|p| p.name == "sphere").unwrap();
    assert_eq!(q.shapes.prism, 4 * wall.size);
    // The cells fill the box minus the (triangulated) sphere exactly.
    let sphere =
        hexdom::surface::shapes::cube_sphere(hexdom::geom::DVec3::ZERO, 0.5, 0.1, "s").unwrap();
    let v_sphere: f64 = (0..sphere.triangles.len())
        .map(|t| {
            let [a, b, c] = sphere.corners(t);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    let v_box = 5.0 * 3.2 * 3.2;
    let v = total_volume(&s.mesh);
    let want = v_box - v_sphere;
    assert!(((v - want) / want).abs() < 1e-9, "volume {v} vs {want}");
    let out = assert_mesh_ok(&dir.path().join("case"), &[]);
    let non_ortho = figure_after(&out, "Mesh non-orthogonality Max:").unwrap();
    // hexdom's own figure agrees with checkMesh's to its printed digits.
    let mine = q.figures.max_non_ortho.unwrap();
    assert!(
        (mine - non_ortho).abs() <= 1e-4 * non_ortho.max(1.0),
        "{mine} vs {non_ortho}"
    );
}

/// Issue 6's quality target: max non-orthogonality under 65° (55° measured).
#[test]
fn full_sphere_mesh_max_non_orthogonality_under_65() {
    let dir = tempfile::tempdir().unwrap();
    mesh_case(SPHERE, dir.path());
    let out = assert_mesh_ok(&dir.path().join("case"), &[]);
    let non_ortho = figure_after(&out, "Mesh non-orthogonality Max:").unwrap();
    assert!(non_ortho < 65.0, "max non-orthogonality {non_ortho}");
}
