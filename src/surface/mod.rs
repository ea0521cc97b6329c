//! The wall surface: vertices, triangles and the patch of each triangle;
//! readers, repair, topology, regions and built-in shapes.

pub mod clip;
pub mod closure;
pub mod edges;
pub mod error;
pub mod info;
pub mod inside;
pub mod intersections;
pub mod orient;
pub mod read;
pub mod regions;
pub mod remesh;
pub mod repair;
pub mod shapes;
pub mod topology;

use glam::DVec3;

/// A triangulated surface with a patch label per triangle.
///
/// Triangles are counter-clockwise seen from the side their normal points
/// to. Topology (edges, shells, regions) lives in separate types built from
/// this one; `Surface` itself is plain data.
#[derive(Clone, Debug, Default)]
pub struct Surface {
    pub points: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Patch index of each triangle, into `patch_names`.
    pub patch: Vec<u32>,
    pub patch_names: Vec<String>,
}

impl Surface {
    /// The unit right tetrahedron (corners at the origin and the three unit
    /// points), facing outward, on one patch `patch`: the smallest closed
    /// surface, for tests.
    #[cfg(test)]
    pub(crate) fn unit_tet(patch: &str) -> Surface {
        Surface::one_patch(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            patch,
        )
    }

    /// A surface of `points` and `triangles`, all on one patch `patch`.
    pub fn one_patch(points: Vec<DVec3>, triangles: Vec<[u32; 3]>, patch: &str) -> Surface {
        let n = triangles.len();
        Surface {
            points,
            triangles,
            patch: vec![0; n],
            patch_names: vec![patch.to_string()],
        }
    }

    /// How many patches the surface has: its names, or more where a
    /// triangle's patch id lies past them.
    pub fn n_patches(&self) -> usize {
        self.patch
            .iter()
            .map(|&p| p as usize + 1)
            .max()
            .unwrap_or(0)
            .max(self.patch_names.len())
    }

    /// The three corner positions of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.points[a as usize],
            self.points[b as usize],
            self.points[c as usize],
        ]
    }
}
