//! End to end, issue 16's "hub closed by a box side": a cylinder whose end
//! lies beyond the domain's xmin side, so the box side cuts it and closes
//! it (a propeller hub on a wall). The layers run into the wall at right
//! angles and slide on it; the cavity is capped on the wall round the
//! front. The cavity is checked in full before the fill (no crossing, no
//! near-coincident points); the mesh has every layer, the exact volume,
//! and passes checkMesh.

mod common;

use common::{assert_mesh_ok, mesh_case};
use hexdom::geom::DVec3;
use hexdom::mesh::quality::{cell_geometry, face_geometry};

const HUB: &str = r#"
[[geometry]]
shape = "cylinder"
p0 = [-0.5, 0.0, 0.0]
p1 = [0.6, 0.0, 0.0]
radius = 0.15
patch = "hub"

[patches.hub]
type = "wall"
size = 0.04
layers = { count = 5, first_height = 0.001, growth = 1.2 }

[domain]
min = [0.0, -0.6, -0.6]
max = [1.5, 0.6, 0.6]
sides.xmin = { name = "back", type = "wall" }
default = { name = "sides", type = "patch" }

[sizing]
max_size = 0.2

[[regions]]
name = "fluid"
point = [1.4, 0.5, 0.5]
"#;

#[test]
fn hub_closed_by_a_box_side() {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(HUB, dir.path());
    let m = &s.mesh;
    // Every hub face keeps its five layers at full thickness, right up to
    // the wall (fans wrap the free end's rim).
    let r = &s.regions[0].layer_reports[0];
    assert_eq!(r.name, "hub");
    assert_eq!(r.faces_extruded, r.faces_requested, "{}", s.report);
    assert_eq!(r.layers_min, 5, "{}", s.report);
    assert!(r.thickness_min > 0.99 * r.thickness_requested, "{r:?}");
    // The back wall lies on x = 0.
    let back = m.patches.iter().find(|p| p.name == "back").unwrap();
    for f in back.start..back.start + back.size {
        for &v in m.face(f) {
            assert_eq!(m.points[v as usize].x, 0.0, "back face {f} leaves the wall");
        }
    }
    // Volume: the box minus the part of the (faceted) cylinder inside it.
    let cyl = hexdom::surface::shapes::cylinder(
        DVec3::new(-0.5, 0.0, 0.0),
        DVec3::new(0.6, 0.0, 0.0),
        0.15,
        0.04,
        "hub",
    )
    .unwrap();
    let clipped = hexdom::surface::clip::clip_to_box(
        &cyl,
        DVec3::new(0.0, -0.6, -0.6),
        DVec3::new(1.5, 0.6, 0.6),
    )
    .unwrap()
    .surface;
    let v_hub: f64 = (0..clipped.triangles.len())
        .map(|t| {
            let [a, b, c] = clipped.corners(t);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    // The clipped surface is open on the wall: its signed sum measures the
    // cone from the origin, and the origin lies on the wall, so the cap adds
    // nothing.
    let want = 1.5 * 1.2 * 1.2 - v_hub;
    let (fc, fa) = face_geometry(m);
    let (_, vols) = cell_geometry(m, &fc, &fa);
    let v: f64 = vols.iter().sum();
    assert!(((v - want) / want).abs() < 1e-9, "volume {v} vs {want}");
    assert!(s.report.contains("Mesh OK"), "{}", s.report);
    assert_mesh_ok(&dir.path().join("case"), &[]);
}
