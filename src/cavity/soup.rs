//! Makes the kept octant hexahedra carry the cavity's triangles as their
//! faces: each exposed polygon of a `CellSoup` cell is replaced by its
//! triangles (same orientation, out of the cell), so the hex becomes a
//! polyhedron whose faces match the tetrahedra's exactly.

use rustc_hash::FxHashMap;

use super::polygon::{triangulate_polygon, PolygonError};
use crate::mesh::CellSoup;

/// Why a face replacement could not be applied.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SoupError {
    #[error("face {face} does not exist (the soup has {n_faces} faces)")]
    NoSuchFace { face: u32, n_faces: usize },
    #[error("face {0} is listed twice")]
    Duplicate(u32),
    #[error("face {face} (vertices {verts:?}) cannot be triangulated: {source}")]
    Polygon {
        face: u32,
        verts: Vec<u32>,
        source: PolygonError,
    },
    #[error(
        "face {face} (vertices {verts:?}) uses point {point}, past the soup's {n_points} points"
    )]
    NoSuchPoint {
        face: u32,
        verts: Vec<u32>,
        point: u32,
        n_points: usize,
    },
}

/// Replaces each face `f` of `soup` listed in `replacements` by the given
/// triangles, each keeping the face's patch; every other face stays as it
/// is and cells keep their face order (a split face's triangles take its
/// place). Precondition: the triangles tile the face with its orientation.
pub fn replace_faces(
    soup: &mut CellSoup,
    replacements: &[(u32, Vec<[u32; 3]>)],
) -> Result<(), SoupError> {
    let n_faces = soup.n_faces();
    let mut by_face: FxHashMap<u32, &[[u32; 3]]> = FxHashMap::default();
    for (f, tris) in replacements {
        if *f as usize >= n_faces {
            return Err(SoupError::NoSuchFace { face: *f, n_faces });
        }
        if by_face.insert(*f, tris).is_some() {
            return Err(SoupError::Duplicate(*f));
        }
    }
    let mut verts = Vec::with_capacity(soup.face_verts.len() + 3 * replacements.len());
    let mut start = vec![0u32];
    let mut patch = Vec::with_capacity(n_faces + replacements.len());
    let mut cell_start = vec![0u32];
    for c in 0..soup.n_cells() {
        for f in soup.cell_faces(c) {
            match by_face.get(&(f as u32)) {
                Some(tris) => {
                    for t in *tris {
                        verts.extend_from_slice(t);
                        start.push(verts.len() as u32);
                        patch.push(soup.face_patch[f]);
                    }
                }
                None => {
                    verts.extend_from_slice(soup.face(f));
                    start.push(verts.len() as u32);
                    patch.push(soup.face_patch[f]);
                }
            }
        }
        cell_start.push(patch.len() as u32);
    }
    soup.face_verts = verts;
    soup.face_start = start;
    soup.face_patch = patch;
    soup.cell_start = cell_start;
    Ok(())
}

/// Triangulates the listed faces of `soup` in place (no points added; the
/// same triangles `triangulate_polygon` gives the cavity for the same
/// polygon) and returns, per listed face, its triangles (out of the cell).
pub fn split_soup_faces(
    soup: &mut CellSoup,
    faces: &[u32],
) -> Result<Vec<Vec<[u32; 3]>>, SoupError> {
    let n_faces = soup.n_faces();
    let mut replacements = Vec::with_capacity(faces.len());
    for &f in faces {
        if f as usize >= n_faces {
            return Err(SoupError::NoSuchFace { face: f, n_faces });
        }
        let verts = soup.face(f as usize);
        if let Some(&bad) = verts.iter().find(|&&v| v as usize >= soup.points.len()) {
            return Err(SoupError::NoSuchPoint {
                face: f,
                verts: verts.to_vec(),
                point: bad,
                n_points: soup.points.len(),
            });
        }
        let tris =
            triangulate_polygon(&soup.points, verts).map_err(|source| SoupError::Polygon {
                face: f,
                verts: verts.to_vec(),
                source,
            })?;
        replacements.push((f, tris));
    }
    replace_faces(soup, &replacements)?;
    Ok(replacements.into_iter().map(|(_, t)| t).collect())
}
