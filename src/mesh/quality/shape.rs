//! Cell shapes by OpenFOAM's matching rules, as checkMesh counts them.

use crate::mesh::polymesh::PolyMesh;
use rayon::prelude::*;

/// OpenFOAM's cell shapes, as checkMesh counts them, in the order of their
/// codes (hex 0 … polyhedron 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CellShape {
    Hex,
    Prism,
    Wedge,
    Pyramid,
    TetWedge,
    Tet,
    Polyhedron,
}

impl CellShape {
    /// Every shape, in code order.
    pub const ALL: [CellShape; 7] = [
        CellShape::Hex,
        CellShape::Prism,
        CellShape::Wedge,
        CellShape::Pyramid,
        CellShape::TetWedge,
        CellShape::Tet,
        CellShape::Polyhedron,
    ];

    /// The shape's code: its place in [`CellShape::ALL`] (and the `cellShape`
    /// value the VTU writer gives it).
    pub fn code(self) -> usize {
        self as usize
    }

    /// checkMesh's name of the shape.
    pub fn name(self) -> &'static str {
        match self {
            CellShape::Hex => "hex",
            CellShape::Prism => "prism",
            CellShape::Wedge => "wedge",
            CellShape::Pyramid => "pyramid",
            CellShape::TetWedge => "tetWedge",
            CellShape::Tet => "tet",
            CellShape::Polyhedron => "polyhedron",
        }
    }
}

/// The five classes the report's shape table and the slice picture tell
/// apart: checkMesh's shapes, with wedges and tet-wedges counted as prisms
/// (they are collapsed prisms).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShapeClass {
    Hex,
    Prism,
    Tet,
    Pyramid,
    Polyhedron,
}

impl ShapeClass {
    /// All classes in table (and legend) order.
    pub const ALL: [ShapeClass; 5] = [
        ShapeClass::Hex,
        ShapeClass::Prism,
        ShapeClass::Tet,
        ShapeClass::Pyramid,
        ShapeClass::Polyhedron,
    ];

    /// The class of a checkMesh shape.
    pub fn of(s: CellShape) -> ShapeClass {
        match s {
            CellShape::Hex => ShapeClass::Hex,
            CellShape::Prism | CellShape::Wedge | CellShape::TetWedge => ShapeClass::Prism,
            CellShape::Tet => ShapeClass::Tet,
            CellShape::Pyramid => ShapeClass::Pyramid,
            CellShape::Polyhedron => ShapeClass::Polyhedron,
        }
    }

    /// The class's place in [`ShapeClass::ALL`]: its column or slot.
    pub fn slot(self) -> usize {
        self as usize
    }

    /// The class's label (checkMesh's name of its main shape).
    pub fn label(self) -> &'static str {
        match self {
            ShapeClass::Hex => "hex",
            ShapeClass::Prism => "prism",
            ShapeClass::Tet => "tet",
            ShapeClass::Pyramid => "pyramid",
            ShapeClass::Polyhedron => "polyhedron",
        }
    }
}

/// Classifies a cell from its faces' vertex lists by OpenFOAM's matching
/// rules (face count, face sizes and vertex count of each model).
pub fn cell_shape<'a>(faces: impl Iterator<Item = &'a [u32]>) -> CellShape {
    let (mut nf, mut tri, mut quad, mut other) = (0, 0, 0, 0);
    let mut verts: Vec<u32> = Vec::with_capacity(16);
    for f in faces {
        nf += 1;
        match f.len() {
            3 => tri += 1,
            4 => quad += 1,
            _ => other += 1,
        }
        verts.extend_from_slice(f);
    }
    verts.sort_unstable();
    verts.dedup();
    let nv = verts.len();
    match (nf, tri, quad, other, nv) {
        (6, 0, 6, 0, 8) => CellShape::Hex,
        (4, 4, 0, 0, 4) => CellShape::Tet,
        (5, 4, 1, 0, 5) => CellShape::Pyramid,
        (5, 2, 3, 0, 6) => CellShape::Prism,
        (6, 2, 4, 0, 7) => CellShape::Wedge,
        (4, 2, 2, 0, 5) => CellShape::TetWedge,
        _ => CellShape::Polyhedron,
    }
}

/// Shape of every cell.
pub fn cell_shapes(mesh: &PolyMesh) -> Vec<CellShape> {
    let (off, faces) = mesh.cell_faces();
    (0..mesh.n_cells)
        .into_par_iter()
        .map(|c| {
            cell_shape(
                faces[off[c] as usize..off[c + 1] as usize]
                    .iter()
                    .map(|&f| mesh.face(f as usize)),
            )
        })
        .collect()
}

/// Counts of cells by shape.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShapeCounts {
    pub hex: usize,
    pub prism: usize,
    pub wedge: usize,
    pub pyramid: usize,
    pub tet_wedge: usize,
    pub tet: usize,
    pub polyhedron: usize,
}

impl ShapeCounts {
    /// Counts `shapes`.
    pub fn of(shapes: &[CellShape]) -> ShapeCounts {
        let mut s = ShapeCounts::default();
        for sh in shapes {
            *match sh {
                CellShape::Hex => &mut s.hex,
                CellShape::Prism => &mut s.prism,
                CellShape::Wedge => &mut s.wedge,
                CellShape::Pyramid => &mut s.pyramid,
                CellShape::TetWedge => &mut s.tet_wedge,
                CellShape::Tet => &mut s.tet,
                CellShape::Polyhedron => &mut s.polyhedron,
            } += 1;
        }
        s
    }
}
