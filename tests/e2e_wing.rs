//! End to end: a wing section with a sharp trailing edge, extruded between
//! the two domain planes that cut it (open at both ends, as a 2.5D wing
//! case is set up). The trailing edge is a very acute convex edge running
//! from plane to plane: it fans (its fan nearly a half-turn, slid on the
//! planes at its ends), so the layers wrap round it at full thickness and
//! the prisms either side of it do not meet on a flat, leaning face.

mod common;

use common::{assert_mesh_ok, figure_after, mesh_case};
use hexdom::mesh::hotspots::hotspots;
use hexdom::mesh::quality::{CellShape, Metrics};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Half span; the domain planes are z = -SPAN and z = SPAN.
const SPAN: f64 = 0.1;

/// Writes a NACA 00xx section (thickness `t` of the chord, closed sharp
/// trailing edge), chord 1 at `alpha` degrees incidence, `n` points per
/// side (cosine spaced), extruded through z in [-SPAN, SPAN] as one row of
/// spanning slivers (as CAD writes it), as OBJ into `dir`. Returns the file.
fn write_wing(dir: &Path, t: f64, n: usize, alpha: f64) -> PathBuf {
    let half = |x: f64| {
        5.0 * t
            * (0.2969 * x.sqrt() - 0.126 * x - 0.3516 * x * x + 0.2843 * x.powi(3)
                - 0.1036 * x.powi(4))
    };
    // Once round from the trailing edge, over the upper side to the nose
    // (angle 0 to pi) and back under it; the trailing edge once.
    let section: Vec<(f64, f64)> = (0..2 * n)
        .map(|i| {
            let x = 0.5 * (1.0 + (PI * i as f64 / n as f64).cos());
            (x, if i < n { half(x) } else { -half(x) })
        })
        .collect();
    let (sa, ca) = alpha.to_radians().sin_cos();
    let m = section.len();
    let mut s = String::new();
    for z in [-SPAN, SPAN] {
        for &(x, y) in &section {
            s += &format!("v {:?} {:?} {z:?}\n", x * ca + y * sa, y * ca - x * sa);
        }
    }
    for i in 1..=m {
        let j = i % m + 1;
        s += &format!("f {i} {j} {}\nf {i} {} {}\n", m + j, m + j, m + i);
    }
    let path = dir.join("wing.obj");
    std::fs::write(&path, s).unwrap();
    path
}

fn case_text(obj: &Path) -> String {
    format!(
        r#"
[[geometry]]
file = "{}"
patch = "wing"

[patches.wing]
type = "wall"
size = 0.04
remesh = true
layers = {{ count = 6, first_height = 0.002, growth = 1.2 }}

[domain]
min = [-1.0, -0.8, {lo:?}]
max = [2.0, 0.8, {SPAN:?}]
sides.xmin = {{ name = "inlet", type = "patch" }}
sides.xmax = {{ name = "outlet", type = "patch" }}
sides.zmin = {{ name = "front", type = "symmetryPlane" }}
sides.zmax = {{ name = "back", type = "symmetryPlane" }}
default = {{ name = "sides", type = "symmetry" }}

[sizing]
max_size = 0.2

[[regions]]
name = "fluid"
point = [-0.9, 0.0, 0.0]
"#,
        obj.display(),
        lo = -SPAN
    )
}

/// A NACA 0012 at 5 degrees, its trailing edge (wedge angle about 16
/// degrees) from plane to plane: every face layered in full thickness (no
/// column cut by the 1/cos scale limit, as a trailing edge left unfanned
/// is), Mesh OK under 65 degrees and skewness 4 (the unfanned edge gave
/// 69, a fan of six thin 30-degree strips 69 in the tetrahedra round it),
/// and no face between two layer prisms over 50 degrees (the unfanned edge
/// had 63).
#[test]
fn sharp_trailing_edge_between_domain_planes_fans() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write_wing(dir.path(), 0.12, 40, 5.0);
    let s = mesh_case(&case_text(&obj), dir.path());
    let r = &s.regions[0].layer_reports[0];
    println!("{r}");
    assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
    assert_eq!(r.layers_min, 6, "{r}");
    assert_eq!(r.cut_by_scale_limit, 0, "{r}");
    assert!(
        r.thickness_min >= 0.95 * r.thickness_requested,
        "thickness min {} of {} requested",
        r.thickness_min,
        r.thickness_requested
    );
    let out = assert_mesh_ok(&dir.path().join("case"), &[]);
    let ortho = figure_after(&out, "Mesh non-orthogonality Max:").unwrap();
    let skew = figure_after(&out, "Max skewness =").unwrap();
    assert!(ortho < 65.0, "non-orthogonality {ortho}:\n{out}");
    assert!(skew < 4.0, "skewness {skew}:\n{out}");
    let hot = hotspots(&s.mesh, &Metrics::compute(&s.mesh), 5);
    let prisms = hot
        .pairs
        .iter()
        .find(|p| p.shapes == (CellShape::Prism, CellShape::Prism));
    assert!(
        prisms.is_none(),
        "prism-prism faces over 50 degrees: {hot:?}"
    );
}
