//! End to end: what the user reads — the table, report.json (checked
//! against OpenFOAM's checkMesh on the same mesh) and the warning when
//! layers must be cut back between two spheres almost touching.

mod common;

use common::{check_mesh, figure_after, mesh_case};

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
    assert!(
        s.report.lines().count() < 40,
        "report longer than a screen:\n{}",
        s.report
    );

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("report.json")).unwrap()).unwrap();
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
    // The figures agree with checkMesh's whether or not it passes (the
    // narrow gap still gives a few slivers: see the tetra issue).
    let out = check_mesh(&case, &[]);
    assert_eq!(
        out.contains("Mesh OK"),
        json["quality"]["mesh_ok"].as_bool().unwrap(),
        "{out}"
    );
    let cells = figure_after(&out, "cells:").unwrap();
    assert_eq!(json["n_cells"].as_u64().unwrap() as f64, cells);
    let non_ortho = figure_after(&out, "Mesh non-orthogonality Max:").unwrap();
    let mine = json["quality"]["max_non_ortho"].as_f64().unwrap();
    assert!(
        (mine - non_ortho).abs() <= 1e-4 * non_ortho,
        "{mine} vs checkMesh {non_ortho}"
    );
    let skew = figure_after(&out, "Max skewness =").unwrap();
    let mine = json["quality"]["max_skewness"].as_f64().unwrap();
    assert!(
        (mine - skew).abs() <= 1e-4 * skew.max(1.0),
        "{mine} vs checkMesh {skew}"
    );
}
