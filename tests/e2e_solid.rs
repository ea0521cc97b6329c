//! End to end: a solid cube inside a fluid box (conjugate heat transfer).
//! Two regions share the cube's surface: the fluid between the domain box
//! and the cube, with layers on the cube, and the solid inside the cube,
//! meshed too (octree and cavity inside the cube). One mesh with a cell
//! zone per region and a face zone on the interface, and the multi-region
//! layout with `mappedWall` pairs, each region passing checkMesh.

mod common;

use common::{assert_mesh_ok, mesh_case};
use hexdom::mesh::quality::{cell_geometry, face_geometry};
use hexdom::mesh::PolyMesh;
use std::path::Path;

const BOX_MIN: [f64; 3] = [-0.8, -0.7, -0.6];
const BOX_MAX: [f64; 3] = [0.8, 0.7, 0.6];
/// Cube edge and divisions per edge.
const SIDE: f64 = 0.5;
const N: usize = 8;

/// A cube of edge SIDE, N x N squares per face (two triangles each), turned
/// by `angle` about `axis` and moved to `centre`, written as ASCII STL
/// (solid `cube`, normals out). Every point is computed once from its
/// lattice coordinates, so the faces share edges exactly. Returns the file
/// and the cube's volume from its triangles.
fn write_cube(
    dir: &Path,
    centre: [f64; 3],
    axis: [f64; 3],
    angle: f64,
) -> (std::path::PathBuf, f64) {
    let n = {
        let l = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        axis.map(|a| a / l)
    };
    let (s, c) = angle.sin_cos();
    // Rodrigues' rotation matrix.
    let r = [
        [
            c + n[0] * n[0] * (1.0 - c),
            n[0] * n[1] * (1.0 - c) - n[2] * s,
            n[0] * n[2] * (1.0 - c) + n[1] * s,
        ],
        [
            n[1] * n[0] * (1.0 - c) + n[2] * s,
            c + n[1] * n[1] * (1.0 - c),
            n[1] * n[2] * (1.0 - c) - n[0] * s,
        ],
        [
            n[2] * n[0] * (1.0 - c) - n[1] * s,
            n[2] * n[1] * (1.0 - c) + n[0] * s,
            c + n[2] * n[2] * (1.0 - c),
        ],
    ];
    let point = |l: [usize; 3]| -> [f64; 3] {
        let q = l.map(|i| (i as f64 / N as f64 - 0.5) * SIDE);
        let mut p = [0.0; 3];
        for (i, pi) in p.iter_mut().enumerate() {
            *pi = centre[i] + r[i][0] * q[0] + r[i][1] * q[1] + r[i][2] * q[2];
        }
        p
    };
    let mut tris: Vec<[[f64; 3]; 3]> = Vec::new();
    // Face on axis k at lattice coordinate 0 or N; (u, v) the other two axes
    // in right-handed order, so (u, v, k) is right-handed.
    for k in 0..3 {
        let (u, v) = ((k + 1) % 3, (k + 2) % 3);
        for hi in [false, true] {
            for i in 0..N {
                for j in 0..N {
                    let at = |a: usize, b: usize| {
                        let mut l = [0usize; 3];
                        l[k] = if hi { N } else { 0 };
                        l[u] = a;
                        l[v] = b;
                        point(l)
                    };
                    let (p00, p10, p11, p01) =
                        (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                    // Counter-clockwise in (u, v) is outward on the high face.
                    if hi {
                        tris.push([p00, p10, p11]);
                        tris.push([p00, p11, p01]);
                    } else {
                        tris.push([p00, p11, p10]);
                        tris.push([p00, p01, p11]);
                    }
                }
            }
        }
    }
    let mut text = String::from("solid cube\n");
    let mut vol = 0.0;
    for t in &tris {
        let [a, b, c] = t.map(hexdom::geom::DVec3::from_array);
        vol += a.dot(b.cross(c)) / 6.0;
        text += " facet normal 0 0 0\n  outer loop\n";
        for p in t {
            text += &format!("   vertex {:?} {:?} {:?}\n", p[0], p[1], p[2]);
        }
        text += "  endloop\n endfacet\n";
    }
    text += "endsolid cube\n";
    let path = dir.join("cube.stl");
    std::fs::write(&path, text).unwrap();
    (path, vol)
}

fn case_text(stl: &Path, layout: &str) -> String {
    format!(
        r#"
[[geometry]]
file = "{}"

[patches.cube]
type = "wall"
size = {size}
layers = {{ count = 2, first_height = 0.01, growth = 1.2, side = "front" }}

[domain]
min = {BOX_MIN:?}
max = {BOX_MAX:?}
default = {{ name = "box", type = "patch" }}

[sizing]
max_size = 0.2

[[regions]]
name = "fluid"
point = [0.75, 0.65, 0.55]

[[regions]]
name = "solid"
point = [0.0, 0.0, 0.0]
solid = true

[output]
layout = "{layout}"
"#,
        stl.display(),
        size = SIDE / N as f64,
    )
}

fn zone_volumes(m: &PolyMesh) -> Vec<(String, f64)> {
    let (fc, fa) = face_geometry(m);
    let (_, vols) = cell_geometry(m, &fc, &fa);
    m.cell_zones
        .iter()
        .map(|z| {
            (
                z.name.clone(),
                z.cells.iter().map(|&c| vols[c as usize]).sum(),
            )
        })
        .collect()
}

fn box_volume() -> f64 {
    (0..3).map(|k| BOX_MAX[k] - BOX_MIN[k]).product()
}

fn close(a: f64, b: f64) -> bool {
    ((a - b) / b).abs() < 1e-9
}

/// The turned cube: its faces are parallel to no octant face.
fn turned_cube(dir: &Path) -> (std::path::PathBuf, f64) {
    write_cube(dir, [0.02, -0.01, 0.03], [1.0, 2.0, 3.0], 0.5)
}

#[test]
fn cube_in_box_two_zones_conserve_volume() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, v_cube) = turned_cube(dir.path());
    assert!(close(v_cube, SIDE.powi(3)), "{v_cube}");
    let s = mesh_case(&case_text(&stl, "single"), dir.path());
    let m = &s.mesh;
    let vols = zone_volumes(m);
    assert_eq!(vols.len(), 2);
    let (vf, vs) = (vols[0].1, vols[1].1);
    assert_eq!((vols[0].0.as_str(), vols[1].0.as_str()), ("fluid", "solid"));
    assert!(close(vs, v_cube), "solid {vs} vs {v_cube}");
    assert!(
        close(vf, box_volume() - v_cube),
        "fluid {vf} vs {}",
        box_volume() - v_cube
    );
    // The cube is one interface: every triangle an internal face of the
    // face zone, none left in the wall patch.
    let n_tri = 12 * N * N;
    assert_eq!(m.face_zones.len(), 1);
    assert_eq!(m.face_zones[0].faces.len(), n_tri);
    assert!(m.face_zones[0]
        .faces
        .iter()
        .all(|&f| (f as usize) < m.n_internal_faces()));
    assert!(m.patches.iter().all(|p| p.name != "cube" || p.size == 0));
    // Layers on the fluid side only.
    assert!(s.regions[1].layer_reports.is_empty());
    assert_eq!(s.regions[0].layer_reports[0].faces_extruded, n_tri);
}

/// The whole single-layout mesh through checkMesh, and the solid region
/// alone in the regions layout (once failed on flat tetrahedra closing
/// pairs of bare cube triangles of one flat quad).
#[test]
fn cube_in_box_passes_checkmesh_in_both_layouts() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, _) = turned_cube(dir.path());
    mesh_case(&case_text(&stl, "single"), &dir.path().join("single"));
    assert_mesh_ok(&dir.path().join("single/case"), &[]);
    mesh_case(&case_text(&stl, "regions"), &dir.path().join("regions"));
    assert_mesh_ok(&dir.path().join("regions/case"), &["-region", "solid"]);
}

#[test]
fn cube_in_box_as_two_regions_with_mapped_walls() {
    let dir = tempfile::tempdir().unwrap();
    let (stl, v_cube) = turned_cube(dir.path());
    let s = mesh_case(&case_text(&stl, "regions"), dir.path());
    let case = dir.path().join("case");
    let props = std::fs::read_to_string(case.join("constant/regionProperties")).unwrap();
    let listed = |kind: &str, name: &str| {
        props
            .lines()
            .any(|l| l.trim().starts_with(kind) && l.contains(&format!("({name})")))
    };
    assert!(
        listed("fluid", "fluid") && listed("solid", "solid"),
        "{props}"
    );
    for (region, other) in [("fluid", "solid"), ("solid", "fluid")] {
        let boundary =
            std::fs::read_to_string(case.join(format!("constant/{region}/polyMesh/boundary")))
                .unwrap();
        assert!(
            boundary.contains(&format!("{region}_to_{other}")),
            "{boundary}"
        );
        assert!(boundary.contains("mappedWall"), "{boundary}");
        // The solid's flat tetrahedra (see above) fail checkMesh's cell
        // checks; its topology is still checked here, its cells in the
        // ignored test.
        if region == "fluid" {
            assert_mesh_ok(&case, &["-region", region]);
        } else {
            let t = common::check_mesh(&case, &["-region", region]);
            for ok in [
                "Boundary definition OK",
                "Upper triangular ordering OK",
                "Number of regions: 1 (OK)",
            ] {
                assert!(t.contains(ok), "{t}");
            }
        }
    }
    // Each region's own mesh fills its volume.
    let parts = hexdom::mesh::split::split_regions(&s.mesh).unwrap();
    for (name, part) in &parts {
        let (fc, fa) = face_geometry(part);
        let (_, vols) = cell_geometry(part, &fc, &fa);
        let got: f64 = vols.iter().sum();
        let want = if name == "solid" {
            v_cube
        } else {
            box_volume() - v_cube
        };
        assert!(close(got, want), "{name}: {got} vs {want}");
    }
}
