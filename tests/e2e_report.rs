//! End to end: what the user reads — the table, report.json (checked
//! against OpenFOAM's checkMesh on the same mesh) and the warning when
//! layers must be cut back between two spheres almost touching.

mod common;

use common::{assert_report_agrees, mesh_case};

const TWO_SPHERES: &str = r#"
[[geometry]]
shape = "sphere"
center = [-0.6, 0.0, 0.0]
radius = 0.5
patch = "left"

[[geometry]]
shape = "sphere"
center = [0.6, 0.0, 0.0]
radius = 0.5
patch = "right"

[patches.left]
size = 0.1
layers = { count = 10, first_height = 0.01, growth = 1.2, shortfall = "scale" }

[patches.right]
size = 0.1
layers = { count = 10, first_height = 0.01, growth = 1.2, shortfall = "scale" }

[domain]
min = [-2.0, -1.6, -1.6]
max = [2.0, 1.6, 1.6]
default = { name = "far", type = "patch" }

[sizing]
max_size = 0.4

[[regions]]
name = "fluid"
point = [0.0, 1.2, 0.0]
"#;

#[test]
fn cut_back_layers_are_warned_and_report_json_agrees_with_checkmesh() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(TWO_SPHERES, dir.path());
    let case = dir.path().join("case");
    // The 0.2 gap cannot hold two stacks of 0.26 each: cut back, and said.
    let warned: Vec<&str> = s
        .report
        .lines()
        .filter(|l| l.contains("layers cut back"))
        .collect();
    assert!(!warned.is_empty(), "no layer warning in:\n{}", s.report);
    assert!(
        warned
            .iter()
            .any(|l| l.contains("`left`") || l.contains("`right`")),
        "{warned:?}"
    );
    assert!(warned.iter().all(|l| l.contains("faces")), "{warned:?}");
    // The figures agree with checkMesh's whether or not it passes (the
    // narrow gap still gives a few slivers: see the tetra issue).
    let json = assert_report_agrees(&s, &case);
    assert!(case.join("report.png").exists());
    // Memory per stage: every stage has its peak, none above the run's.
    let peak = json["peak_memory_bytes"].as_u64().unwrap();
    let stages = json["stages"].as_array().unwrap();
    assert!(stages.len() >= 9, "{stages:?}");
    for st in stages {
        let p = st["peak_memory_bytes"].as_u64().unwrap();
        assert!(p > 0 && p <= peak, "{st} vs run peak {peak}");
    }
    assert!(s.report.contains("memory: peak"), "{}", s.report);
}

/// A cube given as two triangles a side (edges 0.5 and 0.71) with a wall
/// size of 0.1, kept as given: the report's warnings name the patch, how
/// much coarser it is, and the fix; report.json holds the same line. With
/// `remesh = true` no such warning.
#[test]
fn a_patch_far_coarser_than_its_size_is_warned_in_the_report() {
    let case = |remesh: bool| {
        format!(
            r#"
[[geometry]]
shape = "box"
min = [-0.25, -0.25, -0.25]
max = [0.25, 0.25, 0.25]
size = 0.5
patch = "cube"

[patches.cube]
type = "wall"
size = 0.1
remesh = {remesh}

[domain]
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
default = {{ name = "walls", type = "wall" }}

[sizing]
max_size = 0.4

[[regions]]
name = "fluid"
point = [-0.9, 0.0, 0.0]
"#
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(&case(false), dir.path());
    let warned: Vec<&str> = s
        .report
        .lines()
        .filter(|l| l.contains("is not remeshed"))
        .collect();
    assert_eq!(warned.len(), 1, "{}", s.report);
    assert!(
        warned[0].contains("`cube`") && warned[0].contains("7.1 times its size 0.1"),
        "{warned:?}"
    );
    assert!(
        warned[0].contains("patches.cube.remesh = true"),
        "{warned:?}"
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("case/report.json")).unwrap(),
    )
    .unwrap();
    let in_json = json["warnings"].as_array().unwrap();
    assert!(
        in_json.iter().any(|w| w.as_str() == Some(warned[0])),
        "{in_json:?}"
    );
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(&case(true), dir.path());
    assert!(!s.report.contains("is not remeshed"), "{}", s.report);
}
