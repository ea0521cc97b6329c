//! Emitting kept leaves as hexahedral cells with hanging points.
//!
//! Corner points are shared through their integer unit coordinates, so the
//! same corner is one point id whatever leaf asks. A leaf face is emitted
//! as the squares it shares with the leaves across it: one square when the
//! neighbour is as large or larger, the neighbours' faces when they are
//! smaller. Every square carries the hanging points on its edges: the
//! midpoint of an edge is a vertex when a smaller leaf touches that edge
//! (recursively, so unbalanced trees are handled too). Both sides of a
//! shared square apply the same rule to the same square, so they list the
//! same vertices; and every edge of a cell is split the same way in the
//! two faces of the cell that use it, so each cell is edge-closed.

use super::tree::{Octree, FACE_DIRS};
use crate::mesh::cells::{CellSoup, NO_PATCH};
use rustc_hash::FxHashMap;

/// Patches and zone for emission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitParams {
    /// Patch of the grid's sides, in the order -x, +x, -y, +y, -z, +z.
    pub domain_patches: [u32; 6],
    /// Patch given to exposed faces inside the soup (castellated mode), or
    /// [`NO_PATCH`] when the cavity will be matched against them.
    pub exposed_patch: u32,
    /// Zone of every emitted cell.
    pub zone: u32,
}

/// A face of the kept region's boundary, oriented out of its cell (into
/// the cavity), with its hanging points.
#[derive(Clone, Debug, PartialEq)]
pub struct ExposedFace {
    pub cell: u32,
    pub leaf: u32,
    pub verts: Vec<u32>,
}

/// The emitted cells, the exposed faces, and the leaf of each cell.
#[derive(Clone, Debug)]
pub struct Emitted {
    pub soup: CellSoup,
    pub exposed: Vec<ExposedFace>,
    pub cell_leaf: Vec<u32>,
}

struct Emitter<'a> {
    tree: &'a Octree,
    soup: CellSoup,
    ids: FxHashMap<[u32; 3], u32>,
}

impl Emitter<'_> {
    fn point(&mut self, p: [u32; 3]) -> u32 {
        if let Some(&id) = self.ids.get(&p) {
            return id;
        }
        let id = self.soup.add_point(self.tree.coord(p));
        self.ids.insert(p, id);
        id
    }

    /// True when a leaf smaller than `t` touches the half of the edge
    /// (axis `e`, from `start`, length `t`) starting at `at`.
    fn smaller_around(&self, start: [u32; 3], e: usize, t: u32, at: u32) -> bool {
        let (u, w) = ((e + 1) % 3, (e + 2) % 3);
        for du in [-1i64, 0] {
            for dw in [-1i64, 0] {
                let mut p = [0i64; 3];
                p[e] = at as i64;
                p[u] = start[u] as i64 + du;
                p[w] = start[w] as i64 + dw;
                if let Some(j) = self.tree.find_signed(p) {
                    if self.tree.size_units(j) < t {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Hanging points strictly inside the edge from `start` along axis `e`
    /// of length `t`, in increasing order.
    fn hanging(&self, start: [u32; 3], e: usize, t: u32, out: &mut Vec<[u32; 3]>) {
        if t < 2 {
            return;
        }
        let h = t / 2;
        let mid_e = start[e] + h;
        if !(self.smaller_around(start, e, t, mid_e - 1) || self.smaller_around(start, e, t, mid_e))
        {
            return;
        }
        let mut mid = start;
        mid[e] = mid_e;
        self.hanging(start, e, h, out);
        out.push(mid);
        self.hanging(mid, e, h, out);
    }

    /// The polygon of the square on plane `axis = plane`, lower corner `q`
    /// (in the other two axes), edge `t`, normal along `+axis` if
    /// `positive`, with all hanging points.
    fn square(&mut self, axis: usize, plane: u32, q: [u32; 3], t: u32, positive: bool) -> Vec<u32> {
        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
        let corner = |db: u32, dc: u32| {
            let mut p = q;
            p[axis] = plane;
            p[b] += db * t;
            p[c] += dc * t;
            p
        };
        // Counter-clockwise about +axis: b × c = axis for the cyclic order.
        let cs = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
        let mut loop_pts: Vec<[u32; 3]> = Vec::with_capacity(8);
        let mut tmp = Vec::new();
        for k in 0..4 {
            let (p0, p1) = (cs[k], cs[(k + 1) % 4]);
            loop_pts.push(p0);
            let e = if p0[b] != p1[b] { b } else { c };
            let lo = if p0[e] < p1[e] { p0 } else { p1 };
            tmp.clear();
            self.hanging(lo, e, t, &mut tmp);
            if p0[e] > p1[e] {
                tmp.reverse();
            }
            loop_pts.extend_from_slice(&tmp);
        }
        if !positive {
            loop_pts.reverse();
        }
        loop_pts.into_iter().map(|p| self.point(p)).collect()
    }
}

/// Emits the leaves with `kept[i]` as cells of a new soup. Faces between
/// kept leaves are internal, faces on the grid sides get
/// `domain_patches`, and faces against non-kept leaves are exposed: listed
/// in `exposed` and put in the soup with `exposed_patch`.
/// Precondition: `kept.len() == tree.len()`.
pub fn emit(tree: &Octree, kept: &[bool], params: &EmitParams) -> Emitted {
    let mut em = Emitter {
        tree,
        soup: CellSoup::new(),
        ids: FxHashMap::default(),
    };
    let mut exposed = Vec::new();
    let mut cell_leaf = Vec::new();
    let mut nb = Vec::new();
    let mut faces: Vec<(Vec<u32>, u32)> = Vec::new();
    for i in (0..tree.len()).filter(|&i| kept[i]) {
        let a = tree.anchor(i);
        let s = tree.size_units(i);
        let cell = em.soup.n_cells() as u32;
        faces.clear();
        let mut exposed_here = Vec::new();
        for (f, d) in FACE_DIRS.iter().enumerate() {
            let axis = f / 2;
            let positive = f % 2 == 1;
            let plane = if positive { a[axis] + s } else { a[axis] };
            nb.clear();
            tree.neighbours(i, *d, &mut nb);
            if nb.is_empty() {
                let poly = em.square(axis, plane, a, s, positive);
                faces.push((poly, params.domain_patches[f]));
                continue;
            }
            for &j in &nb {
                let (q, t) = if tree.size_units(j) < s {
                    (tree.anchor(j), tree.size_units(j))
                } else {
                    (a, s)
                };
                let poly = em.square(axis, plane, q, t, positive);
                if kept[j] {
                    faces.push((poly, NO_PATCH));
                } else {
                    exposed_here.push(poly.clone());
                    faces.push((poly, params.exposed_patch));
                }
            }
        }
        em.soup
            .add_cell(faces.iter().map(|(v, p)| (v.as_slice(), *p)), params.zone);
        for verts in exposed_here {
            exposed.push(ExposedFace {
                cell,
                leaf: i as u32,
                verts,
            });
        }
        cell_leaf.push(i as u32);
    }
    Emitted {
        soup: em.soup,
        exposed,
        cell_leaf,
    }
}
