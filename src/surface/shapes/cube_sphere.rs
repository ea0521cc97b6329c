//! The sphere as a cube-sphere: the six faces of a cube, each an `n × n`
//! grid, mapped to the sphere by the equi-angular (gnomonic) map, so that
//! every grid line is a great circle and the grid's squares are nearly
//! square (corner angles 90° at the faces' centres, down to about 60° at
//! the cube's corners, where three squares meet; sides within 1 : 1/√2 by
//! the midpoints of the cube's edges). Each square is split
//! into two triangles along its shorter diagonal, which is the pair the
//! layers' quad recombination finds again: the wall is quad-dominant and
//! its layers hexahedral, where an icosphere's near-equilateral triangles
//! only pair into 60°/120° rhombi.

use super::sphere::sphere_on_grid;
use super::{ShapeError, MAX_TRIANGLES};
use crate::surface::Surface;
use glam::DVec3;
use rustc_hash::FxHashMap;
use std::f64::consts::FRAC_PI_4;

/// Unit-sphere points and outward triangles of the cube-sphere with `n`
/// squares along each cube edge.
fn cube_sphere_grid(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    // The map per coordinate: lattice index 0..=n to tan of an equal angle
    // step in [-π/4, π/4]; a lattice point on the cube's surface (one
    // coordinate 0 or n) maps to its direction. Shared cube edges and
    // corners are one lattice point, so the faces share their points.
    let t: Vec<f64> = (0..=n)
        .map(|i| {
            if 2 * i == n {
                0.0
            } else {
                (FRAC_PI_4 * (2.0 * i as f64 / n as f64 - 1.0)).tan()
            }
        })
        .collect();
    let mut index: FxHashMap<[usize; 3], u32> = FxHashMap::default();
    let mut points: Vec<DVec3> = Vec::with_capacity(6 * n * n + 2);
    let mut vid = |l: [usize; 3], points: &mut Vec<DVec3>| -> u32 {
        *index.entry(l).or_insert_with(|| {
            points.push(DVec3::new(t[l[0]], t[l[1]], t[l[2]]).normalize());
            (points.len() - 1) as u32
        })
    };
    let mut triangles = Vec::with_capacity(12 * n * n);
    for axis in 0..3 {
        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
        for outer in [false, true] {
            for q in 0..n {
                for p in 0..n {
                    // Corners counter-clockwise seen from +axis: (b, c, axis)
                    // is right-handed.
                    let lattice = |dp: usize, dq: usize| {
                        let mut l = [0; 3];
                        l[axis] = if outer { n } else { 0 };
                        l[b] = p + dp;
                        l[c] = q + dq;
                        l
                    };
                    let mut sq = [(0, 0), (1, 0), (1, 1), (0, 1)]
                        .map(|(dp, dq)| vid(lattice(dp, dq), &mut points));
                    if !outer {
                        sq.reverse();
                    }
                    let d = |i: usize, j: usize| {
                        points[sq[i] as usize].distance_squared(points[sq[j] as usize])
                    };
                    // The shorter diagonal (on a tie, on the faces' mirror
                    // lines, the one through corner 0), which points to the
                    // face's nearest cube corner, so the four squares round
                    // a face's centre (even n) would all meet there: eight
                    // triangles at one point, whose tetrahedra beyond the
                    // layers measured 58.3° non-orthogonal. Those four take
                    // the other diagonal (they are nearly square, so it is
                    // nearly as short): four right angles at the centre,
                    // 55.1° at most on the sphere example. That diagonal
                    // is a slight valley (it is not on the hull of the
                    // square's corners), so those squares stay triangles
                    // under prisms: the recombination pairs across ridges.
                    let centre = (2 * p + 1).abs_diff(n) == 1 && (2 * q + 1).abs_diff(n) == 1;
                    if (d(0, 2) <= d(1, 3)) != centre {
                        triangles.push([sq[0], sq[1], sq[2]]);
                        triangles.push([sq[0], sq[2], sq[3]]);
                    } else {
                        triangles.push([sq[1], sq[2], sq[3]]);
                        triangles.push([sq[1], sq[3], sq[0]]);
                    }
                }
            }
        }
    }
    (points, triangles)
}

/// Longest edge of the squares of the unit cube-sphere with `n` squares
/// per cube edge: the one at a face's centre, an angle step `π / (2n)` of
/// the great circle through it.
fn grid_edge(n: usize) -> f64 {
    2.0 * (FRAC_PI_4 / n as f64).sin()
}

/// A sphere of `radius` around `center` as a cube-sphere whose grid edges
/// (the sides of its near-square quads) are at most `size`; each square is
/// two triangles, so the diagonals are up to `√2 · size`. Vertices lie on
/// the sphere; triangles face outward, patch `patch`.
pub fn cube_sphere(
    center: DVec3,
    radius: f64,
    size: f64,
    patch: &str,
) -> Result<Surface, ShapeError> {
    sphere_on_grid(center, radius, size, patch, || {
        cube_grid_fitting(radius, size)
    })
}

/// The cube-sphere grid of the coarsest resolution whose grid edges, on a
/// sphere of `radius`, are at most `size`: points on the unit sphere.
fn cube_grid_fitting(radius: f64, size: f64) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), ShapeError> {
    let ratio = (size / (2.0 * radius)).min(1.0);
    let mut n = ((FRAC_PI_4 / ratio.asin()).ceil() as usize).max(1);
    // Round-off in the inverse: step to the coarsest n that fits.
    while n > 1 && grid_edge(n - 1) * radius <= size {
        n -= 1;
    }
    while grid_edge(n) * radius > size {
        n += 1;
    }
    let estimate = 12.0 * (n as f64).powi(2);
    if estimate > MAX_TRIANGLES as f64 {
        return Err(ShapeError::TooFine {
            shape: "sphere",
            size,
            estimate,
        });
    }
    Ok(cube_sphere_grid(n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::triangle::min_angle_deg;
    use crate::surface::edges::EdgeMap;

    fn volume(s: &Surface, c: DVec3) -> f64 {
        (0..s.triangles.len())
            .map(|t| {
                let [a, b, cc] = s.corners(t).map(|p| p - c);
                a.dot(b.cross(cc)) / 6.0
            })
            .sum()
    }

    /// Each triangle's edge lengths, shortest first: a half square's two
    /// sides and its diagonal.
    fn sorted_edges(s: &Surface, t: usize) -> [f64; 3] {
        let [a, b, c] = s.corners(t);
        let mut len = [a.distance(b), b.distance(c), c.distance(a)];
        len.sort_by(f64::total_cmp);
        len
    }

    #[test]
    fn cube_sphere_is_closed_exact_and_meets_the_size() {
        let c = DVec3::new(1.0, 2.0, 3.0);
        for (r, size) in [(0.5, 0.1), (0.5, 0.05), (2.0, 0.3), (1.0, 5.0)] {
            let s = cube_sphere(c, r, size, "ball").unwrap();
            let m = EdgeMap::build(&s.triangles);
            for e in 0..m.n_edges() {
                let u = m.uses_of(e);
                assert_eq!(u.len(), 2, "r {r} size {size}: edge {e}");
                assert_ne!(u[0].forward, u[1].forward, "r {r} size {size}");
            }
            let euler = s.points.len() as i64 - m.n_edges() as i64 + s.triangles.len() as i64;
            assert_eq!(euler, 2);
            for p in &s.points {
                assert!((p.distance(c) - r).abs() < 1e-12 * r);
            }
            // Every triangle is half a square: its two short edges are grid
            // edges, at most the size; the long one a diagonal, at most √2
            // times it.
            for t in 0..s.triangles.len() {
                let [a, b, d] = sorted_edges(&s, t);
                assert!(a <= size && b <= size, "r {r} size {size}: sides {a} {b}");
                assert!(d <= 2f64.sqrt() * size, "r {r} size {size}: diagonal {d}");
            }
            let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            let v = volume(&s, c);
            assert!(v > 0.0 && v < exact, "volume {v}");
            if size <= 0.1 * r {
                assert!((exact - v) / exact < 0.02, "r {r} size {size}: volume {v}");
            }
        }
    }

    #[test]
    fn cube_sphere_squares_are_near_square() {
        let s = cube_sphere(DVec3::ZERO, 0.5, 0.05, "ball").unwrap();
        // 16 squares per cube edge: 0.5 · π/32 = 0.049 ≤ 0.05 < 0.5 · π/30.
        assert_eq!(s.triangles.len(), 12 * 16 * 16);
        let mut worst = 90.0f64;
        for t in 0..s.triangles.len() {
            let [a, b, c] = s.corners(t);
            worst = worst.min(min_angle_deg(a, b, c));
        }
        // Half a square has 45° corners; split along the shorter diagonal,
        // the rhombi by the cube's corners make near-equilateral halves.
        // The squares by the midpoints of the cube's edges are the most
        // stretched, rectangles of about 1 by 1/√2: halves of atan(1/√2),
        // 35.3°.
        assert!(worst > 35.0, "min angle {worst}");
    }

    #[test]
    fn bad_arguments_are_errors() {
        crate::surface::shapes::sphere::tests::bad_sphere_arguments_are_errors(cube_sphere);
    }
}
