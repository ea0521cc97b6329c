//! Tetrahedron quality as a finite-volume solver feels it: the mean ratio
//! (1 for the regular tet, 0 for a flat one; it penalises slivers, needles
//! and caps alike, and so bounds skewness and the non-orthogonality between
//! neighbouring cell centres), and the non-orthogonality angle across a face.

use crate::geom::predicates::orient3d;
use glam::DVec3;

/// Smallest mean ratio any tet made by the mesher, its rescues or its
/// quality pass may have. A tet can be exactly positive and still flat
/// (four boundary points on one octant plane, positive by a rounding hair):
/// checkMesh rejects such cells (aspect ratio ~1/q), so they are never made.
/// checkMesh's aspect ratio of a sliver is about 1/q: at 0.003 it stays
/// near 350, below checkMesh's limit of 1000.
pub const MIN_QUALITY: f64 = 0.003;

/// Mean-ratio quality of tet `abcd`: `12 (3V)^(2/3) / Σ l²`; ≤ 0 when the
/// tet is flat or inverted (sign from the exact `orient3d`).
pub fn mean_ratio(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let o = orient3d(a, b, c, d);
    if o <= 0.0 {
        return if o == 0.0 { 0.0 } else { -1.0 };
    }
    let v = o / 6.0;
    let l2 = (a - b).length_squared()
        + (a - c).length_squared()
        + (a - d).length_squared()
        + (b - c).length_squared()
        + (b - d).length_squared()
        + (c - d).length_squared();
    12.0 * (3.0 * v).powf(2.0 / 3.0) / l2
}

/// Mean ratio of the tet with corner ids `t` over `pts`.
pub fn tet_quality(pts: &[DVec3], t: [u32; 4]) -> f64 {
    let [a, b, c, d] = t.map(|i| pts[i as usize]);
    mean_ratio(a, b, c, d)
}

/// Non-orthogonality in degrees across the face `abc` shared by two tets
/// with centroids `c1` and `c2`: the angle between the centre-to-centre
/// line and the face normal.
pub fn non_orthogonality_deg(a: DVec3, b: DVec3, c: DVec3, c1: DVec3, c2: DVec3) -> f64 {
    non_orthogonality_cos(a, b, c, c1, c2).acos().to_degrees()
}

/// Cosine of [`non_orthogonality_deg`] (1 = orthogonal): compare it with a
/// threshold's cosine to skip the `acos` where only "above or below" matters.
pub fn non_orthogonality_cos(a: DVec3, b: DVec3, c: DVec3, c1: DVec3, c2: DVec3) -> f64 {
    let n = (b - a).cross(c - a);
    let d = c2 - c1;
    (n.dot(d).abs() / (n.length() * d.length())).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_tet_has_quality_one() {
        let a = DVec3::new(1.0, 1.0, 1.0);
        let b = DVec3::new(1.0, -1.0, -1.0);
        let c = DVec3::new(-1.0, 1.0, -1.0);
        let d = DVec3::new(-1.0, -1.0, 1.0);
        let q = mean_ratio(a, b, c, d).max(mean_ratio(a, c, b, d));
        assert!((q - 1.0).abs() < 1e-12);
        let flat = mean_ratio(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.3, 0.3, 0.0));
        assert_eq!(flat, 0.0);
    }
}
