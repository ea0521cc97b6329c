//! Shared helpers of the end-to-end tests: running a case text through the
//! pipeline into a temporary folder, and OpenFOAM's own checkMesh.
#![allow(dead_code)]

use hexdom::config::LoadedCase;
use hexdom::pipeline::{self, RunOptions};
use hexdom::summary::Summary;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Meshes the case `text` (paths relative to the repository root) into
/// `dir/case` and returns the summary.
pub fn mesh_case(text: &str, dir: &Path) -> Summary {
    let case_file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/test_case.toml");
    let lc = LoadedCase::from_str(text, &case_file).expect("case parses");
    let opts = RunOptions {
        output_dir: Some(dir.join("case")),
        quiet: true,
        ..Default::default()
    };
    pipeline::run(&lc, &opts).unwrap_or_else(|e| panic!("meshing failed: {e:#}"))
}

/// Runs OpenFOAM's checkMesh in `case` and returns its output. Fails the
/// test (it does not skip) when checkMesh is not installed.
pub fn check_mesh(case: &Path, extra: &[&str]) -> String {
    let out = Command::new("checkMesh")
        .args(extra)
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run OpenFOAM's checkMesh ({e}); install Debian's `openfoam` package (.ci/run does)")
        });
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    text
}

/// Asserts that checkMesh says "Mesh OK" for `case`.
pub fn assert_mesh_ok(case: &Path, extra: &[&str]) -> String {
    let text = check_mesh(case, extra);
    assert!(
        text.contains("Mesh OK"),
        "checkMesh did not say Mesh OK:\n{text}"
    );
    // The figures a report quotes (seen with --nocapture).
    let fig = |k: &str| figure_after(&text, k).unwrap_or(f64::NAN);
    println!(
        "checkMesh: Mesh OK, {} cells, max non-orthogonality {}, max skewness {}",
        fig("cells:"),
        fig("Mesh non-orthogonality Max:"),
        fig("Max skewness =")
    );
    text
}

/// The first number after `key` in checkMesh's output.
pub fn figure_after(text: &str, key: &str) -> Option<f64> {
    let i = text.find(key)? + key.len();
    text[i..]
        .split(|c: char| c.is_whitespace() || c == '=' || c == ':' || c == '(')
        .filter(|s| !s.is_empty())
        .find_map(|s| s.trim_end_matches([',', ')', '.']).parse().ok())
}

/// Asserts that a run's report fits a screen and that its figures (Mesh OK,
/// cells, max non-orthogonality, max skewness) agree with `report.json`
/// and with checkMesh's output on the written case. Returns report.json.
pub fn assert_report_agrees(s: &Summary, case: &Path) -> serde_json::Value {
    assert!(
        s.report.lines().count() < 40,
        "report longer than a screen:\n{}",
        s.report
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("report.json")).unwrap()).unwrap();
    let out = check_mesh(case, &[]);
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
        // The table prints the same figure, as checkMesh formats it.
        let shown = hexdom::mesh::quality::g(mine);
        assert!(
            s.report.contains(&shown),
            "{key} {shown} not in:\n{}",
            s.report
        );
    }
    json
}

/// A coarser version of examples/sphere.toml, quick enough for a test.
pub const SPHERE: &str = r#"
[[geometry]]
shape = "sphere"
radius = 0.5
patch = "sphere"

[patches.sphere]
type = "wall"
size = 0.1
layers = { count = 4, first_height = 0.01, growth = 1.2 }

[domain]
min = [-2.0, -1.6, -1.6]
max = [3.0, 1.6, 1.6]
sides.xmin = { name = "inlet", type = "patch" }
sides.xmax = { name = "outlet", type = "patch" }
default = { name = "sides", type = "symmetry" }

[sizing]
max_size = 0.4

[[regions]]
name = "fluid"
point = [-1.5, 0.0, 0.0]
"#;

/// The sum of the cells' volumes (OpenFOAM's own cell geometry).
pub fn total_volume(mesh: &hexdom::mesh::PolyMesh) -> f64 {
    let (fc, fa) = hexdom::mesh::quality::face_geometry(mesh);
    let (_, vols) = hexdom::mesh::quality::cell_geometry(mesh, &fc, &fa);
    vols.iter().sum()
}
