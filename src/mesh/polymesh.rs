//! `PolyMesh`: the face-based polyhedral mesh in OpenFOAM's layout.
//!
//! Faces are stored compactly (offsets + `u32` vertex ids). Internal faces
//! come first in upper-triangular order (by owner, then neighbour), each
//! with `owner < neighbour` and its right-hand normal pointing from owner to
//! neighbour; boundary faces follow, grouped by patch in patch order, with
//! normals pointing out of the domain.

use glam::DVec3;

/// The boundary condition type a patch is written with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PatchKind {
    Wall,
    Patch,
    SymmetryPlane,
    Symmetry,
    Empty,
    /// A wall coupled to a patch of another region (conjugate heat transfer).
    MappedWall {
        sample_region: String,
        sample_patch: String,
    },
}

impl PatchKind {
    /// OpenFOAM's type name for the patch.
    pub fn type_name(&self) -> &'static str {
        match self {
            PatchKind::Wall => "wall",
            PatchKind::Patch => "patch",
            PatchKind::SymmetryPlane => "symmetryPlane",
            PatchKind::Symmetry => "symmetry",
            PatchKind::Empty => "empty",
            PatchKind::MappedWall { .. } => "mappedWall",
        }
    }

    /// The group OpenFOAM puts a patch of this type in by default, if any.
    pub fn default_group(&self) -> Option<&'static str> {
        match self {
            PatchKind::Wall | PatchKind::MappedWall { .. } => Some("wall"),
            PatchKind::Patch => None,
            PatchKind::SymmetryPlane => Some("symmetryPlane"),
            PatchKind::Symmetry => Some("symmetry"),
            PatchKind::Empty => Some("empty"),
        }
    }
}

/// A patch as the caller describes it to the builder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PatchSpec {
    pub name: String,
    pub kind: PatchKind,
    /// Extra groups besides the type's default group.
    pub in_groups: Vec<String>,
}

impl PatchSpec {
    /// A patch spec without extra groups.
    pub fn new(name: impl Into<String>, kind: PatchKind) -> Self {
        PatchSpec {
            name: name.into(),
            kind,
            in_groups: Vec::new(),
        }
    }
}

/// A patch of the finished mesh: faces `start..start + size`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Patch {
    pub name: String,
    pub kind: PatchKind,
    pub start: usize,
    pub size: usize,
    /// Groups written as `inGroups` (the type's default group included).
    pub in_groups: Vec<String>,
}

/// A named set of cells (one per region).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CellZone {
    pub name: String,
    pub cells: Vec<u32>,
}

/// A named set of faces with an orientation flag per face (`flip[i]` true
/// when the zone's normal is opposite to face `faces[i]`'s normal).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaceZone {
    pub name: String,
    pub faces: Vec<u32>,
    pub flip: Vec<bool>,
}

/// The face-based polyhedral mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolyMesh {
    pub points: Vec<DVec3>,
    /// Face `f` has vertices `face_verts[face_offsets[f]..face_offsets[f + 1]]`.
    pub face_offsets: Vec<u32>,
    pub face_verts: Vec<u32>,
    /// Owner cell of every face.
    pub owner: Vec<u32>,
    /// Neighbour cell of every internal face (the first `neighbour.len()` faces).
    pub neighbour: Vec<u32>,
    pub n_cells: usize,
    pub patches: Vec<Patch>,
    pub cell_zones: Vec<CellZone>,
    pub face_zones: Vec<FaceZone>,
}

impl PolyMesh {
    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.face_offsets.len().saturating_sub(1)
    }

    /// Number of internal faces.
    pub fn n_internal_faces(&self) -> usize {
        self.neighbour.len()
    }

    /// Vertices of face `f`.
    #[inline]
    pub fn face(&self, f: usize) -> &[u32] {
        &self.face_verts[self.face_offsets[f] as usize..self.face_offsets[f + 1] as usize]
    }

    /// For every cell, its faces (CSR: `(offsets, faces)`), internal and
    /// boundary, in increasing face order.
    pub fn cell_faces(&self) -> (Vec<u32>, Vec<u32>) {
        let mut count = vec![0u32; self.n_cells + 1];
        for &o in &self.owner {
            count[o as usize + 1] += 1;
        }
        for &n in &self.neighbour {
            count[n as usize + 1] += 1;
        }
        for i in 0..self.n_cells {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut faces = vec![0u32; count[self.n_cells] as usize];
        for f in 0..self.n_faces() {
            let o = self.owner[f] as usize;
            faces[fill[o] as usize] = f as u32;
            fill[o] += 1;
            if f < self.neighbour.len() {
                let n = self.neighbour[f] as usize;
                faces[fill[n] as usize] = f as u32;
                fill[n] += 1;
            }
        }
        (count, faces)
    }
}
