//! Surfaces as users build them for conjugate heat transfer: a domain box
//! split into layers by open interface sheets whose every open edge lies on
//! a box plane, with a heater block sitting on an interface. The box closes
//! the sheets: five regions, written in the multi-region layout.

mod common;

use common::{assert_mesh_ok, mesh_case};
use hexdom::geom::DVec3;
use hexdom::mesh::quality::{cell_geometry, face_geometry};
use hexdom::surface::Surface;

const H: f64 = 0.25;

/// Appends the rectangle `p[axis] = value`, `(p[u], p[v])` in `lo..hi`
/// (u, v the axes after `axis`, cyclically), as a grid of `H` squares cut
/// into triangles, normal along `+axis` when `up`, else `-axis`.
fn rect(
    s: &mut Surface,
    patch: &str,
    axis: usize,
    value: f64,
    lo: [f64; 2],
    hi: [f64; 2],
    up: bool,
) {
    let pid = match s.patch_names.iter().position(|n| n == patch) {
        Some(i) => i as u32,
        None => {
            s.patch_names.push(patch.into());
            (s.patch_names.len() - 1) as u32
        }
    };
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let nu = ((hi[0] - lo[0]) / H).round() as usize;
    let nv = ((hi[1] - lo[1]) / H).round() as usize;
    let mut point = |i: usize, j: usize| -> u32 {
        let mut p = DVec3::ZERO;
        p[axis] = value;
        p[u] = lo[0] + i as f64 * H;
        p[v] = lo[1] + j as f64 * H;
        s.points.push(p);
        (s.points.len() - 1) as u32
    };
    let mut tris = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (
                point(i, j),
                point(i + 1, j),
                point(i + 1, j + 1),
                point(i, j + 1),
            );
            if up {
                tris.extend([[a, b, c], [a, c, d]]);
            } else {
                tris.extend([[a, c, b], [a, d, c]]);
            }
        }
    }
    s.patch.extend(std::iter::repeat_n(pid, tris.len()));
    s.triangles.extend(tris);
}

/// The box [0, 2] x [0, 1] x [0, 2]: air below z = 0.5 (`lowIface`); two
/// solid blocks between z = 0.5 and 1 split at x = 1 (`solidIface`); on
/// their top (`topIface`) a heater block [0.5, 1.5] x [0.25, 0.75] x
/// [1, 1.5] (walls `heater`, footprint `heaterBase`) across the split; air
/// above. Every open edge lies on a box plane. Coincident corners of the
/// separate rectangles are merged when the case is read.
fn cht_surface() -> Surface {
    let mut s = Surface::default();
    rect(&mut s, "lowIface", 2, 0.5, [0.0, 0.0], [2.0, 1.0], true);
    rect(&mut s, "solidIface", 0, 1.0, [0.0, 0.5], [1.0, 1.0], true);
    for i in 0..8 {
        for j in 0..4 {
            let (x, y) = (i as f64 * H, j as f64 * H);
            let under = (0.5..1.5).contains(&x) && (0.25..0.75).contains(&y);
            let patch = if under { "heaterBase" } else { "topIface" };
            rect(&mut s, patch, 2, 1.0, [x, y], [x + H, y + H], true);
        }
    }
    rect(&mut s, "heater", 2, 1.5, [0.5, 0.25], [1.5, 0.75], true);
    rect(&mut s, "heater", 0, 0.5, [0.25, 1.0], [0.75, 1.5], false);
    rect(&mut s, "heater", 0, 1.5, [0.25, 1.0], [0.75, 1.5], true);
    rect(&mut s, "heater", 1, 0.25, [1.0, 0.5], [1.5, 1.5], false);
    rect(&mut s, "heater", 1, 0.75, [1.0, 0.5], [1.5, 1.5], true);
    s
}

/// Region names, points, solid or not, and their exact volumes.
const REGIONS: [(&str, [f64; 3], bool, f64); 5] = [
    ("airBelow", [0.9, 0.45, 0.2], false, 1.0),
    ("leftSolid", [0.3, 0.45, 0.7], true, 0.5),
    ("rightSolid", [1.7, 0.45, 0.7], true, 0.5),
    ("heater", [0.9, 0.45, 1.2], true, 0.25),
    ("airAbove", [0.9, 0.45, 1.7], false, 1.75),
];

fn cht_case(stl: &std::path::Path) -> String {
    let mut text = format!(
        r#"
[[geometry]]
file = "{}"

[domain]
min = [0.0, 0.0, 0.0]
max = [2.0, 1.0, 2.0]
default = {{ name = "walls", type = "wall" }}

[sizing]
default_size = 0.25
max_size = 0.125

[patches.heater]
layers = {{ count = 2, first_height = 0.04, growth = 1.2, side = "front" }}
[patches.topIface]
layers = {{ count = 2, first_height = 0.04, growth = 1.2, side = "front" }}
[patches.lowIface]
layers = {{ count = 2, first_height = 0.04, growth = 1.2, side = "back" }}

[output]
layout = "regions"
"#,
        stl.display()
    );
    for (name, p, solid, _) in REGIONS {
        text.push_str(&format!(
            "\n[[regions]]\nname = \"{name}\"\npoint = {p:?}\nsolid = {solid}\n"
        ));
    }
    text
}

/// Issue 17, item 1: the layered box meshes into five regions in the CHT
/// layout, each Mesh OK, zone volumes the regions' exact volumes (summing
/// to the box's), layers on the air side of each interface that asks.
#[test]
fn interface_sheets_closed_by_the_box_mesh_five_regions() {
    let dir = tempfile::tempdir().unwrap();
    let stl = dir.path().join("cht.stl");
    hexdom::surface::read::write_stl_ascii(&cht_surface(), &stl).unwrap();
    let s = mesh_case(&cht_case(&stl), dir.path());
    let m = &s.mesh;
    assert_eq!(m.cell_zones.len(), 5);
    let (fc, fa) = face_geometry(m);
    let (_, vols) = cell_geometry(m, &fc, &fa);
    let mut total = 0.0;
    for (name, _, _, want) in REGIONS {
        let z = m.cell_zones.iter().find(|z| z.name == name).unwrap();
        let v: f64 = z.cells.iter().map(|&c| vols[c as usize]).sum();
        assert!(((v - want) / want).abs() < 1e-9, "{name}: {v} vs {want}");
        total += v;
    }
    assert!(((total - 4.0) / 4.0).abs() < 1e-9, "total {total}");

    // Layers where asked, on the air side only.
    let layered = |region: &str| -> Vec<(String, usize, usize)> {
        let r = s.regions.iter().find(|r| r.name == region).unwrap();
        r.layer_reports
            .iter()
            .map(|l| (l.name.clone(), l.faces_requested, l.faces_extruded))
            .collect()
    };
    assert_eq!(layered("airBelow"), vec![("lowIface".into(), 64, 64)]);
    let above = layered("airAbove");
    assert!(
        above.iter().any(|l| *l == ("heater".into(), 64, 64)),
        "{above:?}"
    );
    assert!(
        above.iter().any(|l| *l == ("topIface".into(), 48, 48)),
        "{above:?}"
    );
    for solid in ["leftSolid", "rightSolid", "heater"] {
        assert!(layered(solid).is_empty(), "{solid}: {:?}", layered(solid));
    }

    let case = dir.path().join("case");
    let props = std::fs::read_to_string(case.join("constant/regionProperties")).unwrap();
    assert!(
        props.contains("fluid") && props.contains("(airBelow airAbove)"),
        "{props}"
    );
    assert!(props.contains("(leftSolid rightSolid heater)"), "{props}");
    for (name, _, _, _) in REGIONS {
        let boundary =
            std::fs::read_to_string(case.join(format!("constant/{name}/polyMesh/boundary")))
                .unwrap();
        assert!(boundary.contains("mappedWall"), "{name}:\n{boundary}");
        assert_mesh_ok(&case, &["-region", name]);
    }
}
