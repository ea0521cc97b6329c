//! Surfaces as users have them: inward normals, triangles flipped here and
//! there, back-to-back duplicate pairs, bodies that intersect, open bodies
//! in a box, and each error's reason said once.

mod common;

use common::mesh_case;
use hexdom::geom::DVec3;
use hexdom::mesh::quality::{cell_geometry, face_geometry};
use hexdom::surface::read::write_stl_ascii;
use hexdom::surface::shapes::icosphere;
use hexdom::surface::Surface;
use std::path::Path;
use std::process::Command;

fn sphere() -> Surface {
    icosphere(DVec3::ZERO, 0.5, 0.2, "ball").unwrap()
}

/// A sphere (read from `stl`) with two layers in a box, coarse.
fn sphere_case(stl: &Path) -> String {
    format!(
        r#"
[[geometry]]
file = "{}"

[patches.ball]
size = 0.2
layers = {{ count = 2, first_height = 0.03, growth = 1.2 }}

[domain]
min = [-1.5, -1.5, -1.5]
max = [1.5, 1.5, 1.5]

[sizing]
max_size = 0.5

[[regions]]
name = "fluid"
point = [-1.2, -1.1, -1.3]
"#,
        stl.display()
    )
}

fn cells_and_volume(s: &hexdom::summary::Summary) -> (usize, f64, usize) {
    let m = &s.mesh;
    let (fc, fa) = face_geometry(m);
    let (_, vols) = cell_geometry(m, &fc, &fa);
    let prisms: usize = s
        .regions
        .iter()
        .flat_map(|r| &r.layer_reports)
        .map(|l| l.faces_extruded)
        .sum();
    (m.n_cells, vols.iter().sum(), prisms)
}

/// `hexdom mesh case.toml` in `dir`: (exit code, stderr).
fn hexdom_mesh(dir: &Path, case: &str) -> (i32, String) {
    std::fs::write(dir.join("case.toml"), case).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hexdom"))
        .args(["mesh", "case.toml"])
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Issue 17, item 2: a sphere whose normals all point in, and one with a
/// few triangles flipped, mesh exactly as the outward one: same cells, same
/// volume, the same layers.
#[test]
fn inward_and_partly_flipped_bodies_mesh_as_the_outward_one() {
    let dir = tempfile::tempdir().unwrap();
    let good = sphere();
    let mut inward = good.clone();
    for t in &mut inward.triangles {
        t.swap(1, 2);
    }
    let mut patchy = good.clone();
    for t in patchy.triangles.iter_mut().step_by(7) {
        t.swap(1, 2);
    }
    let mut results = Vec::new();
    for (name, s) in [("good", &good), ("inward", &inward), ("patchy", &patchy)] {
        let stl = dir.path().join(format!("{name}.stl"));
        write_stl_ascii(s, &stl).unwrap();
        let sub = dir.path().join(name);
        std::fs::create_dir_all(&sub).unwrap();
        results.push(cells_and_volume(&mesh_case(&sphere_case(&stl), &sub)));
    }
    let (n, v, prisms) = results[0];
    assert!(
        prisms == good.triangles.len(),
        "outward sphere: {prisms} faces layered"
    );
    let box_minus_ball = 27.0 - hexdom::surface::topology::Topology::build(&good).shells[0].volume;
    assert!(
        ((v - box_minus_ball) / box_minus_ball).abs() < 1e-9,
        "{v} vs {box_minus_ball}"
    );
    for r in &results[1..] {
        assert_eq!(r.0, n, "cell counts differ: {results:?}");
        assert_eq!(r.2, prisms, "layered faces differ: {results:?}");
        assert!(((r.1 - v) / v).abs() < 1e-12, "volumes differ: {results:?}");
    }
}

/// Item 2, the other half: an open sheet whose triangles disagree cannot be
/// oriented for the user: refused with how many and where.
#[test]
fn inconsistent_open_sheet_is_refused_with_count_and_place() {
    let dir = tempfile::tempdir().unwrap();
    // A square plate of 8 triangles in the box, two of them flipped.
    let mut s = Surface {
        patch_names: vec!["plate".into()],
        ..Default::default()
    };
    let p = |i: usize, j: usize| DVec3::new(i as f64 * 0.25, j as f64 * 0.25, 0.1);
    for i in 0..3 {
        for j in 0..3 {
            s.points.push(p(i, j));
        }
    }
    let id = |i: usize, j: usize| (3 * i + j) as u32;
    for i in 0..2 {
        for j in 0..2 {
            s.triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            s.triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    s.triangles[3].swap(1, 2);
    s.triangles[6].swap(1, 2);
    s.patch = vec![0; s.triangles.len()];
    write_stl_ascii(&s, &dir.path().join("plate.stl")).unwrap();
    let case = r#"
[[geometry]]
file = "plate.stl"
[patches.plate]
size = 0.25
layers = { count = 1, first_height = 0.02, side = "both" }
[domain]
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
[[regions]]
name = "fluid"
point = [-0.9, -0.9, -0.9]
"#;
    let (code, err) = hexdom_mesh(dir.path(), case);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("patch `plate`: 2 of the 8 triangles")
            && err.contains("triangle 3 at (0.000000, 0.250000, 0.100000)"),
        "{err}"
    );
    assert!(!dir.path().join("hexdom_case").exists());
}

/// Item 3: back-to-back duplicate pairs on a closed body are removed with a
/// warning saying how many and where, and the body meshes.
#[test]
fn back_to_back_pairs_are_removed_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = sphere();
    for t in [0, 5] {
        let [a, b, c] = s.triangles[t];
        s.triangles.push([a, c, b]);
        s.patch.push(s.patch[t]);
    }
    let [a, b, c] = s.corners(0);
    let at = (a + b + c) / 3.0;
    write_stl_ascii(&s, &dir.path().join("ball.stl")).unwrap();
    let case = sphere_case(Path::new("ball.stl")) + "\n[output]\ndirectory = \"out\"\n";
    let (code, err) = hexdom_mesh(dir.path(), &case);
    assert_eq!(code, 0, "{err}");
    let want = format!(
        "removed 2 back-to-back duplicate triangle pairs (the same triangle twice, opposite normals) at ({:.6}, {:.6}, {:.6})",
        at.x, at.y, at.z
    );
    assert!(err.contains(&want), "no `{want}` in:\n{err}");
    assert!(dir.path().join("out/constant/polyMesh/faces").exists());
}

/// Item 4: two closed spheres that cut each other are refused before
/// meshing, naming both patches and a point on both spheres.
#[test]
fn intersecting_bodies_are_refused_with_patches_and_a_point() {
    let dir = tempfile::tempdir().unwrap();
    let case = r#"
[[geometry]]
shape = "sphere"
radius = 0.5
patch = "ballA"
[[geometry]]
shape = "sphere"
radius = 0.5
center = [0.6, 0.0, 0.0]
patch = "ballB"
[sizing]
default_size = 0.15
[domain]
min = [-2.0, -2.0, -2.0]
max = [3.0, 2.0, 2.0]
[[regions]]
name = "fluid"
point = [-1.5, 0.0, 0.0]
"#;
    let (code, err) = hexdom_mesh(dir.path(), case);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("patches `ballA` and `ballB` intersect"),
        "{err}"
    );
    let i = err.find(" near (").expect("a point") + 7;
    let xyz: Vec<f64> = err[i..]
        .split(')')
        .next()
        .unwrap()
        .split(", ")
        .map(|v| v.parse().unwrap())
        .collect();
    let p = DVec3::new(xyz[0], xyz[1], xyz[2]);
    // On both (faceted) spheres: within a facet's sag of radius 0.5.
    let sag = 0.5 * 0.15 * 0.15;
    for c in [DVec3::ZERO, DVec3::new(0.6, 0.0, 0.0)] {
        let r = (p - c).length();
        assert!(r <= 0.5 + 1e-9 && r > 0.5 - sag, "{p} at {r} from {c}");
    }
    assert!(!dir.path().join("hexdom_case").exists());
}

/// Item 4, open bodies: a sphere with a hole inside the box is meshed as a
/// baffle, with a warning naming its patch.
#[test]
fn open_body_in_the_box_is_a_warning_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = sphere();
    s.triangles.pop();
    s.patch.pop();
    write_stl_ascii(&s, &dir.path().join("ball.stl")).unwrap();
    let case = sphere_case(Path::new("ball.stl"))
        .replace("growth = 1.2", "growth = 1.2, side = \"both\"")
        + "\n[output]\ndirectory = \"out\"\n";
    let (_, err) = hexdom_mesh(dir.path(), &case);
    assert!(
        err.contains("patch `ball` is an open surface (3 open edges inside the domain box"),
        "{err}"
    );
    assert!(err.contains("patches.ball.baffle = true"), "{err}");
}

/// Item 5: a reason is said once, though the error wraps its source.
#[test]
fn each_reason_is_said_once() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = hexdom_mesh(dir.path(), &sphere_case(Path::new("missing.stl")));
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert!(err.contains("missing.stl: cannot read"), "{err}");
}

/// Item 2 for a sheet closed by the box: a dome on the ground given with
/// its normals pointing into it is turned to face the fluid (the meshed
/// region beside it) and meshes as the outward one.
#[test]
fn inward_dome_on_the_ground_meshes_as_the_outward_one() {
    let dir = tempfile::tempdir().unwrap();
    let ball = icosphere(DVec3::ZERO, 0.5, 0.2, "dome").unwrap();
    let lo = DVec3::new(-1.5, -1.2, 0.0);
    let hi = DVec3::new(1.5, 1.2, 1.2);
    let good = hexdom::surface::clip::clip_to_box(&ball, lo, hi)
        .unwrap()
        .surface;
    let mut inward = good.clone();
    for t in &mut inward.triangles {
        t.swap(1, 2);
    }
    let mut results = Vec::new();
    for (name, s) in [("good", &good), ("inward", &inward)] {
        let stl = dir.path().join(format!("{name}.stl"));
        write_stl_ascii(s, &stl).unwrap();
        let case = format!(
            r#"
[[geometry]]
file = "{}"
[patches.dome]
size = 0.2
layers = {{ count = 2, first_height = 0.03, growth = 1.2 }}
[domain]
min = [-1.5, -1.2, 0.0]
max = [1.5, 1.2, 1.2]
sides.zmin = {{ name = "ground", type = "symmetryPlane" }}
[sizing]
max_size = 0.5
[[regions]]
name = "fluid"
point = [-1.2, -1.1, 0.9]
"#,
            stl.display()
        );
        let sub = dir.path().join(name);
        std::fs::create_dir_all(&sub).unwrap();
        results.push(cells_and_volume(&mesh_case(&case, &sub)));
    }
    assert_eq!(results[0].2, good.triangles.len(), "{results:?}");
    assert_eq!(results[0].0, results[1].0, "{results:?}");
    assert_eq!(results[0].2, results[1].2, "{results:?}");
    assert!(
        ((results[0].1 - results[1].1) / results[0].1).abs() < 1e-12,
        "{results:?}"
    );
}
