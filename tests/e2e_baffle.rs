//! End to end: a zero-thickness plate with free edges inside the fluid box
//! (a baffle: the fluid on both sides of it). Layers grow on both sides or
//! on one; the cavity wraps the plate and the layers' side faces at its free
//! edges. By default the plate becomes internal faces in a face zone; with
//! `baffle = true` two wall patches, `plate` and `plate_slave`.

mod common;

use common::{assert_mesh_ok, figure_after, mesh_case, total_volume};
use hexdom::config::LoadedCase;
use hexdom::mesh::quality::face_geometry;
use hexdom::mesh::PolyMesh;
use std::path::Path;

/// Plate corners: x in [X0, X0 + NX H], y in [Y0, Y0 + NY H], at z = Z. Off
/// the octree's grid planes, so no octant face is flush with the plate.
const X0: f64 = -0.33;
const Y0: f64 = -0.21;
const Z: f64 = 0.013;
const H: f64 = 0.1;
const NX: usize = 6;
const NY: usize = 4;
const BOX_MIN: [f64; 3] = [-0.8, -0.6, -0.5];
const BOX_MAX: [f64; 3] = [0.8, 0.6, 0.5];

/// Writes the plate as ASCII STL (solid `plate`, normals +z) into `dir`:
/// a grid of NX x NY squares, two triangles each. Returns the file and the
/// number of triangles.
fn write_plate(dir: &Path) -> (std::path::PathBuf, usize) {
    write_bent_plate(dir, 0.0)
}

/// The plate bent along the grid line i = NX / 2 (parallel to y): the
/// squares past it rise at `slope` (dz/dx).
fn write_bent_plate(dir: &Path, slope: f64) -> (std::path::PathBuf, usize) {
    let p = |i: usize, j: usize| {
        let rise = i.saturating_sub(NX / 2) as f64 * H * slope;
        [X0 + i as f64 * H, Y0 + j as f64 * H, Z + rise]
    };
    let mut s = String::from("solid plate\n");
    let mut n = 0;
    for i in 0..NX {
        for j in 0..NY {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            for t in [[a, b, c], [a, c, d]] {
                s += " facet normal 0 0 1\n  outer loop\n";
                for v in t {
                    s += &format!("   vertex {:?} {:?} {:?}\n", v[0], v[1], v[2]);
                }
                s += "  endloop\n endfacet\n";
                n += 1;
            }
        }
    }
    s += "endsolid plate\n";
    let path = dir.join("plate.stl");
    std::fs::write(&path, s).unwrap();
    (path, n)
}

fn case_text(stl: &Path, layers: &str, baffle: bool) -> String {
    case_text_layout(stl, layers, baffle, "single")
}

fn case_text_layout(stl: &Path, layers: &str, baffle: bool, layout: &str) -> String {
    format!(
        r#"
[[geometry]]
file = "{}"

[patches.plate]
type = "wall"
size = 0.1
baffle = {baffle}
{layers}

[domain]
min = {BOX_MIN:?}
max = {BOX_MAX:?}
default = {{ name = "box", type = "patch" }}

[sizing]
max_size = 0.2

[[regions]]
name = "fluid"
point = [0.7, 0.5, 0.4]

[output]
layout = "{layout}"
"#,
        stl.display()
    )
}

fn box_volume() -> f64 {
    (0..3).map(|k| BOX_MAX[k] - BOX_MIN[k]).product()
}

fn patch<'a>(m: &'a PolyMesh, name: &str) -> &'a hexdom::mesh::Patch {
    m.patches
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no patch {name}"))
}

/// Sorted vertex coordinates of a face, as a key to compare faces by place.
fn face_key(m: &PolyMesh, f: usize) -> Vec<[u64; 3]> {
    let mut k: Vec<[u64; 3]> = m
        .face(f)
        .iter()
        .map(|&v| m.points[v as usize].to_array().map(f64::to_bits))
        .collect();
    k.sort_unstable();
    k
}

#[test]
fn plate_layered_both_sides_is_a_face_zone() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, n_tri) = write_plate(dir.path());
    let layers = r#"layers = { count = 1, first_height = 0.03, side = "both" }"#;
    let s = mesh_case(&case_text(&stl, layers, false), dir.path());
    let m = &s.mesh;
    // Every plate triangle is one internal face of the zone; the wall patch
    // is left empty.
    let z = m
        .face_zones
        .iter()
        .find(|z| z.name == "plate")
        .expect("face zone plate");
    assert_eq!(z.faces.len(), n_tri);
    assert!(z.faces.iter().all(|&f| (f as usize) < m.n_internal_faces()));
    assert_eq!(patch(m, "plate").size, 0);
    // Both sides were layered: two prisms on each plate triangle.
    assert_eq!(s.regions[0].layer_reports[0].faces_requested, 2 * n_tri);
    let v = total_volume(m);
    assert!(
        ((v - box_volume()) / box_volume()).abs() < 1e-9,
        "{v} vs {}",
        box_volume()
    );
    assert_mesh_ok(&dir.path().join("case"), &[]);
}

#[test]
fn plate_as_master_slave_baffle() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, n_tri) = write_plate(dir.path());
    let layers = r#"layers = { count = 1, first_height = 0.03, side = "both" }"#;
    let s = mesh_case(&case_text(&stl, layers, true), dir.path());
    let m = &s.mesh;
    let (master, slave) = (patch(m, "plate"), patch(m, "plate_slave"));
    assert_eq!(master.size, n_tri);
    assert_eq!(slave.size, n_tri);
    // The two patches cover the same triangles, from opposite sides: the
    // master's cells lie on the +z side (the triangles' front), so its
    // outward normals point down.
    let (_, fa) = face_geometry(m);
    let mut a: Vec<_> = (master.start..master.start + master.size)
        .map(|f| face_key(m, f))
        .collect();
    let mut b: Vec<_> = (slave.start..slave.start + slave.size)
        .map(|f| face_key(m, f))
        .collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
    assert!((master.start..master.start + master.size).all(|f| fa[f].z < 0.0));
    assert!((slave.start..slave.start + slave.size).all(|f| fa[f].z > 0.0));
    assert!(m.face_zones.iter().all(|z| z.name != "plate"));
    let v = total_volume(m);
    assert!(
        ((v - box_volume()) / box_volume()).abs() < 1e-9,
        "{v} vs {}",
        box_volume()
    );
    let text = assert_mesh_ok(&dir.path().join("case"), &[]);
    assert!(text.contains("plate_slave"), "{text}");
}

/// A plate bent by 30 degrees along a line across it: the layers on the
/// two sides meet the bend as a concave and a convex edge. (Once failed
/// on sliver tetrahedra joining a layer-front edge and a parallel octant
/// edge; the frontal mesher's quality floor now keeps them out.)
#[test]
fn bent_plate_layered_both_sides() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, n_tri) = write_bent_plate(dir.path(), 30f64.to_radians().tan());
    let layers = r#"layers = { count = 1, first_height = 0.03, side = "both" }"#;
    let s = mesh_case(&case_text(&stl, layers, false), dir.path());
    let m = &s.mesh;
    let z = m.face_zones.iter().find(|z| z.name == "plate").unwrap();
    assert_eq!(z.faces.len(), n_tri);
    let v = total_volume(m);
    assert!(((v - box_volume()) / box_volume()).abs() < 1e-9);
    assert_mesh_ok(&dir.path().join("case"), &[]);
}

/// The master/slave pair survives the per-region layout (each region's mesh
/// is rebuilt from its cells there).
#[test]
fn master_slave_baffle_in_the_regions_layout() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, n_tri) = write_plate(dir.path());
    let layers = r#"layers = { count = 1, first_height = 0.03, side = "both" }"#;
    mesh_case(&case_text_layout(&stl, layers, true, "regions"), dir.path());
    let case = dir.path().join("case");
    let boundary = std::fs::read_to_string(case.join("constant/fluid/polyMesh/boundary")).unwrap();
    for name in ["plate", "plate_slave"] {
        let at = boundary
            .find(&format!("    {name}\n"))
            .unwrap_or_else(|| panic!("no patch {name} in {boundary}"));
        let rest = &boundary[at..];
        let rest = &rest[rest.find("nFaces").unwrap() + "nFaces".len()..];
        let n: usize = rest[..rest.find(';').unwrap()].trim().parse().unwrap();
        assert_eq!(n, n_tri, "{name}");
    }
    assert_mesh_ok(&case, &["-region", "fluid"]);
}

/// Layers on the front side only, the back side bare. (Once failed on a
/// flat tetrahedron closing two layer-front triangles of one flat quad.)
#[test]
fn plate_layered_on_one_side() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, n_tri) = write_plate(dir.path());
    let layers = r#"layers = { count = 1, first_height = 0.03, side = "front" }"#;
    let s = mesh_case(&case_text(&stl, layers, false), dir.path());
    let m = &s.mesh;
    let z = m.face_zones.iter().find(|z| z.name == "plate").unwrap();
    assert_eq!(z.faces.len(), n_tri);
    assert_eq!(s.regions[0].layer_reports[0].faces_requested, n_tri);
    let v = total_volume(m);
    assert!(((v - box_volume()) / box_volume()).abs() < 1e-9);
    assert_mesh_ok(&dir.path().join("case"), &[]);
}

#[test]
fn bare_baffle_is_refused_with_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, _) = write_plate(dir.path());
    let text = case_text(&stl, "", false);
    let case_file = dir.path().join("case.toml");
    let lc = LoadedCase::from_str(&text, &case_file).expect("case parses");
    let opts = hexdom::pipeline::RunOptions {
        output_dir: Some(dir.path().join("case")),
        quiet: true,
        ..Default::default()
    };
    let e = format!("{:#}", hexdom::pipeline::run(&lc, &opts).unwrap_err());
    assert!(e.contains("no layers on either side"), "{e}");
    assert!(e.contains("patches.plate.layers"), "{e}");
    assert!(!dir.path().join("case").exists());
}

#[test]
fn baffle_on_a_symmetry_patch_is_a_config_error() {
    let text = r#"
[[geometry]]
shape = "sphere"
radius = 0.5
patch = "s"

[patches.s]
type = "symmetry"
baffle = true
"#;
    let e = LoadedCase::from_str(text, Path::new("x.toml"))
        .expect_err("refused")
        .to_string();
    assert!(e.contains("patches.s.baffle"), "{e}");
}

/// A plate of `nx` x `ny` squares `h` wide from (x0, y0), seen from +z,
/// two triangles each, at z = Z + slope y, written as `plate.stl` in `dir`;
/// returns the file and the triangle count. (See [`write_grid_plate_xy`]
/// for rectangles.)
fn write_grid_plate(
    dir: &Path,
    at: (f64, f64, f64),
    n: (usize, usize),
    h: f64,
) -> (std::path::PathBuf, usize) {
    write_grid_plate_xy(dir, at, n, (h, h))
}

/// As [`write_grid_plate`], with rectangles `hx` by `hy`.
fn write_grid_plate_xy(
    dir: &Path,
    (x0, y0, slope): (f64, f64, f64),
    (nx, ny): (usize, usize),
    (hx, hy): (f64, f64),
) -> (std::path::PathBuf, usize) {
    let mut stl = String::from("solid plate\n");
    let p = |i: usize, j: usize| {
        let y = y0 + j as f64 * hy;
        [x0 + i as f64 * hx, y, Z + slope * y]
    };
    for i in 0..nx {
        for j in 0..ny {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            for t in [[a, b, c], [a, c, d]] {
                stl += " facet normal 0 0 1\n  outer loop\n";
                for v in t {
                    stl += &format!("   vertex {:?} {:?} {:?}\n", v[0], v[1], v[2]);
                }
                stl += "  endloop\n endfacet\n";
            }
        }
    }
    stl += "endsolid plate\n";
    let path = dir.join("plate.stl");
    std::fs::write(&path, stl).unwrap();
    (path, 2 * nx * ny)
}

/// A channel 3 x 1 x 1 (x from -1, y and z from -0.5) with the plate in
/// it, surface size `h`, five layers of first height 0.002 on both sides.
fn channel_case(stl: &Path, h: f64) -> String {
    format!(
        r#"
[[geometry]]
file = "{}"

[patches.plate]
type = "wall"
size = {h}
layers = {{ count = 5, first_height = 0.002, growth = 1.2, side = "both" }}

[domain]
min = [-1.0, -0.5, -0.5]
max = [2.0, 0.5, 0.5]
sides.xmin = {{ name = "inlet", type = "patch" }}
sides.xmax = {{ name = "outlet", type = "patch" }}
default = {{ name = "walls", type = "wall" }}

[sizing]
max_size = 0.2

[[regions]]
name = "fluid"
point = [1.5, 0.4, 0.4]
"#,
        stl.display()
    )
}

/// Meshes the channel case with the plate, checks every face layered in
/// full, Mesh OK with no face over 70 degrees or skewness 4, and the
/// channel's volume; returns checkMesh's output.
fn assert_channel_plate_meshes(dir: &Path, stl: &Path, n_tri: usize, h: f64) -> String {
    let s = mesh_case(&channel_case(stl, h), dir);
    let r = &s.regions[0].layer_reports[0];
    println!("{r}");
    assert_eq!(r.faces_requested, 2 * n_tri);
    assert_eq!(r.faces_extruded, 2 * n_tri, "{r}");
    assert_eq!(r.layers_min, 5, "{r}");
    let out = assert_mesh_ok(&dir.join("case"), &[]);
    let ortho = figure_after(&out, "Mesh non-orthogonality Max:").unwrap();
    let skew = figure_after(&out, "Max skewness =").unwrap();
    assert!(ortho < 70.0, "non-orthogonality {ortho}:\n{out}");
    assert!(skew < 4.0, "skewness {skew}:\n{out}");
    let v = total_volume(&s.mesh);
    assert!(((v - 3.0) / 3.0).abs() < 1e-9, "volume {v}");
    let inside =
        |p: &glam::DVec3| (-1.0..=2.0).contains(&p.x) && p.y.abs() <= 0.5 && p.z.abs() <= 0.5;
    assert!(s.mesh.points.iter().all(inside), "a point left the channel");
    println!("{} cells", s.mesh.n_cells);
    out
}

/// Issue 16's baffle class: a plate in a channel, five thin layers on both
/// sides (first height 1/25 of the surface size). The layers wrap round
/// the free edges (a half-turn fan), so the two sides' fronts never meet
/// in a flat strip of slivers: every face layered in full, the cavity
/// passes its own check (no close points, no crossings) and checkMesh has
/// no face over 70 degrees or skewness 4.
#[test]
fn plate_with_thin_layers_in_a_channel_wraps_its_free_edges() {
    let dir = tempfile::tempdir().unwrap();
    let h = 0.05;
    let (stl, n_tri) = write_grid_plate(dir.path(), (X0, Y0, 0.0), (12, 8), h);
    assert_channel_plate_meshes(dir.path(), &stl, n_tri, h);
}

/// The plate across the channel: its edges y = -0.5 and y = 0.5 lie on the
/// channel's side walls, its two free edges (x = -0.33 and x = 0.27) run
/// from wall to wall. Those folds end on the walls, their fans' last arcs
/// slid on them (once both sides' stacks ended in flat side faces there
/// and the fill ran for over ten minutes). Every face layered in full,
/// Mesh OK, and no point of the mesh leaves the channel, in seconds.
#[test]
fn plate_across_a_channel_folds_up_to_its_walls() {
    let dir = tempfile::tempdir().unwrap();
    let h = 0.05;
    let (stl, n_tri) = write_grid_plate(dir.path(), (X0, -0.5, 0.0), (12, 20), h);
    let t = std::time::Instant::now();
    assert_channel_plate_meshes(dir.path(), &stl, n_tri, h);
    println!(
        "plate across the channel in {:.1} s",
        t.elapsed().as_secs_f64()
    );
}

/// The plate from the inlet plane across the channel: three edges on the
/// domain's sides (the corners on two planes at once), one free edge in
/// the flow, folded up to the side walls.
#[test]
fn plate_from_the_inlet_across_a_channel_folds_its_one_free_edge() {
    let dir = tempfile::tempdir().unwrap();
    let h = 0.05;
    let (stl, n_tri) = write_grid_plate(dir.path(), (-1.0, -0.5, 0.0), (20, 20), h);
    assert_channel_plate_meshes(dir.path(), &stl, n_tri, h);
}

/// The plate across the channel tilted 15 degrees about x: its folds meet
/// the side walls obliquely, so their fans' last arcs are turned into the
/// walls' planes.
#[test]
fn tilted_plate_across_a_channel_folds_up_to_its_walls() {
    let dir = tempfile::tempdir().unwrap();
    let h = 0.05;
    let slope = 15f64.to_radians().tan();
    let (stl, n_tri) = write_grid_plate(dir.path(), (X0, -0.5, slope), (12, 20), h);
    assert_channel_plate_meshes(dir.path(), &stl, n_tri, h);
}

/// The tilted plate across the channel as one row of rectangles 0.1 by
/// 1.0 (a coarse CAD plate, not remeshed): its folds run the whole width
/// in one edge, so the fans round them are strips 1.0 long and 0.02 wide.
/// The cavity passes its own check (and TetGen's `-d` check; TetGen `-pY` fills it
/// without Steiner points, 857 tets in 0.2 s), but the fill ends stuck
/// with 352 open faces after about 230 s on a loaded machine, the Delaunay
/// resort failing too: its recovery leaves the 32 long triangles (0.1 by
/// 1.04, the plate's fronts and the fan strips) missing, every edge 1.04
/// long among them, and flips from the segments' ends do not recover
/// those either. Owed by the fill (face recovery by re-tetrahedralizing
/// the tets a missing triangle cuts, as TetGen does). The run warns that
/// the plate is 10 times coarser than its size.
#[test]
#[ignore = "issue 15: the fill ends stuck (352 open faces) after ~230 s on this valid cavity; the Delaunay resort does not close it either"]
fn coarse_tilted_plate_across_a_channel() {
    let dir = tempfile::tempdir().unwrap();
    let slope = 15f64.to_radians().tan();
    let (stl, n_tri) = write_grid_plate_xy(dir.path(), (X0, -0.5, slope), (6, 1), (0.1, 1.0));
    assert_channel_plate_meshes(dir.path(), &stl, n_tri, 0.1);
}

/// The same coarse plate with `remesh = true`, as the warning says:
/// remeshed to its size it meshes in seconds, every face layered in full,
/// Mesh OK, the channel's volume kept.
#[test]
fn coarse_tilted_plate_remeshed_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let slope = 15f64.to_radians().tan();
    let (stl, _) = write_grid_plate_xy(dir.path(), (X0, -0.5, slope), (6, 1), (0.1, 1.0));
    let case = channel_case(&stl, 0.1).replace("size = 0.1\n", "size = 0.1\nremesh = true\n");
    assert!(case.contains("remesh = true"));
    let s = mesh_case(&case, dir.path());
    let r = &s.regions[0].layer_reports[0];
    println!("{r}");
    assert!(r.faces_requested > 2 * 2 * 12, "not remeshed: {r}");
    assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
    assert_eq!(r.layers_min, 5, "{r}");
    assert_mesh_ok(&dir.path().join("case"), &[]);
    let v = total_volume(&s.mesh);
    assert!(((v - 3.0) / 3.0).abs() < 1e-9, "volume {v}");
}
