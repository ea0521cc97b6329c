//! Cells numbered as VTK shapes: a cell that is exactly a hexahedron,
//! wedge (prism), pyramid or tetrahedron gets its vertices in the order
//! VTK's cell model requires, checked face by face against the model.
//! The base face is chosen by a fixed rule (the first face reversed for a
//! hexahedron or tetrahedron, the first triangle reversed for a wedge, the
//! quad reversed for a pyramid) and the other vertices are reached along the
//! edge leaving each base vertex.
//!
//! The cell is worked on in local vertex numbers (at most 8, else it is no
//! VTK shape) with a table of its directed edges, so a cell costs a few
//! dozen small-array steps: no search of its faces per vertex or per
//! model face, and no allocation. The faces are read where they are (the
//! mesh's face lists, each with the side the cell is on), not copied.

use super::NEIGHBOUR_SIDE;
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
// The wedge's triangle 0-1-2 turns (right-hand rule) toward 3-4-5, as in
// VTK's parametric wedge: VTK 9's volume and quality filters give the
// other turn a negative volume.
const WEDGE_FACES: &[&[usize]] = &[
    &[0, 2, 1],
    &[3, 4, 5],
    &[0, 1, 4, 3],
    &[1, 2, 5, 4],
    &[2, 0, 3, 5],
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
    /// A cell's faces `faces` (a row of the cell's face lists, those it is
    /// the neighbour of marked with [`NEIGHBOUR_SIDE`]), each turned to
    /// face out of the cell. The vertices are pushed one by one: a face has
    /// a handful, fewer than make a call to copy them pay.
    pub(super) fn fill(&mut self, mesh: &PolyMesh, faces: &[u32]) {
        self.verts.clear();
        self.end.clear();
        for &f in faces {
            let v = mesh.face((f & !NEIGHBOUR_SIDE) as usize);
            if f & NEIGHBOUR_SIDE == 0 {
                for &x in v {
                    self.verts.push(x);
                }
            } else {
                for &x in v.iter().rev() {
                    self.verts.push(x);
                }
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

/// The faces of one cell as the numbering reads them: face `i`'s vertex
/// list and whether it is walked backwards to face out of the cell.
pub(super) trait Faces {
    fn count(&self) -> usize;
    fn face(&self, i: usize) -> (&[u32], bool);
}

impl Faces for CellFaces {
    fn count(&self) -> usize {
        self.len()
    }

    fn face(&self, i: usize) -> (&[u32], bool) {
        (CellFaces::face(self, i), false)
    }
}

/// A cell's faces in the mesh: its row of the cell face lists, those it
/// is the neighbour of marked with [`NEIGHBOUR_SIDE`].
pub(super) struct MeshCell<'a> {
    pub(super) mesh: &'a PolyMesh,
    pub(super) row: &'a [u32],
}

impl Faces for MeshCell<'_> {
    #[inline]
    fn count(&self) -> usize {
        self.row.len()
    }

    #[inline]
    fn face(&self, i: usize) -> (&[u32], bool) {
        let f = self.row[i];
        (
            self.mesh.face((f & !NEIGHBOUR_SIDE) as usize),
            f & NEIGHBOUR_SIDE != 0,
        )
    }
}

/// A cell's vertices in the order of a VTK cell model (at most 8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Numbered {
    pub(super) ty: u8,
    verts: [u32; 8],
    n: usize,
}

impl Numbered {
    pub(super) fn verts(&self) -> &[u32] {
        &self.verts[..self.n]
    }
}

/// Face-vertex entries of the largest VTK shape (a hexahedron's 6 × 4).
const MAX_ENTRIES: usize = 24;

/// Faces of the VTK shape with the most (a hexahedron's 6).
const MAX_FACES: usize = 6;

/// Slots of [`Local::new`]'s table of ids (a power of two, four times the
/// most ids a VTK shape has).
const SLOTS: usize = 32;

/// The slot of [`Local::new`]'s table where the search for id `v` starts
/// (Fibonacci hashing: the top bits of `v` times 2^32 over the golden ratio).
fn home_slot(v: u32) -> usize {
    (v.wrapping_mul(0x9e37_79b1) >> (32 - SLOTS.trailing_zeros())) as usize
}

/// A candidate cell in local vertex numbers: `ids[l]` is local vertex
/// `l`'s id, `lv` the faces' entries in local numbers (face `i` is
/// `lv[start[i]..start[i + 1]]`), and `edge[a][b]` the face holding the
/// directed edge `a → b` and the entry of `a` in it, packed by
/// [`Local::slot`] (0: none). The entry an edge leads to makes a model
/// face's check a walk from a known place: no search in the face.
struct Local {
    ids: [u32; 8],
    n: usize,
    lv: [u8; MAX_ENTRIES],
    start: [u8; MAX_FACES + 1],
    edge: [[u8; 8]; 8],
}

impl Local {
    /// The edge table's value for entry `e` of face `i`: never 0, and
    /// both fit (at most 6 faces, 24 entries).
    fn slot(i: usize, e: usize) -> u8 {
        (i << 5 | (e + 1)) as u8
    }

    /// The face and entry a nonzero edge-table value holds.
    fn unslot(v: u8) -> (usize, usize) {
        ((v >> 5) as usize, (v & 31) as usize - 1)
    }

    /// The cell in local numbers; `None` when it has more than 8 vertices
    /// or a directed edge in two faces (so it is no VTK shape: each model's
    /// faces use each directed edge once). Precondition: at most
    /// [`MAX_FACES`] faces of [`MAX_ENTRIES`] entries in all (the face
    /// counts of a model, which [`vtk_shape`] checks first).
    fn new(faces: &impl Faces) -> Option<Local> {
        let mut l = Local {
            ids: [0; 8],
            n: 0,
            lv: [0; MAX_ENTRIES],
            start: [0; MAX_FACES + 1],
            edge: [[0; 8]; 8],
        };
        // Each id finds its local number in a small hash table (open
        // addressing, at most 8 of its slots taken): a probe or two per
        // entry, where comparing against every id taken so far costs
        // several times more (and a compare of all eight at once waits on
        // the store of the id taken just before).
        let mut table = [0u64; SLOTS];
        let mut end = [0usize; MAX_FACES];
        let mut e = 0;
        for (i, end) in end.iter_mut().enumerate().take(faces.count()) {
            let (v, rev) = faces.face(i);
            let last = v.len() - 1;
            for k in 0..v.len() {
                let x = v[if rev { last - k } else { k }];
                let key = u64::from(x) + 1;
                let mut h = home_slot(x);
                let local = loop {
                    let t = table[h];
                    if t == 0 {
                        if l.n == 8 {
                            return None;
                        }
                        table[h] = key << 8 | l.n as u64;
                        l.ids[l.n] = x;
                        l.n += 1;
                        break l.n - 1;
                    }
                    if t >> 8 == key {
                        break (t & 0xff) as usize;
                    }
                    h = (h + 1) % SLOTS;
                };
                l.lv[e] = local as u8;
                e += 1;
            }
            *end = e;
        }
        let mut start = 0;
        for (i, &end) in end.iter().enumerate().take(faces.count()) {
            l.start[i] = start as u8;
            // Each edge from the entry before (the last, for the first) to
            // the entry at hand; local numbers are below 8, which the masks
            // tell the compiler.
            let f = &l.lv[start..end];
            let (mut a, mut ea) = (f[f.len() - 1] as usize & 7, end - 1);
            for (e, &b) in (start..end).zip(f) {
                let b = b as usize & 7;
                let slot = &mut l.edge[a][b];
                if *slot != 0 {
                    return None;
                }
                *slot = Local::slot(i, ea);
                (a, ea) = (b, e);
            }
            start = end;
        }
        l.start[faces.count()] = start as u8;
        Some(l)
    }

    /// Face `i` in local numbers.
    fn face(&self, i: usize) -> &[u8] {
        &self.lv[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Numbers the cell as `model` over the base face `base` (local
    /// numbers, model vertices `0..base.len()`): the lowest vertex off the
    /// base for a model of one more vertex, else the lowest vertex off the
    /// base sharing an edge with each base vertex; then checks that every
    /// model face is a face of the cell, by the one face holding its first
    /// directed edge. Returns the numbering in vertex ids.
    fn number(&self, base: &[u8], model: &[&[usize]], n_verts: usize) -> Option<[u32; 8]> {
        let nb = base.len();
        if self.n != n_verts {
            return None;
        }
        let mut verts = [0u8; 8];
        verts[..nb].copy_from_slice(base);
        let on_base = base.iter().fold(0u32, |m, &b| m | 1 << b);
        let off_base = (0..self.n as u8).filter(|&v| on_base & 1 << v == 0);
        if n_verts == nb + 1 {
            verts[nb] = off_base.clone().next()?;
        } else if n_verts == 2 * nb {
            for k in 0..nb {
                let b = base[k] as usize;
                verts[nb + k] = off_base
                    .clone()
                    .find(|&y| self.edge[b][y as usize] != 0 || self.edge[y as usize][b] != 0)?;
            }
        } else {
            return None;
        }
        for mf in model {
            let (v0, v1) = (verts[mf[0]], verts[mf[1]]);
            let slot = self.edge[v0 as usize][v1 as usize];
            if slot == 0 {
                return None;
            }
            let (i, e) = Local::unslot(slot);
            let (lo, hi) = (self.start[i] as usize, self.start[i + 1] as usize);
            if hi - lo != mf.len() {
                return None;
            }
            // Entry e is v0, followed in its face by v1: walk on from there.
            let mut j = e;
            for &m in &mf[1..] {
                j = if j + 1 == hi { lo } else { j + 1 };
                if self.lv[j] != verts[m] {
                    return None;
                }
            }
        }
        let mut out = [0u32; 8];
        for (o, &v) in out.iter_mut().zip(&verts[..n_verts]) {
            *o = self.ids[v as usize];
        }
        Some(out)
    }
}

/// VTK type and vertex numbering of a cell when it is exactly a VTK shape.
///
/// Precondition: no face repeats a vertex (the builder refuses such
/// faces). Under it a cell that is a model has exactly the model's faces,
/// so each base vertex has one edge off the base, and the numbering does
/// not depend on the order edges are looked at.
pub(super) fn vtk_shape(faces: &impl Faces) -> Option<Numbered> {
    let (mut n_tri, mut n_quad) = (0, 0);
    for i in 0..faces.count() {
        match faces.face(i).0.len() {
            3 => n_tri += 1,
            4 => n_quad += 1,
            _ => {}
        }
    }
    let (ty, model, n_verts) = match (faces.count(), n_tri, n_quad) {
        (6, 0, 6) => (VTK_HEXAHEDRON, HEX_FACES, 8),
        (5, 2, 3) => (VTK_WEDGE, WEDGE_FACES, 6),
        (5, 4, 1) => (VTK_PYRAMID, PYR_FACES, 5),
        (4, 4, 0) => (VTK_TETRA, TET_FACES, 4),
        _ => return None,
    };
    let local = Local::new(faces)?;
    let first = |len: usize| (0..faces.count()).find(|&i| local.face(i).len() == len);
    // The base face: its index and whether it is reversed.
    let (bi, rev) = match ty {
        VTK_HEXAHEDRON | VTK_TETRA => (0, true),
        _ => (first(if ty == VTK_WEDGE { 3 } else { 4 })?, true),
    };
    let f = local.face(bi);
    let mut base = [0u8; 4];
    for (k, b) in base.iter_mut().take(f.len()).enumerate() {
        *b = if rev { f[f.len() - 1 - k] } else { f[k] };
    }
    let verts = local.number(&base[..f.len()], model, n_verts)?;
    Some(Numbered {
        ty,
        verts,
        n: n_verts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// True when `a` and `b` are the same cycle of vertices (any rotation).
    fn same_cycle(a: &[u32], b: &[u32]) -> bool {
        a.len() == b.len()
            && b.iter()
                .position(|&x| x == a[0])
                .is_some_and(|j| (0..a.len()).all(|i| a[i] == b[(j + i) % b.len()]))
    }

    /// The faces given as vertex lists, already outward.
    fn cell_of(lists: &[Vec<u32>]) -> CellFaces {
        let mut c = CellFaces::default();
        for f in lists {
            c.verts.extend_from_slice(f);
            c.end.push(c.verts.len());
        }
        c
    }

    /// Outward faces of the unit cube, vertex i at (i&1, (i>>1)&1, i>>2).
    fn unit_cube_faces() -> Vec<Vec<u32>> {
        vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ]
    }

    #[test]
    fn unit_hex_is_vtk_hexahedron() {
        let faces = unit_cube_faces();
        let numbered = vtk_shape(&cell_of(&faces)).unwrap();
        assert_eq!(numbered.ty, VTK_HEXAHEDRON);
        let v = numbered.verts();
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

    /// Eight ids whose searches all start at one slot of the table (so
    /// each new id probes past the others, round the table's end too)
    /// number the cube as its plain ids do.
    #[test]
    fn colliding_ids_number_as_plain_ids() {
        let faces = unit_cube_faces();
        let plain = vtk_shape(&cell_of(&faces)).unwrap();
        let last = SLOTS - 1;
        let ids: Vec<u32> = (0u32..).filter(|&v| home_slot(v) == last).take(8).collect();
        let relabelled: Vec<Vec<u32>> = faces
            .iter()
            .map(|f| f.iter().map(|&v| ids[v as usize]).collect())
            .collect();
        let numbered = vtk_shape(&cell_of(&relabelled)).unwrap();
        assert_eq!(numbered.ty, plain.ty);
        let expected: Vec<u32> = plain.verts().iter().map(|&v| ids[v as usize]).collect();
        assert_eq!(numbered.verts(), &expected[..]);
    }
}
