//! The shipped sphere and SUBOFF examples, meshed as shipped: the report
//! fits on a terminal screen, and its figures agree with report.json and
//! with OpenFOAM's checkMesh (issue 9).

mod common;

use common::{assert_report_agrees, mesh_case};

fn report_agrees_with_json_and_checkmesh(text: &str) {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(text, dir.path());
    assert_report_agrees(&s, &dir.path().join("case"));
}

#[test]
fn sphere_example_report() {
    report_agrees_with_json_and_checkmesh(include_str!("../examples/sphere.toml"));
}

/// (With near-flat tetrahedra, before the frontal mesher's quality floor,
/// the centroid of such a cell was round-off noise and the skewness there
/// differed from checkMesh's.)
///
/// Issue 6's quality target: max non-orthogonality under 65°, as checkMesh
/// measures it (the tetrahedral mesher judges the cavity's boundary faces
/// against the prisms and octants beyond them).
#[test]
fn suboff_example_report() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(include_str!("../examples/suboff.toml"), dir.path());
    let json = assert_report_agrees(&s, &dir.path().join("case"));
    let non_ortho = json["quality"]["max_non_ortho"].as_f64().unwrap();
    assert!(non_ortho < 65.0, "max non-orthogonality {non_ortho}");
}

/// A CAD-style STL remeshed before layering (issue 8): the blob remeshed
/// to 0.12 meshes end to end, passes checkMesh, and the remesher's figures
/// reach the table and report.json.
#[test]
fn remeshed_blob_end_to_end() {
    let text = r#"
[[geometry]]
file = "/work/shared/geometry/blob.stl.gz"
patch = "blob"

[patches.blob]
type = "wall"
size = 0.12
remesh = true
layers = { count = 3, first_height = 0.01, growth = 1.2 }

[domain]
min = [-3.0, -2.5, -2.5]
max = [3.0, 2.5, 2.5]

[sizing]
max_size = 0.8

[[regions]]
name = "fluid"
point = [-2.8, 0.0, 0.0]
"#;
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(text, dir.path());
    let json = assert_report_agrees(&s, &dir.path().join("case"));
    assert!(s.report.contains("Mesh OK"), "{}", s.report);
    let r = &json["remesh"];
    assert_eq!(r["triangles_in"].as_u64(), Some(3072));
    // The wall the layers grew from is the remeshed surface.
    let blob = s.mesh.patches.iter().find(|p| p.name == "blob").unwrap();
    assert_eq!(r["triangles_out"].as_u64(), Some(blob.size as u64));
    assert!(r["min_angle_deg"].as_f64().unwrap() >= 25.0, "{r}");
    assert!(r["edges_within_target"].as_f64().unwrap() >= 0.95, "{r}");
    assert!(s.report.contains("remeshed: 3072 -> "), "{}", s.report);
}

/// `examples/cube_in_box.toml` as shipped: the solid cube and the fluid
/// round it, layers fanned round the cube's edges (every cube face gets all
/// four), the zones' volumes exact, and checkMesh passes.
#[test]
fn cube_in_box_example() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(include_str!("../examples/cube_in_box.toml"), dir.path());
    let m = &s.mesh;
    let (fc, fa) = hexdom::mesh::quality::face_geometry(m);
    let (_, vols) = hexdom::mesh::quality::cell_geometry(m, &fc, &fa);
    let zone_vol = |name: &str| -> f64 {
        let z = m.cell_zones.iter().find(|z| z.name == name).unwrap();
        z.cells.iter().map(|&c| vols[c as usize]).sum()
    };
    let (solid, fluid) = (0.5f64.powi(3), 4.0 * 2.0 * 2.0 - 0.5f64.powi(3));
    assert!(((zone_vol("solid") - solid) / solid).abs() < 1e-9);
    assert!(((zone_vol("fluid") - fluid) / fluid).abs() < 1e-9);
    let cube = &s.regions[0].layer_reports[0];
    assert_eq!(cube.faces_extruded, cube.faces_requested, "{cube:?}");
    assert_eq!(cube.faces_short_of_layers, 0, "{cube:?}");
    assert_eq!(cube.layers_min, 4, "{cube:?}");
    common::assert_mesh_ok(&dir.path().join("case"), &[]);
}

/// `examples/building.toml` as shipped (issues 8 and 18): the CAD-style
/// building, remeshed to 0.01 with the size capped on its narrow ledge and
/// spire, with five layers, in a wind box whose ground is a little below
/// the building's base. It meshes end to end and checkMesh passes; the
/// ground patch covers the box's whole bottom (the cavity's cap under the
/// base included, with no gap or overlap). Under issue 18's decision the
/// layers thin on features narrower than the stack and the report says by
/// how much: every face short of its stack is on such a feature, and
/// those faces are counted there.
#[test]
fn building_example_end_to_end() {
    let text = include_str!("../examples/building.toml")
        .replace("../../shared/geometry/", "/work/shared/geometry/");
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(&text, dir.path());
    let json = assert_report_agrees(&s, &dir.path().join("case"));
    assert!(s.report.contains("Mesh OK"), "{}", s.report);
    let b = &s.regions[0].layer_reports[0];
    let rem = s.remesh.as_ref().expect("remeshed");
    let thinned: usize = rem
        .narrow_features
        .iter()
        .map(|n| n.layer_faces_thinned)
        .sum();
    let on_narrow: usize = rem.narrow_features.iter().map(|n| n.layer_faces).sum();
    assert!(
        thinned > 0 && thinned <= on_narrow,
        "{thinned} of {on_narrow}"
    );
    assert!(
        b.faces_requested - b.faces_extruded <= thinned,
        "{} faces got no layer, {thinned} thinned on narrow features: {b:?}",
        b.faces_requested - b.faces_extruded
    );
    // Off the narrow features every face keeps layers (above); the faces
    // with none are mostly the spire's structured tip (its rings and fan,
    // 2,450 triangles, bare by the wedge's cap): 89.5% of all faces keep
    // layers (95.6% before the tip was structured, on 22,626 faces).
    assert!(
        b.faces_extruded as f64 >= 0.88 * b.faces_requested as f64,
        "{b:?}"
    );
    assert!(b.cut_by_narrow > 0 && s.report.contains("layers thinned on"));
    let feats = json["remesh"]["narrow_features"].as_array().unwrap();
    assert!(feats
        .iter()
        .any(|f| f["layer_ratio_min"].as_f64().unwrap() < f["layer_ratio_mean"].as_f64().unwrap()));
    // Issue 18 asks for 75° (74.1° with the crown's deep valleys split
    // the other way and the spire's stuck pocket filled by the Delaunay
    // resort alone; 78.4° before, 86.6° before the structured apex; 556
    // faces over 75° before the narrow caps).
    let worst = json["quality"]["max_non_ortho"].as_f64().unwrap();
    assert!(worst <= 75.0, "max non-orthogonality {worst}°");
    let hs = hexdom::mesh::hotspots::hotspots(&s.mesh, &s.quality.metrics, 0);
    let over_70: usize = hs.pairs.iter().map(|p| p.over[3]).sum();
    assert!(over_70 <= 10, "{over_70} faces over 70°: {:?}", hs.pairs);
    // The remeshed wall is what the layers grew from.
    let wall = s
        .mesh
        .patches
        .iter()
        .find(|p| p.name == "building")
        .unwrap();
    assert_eq!(
        json["remesh"]["triangles_out"].as_u64(),
        Some(wall.size as u64)
    );
    let ground = s.mesh.patches.iter().find(|p| p.name == "ground").unwrap();
    let (_, fa) = hexdom::mesh::quality::face_geometry(&s.mesh);
    let down: f64 = (ground.start..ground.start + ground.size)
        .map(|f| -fa[f].z)
        .sum();
    let bottom = (2.0 - -0.7) * (0.8 - -0.5);
    assert!(
        (down - bottom).abs() < 1e-9 * bottom,
        "ground area {down} vs {bottom}"
    );
    assert!(fa[ground.start..ground.start + ground.size]
        .iter()
        .all(|a| a.z < 0.0 && a.x.abs().max(a.y.abs()) <= 1e-12 * a.z.abs()));
}
