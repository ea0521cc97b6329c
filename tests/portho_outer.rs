//! The tetrahedral mesher told the centres of the cells beyond its boundary
//! triangles (a thin last prism on a sphere front, octants beyond a box of
//! quads) lowers the non-orthogonality of those boundary faces below what a
//! fill that does not know them leaves; the reported maximum includes
//! them; a dump keeps them.

#[path = "tetra_util.rs"]
mod util;

use glam::DVec3;
use hexdom::tetra::ortho::{boundary_cos, OuterCells};
use hexdom::tetra::quality::non_orthogonality_deg;
use hexdom::tetra::{dump, fill, TetFill, TetInput, TetParams, TetraError};
use std::collections::HashMap;
use util::{check_fill, icosphere, Shell};

/// Octant size of the box and height of the last prism on the sphere.
const H: f64 = 0.4;
const PRISM: f64 = 0.004;

/// A sphere front (normals out of the sphere, into the cavity) in a box of
/// `H` quads (normals into the box), and per triangle the centre of the cell
/// beyond it: half a thin prism below a sphere triangle, the centre of the
/// octant cube behind a box quad (half an octant behind the middle of the
/// quad's diagonal, the triangle's longest edge).
fn cavity() -> (Shell, Vec<DVec3>) {
    let mut s = Shell::default();
    let b = 1.6;
    let n = (2.0 * b / H).round() as usize;
    s.box_faces(
        DVec3::splat(-b),
        DVec3::splat(b),
        [n; 3],
        true,
        &mut |i, j| (i + j) % 2 == 0,
    );
    let n_box = s.tris.len();
    icosphere(&mut s, DVec3::ZERO, 1.1, 2);
    let outer = s
        .tris
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let [a, b, c] = t.map(|v| s.points[v as usize]);
            let nrm = (b - a).cross(c - a).normalize();
            if i < n_box {
                let edges = [(a, b), (b, c), (c, a)];
                let (p, q) = edges
                    .into_iter()
                    .max_by(|x, y| (x.1 - x.0).length().total_cmp(&(y.1 - y.0).length()))
                    .unwrap();
                (p + q) / 2.0 - nrm * (H / 2.0)
            } else {
                (a + b + c) / 3.0 - nrm * (PRISM / 2.0)
            }
        })
        .collect();
    (s, outer)
}

fn size(p: DVec3) -> f64 {
    (0.3 + (p.length() - 1.1).max(0.0) * 0.2).min(0.4)
}

fn all_points(points: &[DVec3], f: &TetFill) -> Vec<DVec3> {
    let mut pts = points.to_vec();
    pts.extend_from_slice(&f.new_points);
    pts
}

/// Worst non-orthogonality (degrees) of the boundary faces against their
/// outer centres, and of the faces shared by two tets, measured here from
/// the definitions (not by the mesher's own code).
fn worst(s: &Shell, outer: &[DVec3], f: &TetFill) -> (f64, f64) {
    let pts = all_points(&s.points, f);
    let key = |mut v: [u32; 3]| {
        v.sort_unstable();
        v
    };
    let mut faces: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
    for (i, t) in f.tets.iter().enumerate() {
        for k in 0..4 {
            faces
                .entry(key([t[k], t[(k + 1) % 4], t[(k + 2) % 4]]))
                .or_default()
                .push(i);
        }
    }
    let centroid = |t: usize| f.tets[t].iter().map(|&i| pts[i as usize]).sum::<DVec3>() / 4.0;
    let mut interior: f64 = 0.0;
    for (k, ts) in &faces {
        if ts.len() == 2 {
            let [a, b, c] = k.map(|i| pts[i as usize]);
            interior = interior.max(non_orthogonality_deg(
                a,
                b,
                c,
                centroid(ts[0]),
                centroid(ts[1]),
            ));
        }
    }
    let mut boundary: f64 = 0.0;
    for (t, o) in s.tris.iter().zip(outer) {
        let [a, b, c] = t.map(|i| pts[i as usize]);
        let n = (b - a).cross(c - a);
        let ts = &faces[&key(*t)];
        assert_eq!(ts.len(), 1, "boundary triangle {t:?} is one tet's face");
        let d = centroid(ts[0]) - *o;
        let deg = (n.dot(d) / (n.length() * d.length()))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        boundary = boundary.max(deg);
    }
    (boundary, interior)
}

#[test]
fn outer_centres_lower_the_boundary_non_orthogonality() {
    let (s, outer) = cavity();
    let params = TetParams::default();
    let blind = fill(&TetInput::new(&s.points, &s.tris), &size, &params).expect("fills");
    check_fill(&s.points, &s.tris, &blind);
    let input = TetInput::new(&s.points, &s.tris).with_outer_centres(&outer);
    let seen = fill(&input, &size, &params).expect("fills");
    check_fill(&s.points, &s.tris, &seen);
    let (b0, i0) = worst(&s, &outer, &blind);
    let (b1, i1) = worst(&s, &outer, &seen);
    println!("boundary {b0:.2} -> {b1:.2} deg, interior {i0:.2} -> {i1:.2} deg");
    // Blind, some boundary face is over the 50 degrees above which the
    // repair works on a face (so there is something to fix). Knowing the
    // outer cells, the repair works on the boundary faces too: their worst
    // drops, to no more than 55 degrees (above which every face counts
    // against a change) or the interior's worst, and the interior does not
    // pay for it beyond the 65 degrees the project aims at.
    assert!(b0 > 50.0, "blind boundary worst {b0}: nothing to fix");
    assert!(
        b1 < b0,
        "boundary worst {b1} not below {b0} without outer centres"
    );
    assert!(b1 <= i1.max(55.0), "boundary {b0} -> {b1}, interior {i1}");
    assert!(i1 < 65.0_f64.max(i0), "interior {i0} -> {i1}");
    // The reported maximum is the larger of the two, boundary included.
    let reported = seen.stats.max_non_orthogonality;
    assert!(
        (reported - b1.max(i1)).abs() < 1e-6,
        "reported {reported}, measured {}",
        b1.max(i1)
    );
}

#[test]
fn outer_centre_measure_matches_the_definition() {
    // A face in z = 0 seen from above; the cell beyond is below it.
    let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
    let pts = vec![a, b, c];
    let outer = OuterCells::new(&pts, &[[0, 1, 2]], &[DVec3::new(0.3, 0.3, -1.0)]);
    let (o, n) = outer.get(&[0, 1, 2]).expect("the face has an outer cell");
    // Straight above the outer centre: orthogonal; 45 degrees off; behind it.
    assert!((boundary_cos(n, o, DVec3::new(0.3, 0.3, 1.0)) - 1.0).abs() < 1e-12);
    let c45 = boundary_cos(n, o, DVec3::new(2.3, 0.3, 1.0));
    assert!((c45.acos().to_degrees() - 45.0).abs() < 1e-9);
    assert!(boundary_cos(n, o, DVec3::new(0.3, 0.3, -2.0)) < 0.0);
    // No cell (NaN) means the face is not judged.
    let none = OuterCells::new(&pts, &[[0, 1, 2]], &[DVec3::NAN]);
    assert!(none.is_empty());
}

#[test]
fn wrong_number_of_outer_centres_is_refused() {
    let (s, outer) = cavity();
    let input = TetInput::new(&s.points, &s.tris).with_outer_centres(&outer[1..]);
    let e = fill(&input, &size, &TetParams::default()).unwrap_err();
    assert!(
        matches!(e, TetraError::OuterCentres { given, triangles } if given + 1 == triangles),
        "{e}"
    );
}

#[test]
fn cavity_dump_keeps_the_outer_centres() {
    let (s, mut outer) = cavity();
    outer[0] = DVec3::NAN;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cavity.bin");
    dump::write_cavity(&path, &s.points, &s.tris, &outer, &size).unwrap();
    let back = dump::read_cavity(&path).unwrap();
    assert_eq!(back.boundary.len(), s.tris.len());
    assert_eq!(back.outer_centres.len(), outer.len());
    assert!(back.outer_centres[0].is_nan());
    assert_eq!(&back.outer_centres[1..], &outer[1..]);
    // Every point of the shell is used, so the renumbered points are the
    // same set in first-use order: the triangles map back to the same corners.
    for (t, u) in s.tris.iter().zip(&back.boundary) {
        for k in 0..3 {
            assert_eq!(s.points[t[k] as usize], back.points[u[k] as usize]);
        }
    }
}
