//! End to end: a body cut by a plane of the domain box (a sphere cut at the
//! ground plane z = 0, a symmetry plane): the surface is clipped, the layers
//! slide on the plane, the cavity is capped there, and the plane's patch is
//! flat, closed against the body and conformal.

mod common;

use common::{assert_mesh_ok, mesh_case};
use hexdom::geom::DVec3;
use hexdom::mesh::quality::{cell_geometry, face_geometry};

const HEMI: &str = r#"
[[geometry]]
shape = "sphere"
radius = 0.5
patch = "dome"

[patches.dome]
type = "wall"
size = 0.1
layers = { count = 4, first_height = 0.01, growth = 1.2 }

[domain]
min = [-2.0, -1.6, 0.0]
max = [3.0, 1.6, 1.6]
sides.xmin = { name = "inlet", type = "patch" }
sides.xmax = { name = "outlet", type = "patch" }
sides.zmin = { name = "ground", type = "symmetryPlane" }
default = { name = "sides", type = "symmetry" }

[sizing]
max_size = 0.4

[[regions]]
name = "fluid"
point = [-1.5, 0.0, 0.5]
"#;

/// Every layered face got all `count` layers (by the layer report: with
/// wall quads the cell shapes no longer count the faces).
fn assert_full_layers(s: &hexdom::summary::Summary, count: u32) {
    let reps: Vec<_> = s.regions.iter().flat_map(|r| &r.layer_reports).collect();
    assert!(!reps.is_empty());
    for r in reps {
        assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
        assert_eq!(r.layers_min, count, "{r}");
    }
}

/// Text of `case` with the wall quads on or off.
fn with_quads(case: &str, quads: bool) -> String {
    format!("{case}\n[layers]\nquads = {quads}\n")
}

/// Relative volume tolerance: round-off over triangles; over quads the
/// wall as OpenFOAM sees it (each quad fanned from its centre) departs from
/// the pair's two triangles by a fraction of the quad's warp, which on these
/// coarse spheres (15° folds at most) comes to a few 1e-5 of the volume.
fn volume_tolerance(quads: bool) -> f64 {
    if quads {
        1e-4
    } else {
        1e-9
    }
}

#[test]
fn hemisphere_on_a_symmetry_plane() {
    hemisphere(false);
}

#[test]
fn hemisphere_on_a_symmetry_plane_over_quads() {
    hemisphere(true);
}

fn hemisphere(quads: bool) {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(&with_quads(HEMI, quads), dir.path());
    let m = &s.mesh;
    let dome = m.patches.iter().find(|p| p.name == "dome").unwrap();
    let ground = m.patches.iter().find(|p| p.name == "ground").unwrap();
    // Full layers on every dome face (a triangle or a quad), right up to
    // the plane.
    assert!(dome.size > 0);
    assert_full_layers(&s, 4);
    // The ground patch lies exactly on z = 0.
    for f in ground.start..ground.start + ground.size {
        for &v in m.face(f) {
            assert_eq!(
                m.points[v as usize].z, 0.0,
                "ground face {f} leaves the plane"
            );
        }
    }
    // Volume: the box minus the dome closed by the plane.
    let sphere = hexdom::surface::shapes::cube_sphere(DVec3::ZERO, 0.5, 0.1, "dome").unwrap();
    let clipped = hexdom::surface::clip::clip_to_box(
        &sphere,
        DVec3::new(-2.0, -1.6, 0.0),
        DVec3::new(3.0, 1.6, 1.6),
    )
    .unwrap()
    .surface;
    let v_dome: f64 = (0..clipped.triangles.len())
        .map(|t| {
            let [a, b, c] = clipped.corners(t);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    let want = 5.0 * 3.2 * 1.6 - v_dome;
    let (fc, fa) = face_geometry(m);
    let (_, vols) = cell_geometry(m, &fc, &fa);
    let v: f64 = vols.iter().sum();
    assert!(
        ((v - want) / want).abs() < volume_tolerance(quads),
        "volume {v} vs {want}"
    );
    // checkMesh: a symmetryPlane that is not planar is a fatal error there.
    assert_mesh_ok(&dir.path().join("case"), &[]);
}

/// Issue 7: a closed hull crossing a box plane (SUBOFF cut at its centre
/// plane y = 0, the usual half-body RANS set-up): clipped there, full layers
/// up to the plane, the plane's patch flat, the volume that of the box minus
/// the half hull, and checkMesh passes. Coarser than
/// `examples/suboff_half.toml` so it runs in seconds.
const HALF_SUBOFF: &str = r#"
[[geometry]]
shape = "suboff"
patch = "hull"

[patches.hull]
type = "wall"
size = 0.08
layers = { count = 5, first_height = 1e-3, growth = 1.3 }

[domain]
min = [-4.4, 0.0, -1.6]
max = [8.7, 1.6, 1.6]
sides.xmin = { name = "inlet", type = "patch" }
sides.xmax = { name = "outlet", type = "patch" }
sides.ymin = { name = "centreplane", type = "symmetryPlane" }
default = { name = "farfield", type = "patch" }

[sizing]
max_size = 0.8

[[regions]]
name = "fluid"
point = [-4.0, 0.5, 0.0]
"#;

#[test]
fn half_suboff_on_its_centre_plane() {
    half_suboff(false);
}

#[test]
fn half_suboff_on_its_centre_plane_over_quads() {
    half_suboff(true);
}

fn half_suboff(quads: bool) {
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(&with_quads(HALF_SUBOFF, quads), dir.path());
    let m = &s.mesh;
    let hull = m.patches.iter().find(|p| p.name == "hull").unwrap();
    let plane = m.patches.iter().find(|p| p.name == "centreplane").unwrap();
    // Every hull face carries all five layers, up to the plane.
    assert_full_layers(&s, 5);
    for f in plane.start..plane.start + plane.size {
        for &v in m.face(f) {
            assert_eq!(m.points[v as usize].y, 0.0, "plane face {f} leaves y = 0");
        }
    }
    // Hull faces touching the plane exist (the layers reach it).
    let on_plane = (hull.start..hull.start + hull.size)
        .filter(|&f| m.face(f).iter().any(|&v| m.points[v as usize].y == 0.0))
        .count();
    assert!(on_plane > 0, "no hull face reaches the centre plane");
    // Volume: the box minus the half hull (the clipped hull closed by the
    // plane; the plane's own triangles add nothing to the divergence sum
    // because their points have y = 0 and the sum below is over y-moments).
    let hull_surface = hexdom::surface::shapes::suboff(0.08, "hull").unwrap();
    let half = hexdom::surface::clip::clip_to_box(
        &hull_surface,
        DVec3::new(-4.4, 0.0, -1.6),
        DVec3::new(8.7, 1.6, 1.6),
    )
    .unwrap()
    .surface;
    // Volume of the open half hull closed by y = 0: the flux of (0, y, 0)
    // through its triangles (zero through the plane itself).
    let v_half: f64 = (0..half.triangles.len())
        .map(|t| {
            let [a, b, c] = half.corners(t);
            let n = (b - a).cross(c - a) / 2.0;
            n.y * (a.y + b.y + c.y) / 3.0
        })
        .sum();
    let want = 13.1 * 1.6 * 3.2 - v_half;
    let (fc, fa) = face_geometry(m);
    let (_, vols) = cell_geometry(m, &fc, &fa);
    let v: f64 = vols.iter().sum();
    assert!(
        ((v - want) / want).abs() < volume_tolerance(quads),
        "volume {v} vs {want}"
    );
    assert_mesh_ok(&dir.path().join("case"), &[]);
}
