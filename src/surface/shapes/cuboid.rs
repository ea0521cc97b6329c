//! Axis-aligned boxes: each face a structured grid of near-square cells,
//! each cell split into two right triangles along alternating diagonals.
//! The grid is one lattice over the whole box, so faces share their edge
//! vertices and the surface is closed.

use super::{check_count, check_inputs, ShapeError};
use crate::surface::Surface;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// A box `[min, max]` with grid cells of sides at most `size` (the cell
/// diagonals are up to `√2·size`), all faces in patch `patch`.
pub fn box_surface(min: DVec3, max: DVec3, size: f64, patch: &str) -> Result<Surface, ShapeError> {
    box_surface_named(min, max, size, [patch; 6])
}

/// A box like [`box_surface`] with a patch per face, in the order
/// x-min, x-max, y-min, y-max, z-min, z-max; equal names share a patch.
pub fn box_surface_named(
    min: DVec3,
    max: DVec3,
    size: f64,
    face_patches: [&str; 6],
) -> Result<Surface, ShapeError> {
    const SHAPE: &str = "box";
    let corners = [("min corner", min), ("max corner", max)];
    check_inputs(SHAPE, &corners, &[("size", size)])?;
    let ext = max - min;
    let extents = [
        ("x extent (max - min)", ext.x),
        ("y extent (max - min)", ext.y),
        ("z extent (max - min)", ext.z),
    ];
    check_inputs(SHAPE, &[], &extents)?;
    let area = 2.0 * (ext.x * ext.y + ext.y * ext.z + ext.z * ext.x);
    check_count(SHAPE, area, size)?;
    let cells: [usize; 3] = std::array::from_fn(|k| ((ext[k] / size).ceil() as usize).max(1));
    // Lattice coordinate → position; the last plane is exactly `max`.
    let coord = |k: usize, i: usize| -> f64 {
        if i == cells[k] {
            max[k]
        } else {
            min[k] + ext[k] * (i as f64 / cells[k] as f64)
        }
    };
    let mut patch_names: Vec<String> = vec![];
    let mut face_patch = [0u32; 6];
    for (f, name) in face_patches.iter().enumerate() {
        face_patch[f] = match patch_names.iter().position(|n| n == name) {
            Some(i) => i as u32,
            None => {
                patch_names.push(name.to_string());
                (patch_names.len() - 1) as u32
            }
        };
    }
    let mut index: FxHashMap<[usize; 3], u32> = FxHashMap::default();
    let mut points = vec![];
    let mut triangles = vec![];
    let mut patch = vec![];
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for high in [false, true] {
            let level = if high { cells[axis] } else { 0 };
            let mut vid = |i: usize, j: usize| -> u32 {
                let mut key = [0usize; 3];
                key[axis] = level;
                key[u] = i;
                key[v] = j;
                *index.entry(key).or_insert_with(|| {
                    points.push(DVec3::new(
                        coord(0, key[0]),
                        coord(1, key[1]),
                        coord(2, key[2]),
                    ));
                    (points.len() - 1) as u32
                })
            };
            let pid = face_patch[2 * axis + high as usize];
            for i in 0..cells[u] {
                for j in 0..cells[v] {
                    let (a, b, c, d) = (vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1));
                    // (u, v, axis) is right-handed, so a→b→c→d turns about
                    // +axis: keep it on the high face, reverse it on the low.
                    let quad = if high { [a, b, c, d] } else { [a, d, c, b] };
                    // Alternate diagonals so that no direction is favoured.
                    let tris = if (i + j) % 2 == 0 {
                        [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
                    } else {
                        [[quad[0], quad[1], quad[3]], [quad[1], quad[2], quad[3]]]
                    };
                    triangles.extend_from_slice(&tris);
                    patch.extend_from_slice(&[pid, pid]);
                }
            }
        }
    }
    Ok(Surface {
        points,
        triangles,
        patch,
        patch_names,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::edges::EdgeMap;

    #[test]
    fn box_is_closed_outward_and_exact() {
        let (lo, hi) = (DVec3::new(-1.0, 0.0, 2.0), DVec3::new(2.0, 1.0, 2.5));
        let s =
            box_surface_named(lo, hi, 0.3, ["in", "out", "side", "side", "side", "side"]).unwrap();
        assert_eq!(s.patch_names, vec!["in", "out", "side"]);
        let m = EdgeMap::build(&s.triangles);
        for e in 0..m.n_edges() {
            let u = m.uses_of(e);
            assert_eq!(u.len(), 2);
            assert_ne!(u[0].forward, u[1].forward);
        }
        let v: f64 = (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        assert!((v - 1.5).abs() < 1e-12, "volume {v}");
        for t in 0..s.triangles.len() {
            let [a, b, c] = s.corners(t);
            let n = (b - a).cross(c - a);
            let centre = (a + b + c) / 3.0 - (lo + hi) / 2.0;
            // Outward: the normal has the sign of the offset from the centre
            // along its axis.
            let k = n.abs().max_position();
            assert!(n[k] * centre[k] > 0.0);
            for e in [b - a, c - b, a - c] {
                assert!(e.length() <= 0.3 * 2f64.sqrt() + 1e-12);
            }
        }
    }

    #[test]
    fn flat_box_is_an_error() {
        assert!(box_surface(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0), 0.1, "b").is_err());
    }
}
