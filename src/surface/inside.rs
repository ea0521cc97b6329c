//! Exact point-in-shell tests: the winding number of a closed, oriented set
//! of triangles around a point, and whether the point lies on one of them.
//!
//! A ray (a long segment) is cast from the point; every crossing is decided
//! by the exact `segment_triangle` test and signed by the exact side of the
//! point against the crossed triangle. When the ray grazes an edge or a
//! vertex, or runs inside a triangle's plane, the count could be wrong, so
//! the ray is thrown away and the next direction of a fixed sequence is
//! tried: the answer is exact and deterministic, never a tolerance.

use crate::geom::intersect::{segment_triangle, SegTri};
use crate::geom::predicates::{orient3d, sign};
use crate::geom::{Aabb, Bvh, DVec3};
use crate::surface::Surface;

/// How many ray directions are tried before giving up. A point off the
/// surface has bad directions only on a set of measure zero, so a handful
/// always suffices in practice; the limit guards against endless loops.
const MAX_RAYS: usize = 64;

/// The winding number of a shell around a point, or that the point is on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Winding {
    /// The point lies on a triangle of the shell (closed triangles).
    OnSurface,
    /// Signed count of the shell's windings around the point: 1 inside a
    /// closed shell whose normals point outward, 0 outside, -1 inside an
    /// inward-oriented one.
    Number(i32),
}

/// Failure of a point-in-shell test.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum InsideError {
    #[error("no ray from point {0:?} avoided the shell's edges after {MAX_RAYS} directions")]
    NoClearRay(DVec3),
}

/// A set of triangles of a [`Surface`], each possibly flipped, with a BVH
/// for ray queries. Build once, query many points.
#[derive(Clone, Debug)]
pub struct Shell {
    /// Surface triangle of each member.
    pub triangles: Vec<u32>,
    /// True when member `i` is used with its orientation reversed.
    pub flipped: Vec<bool>,
    bvh: Bvh,
    bounds: Aabb,
}

impl Shell {
    /// Builds a shell from `(triangle, flipped)` pairs of `surface`.
    /// Precondition: triangle and vertex indices are valid.
    pub fn new(surface: &Surface, members: impl IntoIterator<Item = (u32, bool)>) -> Shell {
        let (triangles, flipped): (Vec<u32>, Vec<bool>) = members.into_iter().unzip();
        let boxes: Vec<Aabb> = triangles
            .iter()
            .map(|&t| Aabb::from_points(&surface.corners(t as usize)))
            .collect();
        let bvh = Bvh::build(&boxes);
        let bounds = bvh.bounds();
        Shell {
            triangles,
            flipped,
            bvh,
            bounds,
        }
    }

    /// A shell of all triangles of `surface`, unflipped.
    pub fn whole(surface: &Surface) -> Shell {
        Shell::new(
            surface,
            (0..surface.triangles.len() as u32).map(|t| (t, false)),
        )
    }

    /// Number of member triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// True for a shell without triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The surface triangle and orientation weight of member `i`.
    #[inline]
    fn member(&self, i: u32) -> Option<(u32, i32)> {
        let w = if self.flipped[i as usize] { -1 } else { 1 };
        Some((self.triangles[i as usize], w))
    }

    /// Exact winding number of the shell around `p`, or `OnSurface`.
    /// Precondition: `surface` is the one the shell was built from.
    pub fn winding(&self, surface: &Surface, p: DVec3) -> Result<Winding, InsideError> {
        winding_in(surface, &self.bvh, &self.bounds, p, |i| self.member(i))
    }
}

/// True when `p` lies on a closed triangle that `member` selects among the
/// primitives of `bvh`, exactly. `member(i)` maps BVH primitive `i` to its
/// `(surface triangle, weight)`, or `None` to ignore it.
pub fn on_surface_in(
    surface: &Surface,
    bvh: &Bvh,
    p: DVec3,
    member: impl Fn(u32) -> Option<(u32, i32)>,
) -> bool {
    let mut on = false;
    bvh.query_box(&Aabb::new(p, p), |i| {
        if on {
            return;
        }
        if let Some((t, _)) = member(i) {
            let [a, b, c] = surface.corners(t as usize);
            // A zero-length segment meets a triangle only when the point is
            // in the closed triangle.
            on = segment_triangle(p, p, a, b, c) != SegTri::Disjoint;
        }
    });
    on
}

/// Exact winding number around `p` of weighted triangles indexed by `bvh`:
/// `member(i)` maps primitive `i` to `(surface triangle, weight)` — weight
/// +1 for the triangle as oriented, -1 flipped, 0 for both sides (they
/// cancel) — or `None` for a triangle not in the set. `bounds` must hold
/// every member. Returns `OnSurface` when `p` is on a member.
pub fn winding_in(
    surface: &Surface,
    bvh: &Bvh,
    bounds: &Aabb,
    p: DVec3,
    member: impl Fn(u32) -> Option<(u32, i32)>,
) -> Result<Winding, InsideError> {
    if bvh.is_empty() || !bounds.contains(p) {
        // Outside the box of every member: no member is on the point, and a
        // ray away from the box crosses nothing.
        return Ok(Winding::Number(0));
    }
    if on_surface_in(surface, bvh, p, &member) {
        return Ok(Winding::OnSurface);
    }
    let reach = 2.0 * (bounds.diagonal() + (p - bounds.center()).length());
    // Node boxes are widened so that round-off in the float slab test never
    // drops a candidate; the exact test decides afterwards.
    let pad = 1e-9 * bounds.diagonal() + f64::MIN_POSITIVE;
    for k in 0..MAX_RAYS {
        let q = p + ray_direction(k) * reach;
        if let Some(w) = count_crossings(surface, bvh, p, q, pad, &member) {
            return Ok(Winding::Number(w));
        }
    }
    Err(InsideError::NoClearRay(p))
}

/// Weighted signed crossings of segment `pq` with the members, or `None`
/// when the segment touches a member's edge or vertex or lies in its plane.
/// Precondition: `p` is on no member and `q` is outside their bounds.
fn count_crossings(
    surface: &Surface,
    bvh: &Bvh,
    p: DVec3,
    q: DVec3,
    pad: f64,
    member: impl Fn(u32) -> Option<(u32, i32)>,
) -> Option<i32> {
    let inv = DVec3::ONE / (q - p);
    let mut total = 0i32;
    let mut clear = true;
    bvh.walk(
        |b| b.inflated(pad).ray_entry(p, inv, 1.0).is_some(),
        |i| {
            let Some((t, weight)) = member(i) else {
                return true;
            };
            if bvh
                .primitive_box(i)
                .inflated(pad)
                .ray_entry(p, inv, 1.0)
                .is_none()
            {
                return true;
            }
            let [a, b, c] = surface.corners(t as usize);
            match segment_triangle(p, q, a, b, c) {
                SegTri::Disjoint => true,
                SegTri::Proper => {
                    // Leaving through the back of a triangle means the point
                    // is on its back side: counts +1, so that an outward
                    // shell winds once around its inside.
                    let crossing = if sign(orient3d(a, b, c, p)) < 0 {
                        1
                    } else {
                        -1
                    };
                    total += weight * crossing;
                    true
                }
                SegTri::Touch | SegTri::Coplanar => {
                    clear = false;
                    false
                }
            }
        },
    );
    clear.then_some(total)
}

/// The `k`-th direction of a fixed, well-spread sequence on the unit sphere
/// (a spherical Fibonacci walk with irrational offsets, so that no direction
/// is axis-aligned: axis-aligned rays hit the edges of structured grids).
fn ray_direction(k: usize) -> DVec3 {
    const G1: f64 = 0.618_033_988_749_894_9;
    const G2: f64 = 0.754_877_666_246_692_7;
    let kf = k as f64;
    let z = 1.0 - 2.0 * (0.377_123_4 + kf * G1).fract();
    let phi = std::f64::consts::TAU * (0.141_592_65 + kf * G2).fract();
    let s = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(s * phi.cos(), s * phi.sin(), z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube, two triangles per side, outward.
    fn cube() -> Surface {
        crate::surface::shapes::box_surface(DVec3::ZERO, DVec3::ONE, 1.0, "cube").unwrap()
    }

    #[test]
    fn cube_inside_outside_on() {
        let s = cube();
        let shell = Shell::whole(&s);
        let w = |p: DVec3| shell.winding(&s, p).unwrap();
        assert_eq!(w(DVec3::splat(0.5)), Winding::Number(1));
        // On the centre of a face: the axis-free rays must still work.
        assert_eq!(w(DVec3::new(0.5, 0.5, 0.0)), Winding::OnSurface);
        // On a face diagonal and on a corner.
        assert_eq!(w(DVec3::new(0.25, 0.25, 0.0)), Winding::OnSurface);
        assert_eq!(w(DVec3::ONE), Winding::OnSurface);
        // Just off a face, both sides (exact).
        let e = 1e-300;
        assert_eq!(w(DVec3::new(0.5, 0.5, e)), Winding::Number(1));
        assert_eq!(w(DVec3::new(0.5, 0.5, -e)), Winding::Number(0));
        assert_eq!(w(DVec3::new(2.0, 0.5, 0.5)), Winding::Number(0));
        // A point level with the faces' planes, outside: rays from it may
        // graze, the retry handles it.
        assert_eq!(w(DVec3::new(1.0, 0.5, 2.0)), Winding::Number(0));
        assert_eq!(w(DVec3::new(0.5, 0.5, 1.0 - 1e-12)), Winding::Number(1));
    }

    #[test]
    fn flipped_shell_winds_negatively() {
        let s = cube();
        let shell = Shell::new(&s, (0..12).map(|t| (t, true)));
        assert_eq!(
            shell.winding(&s, DVec3::splat(0.5)).unwrap(),
            Winding::Number(-1)
        );
    }

    #[test]
    fn directions_are_unit_and_distinct() {
        for k in 0..MAX_RAYS {
            let d = ray_direction(k);
            assert!((d.length() - 1.0).abs() < 1e-12);
            for j in 0..k {
                assert!(d.dot(ray_direction(j)) < 0.9999);
            }
        }
    }
}
