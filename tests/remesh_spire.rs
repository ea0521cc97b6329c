//! A spire like the building's (issue 18): a hexagonal plinth whose top
//! steps in to a needle, a hexagonal pyramid of half-angle about 2° with
//! six sharp ridges meeting at its apex, remeshed with the feature-size cap
//! and layered. Its faces between two ridges are narrower than the size for
//! most of its height, so the size grades down toward their width, the
//! layers thin and stop short of the apex, and the tetrahedra meet the
//! bare wall there. The apex is structured (`surface::remesh::apex`):
//! rings no more than three times longer than their faces are wide, then
//! a fan; before that, the remesher's rings there were up to 30 times
//! longer than wide and the tetrahedra over both halves of one ring quad
//! met at up to 86.5°, with one face of skewness 5.1.

mod common;

use glam::DVec3;
use hexdom::surface::read::write_stl_ascii;
use hexdom::surface::Surface;

/// The plinth (radius `big`, height `h`) with the needle (base radius
/// `small`, height `spire`) on it, outward, as one closed surface.
fn spire_body(big: f64, h: f64, small: f64, spire: f64) -> Surface {
    let n = 6u32;
    let ring = |r: f64, z: f64| -> Vec<DVec3> {
        (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                DVec3::new(r * a.cos(), r * a.sin(), z)
            })
            .collect()
    };
    let mut points = ring(big, 0.0); // 0..6: bottom rim
    points.extend(ring(big, h)); // 6..12: top rim
    points.extend(ring(small, h)); // 12..18: the needle's foot
    points.push(DVec3::new(0.0, 0.0, 0.0)); // 18: bottom centre
    points.push(DVec3::new(0.0, 0.0, h + spire)); // 19: apex
    let mut triangles = Vec::new();
    for k in 0..n {
        let j = (k + 1) % n;
        // Bottom (facing down), side, top annulus, needle.
        triangles.push([18, j, k]);
        triangles.push([k, j, n + j]);
        triangles.push([k, n + j, n + k]);
        triangles.push([n + k, n + j, 2 * n + j]);
        triangles.push([n + k, 2 * n + j, 2 * n + k]);
        triangles.push([2 * n + k, 2 * n + j, 19]);
    }
    Surface {
        patch: vec![0; triangles.len()],
        points,
        triangles,
        patch_names: vec!["body".into()],
    }
}

/// Meshes the spire case into `dir/case`.
fn mesh_spire(dir: &std::path::Path) -> hexdom::summary::Summary {
    let stl = dir.join("spire.stl");
    write_stl_ascii(&spire_body(0.05, 0.04, 0.004, 0.12), &stl).unwrap();
    let text = format!(
        r#"
[[geometry]]
file = "{}"
patch = "body"

[patches.body]
type = "wall"
size = 0.01
remesh = true
layers = {{ count = 4, first_height = 0.001, growth = 1.2 }}

[domain]
min = [-0.2, -0.2, -0.1]
max = [0.3, 0.2, 0.3]
default = {{ name = "far", type = "patch" }}

[sizing]
max_size = 0.08
feature_size = true

[[regions]]
name = "air"
point = [-0.15, 0.0, 0.2]
"#,
        stl.display()
    );
    common::mesh_case(&text, dir)
}

/// The needle meshes end to end with every cell of positive volume and
/// no inverted face pyramid; it is found as a wedge narrower than the size
/// at its apex, every triangle under 25° is on a narrow feature, and the
/// layers thin on it (counted there).
#[test]
fn a_needle_spire_meshes_with_valid_cells() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_spire(dir.path());
    let q = &s.quality;
    assert_eq!(
        (q.figures.n_pyramid_errors, q.figures.n_zero_volume),
        (0, 0)
    );
    let rem = s.remesh.as_ref().expect("remeshed");
    let apex = DVec3::new(0.0, 0.0, 0.16);
    let wedge = rem
        .narrow_features
        .iter()
        .find(|n| n.kind == "wedge" && DVec3::from_array(n.at).distance(apex) < 0.02)
        .unwrap_or_else(|| panic!("no wedge at the apex: {rem}"));
    assert!(
        wedge.width_min < 0.01 && wedge.layer_faces_thinned > 0,
        "{wedge:?}"
    );
    assert!(wedge.layer_ratio_min < 1.0, "{wedge:?}");
    assert_eq!(rem.triangles_under_25_off_narrow, 0, "{rem}");
    assert_eq!(rem.apexes, 1, "{rem}");
    let hs = hexdom::mesh::hotspots::hotspots(&s.mesh, &s.quality.metrics, 8);
    println!(
        "needle: {} cells, max non-orthogonality {:.2}°, worst {:?}",
        s.mesh.n_cells,
        s.quality.figures.max_non_ortho.unwrap_or(f64::NAN),
        hs.worst.first()
    );
}

/// Issue 18: Mesh OK, and within 75° at the foot and the apex too (the
/// worst faces left are at the plinth's convex rims, about 74.7°).
#[test]
fn a_needle_spire_meshes_within_75_degrees() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_spire(dir.path());
    let check = common::assert_mesh_ok(&dir.path().join("case"), &[]);
    let hs = hexdom::mesh::hotspots::hotspots(&s.mesh, &s.quality.metrics, 8);
    let max = s.quality.figures.max_non_ortho.expect("internal faces");
    assert!(max <= 75.0, "max non-orthogonality {max:.2}°: {hs:?}");
    let max = common::figure_after(&check, "Mesh non-orthogonality Max:").unwrap();
    assert!(max <= 75.0, "checkMesh: {max}°");
}
