//! End to end, issue 16's classes of bodies whose layers meet a domain
//! plane or run over slivered input: a half ellipsoid tilted 10° to its
//! symmetry plane (its layers run into the plane at a shallow angle at both
//! ends), a half body whose bow meets the plane with a bulb, and a slender
//! bullet-shaped body of revolution made of CAD-style slivers (long thin
//! triangles fanning from the axis), remeshed at L/80 with five layers of
//! size/50 first height. Each is built here, meshes end to end, passes
//! OpenFOAM's checkMesh, and keeps its layers on every face.

mod common;

use common::{assert_mesh_ok, figure_after, mesh_case};
use hexdom::geom::DVec3;
use std::f64::consts::PI;
use std::path::Path;

/// Writes `tris` over `pts` as an ASCII STL solid `name` into `dir`.
fn write_stl(dir: &Path, name: &str, pts: &[DVec3], tris: &[[usize; 3]]) -> std::path::PathBuf {
    let mut s = format!("solid {name}\n");
    for t in tris {
        s += " facet normal 0 0 0\n  outer loop\n";
        for &v in t {
            let p = pts[v];
            s += &format!("   vertex {:?} {:?} {:?}\n", p.x, p.y, p.z);
        }
        s += "  endloop\n endfacet\n";
    }
    s += &format!("endsolid {name}\n");
    let path = dir.join(format!("{name}.stl"));
    std::fs::write(&path, s).unwrap();
    path
}

/// A closed body of revolution about the x axis: `rings` rings of `around`
/// points at the given (x, radius), closed by a tip point at each end.
/// Triangles face outward.
fn revolve(
    profile: &[(f64, f64)],
    around: usize,
    tip0: f64,
    tip1: f64,
) -> (Vec<DVec3>, Vec<[usize; 3]>) {
    let mut pts = vec![DVec3::new(tip0, 0.0, 0.0)];
    for &(x, r) in profile {
        for j in 0..around {
            let ph = 2.0 * PI * j as f64 / around as f64;
            pts.push(DVec3::new(x, r * ph.cos(), r * ph.sin()));
        }
    }
    pts.push(DVec3::new(tip1, 0.0, 0.0));
    let id = |i: usize, j: usize| 1 + i * around + j % around;
    let last = pts.len() - 1;
    let mut tris = Vec::new();
    for j in 0..around {
        tris.push([0, id(0, j + 1), id(0, j)]);
    }
    for i in 0..profile.len() - 1 {
        for j in 0..around {
            let (p, q, r, s) = (id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j));
            tris.push([p, q, r]);
            tris.push([p, r, s]);
        }
    }
    let n = profile.len() - 1;
    for j in 0..around {
        tris.push([last, id(n, j), id(n, j + 1)]);
    }
    (pts, tris)
}

/// A case of one wall patch `name` in a box whose z-min side is a
/// symmetry plane (or the whole box symmetric when `sym_plane` is false).
fn case(
    stl: &Path,
    name: &str,
    size: f64,
    remesh: bool,
    layers: &str,
    box_: [[f64; 3]; 2],
    sym_plane: bool,
) -> String {
    let zmin = if sym_plane {
        r#"sides.zmin = { name = "sym", type = "symmetryPlane" }"#
    } else {
        ""
    };
    format!(
        r#"
[[geometry]]
file = "{}"

[patches.{name}]
type = "wall"
size = {size}
remesh = {remesh}
layers = {layers}

[domain]
min = {:?}
max = {:?}
sides.xmin = {{ name = "inlet", type = "patch" }}
sides.xmax = {{ name = "outlet", type = "patch" }}
{zmin}
default = {{ name = "sides", type = "symmetry" }}

[sizing]
max_size = {}

[[regions]]
name = "fluid"
point = {:?}
"#,
        stl.display(),
        box_[0],
        box_[1],
        8.0 * size,
        [box_[1][0] - 0.2, box_[1][1] - 0.1, box_[1][2] - 0.1],
    )
}

/// Meshes `text`, asserts checkMesh's Mesh OK with no face skewness over
/// 4, and returns the layer report of the one patch, printed.
fn mesh_and_check(text: &str, dir: &Path) -> hexdom::layers::LayerReport {
    let s = mesh_case(text, dir);
    let r = s.regions[0].layer_reports[0].clone();
    println!("{r}");
    let out = assert_mesh_ok(&dir.join("case"), &[]);
    let skew = figure_after(&out, "Max skewness =").unwrap();
    assert!(skew <= 4.0, "skewness {skew}:\n{out}");
    r
}

/// A half ellipsoid (1 x 0.3 x 0.3) whose axis is tilted 10° to the
/// symmetry plane z = 0, remeshed at 0.03, five layers from 0.002: at
/// both ends the wall dives into the plane at a shallow angle and the
/// layers slide on it. Every face keeps its layers, nearly all five.
#[test]
fn half_ellipsoid_tilted_to_its_symmetry_plane() {
    let dir = tempfile::tempdir().unwrap();
    let (nu, around) = (34, 32);
    let profile: Vec<(f64, f64)> = (1..nu)
        .map(|i| {
            let th = PI * i as f64 / nu as f64;
            (-0.5 * th.cos(), 0.15 * th.sin())
        })
        .collect();
    let (pts, tris) = revolve(&profile, around, -0.5, 0.5);
    let (c, s) = (10f64.to_radians().cos(), 10f64.to_radians().sin());
    let pts: Vec<DVec3> = pts
        .iter()
        .map(|p| DVec3::new(p.x * c - p.z * s, p.y, p.x * s + p.z * c + 0.02))
        .collect();
    let stl = write_stl(dir.path(), "hull", &pts, &tris);
    let layers = "{ count = 5, first_height = 0.002, growth = 1.2 }";
    let text = case(
        &stl,
        "hull",
        0.03,
        true,
        layers,
        [[-1.5, -1.0, 0.0], [2.5, 1.0, 1.0]],
        true,
    );
    let r = mesh_and_check(&text, dir.path());
    assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
    assert!(r.layers_mean >= 4.8, "{r}");
    assert!(r.thickness_min > 0.0, "{r}");
}

/// A half body of revolution cut through its axis by the symmetry plane,
/// its bow swelling into a bulb where it meets the plane: the layers slide
/// on the plane over the bulb, its neck and the hull. Full layers on every
/// face.
#[test]
fn half_body_with_a_bulbous_bow_on_its_symmetry_plane() {
    let dir = tempfile::tempdir().unwrap();
    let (nu, around) = (60, 32);
    let r = |x: f64| {
        let t = 2.0 * x - 1.0;
        0.12 * (1.0 - t * t).max(0.0).sqrt() + 0.05 * (-((x - 0.06) / 0.04).powi(2)).exp()
    };
    let profile: Vec<(f64, f64)> = (1..nu)
        .map(|i| {
            let x = 0.5 * (1.0 - (PI * i as f64 / nu as f64).cos());
            (x, r(x))
        })
        .collect();
    let (mut pts, tris) = revolve(&profile, around, 0.0, 1.0);
    // The rings' points at half turns lie on the plane exactly.
    for p in &mut pts {
        if p.z.abs() < 1e-12 {
            p.z = 0.0;
        }
    }
    let stl = write_stl(dir.path(), "hull", &pts, &tris);
    let layers = "{ count = 5, first_height = 0.002, growth = 1.2 }";
    let text = case(
        &stl,
        "hull",
        0.03,
        false,
        layers,
        [[-1.0, -0.8, 0.0], [2.5, 0.8, 0.8]],
        true,
    );
    let r = mesh_and_check(&text, dir.path());
    assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
    assert_eq!(r.layers_min, 5, "{r}");
}

/// A slender bullet (length 1, radius 0.06: an ogive nose, a cylinder
/// made of single triangles the whole body long, a short tail cone), as a
/// CAD export triangulates it: slivers fanning from the axis points and
/// running along the body. Remeshed at L/80 with five layers of size/50
/// first height: every face keeps all five.
#[test]
fn slivered_bullet_remeshed_keeps_its_layers() {
    let dir = tempfile::tempdir().unwrap();
    let (len, rad) = (1.0, 0.06);
    let mut profile: Vec<(f64, f64)> = (1..=8)
        .map(|i| {
            let t = i as f64 / 8.0;
            (0.25 * t, rad * (1.0 - (1.0 - t) * (1.0 - t)).sqrt())
        })
        .collect();
    profile.push((len - 0.05, rad));
    let (pts, tris) = revolve(&profile, 40, 0.0, len);
    // The slivers are there: the longest edge over the shortest height of
    // some triangle is far above 10.
    let worst = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pts[v]);
            let area2 = (b - a).cross(c - a).length();
            let l = a.distance(b).max(b.distance(c)).max(c.distance(a));
            l * l / area2
        })
        .fold(0.0f64, f64::max);
    assert!(worst > 10.0, "{worst}");
    let stl = write_stl(dir.path(), "bullet", &pts, &tris);
    let size = len / 80.0;
    let layers = format!(
        "{{ count = 5, first_height = {}, growth = 1.2 }}",
        size / 50.0
    );
    let text = case(
        &stl,
        "bullet",
        size,
        true,
        &layers,
        [[-0.5, -0.4, -0.4], [1.8, 0.4, 0.4]],
        false,
    );
    let r = mesh_and_check(&text, dir.path());
    assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
    assert_eq!(r.layers_min, 5, "{r}");
}
