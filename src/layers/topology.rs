//! Connectivity of the layered set: the extruded faces oriented toward their
//! fluid side, which faces are neighbours across an edge, and the columns
//! (one per surface vertex and fan of faces around it). Pure connectivity:
//! no coordinates.
//!
//! A column is not a surface vertex: where a vertex is shared by faces that
//! are not joined edge to edge on the same side (a baffle layered on both
//! sides, two bodies touching at a point), each fan gets its own column.

use super::{LayerParams, Side};
use crate::geom::UnionFind;
use crate::surface::edges::EdgeMap;
use crate::surface::Surface;

/// No neighbour across an edge.
pub const NONE: u32 = u32::MAX;

/// One extruded face, oriented so its right-hand normal points to the side
/// the layers grow on.
#[derive(Clone, Copy, Debug)]
pub struct OFace {
    pub tri: u32,
    pub patch: u32,
    /// Surface vertex ids, counter-clockwise seen from the layered side.
    pub v: [u32; 3],
    /// Column of each corner.
    pub col: [u32; 3],
    /// Face across edge `k` (from corner `k` to `k + 1`), or [`NONE`].
    pub nbr: [u32; 3],
}

/// The layered set's connectivity.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    pub faces: Vec<OFace>,
    /// Surface vertex of each column.
    pub col_vertex: Vec<u32>,
    /// Faces (and the corner in each) around column `c`:
    /// `col_faces[col_start[c]..col_start[c + 1]]`.
    pub col_start: Vec<u32>,
    pub col_faces: Vec<(u32, u8)>,
    /// Neighbouring columns (joined by a face edge), same layout.
    pub nbr_start: Vec<u32>,
    pub nbrs: Vec<u32>,
    /// For each open edge `(face, k)` of the layered set, the surface
    /// triangles on that edge that are not layered at all.
    pub open_edges: Vec<(u32, u8, Vec<u32>)>,
}

impl Topology {
    /// Builds the connectivity of `params.faces` on `surface`.
    /// Precondition: indices validated.
    pub fn build(surface: &Surface, params: &LayerParams) -> Topology {
        let mut faces: Vec<OFace> = params
            .faces
            .iter()
            .map(|&(t, side)| {
                let [a, b, c] = surface.triangles[t as usize];
                let v = match side {
                    Side::Normal => [a, b, c],
                    Side::Against => [a, c, b],
                };
                OFace {
                    tri: t,
                    patch: surface.patch.get(t as usize).copied().unwrap_or(0),
                    v,
                    col: [NONE; 3],
                    nbr: [NONE; 3],
                }
            })
            .collect();

        // Directed edge uses, grouped by undirected edge.
        let mut uses: Vec<((u32, u32), u32, u8)> = Vec::with_capacity(faces.len() * 3);
        for (f, of) in faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (of.v[k], of.v[(k + 1) % 3]);
                uses.push(((a.min(b), a.max(b)), f as u32, k as u8));
            }
        }
        uses.sort_unstable_by_key(|u| u.0);
        let forward = |faces: &[OFace], f: u32, k: u8| {
            let of = &faces[f as usize];
            of.v[k as usize] < of.v[(k as usize + 1) % 3]
        };
        let mut i = 0;
        while i < uses.len() {
            let mut j = i;
            while j < uses.len() && uses[j].0 == uses[i].0 {
                j += 1;
            }
            let group = &uses[i..j];
            // Join two uses when each is the other's only candidate: opposite
            // direction, different triangle. This pairs a manifold edge, and
            // the same-side uses of a baffle layered on both sides.
            let only_candidate = |u: usize| -> Option<usize> {
                let (fu, ku) = (group[u].1, group[u].2);
                let mut found = None;
                for (w, x) in group.iter().enumerate() {
                    if forward(&faces, x.1, x.2) != forward(&faces, fu, ku)
                        && faces[x.1 as usize].tri != faces[fu as usize].tri
                    {
                        if found.is_some() {
                            return None;
                        }
                        found = Some(w);
                    }
                }
                found
            };
            let mut pairs = Vec::new();
            for u in 0..group.len() {
                if let Some(w) = only_candidate(u) {
                    if u < w && only_candidate(w) == Some(u) {
                        pairs.push((group[u].1, group[u].2, group[w].1, group[w].2));
                    }
                }
            }
            for (f, k, g, l) in pairs {
                faces[f as usize].nbr[k as usize] = g;
                faces[g as usize].nbr[l as usize] = f;
            }
            i = j;
        }

        // Columns: corners joined across shared edges.
        let mut uf = UnionFind::new(faces.len() * 3);
        for (f, of) in faces.iter().enumerate() {
            for k in 0..3 {
                let g = of.nbr[k];
                if g == NONE {
                    continue;
                }
                let og = &faces[g as usize];
                let (a, b) = (of.v[k], of.v[(k + 1) % 3]);
                let ca = og.v.iter().position(|&x| x == a).unwrap();
                let cb = og.v.iter().position(|&x| x == b).unwrap();
                uf.union(f * 3 + k, g as usize * 3 + ca);
                uf.union(f * 3 + (k + 1) % 3, g as usize * 3 + cb);
            }
        }
        let mut root_col = vec![NONE; faces.len() * 3];
        let mut col_vertex = Vec::new();
        for (f, of) in faces.iter_mut().enumerate() {
            for k in 0..3 {
                let r = uf.find(f * 3 + k);
                if root_col[r] == NONE {
                    root_col[r] = col_vertex.len() as u32;
                    col_vertex.push(of.v[k]);
                }
                of.col[k] = root_col[r];
            }
        }
        let nc = col_vertex.len();
        let mut col_start = vec![0u32; nc + 1];
        for of in &faces {
            for &c in &of.col {
                col_start[c as usize + 1] += 1;
            }
        }
        for c in 0..nc {
            col_start[c + 1] += col_start[c];
        }
        let mut fill = col_start.clone();
        let mut col_faces = vec![(0u32, 0u8); col_start[nc] as usize];
        for (f, of) in faces.iter().enumerate() {
            for k in 0..3 {
                let c = of.col[k] as usize;
                col_faces[fill[c] as usize] = (f as u32, k as u8);
                fill[c] += 1;
            }
        }
        // Column neighbours: the other two corners of each face, deduplicated.
        let mut nbr_start = vec![0u32; nc + 1];
        let mut nbrs = Vec::with_capacity(col_faces.len() * 2);
        let mut scratch: Vec<u32> = Vec::new();
        for c in 0..nc {
            scratch.clear();
            for &(f, k) in &col_faces[col_start[c] as usize..col_start[c + 1] as usize] {
                let of = &faces[f as usize];
                scratch.push(of.col[(k as usize + 1) % 3]);
                scratch.push(of.col[(k as usize + 2) % 3]);
            }
            scratch.sort_unstable();
            scratch.dedup();
            nbrs.extend_from_slice(&scratch);
            nbr_start[c + 1] = nbrs.len() as u32;
        }

        // Open edges and the unlayered triangles across them.
        let mut layered = vec![false; surface.triangles.len()];
        for of in &faces {
            layered[of.tri as usize] = true;
        }
        let mut open_edges = Vec::new();
        if faces.iter().any(|of| of.nbr.contains(&NONE)) {
            let em = EdgeMap::build(&surface.triangles);
            for (f, of) in faces.iter().enumerate() {
                let te = em.tri_edges[of.tri as usize];
                let tri = surface.triangles[of.tri as usize];
                for k in 0..3 {
                    if of.nbr[k] != NONE {
                        continue;
                    }
                    let (a, b) = (of.v[k], of.v[(k + 1) % 3]);
                    let e = te
                        .iter()
                        .zip(0..3)
                        .find(|&(_, j)| {
                            let (p, q) = (tri[j], tri[(j + 1) % 3]);
                            (p == a && q == b) || (p == b && q == a)
                        })
                        .map(|(&e, _)| e as usize)
                        .unwrap();
                    let across: Vec<u32> = em
                        .uses_of(e)
                        .iter()
                        .map(|u| u.triangle)
                        .filter(|&t| !layered[t as usize])
                        .collect();
                    open_edges.push((f as u32, k as u8, across));
                }
            }
        }

        Topology {
            faces,
            col_vertex,
            col_start,
            col_faces,
            nbr_start,
            nbrs,
            open_edges,
        }
    }

    pub fn n_cols(&self) -> usize {
        self.col_vertex.len()
    }

    /// Faces and corners around column `c`.
    #[inline]
    pub fn faces_of(&self, c: usize) -> &[(u32, u8)] {
        &self.col_faces[self.col_start[c] as usize..self.col_start[c + 1] as usize]
    }

    /// Neighbouring columns of `c`.
    #[inline]
    pub fn nbrs_of(&self, c: usize) -> &[u32] {
        &self.nbrs[self.nbr_start[c] as usize..self.nbr_start[c + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::LayerSpec;
    use glam::DVec3;

    fn tet() -> Surface {
        Surface {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            patch: vec![0; 4],
            patch_names: vec!["wall".into()],
        }
    }

    #[test]
    fn closed_surface_has_one_column_per_vertex() {
        let s = tet();
        let p = LayerParams::all_faces(&s, LayerSpec::geometric(2, 0.01, 1.2));
        let t = Topology::build(&s, &p);
        assert_eq!(t.n_cols(), 4);
        assert!(t.faces.iter().all(|f| !f.nbr.contains(&NONE)));
        assert!(t.open_edges.is_empty());
        for c in 0..4 {
            assert_eq!(t.faces_of(c).len(), 3);
            assert_eq!(t.nbrs_of(c).len(), 3);
        }
    }

    #[test]
    fn baffle_on_both_sides_gets_two_columns_per_vertex() {
        let s = Surface {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
            patch: vec![0; 2],
            patch_names: vec!["baffle".into()],
        };
        let mut p = LayerParams::all_faces(&s, LayerSpec::geometric(2, 0.01, 1.2));
        p.faces.push((0, Side::Against));
        p.faces.push((1, Side::Against));
        let t = Topology::build(&s, &p);
        assert_eq!(t.n_cols(), 8);
        // Each face is joined only to the face on its own side.
        assert_eq!(t.faces[0].nbr.iter().filter(|&&n| n == 1).count(), 1);
        assert_eq!(t.faces[2].nbr.iter().filter(|&&n| n == 3).count(), 1);
        assert_eq!(t.open_edges.len(), 8);
    }
}
