//! `CellSoup`: cells as lists of outward-oriented polygons over a point
//! array — the one hand-off format from every meshing stage to the builder.
//!
//! Faces are stored per cell, so a face shared by two cells appears twice
//! (once from each side, opposite orientation); the builder matches them.

use glam::DVec3;

/// Patch label of a face that must end up internal (matched by another cell).
pub const NO_PATCH: u32 = u32::MAX;

/// Cells given face by face over a shared point array.
#[derive(Clone, Debug, Default)]
pub struct CellSoup {
    pub points: Vec<DVec3>,
    /// Vertices of all faces, concatenated.
    pub face_verts: Vec<u32>,
    /// Face `f` has vertices `face_verts[face_start[f]..face_start[f + 1]]`;
    /// `face_start[0] == 0`.
    pub face_start: Vec<u32>,
    /// Patch of each face when it is a boundary face, or [`NO_PATCH`].
    pub face_patch: Vec<u32>,
    /// Cell `c` has faces `cell_start[c]..cell_start[c + 1]`; `cell_start[0] == 0`.
    pub cell_start: Vec<u32>,
    /// Zone (region) of each cell.
    pub cell_zone: Vec<u32>,
}

impl CellSoup {
    pub fn new() -> Self {
        CellSoup {
            face_start: vec![0],
            cell_start: vec![0],
            ..Default::default()
        }
    }

    pub fn n_cells(&self) -> usize {
        self.cell_start.len().saturating_sub(1)
    }

    pub fn n_faces(&self) -> usize {
        self.face_start.len().saturating_sub(1)
    }

    /// Adds a point and returns its id.
    pub fn add_point(&mut self, p: DVec3) -> u32 {
        self.points.push(p);
        (self.points.len() - 1) as u32
    }

    /// Adds a cell from its faces, each `(vertices, patch)` with vertices
    /// ordered so the right-hand normal points out of the cell. Returns the
    /// cell id.
    pub fn add_cell<'a>(
        &mut self,
        faces: impl IntoIterator<Item = (&'a [u32], u32)>,
        zone: u32,
    ) -> u32 {
        for (verts, patch) in faces {
            self.face_verts.extend_from_slice(verts);
            self.face_start.push(self.face_verts.len() as u32);
            self.face_patch.push(patch);
        }
        self.cell_start.push(self.face_patch.len() as u32);
        self.cell_zone.push(zone);
        (self.cell_zone.len() - 1) as u32
    }

    /// Vertices of face `f`.
    #[inline]
    pub fn face(&self, f: usize) -> &[u32] {
        &self.face_verts[self.face_start[f] as usize..self.face_start[f + 1] as usize]
    }

    /// Face ids of cell `c`.
    #[inline]
    pub fn cell_faces(&self, c: usize) -> std::ops::Range<usize> {
        self.cell_start[c] as usize..self.cell_start[c + 1] as usize
    }

    /// Appends all of `other`, its point ids shifted past this soup's points
    /// and its zones shifted by `zone_offset`. Returns the id offset applied
    /// to `other`'s points.
    pub fn append(&mut self, other: &CellSoup, zone_offset: u32) -> u32 {
        let off = self.points.len() as u32;
        self.points.extend_from_slice(&other.points);
        self.append_sharing_points(other, |v| v + off, zone_offset);
        off
    }

    /// Appends `other`'s cells, mapping each of its point ids through `map`
    /// into this soup's points (for stages that share points, like a
    /// cavity's boundary), zones shifted by `zone_offset`.
    pub fn append_sharing_points(
        &mut self,
        other: &CellSoup,
        map: impl Fn(u32) -> u32,
        zone_offset: u32,
    ) {
        let fbase = self.face_patch.len() as u32;
        let vbase = self.face_verts.len() as u32;
        self.face_verts
            .extend(other.face_verts.iter().map(|&v| map(v)));
        self.face_start
            .extend(other.face_start[1..].iter().map(|&s| s + vbase));
        self.face_patch.extend_from_slice(&other.face_patch);
        self.cell_start
            .extend(other.cell_start[1..].iter().map(|&s| s + fbase));
        self.cell_zone
            .extend(other.cell_zone.iter().map(|&z| z + zone_offset));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn append_shifts_ids() {
        let mut a = CellSoup::new();
        for p in [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z] {
            a.add_point(p);
        }
        let faces: [&[u32]; 4] = [&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[0, 3, 2]];
        a.add_cell(faces.iter().map(|f| (*f, NO_PATCH)), 0);
        let mut b = a.clone();
        let off = b.append(&a, 1);
        assert_eq!(off, 4);
        assert_eq!(b.n_cells(), 2);
        assert_eq!(b.face(4), &[4, 6, 5]);
        assert_eq!(b.cell_faces(1), 4..8);
        assert_eq!(b.cell_zone, vec![0, 1]);
    }
}
