//! The `hexdom` command as a user runs it: help, info, example, check.

use std::process::Command;

fn hexdom(args: &[&str], dir: &std::path::Path) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hexdom"))
        .args(args)
        .current_dir(dir)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .expect("the hexdom binary runs");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

#[test]
fn help_lists_the_subcommands() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, text) = hexdom(&["--help"], dir.path());
    assert!(ok, "{text}");
    for sub in ["mesh", "check", "info", "example"] {
        assert!(text.contains(sub), "--help lacks {sub}: {text}");
    }
}

#[test]
fn info_on_the_blob_reports_one_closed_shell_and_its_volume() {
    let dir = tempfile::tempdir().unwrap();
    let blob = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/geometry/blob.stl.gz"
    );
    let blob = if std::path::Path::new(blob).exists() {
        blob.to_string()
    } else {
        "/work/shared/geometry/blob.stl.gz".to_string()
    };
    let (ok, text) = hexdom(&["info", &blob], dir.path());
    assert!(ok, "{text}");
    assert!(text.contains("3072"), "triangle count missing: {text}");
    assert!(text.to_lowercase().contains("closed"), "{text}");
    assert!(text.contains("3.81"), "volume 3.817 missing: {text}");
}

#[test]
fn example_writes_a_case_that_parses_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, text) = hexdom(&["example", "sphere"], dir.path());
    assert!(ok, "{text}");
    let written = std::fs::read_to_string(dir.path().join("sphere.toml")).unwrap();
    hexdom::config::LoadedCase::from_str(&written, &dir.path().join("sphere.toml")).unwrap();
    let (ok, text) = hexdom(&["example", "sphere"], dir.path());
    assert!(!ok && text.contains("exists"), "{text}");
    let (ok, text) = hexdom(&["example", "nonesuch"], dir.path());
    assert!(!ok && text.contains("suboff"), "{text}");
}

#[test]
fn bad_case_file_exits_nonzero_with_the_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("c.toml"),
        "[[geometry]]\nshap = \"sphere\"\n",
    )
    .unwrap();
    let (ok, text) = hexdom(&["mesh", "c.toml"], dir.path());
    assert!(!ok);
    assert!(text.contains("c.toml:2") && text.contains("shap"), "{text}");
}

/// A reader that is gone (`hexdom example | head -0`) is not an error: the
/// command ends quietly instead of panicking on the broken pipe.
#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader); // every write now fails with a broken pipe
    let out = Command::new(env!("CARGO_BIN_EXE_hexdom"))
        .arg("example")
        .current_dir(dir.path())
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .expect("the hexdom binary runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?}: {err}", out.status);
}
