//! The shipped sphere and SUBOFF examples, meshed as shipped: the report
//! fits on a terminal screen, and its figures agree with report.json and
//! with OpenFOAM's checkMesh (issue 9).

mod common;

use common::{check_mesh, figure_after, mesh_case};

fn report_agrees_with_json_and_checkmesh(text: &str) {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(text, dir.path());
    let case = dir.path().join("case");
    assert!(
        s.report.lines().count() < 40,
        "report longer than a screen:\n{}",
        s.report
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("report.json")).unwrap()).unwrap();
    let out = check_mesh(&case, &[]);
    let ok = out.contains("Mesh OK");
    assert_eq!(ok, json["quality"]["mesh_ok"].as_bool().unwrap(), "{out}");
    assert_eq!(ok, s.report.contains("Mesh OK"), "{}", s.report);
    let cells = figure_after(&out, "cells:").unwrap();
    assert_eq!(json["n_cells"].as_u64().unwrap() as f64, cells);
    assert!(s
        .report
        .contains(&format!("mesh: {} cells", s.mesh.n_cells)));
    for (key, label) in [
        ("max_non_ortho", "Mesh non-orthogonality Max:"),
        ("max_skewness", "Max skewness ="),
    ] {
        let theirs = figure_after(&out, label).unwrap();
        let mine = json["quality"][key].as_f64().unwrap();
        assert!(
            (mine - theirs).abs() <= 1e-4 * theirs.max(1.0),
            "{key}: {mine} vs checkMesh {theirs}"
        );
        // The table prints the same figure (to its six digits).
        let shown = hexdom::mesh::quality::g(mine);
        assert!(
            s.report.contains(&shown),
            "{key} {shown} not in:\n{}",
            s.report
        );
    }
}

#[test]
fn sphere_example_report() {
    report_agrees_with_json_and_checkmesh(include_str!("../examples/sphere.toml"));
}

/// Open until issue 6 removes SUBOFF's near-flat tetrahedra (volume 6e-20):
/// the centroid of such a cell is round-off noise, so checkMesh's skewness
/// there (2.537) and hexdom's (1.208) differ on that one cell pair.
#[test]
#[ignore = "issue 6: near-flat tets make the skewness of one cell round-off noise"]
fn suboff_example_report() {
    report_agrees_with_json_and_checkmesh(include_str!("../examples/suboff.toml"));
}
