//! End to end: two regions sharing a surface (a sphere inside an ellipsoid,
//! the HexDom paper's Fig. 1), both meshed, conformal across the sphere;
//! one mesh with a cell zone per region, and the multi-region layout.

mod common;

use common::{assert_mesh_ok, mesh_case};
use hexdom::mesh::quality::{cell_geometry, face_geometry};

const FIG1: &str = r#"
[[geometry]]
shape = "ellipsoid"
semi_axes = [2.0, 1.0, 1.0]
patch = "ellipsoid"

[[geometry]]
shape = "sphere"
radius = 0.5
patch = "sphere"

[patches.ellipsoid]
size = 0.2

[patches.sphere]
size = 0.1
layers = { count = 3, first_height = 0.01, growth = 1.2 }

[sizing]
max_size = 0.4

[[regions]]
name = "outer"
point = [1.5, 0.0, 0.0]

[[regions]]
name = "inner"
point = [0.0, 0.0, 0.0]
"#;

fn signed_volume(s: &hexdom::surface::Surface) -> f64 {
    (0..s.triangles.len())
        .map(|t| {
            let [a, b, c] = s.corners(t);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// Asserts that the zones `outer` and `inner` of `m` hold the volumes
/// between the ellipsoid (semi-axes `semi`, built at `ell_size`) and the
/// sphere (radius 0.5, built at `sph_size`), and inside the sphere (1e-9).
fn assert_zone_volumes(m: &hexdom::mesh::PolyMesh, semi: [f64; 3], ell_size: f64, sph_size: f64) {
    let (fc, fa) = face_geometry(m);
    let (_, vols) = cell_geometry(m, &fc, &fa);
    let zone_vol = |name: &str| -> f64 {
        let z = m.cell_zones.iter().find(|z| z.name == name).unwrap();
        z.cells.iter().map(|&c| vols[c as usize]).sum()
    };
    let o = hexdom::geom::DVec3::ZERO;
    let semi = hexdom::geom::DVec3::from_array(semi);
    let ell = hexdom::surface::shapes::ellipsoid(o, semi, ell_size, "e").unwrap();
    let sph = hexdom::surface::shapes::cube_sphere(o, 0.5, sph_size, "s").unwrap();
    let (ve, vs) = (signed_volume(&ell), signed_volume(&sph));
    let (vo, vi) = (zone_vol("outer"), zone_vol("inner"));
    assert!(((vi - vs) / vs).abs() < 1e-9, "inner {vi} vs {vs}");
    assert!(
        ((vo - (ve - vs)) / (ve - vs)).abs() < 1e-9,
        "outer {vo} vs {}",
        ve - vs
    );
}

#[test]
fn sphere_in_ellipsoid_two_zones_conserve_volume() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(FIG1, dir.path());
    let m = &s.mesh;
    assert_eq!(m.cell_zones.len(), 2);
    // The sphere is an interface: internal faces in a face zone, no patch.
    assert!(m.patches.iter().all(|p| p.name != "sphere" || p.size == 0));
    assert_eq!(m.face_zones.len(), 1);
    assert_zone_volumes(m, [2.0, 1.0, 1.0], 0.2, 0.1);
    assert_mesh_ok(&dir.path().join("case"), &[]);
}

#[test]
fn multi_region_layout_passes_checkmesh_all_regions() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{FIG1}\n[output]\nlayout = \"regions\"\n");
    mesh_case(&text, dir.path());
    let case = dir.path().join("case");
    assert!(case.join("constant/regionProperties").exists());
    assert!(case.join("constant/outer/polyMesh/faces").exists());
    // OpenFOAM v1912's checkMesh has no -allRegions: check each region.
    for region in ["outer", "inner"] {
        assert_mesh_ok(&case, &["-region", region]);
    }
}

/// Issue 7's case as shipped: `examples/sphere_in_ellipsoid.toml` meshes
/// both regions into one mesh with two cell zones whose volumes are the
/// regions' enclosed volumes (1e-9), and checkMesh says Mesh OK.
#[test]
fn shipped_sphere_in_ellipsoid_example_passes_checkmesh() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(
        include_str!("../examples/sphere_in_ellipsoid.toml"),
        dir.path(),
    );
    let m = &s.mesh;
    assert_eq!(m.cell_zones.len(), 2);
    assert_zone_volumes(m, [4.0, 2.0, 2.0], 0.25, 0.05);
    assert_mesh_ok(&dir.path().join("case"), &[]);
}

/// The non-orthogonality of the interface's faces (the one face zone), in
/// degrees, sorted.
fn interface_angles(m: &hexdom::mesh::PolyMesh) -> Vec<f64> {
    let metrics = hexdom::mesh::quality::Metrics::compute(m);
    let mut deg: Vec<f64> = m.face_zones[0]
        .faces
        .iter()
        .map(|&f| {
            metrics.ortho[f as usize]
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        })
        .collect();
    deg.sort_by(f64::total_cmp);
    deg
}

/// Merging the fill's tets into polyhedra (on by default) leaves the tets
/// on a wall between two meshed regions as they are, on both sides: each
/// region's merge cannot see the other's cells, so the interface's faces
/// are exactly those of the unmerged mesh, while elsewhere cells merge.
#[test]
fn merging_keeps_the_interface_faces_as_the_fill_made_them() {
    let a_dir = tempfile::tempdir().unwrap();
    let merged = mesh_case(FIG1, a_dir.path());
    let b_dir = tempfile::tempdir().unwrap();
    let plain = mesh_case(&format!("{FIG1}\n[tetra]\nmerge = false\n"), b_dir.path());
    assert!(
        merged.mesh.n_cells < plain.mesh.n_cells,
        "{} merged vs {} plain cells",
        merged.mesh.n_cells,
        plain.mesh.n_cells
    );
    let (am, ap) = (
        interface_angles(&merged.mesh),
        interface_angles(&plain.mesh),
    );
    assert_eq!(am.len(), ap.len());
    for (x, y) in am.iter().zip(&ap) {
        assert!(
            (x - y).abs() < 1e-9,
            "interface face {x} merged vs {y} plain"
        );
    }
    assert_mesh_ok(&a_dir.path().join("case"), &[]);
}
