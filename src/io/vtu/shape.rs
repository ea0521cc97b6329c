//! Cells numbered as VTK shapes: a cell that is exactly a hexahedron,
//! wedge (prism), pyramid or tetrahedron gets its vertices in the order
//! VTK's cell model requires, checked face by face against the model.
//! The base face is chosen by a fixed rule (the first face reversed for a
//! hexahedron or tetrahedron, the first triangle for a wedge, the quad
//! reversed for a pyramid) and the other vertices are reached along the
//! edge leaving each base vertex.

use crate::mesh::polymesh::PolyMesh;

pub(super) const VTK_TETRA: u8 = 10;
pub(super) const VTK_HEXAHEDRON: u8 = 12;
pub(super) const VTK_WEDGE: u8 = 13;
pub(super) const VTK_PYRAMID: u8 = 14;
pub(super) const VTK_POLYHEDRON: u8 = 42;

// VTK's cell models as outward faces over the model's vertex numbers.
const HEX_FACES: &[&[usize]] = &[
    &[0, 4, 7, 3],
    &[1, 2, 6, 5],
    &[0, 1, 5, 4],
    &[3, 7, 6, 2],
    &[0, 3, 2, 1],
    &[4, 5, 6, 7],
];
const WEDGE_FACES: &[&[usize]] = &[
    &[0, 1, 2],
    &[3, 5, 4],
    &[0, 3, 4, 1],
    &[1, 4, 5, 2],
    &[2, 5, 3, 0],
];
const PYR_FACES: &[&[usize]] = &[
    &[0, 3, 2, 1],
    &[0, 1, 4],
    &[1, 2, 4],
    &[2, 3, 4],
    &[3, 0, 4],
];
const TET_FACES: &[&[usize]] = &[&[0, 1, 3], &[1, 2, 3], &[2, 0, 3], &[0, 2, 1]];

/// A cell's faces, outward, as vertex lists in one flat array: filled
/// again for each cell, so numbering a cell allocates nothing per face.
#[derive(Default)]
pub(super) struct CellFaces {
    pub(super) verts: Vec<u32>,
    /// Face `i` is `verts[end[i - 1]..end[i]]` (from 0 for the first).
    end: Vec<usize>,
}

impl CellFaces {
    /// Cell `cell`'s faces `faces`, each turned to face out of the cell.
    pub(super) fn fill(&mut self, mesh: &PolyMesh, cell: usize, faces: &[u32]) {
        self.verts.clear();
        self.end.clear();
        for &f in faces {
            let v = mesh.face(f as usize);
            if mesh.owner[f as usize] as usize == cell {
                self.verts.extend_from_slice(v);
            } else {
                self.verts.extend(v.iter().rev());
            }
            self.end.push(self.verts.len());
        }
    }

    pub(super) fn len(&self) -> usize {
        self.end.len()
    }

    fn face(&self, i: usize) -> &[u32] {
        let start = if i == 0 { 0 } else { self.end[i - 1] };
        &self.verts[start..self.end[i]]
    }

    pub(super) fn iter(&self) -> impl Iterator<Item = &[u32]> {
        (0..self.len()).map(|i| self.face(i))
    }
}

fn same_cycle(a: &[u32], b: &[u32]) -> bool {
    a.len() == b.len()
        && b.iter()
            .position(|&x| x == a[0])
            .is_some_and(|j| (0..a.len()).all(|i| a[i] == b[(j + i) % b.len()]))
}

/// Tries to number the cell's vertices as VTK model `model` with the given
/// base face (model vertices `0..base.len()`), the rest reached by the edge
/// leaving each base vertex; checks every model face against the cell.
fn match_model(
    faces: &CellFaces,
    base: Vec<u32>,
    model: &[&[usize]],
    n_verts: usize,
) -> Option<Vec<u32>> {
    let nb = base.len();
    let mut verts = base;
    if n_verts == nb + 1 {
        // Apex: the one vertex not in the base.
        let apex = *faces.verts.iter().find(|v| !verts.contains(v))?;
        verts.push(apex);
    } else {
        for k in 0..nb {
            let (b, base) = (verts[k], &verts[..nb]);
            let up = faces.iter().find_map(|f| {
                (0..f.len()).find_map(|i| {
                    let (x, y) = (f[i], f[(i + 1) % f.len()]);
                    if x == b && !base.contains(&y) {
                        Some(y)
                    } else if y == b && !base.contains(&x) {
                        Some(x)
                    } else {
                        None
                    }
                })
            })?;
            verts.push(up);
        }
    }
    if verts.len() != n_verts {
        return None;
    }
    for mf in model {
        // Model faces have 3 or 4 vertices: no allocation per face.
        let mut want = [0u32; 4];
        for (w, &i) in want.iter_mut().zip(mf.iter()) {
            *w = verts[i];
        }
        let want = &want[..mf.len()];
        if !faces.iter().any(|f| same_cycle(want, f)) {
            return None;
        }
    }
    Some(verts)
}

/// VTK type and vertex numbering of a cell when it is exactly a VTK shape.
pub(super) fn vtk_shape(faces: &CellFaces) -> Option<(u8, Vec<u32>)> {
    let n_tri = faces.iter().filter(|f| f.len() == 3).count();
    let n_quad = faces.iter().filter(|f| f.len() == 4).count();
    let rev = |f: &[u32]| f.iter().rev().copied().collect::<Vec<u32>>();
    match (faces.len(), n_tri, n_quad) {
        (6, 0, 6) => {
            match_model(faces, rev(faces.face(0)), HEX_FACES, 8).map(|v| (VTK_HEXAHEDRON, v))
        }
        (5, 2, 3) => {
            let t = faces.iter().find(|f| f.len() == 3)?;
            match_model(faces, t.to_vec(), WEDGE_FACES, 6).map(|v| (VTK_WEDGE, v))
        }
        (5, 4, 1) => {
            let q = faces.iter().find(|f| f.len() == 4)?;
            match_model(faces, rev(q), PYR_FACES, 5).map(|v| (VTK_PYRAMID, v))
        }
        (4, 4, 0) => match_model(faces, rev(faces.face(0)), TET_FACES, 4).map(|v| (VTK_TETRA, v)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The faces given as vertex lists, already outward.
    fn cell_of(lists: &[Vec<u32>]) -> CellFaces {
        let mut c = CellFaces::default();
        for f in lists {
            c.verts.extend_from_slice(f);
            c.end.push(c.verts.len());
        }
        c
    }

    #[test]
    fn unit_hex_is_vtk_hexahedron() {
        // Outward faces of the unit cube, vertex i at (i&1, (i>>1)&1, i>>2).
        let faces: Vec<Vec<u32>> = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        let (ty, v) = vtk_shape(&cell_of(&faces)).unwrap();
        assert_eq!(ty, VTK_HEXAHEDRON);
        // The VTK base 0-1-2-3 has its normal towards 4-5-6-7.
        let base: Vec<u32> = v[..4].to_vec();
        assert!(same_cycle(
            &base.iter().rev().copied().collect::<Vec<_>>(),
            &faces[0]
        ));
        // A face split in two makes it a polyhedron.
        let mut split = faces.clone();
        split[0] = vec![0, 2, 3];
        split.push(vec![0, 3, 1]);
        assert!(vtk_shape(&cell_of(&split)).is_none());
    }
}
