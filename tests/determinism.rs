//! The mesh does not depend on how many threads made it: the same case
//! meshed on one thread and on four gives the same polyMesh and VTU, byte
//! for byte (regions, cavity shells and stage loops all run in parallel,
//! and are merged in a fixed order).

use std::path::Path;
use std::process::Command;

/// Two regions meshed in parallel, layers on the inner body, a domain box
/// around nothing: every parallel stage has more than one piece of work.
const CASE: &str = r#"
[[geometry]]
shape = "ellipsoid"
center = [0.0, 0.0, 0.0]
semi_axes = [2.0, 1.2, 1.2]
patch = "outer_wall"

[[geometry]]
shape = "sphere"
center = [0.0, 0.0, 0.0]
radius = 0.5
patch = "sphere"

[patches.outer_wall]
type = "wall"
size = 0.3

[patches.sphere]
type = "wall"
size = 0.12
layers = { count = 3, first_height = 0.01, growth = 1.2, side = "front" }

[sizing]
max_size = 0.5

[[regions]]
name = "outer"
point = [1.5, 0.0, 0.0]

[[regions]]
name = "inner"
point = [0.0, 0.0, 0.0]

[output]
directory = "case"
formats = ["openfoam", "vtu"]
"#;

fn mesh_with_threads(dir: &Path, threads: &str) -> std::path::PathBuf {
    let out = dir.join(format!("case_{threads}"));
    let run = Command::new(env!("CARGO_BIN_EXE_hexdom"))
        .args(["-q", "mesh", "case.toml", "-o"])
        .arg(&out)
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("the hexdom binary runs");
    assert!(
        run.status.success(),
        "{threads} threads: {}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    out
}

#[test]
fn one_thread_and_four_give_the_same_bytes() {
    same_bytes(CASE);
}

/// The binary polyMesh too (its lists written as raw bytes).
#[test]
fn one_thread_and_four_give_the_same_binary_bytes() {
    same_bytes(&format!("{CASE}binary = true\n"));
}

fn same_bytes(case: &str) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("case.toml"), case).unwrap();
    let one = mesh_with_threads(dir.path(), "1");
    let four = mesh_with_threads(dir.path(), "4");
    let mut compared = 0;
    for f in [
        "points",
        "faces",
        "owner",
        "neighbour",
        "boundary",
        "cellZones",
    ] {
        let a = one.join("constant/polyMesh").join(f);
        let b = four.join("constant/polyMesh").join(f);
        if !a.exists() && !b.exists() {
            continue;
        }
        let (a, b) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert!(!a.is_empty());
        assert!(
            a == b,
            "constant/polyMesh/{f} differs between 1 and 4 threads"
        );
        compared += 1;
    }
    assert!(compared >= 5, "only {compared} polyMesh files compared");
    let (a, b) = (
        std::fs::read(one.join("mesh.vtu")).unwrap(),
        std::fs::read(four.join("mesh.vtu")).unwrap(),
    );
    assert!(a == b, "mesh.vtu differs between 1 and 4 threads");
    // Both regions were meshed: the cell zones name them.
    let zones = std::fs::read_to_string(one.join("constant/polyMesh/cellZones")).unwrap();
    assert!(
        zones.contains("outer") && zones.contains("inner"),
        "{zones}"
    );
}
