//! `hexdom info` and `hexdom mesh` name a file's patches the same way: an
//! OBJ group `chain%40` is the patch `chain_40` in both (info shows the
//! file's own name beside it), the config takes `[patches.chain_40]`, and
//! the mesh's boundary carries that name.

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

/// A cube of edge 0.5 about the origin as an OBJ of six quads: the top in
/// group `lid`, the rest in group `chain%40`.
fn cube_obj() -> String {
    let mut o = String::new();
    for c in 0..8 {
        let x = if c & 1 == 0 { -0.25 } else { 0.25 };
        let y = if c & 2 == 0 { -0.25 } else { 0.25 };
        let z = if c & 4 == 0 { -0.25 } else { 0.25 };
        o += &format!("v {x} {y} {z}\n");
    }
    // Counter-clockwise seen from outside, 1-based.
    o += "g chain%40\n";
    for q in [
        [1, 5, 7, 3],
        [2, 4, 8, 6],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 3, 4, 2],
    ] {
        o += &format!("f {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    o += "g lid\nf 5 6 8 7\n";
    o
}

fn case(patch_key: &str) -> String {
    format!(
        r#"[[geometry]]
file = "cube.obj"

[patches.{patch_key}]
type = "wall"
size = 0.1
remesh = true

[patches.lid]
type = "wall"
size = 0.1
remesh = true

[domain]
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
default = {{ name = "walls", type = "wall" }}

[sizing]
max_size = 0.4

[[regions]]
name = "fluid"
point = [-0.9, 0.0, 0.0]

[output]
directory = "case"
"#
    )
}

#[test]
fn info_and_mesh_use_the_cleaned_names() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), cube_obj()).unwrap();
    let (ok, info) = hexdom(&["info", "cube.obj"], dir.path());
    assert!(ok, "{info}");
    assert!(
        info.contains("chain_40 (in the file: chain%40): 10 triangles"),
        "{info}"
    );
    assert!(info.contains(" lid: 2 triangles"), "{info}");
    // The shells list the cleaned names too.
    let shell = info
        .lines()
        .find(|l| l.contains("patches:") && l.contains("closed"))
        .unwrap_or_default();
    assert!(shell.contains("chain_40, lid"), "{info}");

    // The raw name is refused by the config's one name rule, and the
    // message gives the cleaned one.
    std::fs::write(dir.path().join("raw.toml"), case("\"chain%40\"")).unwrap();
    let (ok, text) = hexdom(&["mesh", "raw.toml"], dir.path());
    assert!(!ok, "{text}");
    assert!(
        text.contains("patches.chain%40") && text.contains("meshed as `chain_40`"),
        "{text}"
    );

    // The cleaned name meshes (remeshing both patches of the coarse
    // cube), and the boundary carries it.
    std::fs::write(dir.path().join("clean.toml"), case("chain_40")).unwrap();
    let (ok, text) = hexdom(&["mesh", "clean.toml"], dir.path());
    assert!(ok, "{text}");
    let boundary =
        std::fs::read_to_string(dir.path().join("case/constant/polyMesh/boundary")).unwrap();
    assert!(
        boundary.contains("chain_40") && boundary.contains("lid"),
        "{boundary}"
    );
}
