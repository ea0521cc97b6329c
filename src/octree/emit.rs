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

use super::tree::{LinearMap, LinearPack, LinearSet, Octree, PackedHash, FACE_DIRS};
use crate::mesh::cells::{CellSoup, NO_PATCH};
use rayon::prelude::*;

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
    /// The face in the emitted soup.
    pub face: u32,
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
    /// Packed unit positions of every leaf corner (all leaves, kept or not).
    corners: &'a LinearSet,
    lin: LinearPack,
}

/// The packed corners of every leaf of `tree`. Runs of leaves collect
/// their corners on all threads, each run without its repeats (leaves
/// close in Morton order share most corners), so the set takes about a
/// third of the eight inserts per leaf.
fn all_corners(tree: &Octree, lin: LinearPack) -> LinearSet {
    let runs: Vec<Vec<u64>> = (0..tree.len())
        .into_par_iter()
        .chunks(CHUNK)
        .map(|leaves| {
            let mut v = Vec::with_capacity(8 * leaves.len());
            for i in leaves {
                let a = tree.anchor(i);
                let s = tree.size_units(i);
                for c in 0..8u32 {
                    v.push(lin.pack([
                        a[0] + (c & 1) * s,
                        a[1] + ((c >> 1) & 1) * s,
                        a[2] + ((c >> 2) & 1) * s,
                    ]));
                }
            }
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let n: usize = runs.iter().map(Vec::len).sum();
    let mut set = LinearSet::with_capacity_and_hasher(n, PackedHash);
    for r in runs {
        set.extend(r);
    }
    set
}

/// What the faces of one leaf look up, kept while that leaf is emitted:
/// its lattice points at half its edge (corners, edge midpoints, face
/// centres, centre; every point its squares use in a balanced tree), each
/// asked of the corner set at most once and numbered at most once. A
/// leaf's faces share their edges and corners, so this saves most of the
/// hash lookups; points off the lattice go to the hash maps directly.
struct LeafCache {
    anchor: [u32; 3],
    /// log2 of the lattice step.
    shift: u32,
    /// Lattice points per axis (3, or 2 for a one-unit leaf).
    n: u32,
    /// Corner test per lattice point: 0 not asked yet, 1 no, 2 yes.
    corner: [u8; 27],
    /// Run-local point id per lattice point (`u32::MAX`: not numbered yet).
    id: [u32; 27],
}

impl LeafCache {
    fn new() -> LeafCache {
        LeafCache {
            anchor: [0; 3],
            shift: 0,
            n: 2,
            corner: [0; 27],
            id: [u32::MAX; 27],
        }
    }

    /// Starts on the leaf at anchor `a` with edge `s` units.
    fn reset(&mut self, a: [u32; 3], s: u32) {
        self.anchor = a;
        let step = if s >= 2 { s / 2 } else { 1 };
        self.shift = step.trailing_zeros();
        self.n = s / step + 1;
        self.corner = [0; 27];
        self.id = [u32::MAX; 27];
    }

    /// The lattice slot of unit position `p`, if it is on the lattice.
    #[inline]
    fn slot(&self, p: [u32; 3]) -> Option<usize> {
        let mask = (1u32 << self.shift) - 1;
        let mut idx = 0;
        let mut mul = 1;
        for (&pk, &ak) in p.iter().zip(&self.anchor) {
            let d = pk.wrapping_sub(ak);
            let c = d >> self.shift;
            if d & mask != 0 || c >= self.n {
                return None;
            }
            idx += c * mul;
            mul *= self.n;
        }
        Some(idx as usize)
    }
}

impl Emitter<'_> {
    /// Whether unit position `p` is a corner of some leaf.
    #[inline]
    fn is_corner(&self, p: [u32; 3], cache: &mut LeafCache) -> bool {
        match cache.slot(p) {
            Some(k) => {
                if cache.corner[k] == 0 {
                    cache.corner[k] = 1 + self.corners.contains(&self.lin.pack(p)) as u8;
                }
                cache.corner[k] == 2
            }
            None => self.corners.contains(&self.lin.pack(p)),
        }
    }

    /// Hanging points strictly inside the edge from `start` along axis `e`
    /// of length `t`, in increasing order. `start[e]` is a multiple of `t`
    /// and the edge lies on leaf boundaries.
    ///
    /// The midpoint is a vertex exactly when a leaf smaller than `t`
    /// touches the edge there, and that holds exactly when the midpoint is
    /// a corner of some leaf: a leaf smaller than `t` touching the edge at
    /// the midpoint's unit cells is aligned to a grid through the midpoint,
    /// so has it as a corner; and a leaf with the midpoint (an odd multiple
    /// of `t / 2` along `e`) as corner is at most `t / 2` wide.
    fn hanging(
        &self,
        start: [u32; 3],
        e: usize,
        t: u32,
        out: &mut Vec<[u32; 3]>,
        cache: &mut LeafCache,
    ) {
        if t < 2 {
            return;
        }
        let h = t / 2;
        let mut mid = start;
        mid[e] = start[e] + h;
        if !self.is_corner(mid, cache) {
            return;
        }
        self.hanging(start, e, h, out, cache);
        out.push(mid);
        self.hanging(mid, e, h, out, cache);
    }

    /// Appends to `out` the polygon (unit positions) of the square on
    /// plane `axis = plane`, lower corner `q` (in the other two axes), edge
    /// `t`, normal along `+axis` if `positive`, with all hanging points.
    #[allow(clippy::too_many_arguments)]
    fn square(
        &self,
        axis: usize,
        plane: u32,
        q: [u32; 3],
        t: u32,
        positive: bool,
        out: &mut Vec<[u32; 3]>,
        cache: &mut LeafCache,
    ) {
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
        let first = out.len();
        for k in 0..4 {
            let (p0, p1) = (cs[k], cs[(k + 1) % 4]);
            out.push(p0);
            let e = if p0[b] != p1[b] { b } else { c };
            let lo = if p0[e] < p1[e] { p0 } else { p1 };
            let from = out.len();
            self.hanging(lo, e, t, out, cache);
            if p0[e] > p1[e] {
                out[from..].reverse();
            }
        }
        if !positive {
            out[first..].reverse();
        }
    }
}

/// The faces of a run of kept leaves in unit positions, built in parallel
/// and numbered afterwards in order.
#[derive(Default)]
struct Chunk {
    /// Distinct points of the run, in order of first use.
    uniq: Vec<u64>,
    /// Face vertices as indices into `uniq`.
    pts: Vec<u32>,
    /// End of each face in `pts`.
    face_end: Vec<u32>,
    face_patch: Vec<u32>,
    face_exposed: Vec<bool>,
    /// Leaf and number of faces of each cell.
    cells: Vec<(u32, u32)>,
}

/// Leaves per parallel task.
const CHUNK: usize = 2048;

fn emit_chunk(em: &Emitter, kept: &[bool], leaves: &[u32], params: &EmitParams) -> Chunk {
    let tree = em.tree;
    let mut out = Chunk::default();
    // About 1.2 distinct points per leaf in a run; sized so it never rehashes
    // in the common case.
    let mut local: LinearMap<u32> =
        LinearMap::with_capacity_and_hasher(2 * leaves.len() + 64, PackedHash);
    out.uniq.reserve(2 * leaves.len() + 64);
    out.pts.reserve(28 * leaves.len());
    out.face_end.reserve(7 * leaves.len());
    let mut poly: Vec<[u32; 3]> = Vec::with_capacity(32);
    let mut nb = Vec::new();
    let mut cache = LeafCache::new();
    let mut push = |out: &mut Chunk, poly: &mut Vec<[u32; 3]>, cache: &mut LeafCache| {
        for &p in poly.iter() {
            let mut number = |p: [u32; 3]| {
                let k = em.lin.pack(p);
                *local.entry(k).or_insert_with(|| {
                    out.uniq.push(k);
                    (out.uniq.len() - 1) as u32
                })
            };
            let id = match cache.slot(p) {
                Some(k) => {
                    if cache.id[k] == u32::MAX {
                        cache.id[k] = number(p);
                    }
                    cache.id[k]
                }
                None => number(p),
            };
            out.pts.push(id);
        }
        poly.clear();
        out.face_end.push(out.pts.len() as u32);
    };
    for &li in leaves {
        let i = li as usize;
        let a = tree.anchor(i);
        let s = tree.size_units(i);
        cache.reset(a, s);
        let n_before = out.face_end.len();
        for (f, d) in FACE_DIRS.iter().enumerate() {
            let axis = f / 2;
            let positive = f % 2 == 1;
            let plane = if positive { a[axis] + s } else { a[axis] };
            nb.clear();
            tree.neighbours(i, *d, &mut nb);
            if nb.is_empty() {
                em.square(axis, plane, a, s, positive, &mut poly, &mut cache);
                push(&mut out, &mut poly, &mut cache);
                out.face_patch.push(params.domain_patches[f]);
                out.face_exposed.push(false);
                continue;
            }
            for &j in &nb {
                let (q, t) = if tree.size_units(j) < s {
                    (tree.anchor(j), tree.size_units(j))
                } else {
                    (a, s)
                };
                em.square(axis, plane, q, t, positive, &mut poly, &mut cache);
                push(&mut out, &mut poly, &mut cache);
                if kept[j] {
                    out.face_patch.push(NO_PATCH);
                    out.face_exposed.push(false);
                } else {
                    out.face_patch.push(params.exposed_patch);
                    out.face_exposed.push(true);
                }
            }
        }
        out.cells.push((li, (out.face_end.len() - n_before) as u32));
    }
    out
}

/// Emits the leaves with `kept[i]` as cells of a new soup. Faces between
/// kept leaves are internal, faces on the grid sides get
/// `domain_patches`, and faces against non-kept leaves are exposed: listed
/// in `exposed` and put in the soup with `exposed_patch`.
/// Precondition: `kept.len() == tree.len()`.
///
/// The polygons are built in parallel over runs of leaves, each run
/// numbering its own distinct points in order of first use; global ids are
/// then given run after run in that order, which is the order of first use
/// in leaf order: the result does not depend on the thread count.
pub fn emit(tree: &Octree, kept: &[bool], params: &EmitParams) -> Emitted {
    let t0 = std::time::Instant::now();
    let lin = LinearPack::new(tree);
    let corners = all_corners(tree, lin);
    let em = Emitter {
        tree,
        corners: &corners,
        lin,
    };
    let leaves: Vec<u32> = (0..tree.len() as u32)
        .filter(|&i| kept[i as usize])
        .collect();
    let chunks: Vec<Chunk> = leaves
        .par_chunks(CHUNK)
        .map(|c| emit_chunk(&em, kept, c, params))
        .collect();
    let t1 = std::time::Instant::now();
    let mut soup = CellSoup::new();
    let n_pts: usize = chunks.iter().map(|c| c.pts.len()).sum();
    let n_faces: usize = chunks.iter().map(|c| c.face_end.len()).sum();
    soup.face_verts.reserve(n_pts);
    soup.face_start.reserve(n_faces);
    soup.face_patch.reserve(n_faces);
    soup.cell_start.reserve(leaves.len());
    soup.cell_zone.reserve(leaves.len());
    let mut ids: LinearMap<u32> = LinearMap::with_capacity_and_hasher(corners.len(), PackedHash);
    let mut exposed = Vec::new();
    let mut cell_leaf = Vec::with_capacity(leaves.len());
    let mut remap = Vec::new();
    for ch in &chunks {
        remap.clear();
        remap.extend(ch.uniq.iter().map(|&p| {
            *ids.entry(p).or_insert_with(|| {
                soup.points.push(tree.coord(lin.unpack(p)));
                (soup.points.len() - 1) as u32
            })
        }));
        let mut f = 0;
        for &(leaf, nf) in &ch.cells {
            let cell = soup.n_cells() as u32;
            for _ in 0..nf {
                let from = if f == 0 {
                    0
                } else {
                    ch.face_end[f - 1] as usize
                };
                let to = ch.face_end[f] as usize;
                let v0 = soup.face_verts.len();
                soup.face_verts
                    .extend(ch.pts[from..to].iter().map(|&l| remap[l as usize]));
                soup.face_start.push(soup.face_verts.len() as u32);
                soup.face_patch.push(ch.face_patch[f]);
                if ch.face_exposed[f] {
                    exposed.push(ExposedFace {
                        face: soup.face_patch.len() as u32 - 1,
                        cell,
                        leaf,
                        verts: soup.face_verts[v0..].to_vec(),
                    });
                }
                f += 1;
            }
            soup.cell_start.push(soup.face_patch.len() as u32);
            soup.cell_zone.push(params.zone);
            cell_leaf.push(leaf);
        }
    }
    tracing::debug!(
        polygons = ?t1 - t0,
        numbering = ?t1.elapsed(),
        cells = leaves.len(),
        "octree emit"
    );
    Emitted {
        soup,
        exposed,
        cell_leaf,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_pack_round_trips_up_to_the_far_end() {
        use crate::geom::DVec3;
        let far = 1u32 << 21;
        let grid = crate::octree::RootGrid {
            lo: DVec3::ZERO,
            hi: DVec3::ONE,
            dims: [1, 1, 1],
        };
        let tree = Octree::roots(grid);
        assert_eq!(tree.n_units, [far; 3]);
        let lin = LinearPack::new(&tree);
        for p in [[0, 0, 0], [far, far, far], [far, 1, far - 1], [3, far, 7]] {
            assert_eq!(lin.unpack(lin.pack(p)), p);
        }
        assert_ne!(lin.pack([0, 0, far]), lin.pack([0, 0, 0]));
    }
}
