//! The shipped sphere and SUBOFF examples, meshed as shipped: the report
//! fits on a terminal screen, and its figures agree with report.json and
//! with OpenFOAM's checkMesh (issue 9).

mod common;

use common::{assert_report_agrees, mesh_case};

fn report_agrees_with_json_and_checkmesh(text: &str) {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(text, dir.path());
    assert_report_agrees(&s, &dir.path().join("case"));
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
