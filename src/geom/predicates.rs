//! Exact geometric predicates (Shewchuk's adaptive arithmetic, `robust` crate).
//!
//! Conventions are hexdom's, not Shewchuk's: `orient3d(a, b, c, d) > 0` means
//! the tetrahedron `abcd` has positive volume in the right-handed sense,
//! i.e. `((b - a) × (c - a)) · (d - a) > 0`: `d` lies on the side that the
//! normal of the counter-clockwise triangle `abc` points to.

use glam::{DVec2, DVec3};

#[inline]
fn c3(p: DVec3) -> robust::Coord3D<f64> {
    robust::Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

#[inline]
fn c2(p: DVec2) -> robust::Coord<f64> {
    robust::Coord { x: p.x, y: p.y }
}

/// Six times the signed volume of tetrahedron `abcd`, with exact sign.
/// Positive when `d` is on the side the normal of triangle `abc` points to.
#[inline]
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    // Four points with one coordinate exactly equal lie in an axis plane:
    // the determinant is exactly zero. Octant faces make this common, and
    // the adaptive predicate would otherwise prove the zero the slow way.
    if (a.x == b.x && a.x == c.x && a.x == d.x)
        || (a.y == b.y && a.y == c.y && a.y == d.y)
        || (a.z == b.z && a.z == c.z && a.z == d.z)
    {
        return 0.0;
    }
    -robust::orient3d(c3(a), c3(b), c3(c), c3(d))
}

/// Twice the signed area of triangle `abc` in the plane, with exact sign.
/// Positive when `abc` is counter-clockwise.
#[inline]
pub fn orient2d(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    robust::orient2d(c2(a), c2(b), c2(c))
}

/// Exact in-sphere test. Positive when `e` lies inside the sphere through
/// `a, b, c, d`, for a positively oriented tetrahedron `abcd` (hexdom's
/// convention); zero when cospherical.
#[inline]
pub fn insphere(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> f64 {
    // robust::insphere is positive inside for Shewchuk-positive orientation,
    // which is the opposite of ours; swapping a and b flips orientation.
    robust::insphere(c3(b), c3(a), c3(c), c3(d), c3(e))
}

/// Sign of a value as -1, 0 or 1.
#[inline]
pub fn sign(x: f64) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Orientation of `d` against triangle `abc` projected to the 2D plane that
/// drops axis `drop` (0 = x, 1 = y, 2 = z). Used for coplanar cases.
#[inline]
pub fn orient2d_dropped(a: DVec3, b: DVec3, c: DVec3, drop: usize) -> f64 {
    let p = |v: DVec3| match drop {
        0 => DVec2::new(v.y, v.z),
        1 => DVec2::new(v.z, v.x),
        _ => DVec2::new(v.x, v.y),
    };
    orient2d(p(a), p(b), p(c))
}

/// Relative error bound of the floating-point orientation determinant
/// `n · (x - a)` with `n = (b - a) × (c - a)`, times its permanent: the
/// bound of Shewchuk's first orient3d filter, (7 + 56ε)ε with ε = 2⁻⁵³
/// (the same three rounded differences, two-by-two minors and sum), taken
/// twice over for margin.
const ORIENT_ERR: f64 = 2.0 * (7.0 + 56.0 * f64::EPSILON / 2.0) * (f64::EPSILON / 2.0);

/// The plane of triangle `abc`, set up for many side tests: its normal and
/// the absolute minors that bound the rounding error of each test.
#[derive(Clone, Copy, Debug)]
pub struct Plane {
    a: DVec3,
    b: DVec3,
    c: DVec3,
    n: DVec3,
    nabs: DVec3,
}

impl Plane {
    /// Plane through `a`, `b`, `c` (normal `(b - a) × (c - a)`).
    #[inline]
    pub fn new(a: DVec3, b: DVec3, c: DVec3) -> Self {
        let (u, v) = (b - a, c - a);
        let n = DVec3::new(
            u.y * v.z - u.z * v.y,
            u.z * v.x - u.x * v.z,
            u.x * v.y - u.y * v.x,
        );
        let nabs = DVec3::new(
            (u.y * v.z).abs() + (u.z * v.y).abs(),
            (u.z * v.x).abs() + (u.x * v.z).abs(),
            (u.x * v.y).abs() + (u.y * v.x).abs(),
        );
        Plane { a, b, c, n, nabs }
    }

    /// Exact sign of `orient3d(a, b, c, x)`: the filter decides when the
    /// determinant clears its error bound, else the exact predicate does.
    #[inline]
    pub fn side(&self, x: DVec3) -> i32 {
        let w = x - self.a;
        let det = self.n.x * w.x + self.n.y * w.y + self.n.z * w.z;
        let perm = self.nabs.x * w.x.abs() + self.nabs.y * w.y.abs() + self.nabs.z * w.z.abs();
        let bound = ORIENT_ERR * perm;
        if det > bound {
            1
        } else if det < -bound {
            -1
        } else {
            sign(orient3d(self.a, self.b, self.c, x))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orient3d_positive_for_right_handed_tet() {
        let o = DVec3::ZERO;
        let v = orient3d(o, DVec3::X, DVec3::Y, DVec3::Z);
        assert!(v > 0.0);
        assert!((v - 1.0).abs() < 1e-15);
        assert!(orient3d(o, DVec3::Y, DVec3::X, DVec3::Z) < 0.0);
        assert_eq!(
            orient3d(o, DVec3::X, DVec3::Y, DVec3::new(0.3, 0.2, 0.0)),
            0.0
        );
    }

    #[test]
    fn orient3d_exact_on_near_degenerate_input() {
        // A point a hair off the plane through three nearly collinear points.
        let a = DVec3::new(0.1, 0.1, 0.1);
        let b = DVec3::new(0.2, 0.2, 0.2 + 1e-17);
        let c = DVec3::new(0.3, 0.3000000000000001, 0.3);
        let d = DVec3::new(1.0, 2.0, 3.0);
        let s1 = sign(orient3d(a, b, c, d));
        let s2 = sign(orient3d(b, a, c, d));
        assert_eq!(s1, -s2);
    }

    #[test]
    fn insphere_matches_convention() {
        let (a, b, c, d) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        assert!(orient3d(a, b, c, d) > 0.0);
        assert!(insphere(a, b, c, d, DVec3::splat(0.25)) > 0.0);
        assert!(insphere(a, b, c, d, DVec3::splat(5.0)) < 0.0);
    }

    #[test]
    fn orient2d_ccw_positive() {
        assert!(orient2d(DVec2::ZERO, DVec2::X, DVec2::Y) > 0.0);
    }

    #[test]
    fn filtered_side_matches_exact_orient3d() {
        // Random points, points on the plane, and points a rounding hair
        // off it (where only the exact fallback can tell).
        let mut u = crate::geom::pseudo_random::uniform(0x2545_f491_4f6c_dd1d);
        let mut r = || u() - 0.5;
        for _ in 0..2000 {
            let a = DVec3::new(r(), r(), r());
            let b = DVec3::new(r(), r(), r());
            let c = DVec3::new(r(), r(), r());
            let pl = Plane::new(a, b, c);
            let (s, t) = (r(), r());
            let on = a + (b - a) * s + (c - a) * t;
            let n = (b - a).cross(c - a);
            for x in [
                DVec3::new(r(), r(), r()),
                on,
                on + n * 1e-17,
                on - n * 1e-17,
                a,
                (a + b) * 0.5,
            ] {
                assert_eq!(pl.side(x), sign(orient3d(a, b, c, x)));
            }
        }
    }
}
