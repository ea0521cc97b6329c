//! The plane of a polygon in space: its Newell normal (robust for
//! non-convex and slightly warped polygons) and the coordinate axis to drop
//! to project it to 2D with the least distortion. The projection only picks
//! a frame; the decisions made in it are exact (`predicates`).

use glam::DVec3;

/// Newell's normal of the polygon whose `n` corners, in order, are
/// `corner(0)`, ..., `corner(n - 1)`: twice its area vector for a planar
/// polygon, zero for a degenerate one.
pub fn newell_normal(n: usize, corner: impl Fn(usize) -> DVec3) -> DVec3 {
    let mut normal = DVec3::ZERO;
    for k in 0..n {
        let (a, b) = (corner(k), corner((k + 1) % n));
        normal += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    normal
}

/// The axis (0 x, 1 y, 2 z) along which `normal` is largest in size, the
/// earlier axis on ties: dropping it projects the polygon best (and along
/// it a segment or a box is longest).
pub fn dominant_axis(normal: DVec3) -> usize {
    let an = normal.abs();
    if an.x >= an.y && an.x >= an.z {
        0
    } else if an.y >= an.z {
        1
    } else {
        2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l_shape_normal_is_twice_its_area_and_drops_z() {
        // An L of area 3 in the plane z = 2, counter-clockwise from +z.
        let p = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
            .map(|(x, y)| DVec3::new(x as f64, y as f64, 2.0));
        let n = newell_normal(p.len(), |k| p[k]);
        assert!((n - DVec3::new(0.0, 0.0, 6.0)).length() < 1e-12, "{n}");
        assert_eq!(dominant_axis(n), 2);
        let back = newell_normal(p.len(), |k| p[p.len() - 1 - k]);
        assert!((back + n).length() < 1e-12);
        assert_eq!(dominant_axis(DVec3::new(-3.0, 1.0, 3.0)), 0);
        assert_eq!(dominant_axis(DVec3::new(0.0, -2.0, 1.0)), 1);
    }
}
