//! End to end: `tetra.merge` (on by default) on the sphere in a box.
//! Merged, the fill's tets become fewer cells (convex polyhedra) over the
//! same triangles: the mesh passes checkMesh, holds the same volume, loses
//! exactly the cells the report says were merged away, and its worst face
//! is no worse than with `merge = false`. With `merge = true` the mesh is
//! the one of a case without the key.

mod common;

use common::{assert_mesh_ok, figure_after, mesh_case, total_volume, SPHERE};
use hexdom::summary::Summary;

fn count(s: &Summary, name: &str) -> Option<usize> {
    s.regions[0]
        .tet_counts
        .iter()
        .find(|(k, _)| k == name)
        .map(|&(_, n)| n)
}

#[test]
fn merged_sphere_has_fewer_cells_same_volume_and_passes_checkmesh() {
    let plain_dir = tempfile::tempdir().unwrap();
    let plain = mesh_case(
        &format!("{SPHERE}\n[tetra]\nmerge = false\n"),
        plain_dir.path(),
    );
    let dir = tempfile::tempdir().unwrap();
    let merged = mesh_case(SPHERE, dir.path());

    let (cells, tets) = (
        count(&merged, "merged_cells"),
        count(&merged, "merged_tets"),
    );
    let (cells, tets) = (cells.unwrap(), tets.unwrap());
    assert!(
        cells > 0 && tets >= 2 * cells,
        "{cells} cells of {tets} tets"
    );
    assert_eq!(count(&plain, "merged_cells"), None);
    // Merging only removes faces between tets: every merged cell of k
    // tets is k - 1 cells fewer; nothing else changes.
    assert_eq!(
        merged.mesh.n_cells + tets - cells,
        plain.mesh.n_cells,
        "cells {} merged vs {} plain",
        merged.mesh.n_cells,
        plain.mesh.n_cells
    );
    let (qm, qp) = (&merged.quality.shapes, &plain.quality.shapes);
    assert_eq!(qm.tet + tets, qp.tet, "{qm:?} vs {qp:?}");
    assert_eq!(qm.polyhedron, qp.polyhedron + cells);
    assert_eq!((qm.hex, qm.prism), (qp.hex, qp.prism));
    assert_eq!(merged.mesh.points.len(), plain.mesh.points.len());

    let (vm, vp) = (total_volume(&merged.mesh), total_volume(&plain.mesh));
    assert!(((vm - vp) / vp).abs() < 1e-12, "volume {vm} vs {vp}");

    let out = assert_mesh_ok(&dir.path().join("case"), &[]);
    assert_eq!(
        figure_after(&out, "cells:").unwrap() as usize,
        merged.mesh.n_cells
    );
    let worst = figure_after(&out, "Mesh non-orthogonality Max:").unwrap();
    let out_plain = assert_mesh_ok(&plain_dir.path().join("case"), &[]);
    let worst_plain = figure_after(&out_plain, "Mesh non-orthogonality Max:").unwrap();
    assert!(worst <= worst_plain + 1e-6, "{worst} vs {worst_plain}");
}

#[test]
fn merge_true_is_the_mesh_without_the_key() {
    let a_dir = tempfile::tempdir().unwrap();
    let a = mesh_case(SPHERE, a_dir.path());
    let b_dir = tempfile::tempdir().unwrap();
    let b = mesh_case(&format!("{SPHERE}\n[tetra]\nmerge = true\n"), b_dir.path());
    assert_eq!(a.mesh.points, b.mesh.points);
    assert_eq!(a.mesh.owner, b.mesh.owner);
    assert_eq!(a.mesh.neighbour, b.mesh.neighbour);
    for f in 0..a.mesh.n_faces() {
        assert_eq!(a.mesh.face(f), b.mesh.face(f));
    }
    for name in ["points", "faces", "owner", "neighbour", "boundary"] {
        let p = |d: &std::path::Path| d.join("case/constant/polyMesh").join(name);
        let (x, y) = (
            std::fs::read(p(a_dir.path())).unwrap(),
            std::fs::read(p(b_dir.path())).unwrap(),
        );
        assert!(x == y, "{name} differs");
    }
}
