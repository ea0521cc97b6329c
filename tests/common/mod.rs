//! Shared helpers of the end-to-end tests: running a case text through the
//! pipeline into a temporary folder, and OpenFOAM's own checkMesh.
#![allow(dead_code)]

use hexdom::config::LoadedCase;
use hexdom::pipeline::{self, RunOptions, Summary};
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
