//! Metric queries on single triangles: normal, area, quality, closest point,
//! ray hit. These are floating-point measures, not decisions; decisions go
//! through `predicates`.

use glam::DVec3;

/// Area vector (normal scaled by area) of triangle `abc`.
#[inline]
pub fn area_vector(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    0.5 * (b - a).cross(c - a)
}

/// Unit normal of triangle `abc` (zero for a degenerate triangle).
#[inline]
pub fn normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a).normalize_or_zero()
}

/// Shape quality in [0, 1]: `4√3·area / Σ edge²`; 1 for equilateral,
/// 0 for degenerate.
pub fn quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s == 0.0 {
        return 0.0;
    }
    4.0 * 3f64.sqrt() * area_vector(a, b, c).length() / s
}

/// Smallest interior angle of triangle `abc`, in degrees.
pub fn min_angle_deg(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let ang = |p: DVec3, q: DVec3, r: DVec3| {
        let u = q - p;
        let v = r - p;
        u.cross(v).length().atan2(u.dot(v)).to_degrees()
    };
    ang(a, b, c).min(ang(b, c, a)).min(ang(c, a, b))
}

/// Closest point to `p` on the closed triangle `abc` (Ericson's region test).
pub fn closest_point(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + v * ab;
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + w * ac;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + w * (c - b);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    a + ab * v + ac * w
}

/// Ray parameter `t ∈ [0, tmax]` where `o + t·d` meets triangle `abc`
/// (either side), by Möller–Trumbore; a metric query for distances, not an
/// exact decision.
pub fn ray_hit(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3, tmax: f64) -> Option<f64> {
    let e1 = b - a;
    let e2 = c - a;
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let tv = o - a;
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv;
    (0.0..=tmax).contains(&t).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        assert!(
            closest_point(DVec3::new(0.2, 0.2, 1.0), a, b, c).distance(DVec3::new(0.2, 0.2, 0.0))
                < 1e-15
        );
        assert_eq!(closest_point(DVec3::new(-1.0, -1.0, 0.0), a, b, c), a);
        assert_eq!(
            closest_point(DVec3::new(0.5, -1.0, 0.0), a, b, c),
            DVec3::new(0.5, 0.0, 0.0)
        );
    }

    #[test]
    fn quality_of_equilateral_is_one() {
        let q = quality(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
        );
        assert!((q - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ray_hits_triangle() {
        let t = ray_hit(
            DVec3::new(0.2, 0.2, -1.0),
            DVec3::Z,
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            10.0,
        );
        assert!((t.unwrap() - 1.0).abs() < 1e-15);
    }
}
