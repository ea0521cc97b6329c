//! Connectivity of the layered set: the extruded faces oriented toward their
//! fluid side, which faces are neighbours across an edge, and the columns
//! (one per surface vertex and fan of faces around it). Pure connectivity:
//! no coordinates.
//!
//! A column is not a surface vertex: where a vertex is shared by faces that
//! are not joined edge to edge on the same side (a baffle layered on both
//! sides, two bodies touching at a point), each fan gets its own column.
//!
//! A free edge of a baffle layered on both sides (an edge of the surface
//! with one triangle, extruded on both its sides) is a *fold*: the two
//! sides' faces are joined across it, so the layered set wraps round the
//! edge and `fans` closes the layers round it (a half-turn fan). Folds
//! listed in the `split` argument of [`Topology::build_split`] stay open
//! (each side's stack then ends in its side faces).

use super::{LayerParams, Side};
use crate::geom::Incidence;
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
    /// The joined folds (see the module doc), as `(face, k)` of the side
    /// whose edge runs from the lower surface vertex to the higher.
    pub folds: Vec<(u32, u8)>,
}

impl Topology {
    /// Builds the connectivity of `params.faces` on `surface`, every fold
    /// joined. Precondition: indices validated.
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn build(surface: &Surface, params: &LayerParams) -> Topology {
        Topology::build_split(surface, params, &[])
    }

    /// As [`Topology::build`], with the folds on the surface edges in
    /// `split` (sorted `(low, high)` vertex pairs) left open.
    pub fn build_split(surface: &Surface, params: &LayerParams, split: &[(u32, u32)]) -> Topology {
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
        let mut fold_candidates: Vec<(u32, u8, u32, u8)> = Vec::new();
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
            // A fold: the edge's only two uses are the two sides of one
            // triangle (confirmed below to be the surface's only triangle
            // on the edge).
            if group.len() == 2
                && faces[group[0].1 as usize].tri == faces[group[1].1 as usize].tri
                && split.binary_search(&group[0].0).is_err()
            {
                let u = if forward(&faces, group[0].1, group[0].2) {
                    0
                } else {
                    1
                };
                fold_candidates.push((group[u].1, group[u].2, group[1 - u].1, group[1 - u].2));
            }
            for (f, k, g, l) in pairs {
                faces[f as usize].nbr[k as usize] = g;
                faces[g as usize].nbr[l as usize] = f;
            }
            i = j;
        }
        let mut folds = Vec::new();
        if !fold_candidates.is_empty() {
            let em = EdgeMap::build(&surface.triangles);
            for (f, k, g, l) in fold_candidates {
                let e = em.tri_edges[faces[f as usize].tri as usize];
                let (a, b) = (
                    faces[f as usize].v[k as usize],
                    faces[f as usize].v[(k as usize + 1) % 3],
                );
                let lone = e.iter().any(|&e| {
                    let (p, q) = em.ends[e as usize];
                    (p.min(q), p.max(q)) == (a.min(b), a.max(b))
                        && em.uses_of(e as usize).len() == 1
                });
                if lone {
                    faces[f as usize].nbr[k as usize] = g;
                    faces[g as usize].nbr[l as usize] = f;
                    folds.push((f, k));
                }
            }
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
        let Incidence {
            start: col_start,
            items: col_faces,
        } = Incidence::from_pairs(nc, || {
            faces
                .iter()
                .enumerate()
                .flat_map(|(f, of)| (0..3).map(move |k| (of.col[k], (f as u32, k as u8))))
        });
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
            folds,
        }
    }

    /// The surface edge `(low, high)` of each fold, grouped into chains
    /// (folds sharing a column): chain label per entry of `folds`.
    pub fn fold_chains(&self) -> Vec<((u32, u32), u32)> {
        let mut uf = UnionFind::new(self.n_cols());
        for &(f, k) in &self.folds {
            let c = self.faces[f as usize].col;
            uf.union(c[k as usize] as usize, c[(k as usize + 1) % 3] as usize);
        }
        self.folds
            .iter()
            .map(|&(f, k)| {
                let of = &self.faces[f as usize];
                let (a, b) = (of.v[k as usize], of.v[(k as usize + 1) % 3]);
                (
                    (a.min(b), a.max(b)),
                    uf.find(of.col[k as usize] as usize) as u32,
                )
            })
            .collect()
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
    fn baffle_on_both_sides_folds_round_its_free_edges_unless_split() {
        let (s, p) = crate::layers::two_sided_square();
        // Its four free edges split: each side on its own.
        let split = [(0, 1), (0, 2), (1, 3), (2, 3)];
        let t = Topology::build_split(&s, &p, &split);
        assert_eq!(t.n_cols(), 8);
        // Each face is joined only to the face on its own side.
        assert_eq!(t.faces[0].nbr.iter().filter(|&&n| n == 1).count(), 1);
        assert_eq!(t.faces[2].nbr.iter().filter(|&&n| n == 3).count(), 1);
        assert_eq!(t.open_edges.len(), 8);
        assert!(t.folds.is_empty());
        // Folds joined: the sheet wraps round its free edges, one column
        // per vertex, nothing open; the diagonal stays a same-side join.
        let t = Topology::build(&s, &p);
        assert_eq!(t.n_cols(), 4);
        assert!(t.open_edges.is_empty());
        assert_eq!(t.folds.len(), 4);
        assert_eq!(t.faces[0].nbr.iter().filter(|&&n| n == 1).count(), 1);
        assert_eq!(t.faces[0].nbr.iter().filter(|&&n| n == 2).count(), 2);
        let chains = t.fold_chains();
        assert!(chains.iter().all(|c| c.1 == chains[0].1));
    }
}
