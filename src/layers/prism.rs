//! Exact validity of a prism (wedge): positive volume in every one of its
//! six decompositions into three tetrahedra, by exact `orient3d`.
//!
//! Corners 0, 1, 2 are the bottom triangle (counter-clockwise seen from the
//! top) and 3, 4, 5 the top, `i + 3` above `i`. The six decompositions use
//! twelve distinct tetrahedra: every 4-subset of the corners except the
//! three that are a side quad. A prism whose twelve tetrahedra are all
//! positive is valid whichever diagonal a later stage (or OpenFOAM's
//! face-pyramid check) picks for its side quads.

use crate::geom::predicates::orient3d;
use glam::DVec3;

/// The twelve tetrahedra, each ordered so a right prism gives positive volume.
pub const PRISM_TETS: [[usize; 4]; 12] = prism_tets_table();

/// [`PRISM_TETS`] as the module doc defines it: the 4-subsets of the six
/// corners but the three side quads, in lexicographic order, the first two
/// swapped where the subset's volume on a right prism of integer corners
/// (exact) is negative.
const fn prism_tets_table() -> [[usize; 4]; 12] {
    const P: [[i64; 3]; 6] = [
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [0, 1, 1],
    ];
    const fn volume(t: [usize; 4]) -> i64 {
        let [a, b, c, d] = [P[t[0]], P[t[1]], P[t[2]], P[t[3]]];
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
            + u[2] * (v[0] * w[1] - v[1] * w[0])
    }
    // A side quad (corners i, j of the bottom and i + 3, j + 3) is flat.
    const fn is_side(t: [usize; 4]) -> bool {
        t[0] < 3 && t[1] < 3 && t[2] == t[0] + 3 && t[3] == t[1] + 3
    }
    let mut out = [[0usize; 4]; 12];
    let mut n = 0;
    let mut a = 0;
    while a < 6 {
        let mut b = a + 1;
        while b < 6 {
            let mut c = b + 1;
            while c < 6 {
                let mut d = c + 1;
                while d < 6 {
                    let t = [a, b, c, d];
                    if !is_side(t) {
                        out[n] = if volume(t) > 0 { t } else { [b, a, c, d] };
                        n += 1;
                    }
                    d += 1;
                }
                c += 1;
            }
            b += 1;
        }
        a += 1;
    }
    out
}

/// The tetrahedra of the prism with corners `p` (see the module doc), as
/// corner positions.
#[cfg(test)]
fn prism_tets(p: &[DVec3; 6]) -> [[DVec3; 4]; 12] {
    PRISM_TETS.map(|t| t.map(|i| p[i]))
}

/// True when all twelve tetrahedra of the prism `p` have exactly positive
/// orientation.
pub fn prism_is_valid(p: &[DVec3; 6]) -> bool {
    PRISM_TETS
        .iter()
        .all(|t| orient3d(p[t[0]], p[t[1]], p[t[2]], p[t[3]]) > 0.0)
}

/// True when the cell bounded by `faces` (outward polygons of 3 or 4
/// corners) is star-shaped from its vertex centroid by exact `orient3d`:
/// every triangle of every face triangulation (both diagonals of a quad)
/// has the centroid strictly on its inner side. Positive volume follows,
/// whichever diagonals a later stage picks, as for OpenFOAM's face-pyramid
/// test. Used for the fan cells, whose shapes vary.
pub fn polyhedron_is_valid(faces: &[&[DVec3]]) -> bool {
    let (sum, n) = faces
        .iter()
        .flat_map(|f| f.iter())
        .fold((DVec3::ZERO, 0.0), |(s, n), &p| (s + p, n + 1.0));
    if n == 0.0 {
        return false;
    }
    let x = sum / n;
    faces.iter().all(|f| match f.len() {
        3 => orient3d(f[0], f[1], f[2], x) < 0.0,
        4 => [[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]]
            .iter()
            .all(|t| orient3d(f[t[0]], f[t[1]], f[t[2]], x) < 0.0),
        _ => false,
    })
}

/// True when the cell bounded by `faces` (outward polygons) passes
/// OpenFOAM's face-pyramid test in its strongest form, by exact
/// `orient3d`: each face fanned from its vertex mean into triangles, every
/// triangle has the cell's vertex centroid strictly on its inner side, and
/// so has the mean of the face centres (OpenFOAM's first estimate of the
/// cell centre). Weaker than [`polyhedron_is_valid`] on warped quads,
/// which it accepts when the cell is thinner than their warp (a hexahedral
/// first layer over a wall quad that is not quite planar), as checkMesh
/// does.
pub fn cell_is_valid_from_face_centres(faces: &[&[DVec3]]) -> bool {
    let centre = |f: &[DVec3]| f.iter().copied().sum::<DVec3>() / f.len() as f64;
    let (sum, n) = faces
        .iter()
        .flat_map(|f| f.iter())
        .fold((DVec3::ZERO, 0.0), |(s, n), &p| (s + p, n + 1.0));
    if n == 0.0 || faces.is_empty() {
        return false;
    }
    let fc: Vec<DVec3> = faces.iter().map(|f| centre(f)).collect();
    let xs = [sum / n, fc.iter().copied().sum::<DVec3>() / fc.len() as f64];
    faces.iter().zip(&fc).all(|(f, &c)| {
        xs.iter().all(|&x| match f.len() {
            3 => orient3d(f[0], f[1], f[2], x) < 0.0,
            m => (0..m).all(|i| orient3d(f[i], f[(i + 1) % m], c, x) < 0.0),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn right_prism(h: f64) -> [DVec3; 6] {
        let b = [DVec3::ZERO, DVec3::X, DVec3::Y];
        [
            b[0],
            b[1],
            b[2],
            b[0] + DVec3::Z * h,
            b[1] + DVec3::Z * h,
            b[2] + DVec3::Z * h,
        ]
    }

    #[test]
    fn right_prism_is_valid_and_tets_sum_to_its_volume() {
        let p = right_prism(2.0);
        assert!(prism_is_valid(&p));
        // Each decomposition (three tets) sums to the volume 1; all twelve
        // tets together are four decompositions' worth.
        let six_v: f64 = prism_tets(&p)
            .iter()
            .map(|t| orient3d(t[0], t[1], t[2], t[3]))
            .sum();
        assert!((six_v / 6.0 - 4.0).abs() < 1e-12, "{six_v}");
    }

    #[test]
    fn star_test_accepts_a_tet_and_rejects_it_inside_out() {
        let (a, b, c, d) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        // Outward faces of the positive tet (a, b, c, d).
        let faces: [[DVec3; 3]; 4] = [[a, c, b], [a, b, d], [b, c, d], [a, d, c]];
        let refs: Vec<&[DVec3]> = faces.iter().map(|f| &f[..]).collect();
        assert!(polyhedron_is_valid(&refs));
        let rev: Vec<[DVec3; 3]> = faces.iter().map(|f| [f[0], f[2], f[1]]).collect();
        let refs: Vec<&[DVec3]> = rev.iter().map(|f| &f[..]).collect();
        assert!(!polyhedron_is_valid(&refs));
    }

    #[test]
    fn face_centre_test_accepts_a_thin_warped_slab_the_diagonal_test_refuses() {
        // A unit square lifted at one corner by 0.05, under a copy 0.01 above:
        // thinner than its warp.
        let w = 0.05;
        let b = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, w), DVec3::Y];
        let t = b.map(|p| p + DVec3::Z * 0.01);
        let faces: Vec<Vec<DVec3>> = vec![
            vec![b[0], b[3], b[2], b[1]],
            vec![t[0], t[1], t[2], t[3]],
            vec![b[0], b[1], t[1], t[0]],
            vec![b[1], b[2], t[2], t[1]],
            vec![b[2], b[3], t[3], t[2]],
            vec![b[3], b[0], t[0], t[3]],
        ];
        let refs: Vec<&[DVec3]> = faces.iter().map(|f| &f[..]).collect();
        assert!(cell_is_valid_from_face_centres(&refs));
        assert!(!polyhedron_is_valid(&refs));
        // Turned inside out, it fails.
        let rev: Vec<Vec<DVec3>> = faces
            .iter()
            .map(|f| f.iter().rev().copied().collect())
            .collect();
        let refs: Vec<&[DVec3]> = rev.iter().map(|f| &f[..]).collect();
        assert!(!cell_is_valid_from_face_centres(&refs));
    }

    #[test]
    fn inverted_and_flat_prisms_are_invalid() {
        assert!(!prism_is_valid(&right_prism(-1.0)));
        assert!(!prism_is_valid(&right_prism(0.0)));
        // A top corner pushed past the opposite side: twisted.
        let mut p = right_prism(0.1);
        p[5] = DVec3::new(2.0, -1.0, 0.1);
        assert!(!prism_is_valid(&p));
    }
}
