//! Bad input never panics and never writes a half case: each mistake gives
//! an error naming what to fix.

use hexdom::config::LoadedCase;
use hexdom::pipeline::{self, RunOptions};
use std::path::Path;

/// Runs `text` as a case in `dir`; returns the error text, asserting that
/// no case directory was written.
fn fails(text: &str, dir: &Path) -> String {
    let out = dir.join("case");
    let r = LoadedCase::from_str(text, &dir.join("bad.toml"))
        .map_err(anyhow::Error::from)
        .and_then(|lc| {
            pipeline::run(
                &lc,
                &RunOptions {
                    output_dir: Some(out.clone()),
                    quiet: true,
                    ..Default::default()
                },
            )
        });
    let e = format!("{:#}", r.expect_err("the case must fail"));
    assert!(!out.exists(), "a case directory was written despite: {e}");
    e
}

const SPHERE: &str = r#"
[[geometry]]
shape = "sphere"
radius = 0.5
size = 0.2
patch = "ball"
[sizing]
max_size = 0.5
"#;

#[test]
fn open_surface_without_domain() {
    let dir = tempfile::tempdir().unwrap();
    // A unit cube without its top: five faces.
    let stl = "solid open\n".to_string()
        + &[
            [[0, 0, 0], [0, 1, 0], [1, 1, 0]],
            [[0, 0, 0], [1, 1, 0], [1, 0, 0]],
            [[0, 0, 0], [1, 0, 0], [1, 0, 1]],
            [[0, 0, 0], [1, 0, 1], [0, 0, 1]],
            [[0, 0, 0], [0, 0, 1], [0, 1, 1]],
            [[0, 0, 0], [0, 1, 1], [0, 1, 0]],
            [[1, 0, 0], [1, 1, 0], [1, 1, 1]],
            [[1, 0, 0], [1, 1, 1], [1, 0, 1]],
            [[0, 1, 0], [0, 1, 1], [1, 1, 1]],
            [[0, 1, 0], [1, 1, 1], [1, 1, 0]],
        ]
        .iter()
        .map(|t| {
            let v: Vec<String> = t
                .iter()
                .map(|p| format!("vertex {} {} {}", p[0], p[1], p[2]))
                .collect();
            format!(
                "facet normal 0 0 0\nouter loop\n{}\nendloop\nendfacet\n",
                v.join("\n")
            )
        })
        .collect::<String>()
        + "endsolid open\n";
    let file = dir.path().join("open.stl");
    std::fs::write(&file, stl).unwrap();
    let text = format!("[[geometry]]\nfile = \"{}\"\n", file.display());
    let e = fails(&text, dir.path());
    assert!(e.contains("open") && e.contains("[domain]"), "{e}");
}

#[test]
fn region_point_outside_every_region() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{SPHERE}\n[[regions]]\nname = \"inside\"\npoint = [3.0, 0.0, 0.0]\n");
    let e = fails(&text, dir.path());
    assert!(
        e.contains("regions[0].point") && e.contains("outside every closed surface"),
        "{e}"
    );
}

#[test]
fn region_point_on_the_surface() {
    let dir = tempfile::tempdir().unwrap();
    // A vertex of the built-in sphere lies exactly on the surface.
    let text = format!("{SPHERE}\n[[regions]]\nname = \"inside\"\npoint = [0.0, 0.0, 0.5]\n");
    let s = hexdom::surface::shapes::cube_sphere(hexdom::geom::DVec3::ZERO, 0.5, 0.2, "b").unwrap();
    let p = s.points[0];
    let text = text.replace(
        "[0.0, 0.0, 0.5]",
        &format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z),
    );
    let e = fails(&text, dir.path());
    assert!(e.contains("lies on the surface"), "{e}");
}

#[test]
fn unknown_patch_name() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{SPHERE}\n[patches.bal]\nsize = 0.1\n");
    let e = fails(&text, dir.path());
    assert!(e.contains("patches.bal") && e.contains("ball"), "{e}");
}

#[test]
fn misspelt_key_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = SPHERE.replace("max_size", "max_sise");
    let e = fails(&text, dir.path());
    assert!(e.contains("bad.toml:8") && e.contains("max_sise"), "{e}");
}

#[test]
fn missing_geometry_file() {
    let dir = tempfile::tempdir().unwrap();
    let e = fails("[[geometry]]\nfile = \"nowhere.stl\"\n", dir.path());
    assert!(e.contains("nowhere.stl"), "{e}");
}
