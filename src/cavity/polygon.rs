//! Triangulation of one planar polygon (an exposed octant face) without
//! adding points: the triangles use exactly the polygon's vertices, keep every
//! hanging point, and none has zero area.
//!
//! A plain quad is split along one diagonal chosen by length, with an exact
//! tie rule so that the squares of a uniform octree all split the same way.
//! A polygon with hanging (collinear) points is ear-clipped in its own plane
//! with the exact `orient2d`: an ear's apex must be strictly convex, so a
//! hanging point is never the middle of a degenerate ear, and no other vertex
//! may touch the ear, so no diagonal runs through a vertex.

use glam::{DVec2, DVec3};

use crate::geom::polygon::{dominant_axis, newell_normal};
use crate::geom::predicates::orient2d;
use crate::geom::triangle;

/// Why a polygon could not be triangulated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PolygonError {
    #[error("polygon has {0} vertices; at least 3 are needed")]
    TooFewVertices(usize),
    #[error("polygon repeats vertex {0}")]
    RepeatedVertex(u32),
    #[error("polygon has zero area (all vertices collinear or coincident)")]
    ZeroArea,
    #[error("polygon is not simple in its plane: no valid ear among the remaining vertices {0:?}")]
    NoEar(Vec<u32>),
}

/// The 2D frame of a polygon: the axis dropped and whether the projected
/// vertex order is counter-clockwise.
fn projection(pts: &[DVec3]) -> (usize, impl Fn(DVec3) -> DVec2) {
    // Newell's normal picks the best-conditioned axis to drop; the decisions
    // themselves are made exactly in that projection.
    let n = newell_normal(pts.len(), |k| pts[k]);
    let drop = dominant_axis(n);
    // Cyclic (u, v) keeps the right-handed sense: CCW in (u, v) means the
    // normal points along +drop; flip u when the normal points along -drop.
    let flip = n[drop] < 0.0;
    let proj = move |p: DVec3| {
        let (u, v) = match drop {
            0 => (p.y, p.z),
            1 => (p.z, p.x),
            _ => (p.x, p.y),
        };
        if flip {
            DVec2::new(-u, v)
        } else {
            DVec2::new(u, v)
        }
    };
    (drop, proj)
}

/// Lexicographic order of points (x, then y, then z); total on finite input.
fn lex_less(a: DVec3, b: DVec3) -> bool {
    (a.x, a.y, a.z) < (b.x, b.y, b.z)
}

/// Triangulates the planar polygon `verts` (ids into `points`, in order,
/// collinear runs allowed) into `verts.len() - 2` triangles with the
/// polygon's orientation, using no other points.
/// Precondition: the polygon is simple and (nearly) planar.
pub fn triangulate_polygon(points: &[DVec3], verts: &[u32]) -> Result<Vec<[u32; 3]>, PolygonError> {
    let n = verts.len();
    if n < 3 {
        return Err(PolygonError::TooFewVertices(n));
    }
    {
        let mut sorted = verts.to_vec();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(PolygonError::RepeatedVertex(w[0]));
        }
    }
    let p3: Vec<DVec3> = verts.iter().map(|&v| points[v as usize]).collect();
    let (_, proj) = projection(&p3);
    let p2: Vec<DVec2> = p3.iter().map(|&p| proj(p)).collect();
    let pos = |a: usize, b: usize, c: usize| orient2d(p2[a], p2[b], p2[c]) > 0.0;

    if n == 3 {
        return if pos(0, 1, 2) {
            Ok(vec![[verts[0], verts[1], verts[2]]])
        } else {
            Err(PolygonError::ZeroArea)
        };
    }
    if n == 4 {
        // Diagonal 0-2 gives (0,1,2),(0,2,3); diagonal 1-3 gives (1,2,3),(1,3,0).
        let ok02 = pos(0, 1, 2) && pos(0, 2, 3);
        let ok13 = pos(1, 2, 3) && pos(1, 3, 0);
        let use02 = match (ok02, ok13) {
            (true, true) => {
                let d02 = p3[0].distance_squared(p3[2]);
                let d13 = p3[1].distance_squared(p3[3]);
                if d02 != d13 {
                    d02 < d13
                } else {
                    // Equal diagonals (squares): take the one through the
                    // lexicographically lowest corner, a rule every
                    // neighbouring face applies the same way.
                    let lowest = (0..4).fold(0, |m, i| if lex_less(p3[i], p3[m]) { i } else { m });
                    lowest % 2 == 0
                }
            }
            (true, false) => true,
            (false, true) => false,
            (false, false) => return ear_clip(verts, &p2, &p3),
        };
        let v = verts;
        return Ok(if use02 {
            vec![[v[0], v[1], v[2]], [v[0], v[2], v[3]]]
        } else {
            vec![[v[1], v[2], v[3]], [v[1], v[3], v[0]]]
        });
    }
    ear_clip(verts, &p2, &p3)
}

/// Ear clipping with exact predicates, taking at each step the valid ear of
/// best shape quality (first in polygon order on ties).
fn ear_clip(verts: &[u32], p2: &[DVec2], p3: &[DVec3]) -> Result<Vec<[u32; 3]>, PolygonError> {
    // Total signed area must be positive in the projection; otherwise the
    // polygon is degenerate (or self-overlapping to zero).
    let area2: f64 = (0..p2.len())
        .map(|i| {
            let (a, b) = (p2[i], p2[(i + 1) % p2.len()]);
            a.x * b.y - a.y * b.x
        })
        .sum();
    if area2 <= 0.0 {
        return Err(PolygonError::ZeroArea);
    }
    let mut ring: Vec<usize> = (0..verts.len()).collect();
    let mut out = Vec::with_capacity(verts.len() - 2);
    while ring.len() > 3 {
        let m = ring.len();
        let mut best: Option<(usize, f64)> = None;
        for k in 0..m {
            let (a, b, c) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
            if !is_ear(a, b, c, &ring, p2) {
                continue;
            }
            let q = triangle::quality(p3[a], p3[b], p3[c]);
            if best.is_none_or(|(_, bq)| q > bq) {
                best = Some((k, q));
            }
        }
        let Some((k, _)) = best else {
            return Err(PolygonError::NoEar(
                ring.iter().map(|&i| verts[i]).collect(),
            ));
        };
        let (a, b, c) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
        out.push([verts[a], verts[b], verts[c]]);
        ring.remove(k);
    }
    let (a, b, c) = (ring[0], ring[1], ring[2]);
    if orient2d(p2[a], p2[b], p2[c]) <= 0.0 {
        return Err(PolygonError::NoEar(
            ring.iter().map(|&i| verts[i]).collect(),
        ));
    }
    out.push([verts[a], verts[b], verts[c]]);
    Ok(out)
}

/// Whether `(a, b, c)` is an ear of the ring: strictly convex at `b`, and no
/// other ring vertex in the closed triangle (a vertex on the diagonal `a-c`
/// would leave a zero-area triangle behind).
fn is_ear(a: usize, b: usize, c: usize, ring: &[usize], p2: &[DVec2]) -> bool {
    if orient2d(p2[a], p2[b], p2[c]) <= 0.0 {
        return false;
    }
    ring.iter().all(|&o| {
        o == a
            || o == b
            || o == c
            || orient2d(p2[a], p2[b], p2[o]) < 0.0
            || orient2d(p2[b], p2[c], p2[o]) < 0.0
            || orient2d(p2[c], p2[a], p2[o]) < 0.0
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(points: &[DVec3], tris: &[[u32; 3]]) -> DVec3 {
        tris.iter()
            .map(|t| {
                triangle::area_vector(
                    points[t[0] as usize],
                    points[t[1] as usize],
                    points[t[2] as usize],
                )
            })
            .sum()
    }

    #[test]
    fn square_splits_through_lowest_corner() {
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        // Same square, starting at each corner: the diagonal is always 0-2.
        for s in 0..4u32 {
            let v: Vec<u32> = (0..4).map(|i| (i + s) % 4).collect();
            let t = triangulate_polygon(&p, &v).unwrap();
            let has02 = t.iter().all(|t| t.contains(&0) && t.contains(&2));
            assert!(has02, "start {s}: {t:?}");
        }
    }

    #[test]
    fn rectangle_takes_shorter_diagonal_and_keeps_area() {
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.5, 1.0, 0.0),
            DVec3::new(0.5, 1.0, 0.0),
        ];
        let t = triangulate_polygon(&p, &[0, 1, 2, 3]).unwrap();
        assert!(t.iter().all(|t| t.contains(&1) && t.contains(&3)));
        assert!((area(&p, &t) - DVec3::new(0.0, 0.0, 2.0)).length() < 1e-14);
    }

    #[test]
    fn hanging_points_never_degenerate() {
        // A unit square in the plane x = 1 with a midpoint on every edge,
        // ordered with normal -x.
        let q = |y: f64, z: f64| DVec3::new(1.0, y, z);
        let p = [
            q(0.0, 0.0),
            q(0.0, 0.5),
            q(0.0, 1.0),
            q(0.5, 1.0),
            q(1.0, 1.0),
            q(1.0, 0.5),
            q(1.0, 0.0),
            q(0.5, 0.0),
        ];
        let v: Vec<u32> = (0..8).collect();
        let t = triangulate_polygon(&p, &v).unwrap();
        assert_eq!(t.len(), 6);
        for tri in &t {
            let a =
                triangle::area_vector(p[tri[0] as usize], p[tri[1] as usize], p[tri[2] as usize]);
            assert!(a.x < 0.0, "{tri:?} has area {a}");
        }
        assert!((area(&p, &t) - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-14);
    }

    #[test]
    fn collinear_polygon_is_an_error() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0, DVec3::X * 3.0];
        assert!(triangulate_polygon(&p, &[0, 1, 2, 3]).is_err());
        assert_eq!(
            triangulate_polygon(&p, &[0, 1, 0]),
            Err(PolygonError::RepeatedVertex(0))
        );
    }
}
