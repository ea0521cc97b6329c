//! Built-in shapes, triangulated to a requested edge size with well-shaped
//! triangles, counter-clockwise seen from outside (normals point outward):
//! sphere, ellipsoid, box, capped cylinder and the DARPA SUBOFF bare hull.
//! Every shape takes the patch name its triangles get.

pub mod cube_sphere;
pub mod cuboid;
pub mod revolve;
pub mod sphere;
pub mod suboff;

pub use cube_sphere::cube_sphere;
pub use cuboid::{box_surface, box_surface_named};
pub use revolve::cylinder;
pub use sphere::{ellipsoid, icosphere, icosphere_levels};
pub use suboff::{suboff, suboff_radius_ft};

use super::Surface;
use glam::DVec3;

/// Upper bound on the triangles a built-in shape may produce; a size that
/// asks for more is almost certainly a unit mistake.
pub const MAX_TRIANGLES: usize = 50_000_000;

/// Invalid arguments to a built-in shape.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ShapeError {
    #[error("{shape}: {what} must be finite and positive, got {value}")]
    NotPositive {
        shape: &'static str,
        what: &'static str,
        value: f64,
    },
    #[error("{shape}: {what} must be finite, got {value:?}")]
    NotFinite {
        shape: &'static str,
        what: &'static str,
        value: DVec3,
    },
    #[error("{shape}: {why}")]
    Invalid { shape: &'static str, why: String },
    #[error("{shape}: size {size} would need about {estimate} triangles (limit {MAX_TRIANGLES}); use a larger size")]
    TooFine {
        shape: &'static str,
        size: f64,
        estimate: f64,
    },
}

/// Checks that `value` is finite and positive.
pub(crate) fn positive(
    shape: &'static str,
    what: &'static str,
    value: f64,
) -> Result<f64, ShapeError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ShapeError::NotPositive { shape, what, value })
    }
}

/// Checks that every coordinate of `value` is finite.
pub(crate) fn finite(
    shape: &'static str,
    what: &'static str,
    value: DVec3,
) -> Result<DVec3, ShapeError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ShapeError::NotFinite { shape, what, value })
    }
}

/// The checks every shape makes of its input, in order: each of `points`
/// finite, then each of `lengths` finite and positive; the first failure
/// names the shape and the input.
pub(crate) fn check_inputs(
    shape: &'static str,
    points: &[(&'static str, DVec3)],
    lengths: &[(&'static str, f64)],
) -> Result<(), ShapeError> {
    for &(what, p) in points {
        finite(shape, what, p)?;
    }
    for &(what, x) in lengths {
        positive(shape, what, x)?;
    }
    Ok(())
}

/// Refuses sizes that would give more than [`MAX_TRIANGLES`] triangles,
/// estimated from the area to cover.
pub(crate) fn check_count(shape: &'static str, area: f64, size: f64) -> Result<(), ShapeError> {
    let estimate = area / (0.43 * size * size);
    if estimate > MAX_TRIANGLES as f64 {
        Err(ShapeError::TooFine {
            shape,
            size,
            estimate,
        })
    } else {
        Ok(())
    }
}

/// Joins surfaces into one: points and triangles appended in order, patches
/// with equal names merged. Vertices are not merged, so separate shapes stay
/// separate shells.
pub fn combine(parts: &[Surface]) -> Surface {
    let mut out = Surface::default();
    for s in parts {
        let base = out.points.len() as u32;
        out.points.extend_from_slice(&s.points);
        out.triangles
            .extend(s.triangles.iter().map(|t| t.map(|v| v + base)));
        let map: Vec<u32> = s
            .patch_names
            .iter()
            .map(
                |name| match out.patch_names.iter().position(|n| n == name) {
                    Some(i) => i as u32,
                    None => {
                        out.patch_names.push(name.clone());
                        (out.patch_names.len() - 1) as u32
                    }
                },
            )
            .collect();
        out.patch.extend(s.patch.iter().map(|&p| map[p as usize]));
    }
    out
}
