//! The linear octree: a root grid of boxes and the sorted Morton keys of
//! its leaves, with point location and neighbour finding by key arithmetic
//! and binary search.
//!
//! Positions are integers in *finest units*: the root grid spans
//! `dims[k] · 2^depth` units along axis `k`, and a leaf of level `l` is a
//! cube of `2^(depth − l)` units anchored at a multiple of its size. Roots
//! are level 0. The world coordinate of unit position `i` along axis `k` is
//! `lo[k] + i · unit[k]` (exactly `hi[k]` at the far end), computed by one
//! function, [`Octree::coord`], so every stage sees the same boxes.

use super::morton;
use crate::geom::{Aabb, DVec3, UnionFind};
use thiserror::Error;

/// Bad octree input.
#[derive(Debug, Error, PartialEq)]
pub enum OctreeError {
    #[error("domain box {0:?} is empty or not finite")]
    BadBox(Aabb),
    #[error("root edge must be positive and finite (got {0})")]
    RootEdge(f64),
    #[error("root grid {0:?} has more than 2^21 cubes along an axis; use a larger root edge")]
    TooManyRoots([u32; 3]),
    #[error("seed point {0} is outside the octree's root grid")]
    SeedOutside(DVec3),
    #[error(
        "seed point {0} lies in a leaf cut by the region's surface; move it further from the wall"
    )]
    SeedCut(DVec3),
    #[error("{what} has {got} entries but the octree has {leaves} leaves")]
    LengthMismatch {
        what: &'static str,
        got: usize,
        leaves: usize,
    },
    #[error("triangle id {0} is not in the surface")]
    BadTriangle(u32),
}

/// The root grid: an `nx × ny × nz` array of (nearly) cubic boxes that fits
/// `[lo, hi]` exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootGrid {
    pub lo: DVec3,
    pub hi: DVec3,
    pub dims: [u32; 3],
}

impl RootGrid {
    /// Fits the box `domain` with roots of edge about `root_edge`: the
    /// count per axis is the nearest integer (at least 1), and the roots are
    /// stretched by at most that rounding so the box is matched face for face.
    pub fn fit_box(domain: Aabb, root_edge: f64) -> Result<RootGrid, OctreeError> {
        if domain.is_empty() || !domain.min.is_finite() || !domain.max.is_finite() {
            return Err(OctreeError::BadBox(domain));
        }
        if !(root_edge > 0.0 && root_edge.is_finite()) {
            return Err(OctreeError::RootEdge(root_edge));
        }
        let s = domain.size();
        if s.min_element() <= 0.0 {
            return Err(OctreeError::BadBox(domain));
        }
        let n = |l: f64| (l / root_edge).round().clamp(1.0, 4.0e6) as u32;
        let dims = [n(s.x), n(s.y), n(s.z)];
        if dims.iter().any(|&d| d > 1 << morton::MAX_BITS) {
            return Err(OctreeError::TooManyRoots(dims));
        }
        Ok(RootGrid {
            lo: domain.min,
            hi: domain.max,
            dims,
        })
    }

    /// One cube around `bbox`, each side pushed out by `margin` times the
    /// largest extent (for a region with no domain box).
    pub fn cube_around(bbox: Aabb, margin: f64) -> Result<RootGrid, OctreeError> {
        if bbox.is_empty() || !bbox.min.is_finite() || !bbox.max.is_finite() {
            return Err(OctreeError::BadBox(bbox));
        }
        let e = bbox.size().max_element().max(f64::MIN_POSITIVE) * (1.0 + 2.0 * margin.max(0.0));
        let c = bbox.center();
        Ok(RootGrid {
            lo: c - DVec3::splat(0.5 * e),
            hi: c + DVec3::splat(0.5 * e),
            dims: [1, 1, 1],
        })
    }
}

/// A linear octree over a root grid. Plain data, no global state.
#[derive(Clone, Debug)]
pub struct Octree {
    pub grid: RootGrid,
    /// The finest level; a root is `2^depth` units wide.
    pub depth: u8,
    /// Morton keys of the leaves' anchors, strictly increasing.
    pub keys: Vec<u64>,
    /// Level of each leaf (0 = root).
    pub levels: Vec<u8>,
    /// Extent of the grid in finest units.
    pub n_units: [u32; 3],
    /// World length of one finest unit per axis.
    pub unit: DVec3,
}

/// A hasher for [`LinearPack`]ed positions: a multiply-xorshift mix, as
/// leaf corners are multiples of large powers of two and most keys share
/// their low bits (`FxHash` over the earlier 128-bit keys of the same
/// positions probed long chains, at about three times this mix's cost).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PackedHash;

/// The state of [`PackedHash`]: one mixed word.
pub(crate) struct PackedHasher(u64);

impl std::hash::BuildHasher for PackedHash {
    type Hasher = PackedHasher;
    #[inline]
    fn build_hasher(&self) -> PackedHasher {
        PackedHasher(0)
    }
}

impl std::hash::Hasher for PackedHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u64(&mut self, k: u64) {
        let x = (self.0 ^ k).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        self.0 = x ^ (x >> 31);
    }
}

/// Unit positions of one tree (each coordinate up to and including
/// `n_units`) as one `u64` each, `x + (nx + 1) · (y + (ny + 1) · z)`, which
/// stays below `(2^21 + 1)^3 < 2^64` (three 22-bit fields would not fit),
/// so hash tables of leaf corners take half the memory of 128-bit keys.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LinearPack {
    sx: u64,
    sy: u64,
}

impl LinearPack {
    /// The packing of `tree`'s unit positions.
    pub(crate) fn new(tree: &Octree) -> LinearPack {
        LinearPack {
            sx: tree.n_units[0] as u64 + 1,
            sy: tree.n_units[1] as u64 + 1,
        }
    }

    /// The key of unit position `p`.
    #[inline]
    pub(crate) fn pack(&self, p: [u32; 3]) -> u64 {
        p[0] as u64 + self.sx * (p[1] as u64 + self.sy * p[2] as u64)
    }

    /// The unit position of key `k`.
    #[inline]
    pub(crate) fn unpack(&self, k: u64) -> [u32; 3] {
        let yz = k / self.sx;
        [
            (k % self.sx) as u32,
            (yz % self.sy) as u32,
            (yz / self.sy) as u32,
        ]
    }
}

/// A hash map keyed by [`LinearPack`]ed positions.
pub(crate) type LinearMap<V> = std::collections::HashMap<u64, V, PackedHash>;

/// A hash set of [`LinearPack`]ed positions.
pub(crate) type LinearSet = std::collections::HashSet<u64, PackedHash>;

/// The 6 face directions in the order -x, +x, -y, +y, -z, +z.
pub const FACE_DIRS: [[i32; 3]; 6] = [
    [-1, 0, 0],
    [1, 0, 0],
    [0, -1, 0],
    [0, 1, 0],
    [0, 0, -1],
    [0, 0, 1],
];

impl Octree {
    /// The tree whose leaves are the roots of `grid`, in Morton order.
    pub fn roots(grid: RootGrid) -> Octree {
        let m = grid.dims.iter().copied().max().unwrap_or(1).max(1);
        let root_bits = 32 - (m - 1).leading_zeros();
        let depth = (morton::MAX_BITS - root_bits) as u8;
        let side = 1u32 << depth;
        let n_units = grid.dims.map(|d| d * side);
        let unit = (grid.hi - grid.lo)
            / DVec3::new(n_units[0] as f64, n_units[1] as f64, n_units[2] as f64);
        let mut keys = Vec::with_capacity((grid.dims[0] * grid.dims[1] * grid.dims[2]) as usize);
        for z in 0..grid.dims[2] {
            for y in 0..grid.dims[1] {
                for x in 0..grid.dims[0] {
                    keys.push(morton::encode([x * side, y * side, z * side]));
                }
            }
        }
        keys.sort_unstable();
        let levels = vec![0; keys.len()];
        Octree {
            grid,
            depth,
            keys,
            levels,
            n_units,
            unit,
        }
    }

    /// Number of leaves.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Anchor (lowest corner) of leaf `i` in finest units.
    #[inline]
    pub fn anchor(&self, i: usize) -> [u32; 3] {
        morton::decode(self.keys[i])
    }

    /// Edge of leaf `i` in finest units.
    #[inline]
    pub fn size_units(&self, i: usize) -> u32 {
        1 << (self.depth - self.levels[i])
    }

    /// Edge of a level-`l` cube in finest units.
    #[inline]
    pub fn level_units(&self, l: u8) -> u32 {
        1 << (self.depth - l)
    }

    /// World coordinate of the unit position `p` (the same rounding for
    /// every caller: shared corners are bit-identical).
    #[inline]
    pub fn coord(&self, p: [u32; 3]) -> DVec3 {
        let c = |k: usize| {
            if p[k] >= self.n_units[k] {
                self.grid.hi[k]
            } else {
                self.grid.lo[k] + p[k] as f64 * self.unit[k]
            }
        };
        DVec3::new(c(0), c(1), c(2))
    }

    /// World box of the cube at unit anchor `a` with edge `s` units.
    #[inline]
    pub fn cube_box(&self, a: [u32; 3], s: u32) -> Aabb {
        Aabb::new(self.coord(a), self.coord([a[0] + s, a[1] + s, a[2] + s]))
    }

    /// World box of leaf `i`.
    #[inline]
    pub fn leaf_box(&self, i: usize) -> Aabb {
        self.cube_box(self.anchor(i), self.size_units(i))
    }

    /// Longest world edge of leaf `i`.
    #[inline]
    pub fn leaf_edge(&self, i: usize) -> f64 {
        self.size_units(i) as f64 * self.unit.max_element()
    }

    /// World volume of leaf `i`.
    pub fn leaf_volume(&self, i: usize) -> f64 {
        let s = self.leaf_box(i).size();
        s.x * s.y * s.z
    }

    /// The leaf holding the unit cell at `p` (`p` in `[0, n_units)`), by
    /// binary search: it is the last leaf whose key is not above `p`'s.
    #[inline]
    pub fn find(&self, p: [u32; 3]) -> Option<usize> {
        if p[0] >= self.n_units[0] || p[1] >= self.n_units[1] || p[2] >= self.n_units[2] {
            return None;
        }
        let m = morton::encode(p);
        let i = self.keys.partition_point(|&k| k <= m);
        (i > 0).then(|| i - 1)
    }

    /// Like [`find`](Self::find), searching outward from leaf `hint` by
    /// galloping: `O(log distance)` in the key list, which is short for
    /// neighbours because the Morton order keeps most of them close.
    #[inline]
    pub fn find_near(&self, p: [u32; 3], hint: usize) -> Option<usize> {
        if p[0] >= self.n_units[0] || p[1] >= self.n_units[1] || p[2] >= self.n_units[2] {
            return None;
        }
        let m = morton::encode(p);
        let keys = &self.keys;
        let n = keys.len();
        let hint = hint.min(n - 1);
        // Bracket the answer (last index with key <= m) in [lo, hi).
        let (lo, hi) = if keys[hint] <= m {
            let mut step = 1;
            while hint + step < n && keys[hint + step] <= m {
                step *= 2;
            }
            (hint + step / 2, (hint + step).min(n))
        } else {
            let mut step = 1;
            while step <= hint && keys[hint - step] > m {
                step *= 2;
            }
            if step > hint {
                (0, hint - step / 2 + 1)
            } else {
                (hint - step, hint - step / 2 + 1)
            }
        };
        let i = lo + keys[lo..hi].partition_point(|&k| k <= m);
        (i > 0).then(|| i - 1)
    }

    /// Unit cell holding the world point `x`, if inside the grid.
    pub fn unit_of(&self, x: DVec3) -> Option<[u32; 3]> {
        let mut p = [0u32; 3];
        for k in 0..3 {
            if !(x[k] >= self.grid.lo[k] && x[k] <= self.grid.hi[k]) {
                return None;
            }
            let f = ((x[k] - self.grid.lo[k]) / self.unit[k]).floor();
            p[k] = (f.max(0.0) as u32).min(self.n_units[k] - 1);
        }
        Some(p)
    }

    /// The leaf holding the world point `x`, if inside the grid.
    pub fn find_point(&self, x: DVec3) -> Option<usize> {
        self.unit_of(x).and_then(|p| self.find(p))
    }

    /// Disjoint sets over the leaves in which every two leaves passing
    /// `keep` that share (part of) a face are joined, so each set of
    /// leaves passing `keep` is a face-connected component; each set's root
    /// is its first leaf.
    ///
    /// The leaves of a cube that all pass `keep` are face-connected among
    /// themselves, so runs of leaves are grouped into such cubes (*blocks*:
    /// from a leaf, the cube grows a level while the leaf is its first
    /// corner and every leaf of the larger cube passes) and joined without
    /// a search; only the faces of the blocks are searched, on all threads.
    /// Two leaves of different blocks that share a face share it on a face
    /// of both blocks (blocks are disjoint aligned cubes), so it lies on a
    /// positive face of one of them: each block looks up the leaves across
    /// its three positive faces only.
    pub fn face_sets(&self, keep: impl Fn(usize) -> bool + Sync) -> UnionFind {
        use rayon::prelude::*;
        let n = self.len();
        // Per run of leaves: its blocks (first leaf, end) and the face
        // adjacencies leaving them (block's first leaf, leaf across).
        type Part = (Vec<(u32, u32)>, Vec<(u32, u32)>);
        let parts: Vec<Part> = (0..n.div_ceil(BLOCK_RUN))
            .into_par_iter()
            .map(|r| {
                let (from, to) = (r * BLOCK_RUN, ((r + 1) * BLOCK_RUN).min(n));
                let mut blocks = Vec::with_capacity((to - from) / 4 + 1);
                let mut pairs = Vec::with_capacity(to - from);
                let mut nb = Vec::with_capacity(16);
                let mut i = from;
                while i < to {
                    if !keep(i) {
                        i += 1;
                        continue;
                    }
                    let key = self.keys[i];
                    let (mut l, mut end) = (self.levels[i], i + 1);
                    // Blocks stay within the run, so runs are independent.
                    'grow: while l > 0 {
                        let span = 1u64 << (3 * (self.depth - l + 1) as u32);
                        if key & (span - 1) != 0 {
                            break;
                        }
                        let mut e = end;
                        while e < n && self.keys[e] < key + span {
                            if e >= to || !keep(e) {
                                break 'grow;
                            }
                            e += 1;
                        }
                        end = e;
                        l -= 1;
                    }
                    blocks.push((i as u32, end as u32));
                    let a = morton::decode(key);
                    let s = self.level_units(l);
                    for k in 0..3 {
                        let mut q = a;
                        q[k] += s;
                        if q[k] >= self.n_units[k] {
                            continue;
                        }
                        nb.clear();
                        self.touching(q, s, FACE_DIRS[2 * k + 1], end.min(n - 1), &mut nb);
                        pairs.extend(
                            nb.iter()
                                .filter(|&&j| keep(j))
                                .map(|&j| (i as u32, j as u32)),
                        );
                    }
                    i = end;
                }
                (blocks, pairs)
            })
            .collect();
        let mut sets = UnionFind::new(n);
        for (blocks, pairs) in &parts {
            for &(b, e) in blocks {
                for x in b + 1..e {
                    sets.union(b as usize, x as usize);
                }
            }
            for &(a, b) in pairs {
                sets.union(a as usize, b as usize);
            }
        }
        sets
    }

    /// Appends to `out` every leaf touching leaf `i` across direction `d`
    /// (each component −1, 0 or 1, not all 0: a face, edge or corner), by
    /// descending the same-size neighbour cube wherever it holds smaller
    /// leaves. Nothing is added where the neighbour is outside the grid.
    pub fn neighbours(&self, i: usize, d: [i32; 3], out: &mut Vec<usize>) {
        let a = self.anchor(i);
        let s = self.size_units(i);
        let mut q = [0u32; 3];
        for k in 0..3 {
            let c = a[k] as i64 + d[k] as i64 * s as i64;
            if c < 0 || c >= self.n_units[k] as i64 {
                return;
            }
            q[k] = c as u32;
        }
        self.touching(q, s, d, i, out);
    }

    /// Appends to `out` the leaves in the cube at `q` of edge `s` that touch
    /// its side facing `−d` (the leaf we came from), in key order.
    fn touching(&self, q: [u32; 3], s: u32, d: [i32; 3], hint: usize, out: &mut Vec<usize>) {
        let Some(j) = self.find_near(q, hint) else {
            return;
        };
        if self.size_units(j) >= s {
            out.push(j);
            return;
        }
        // The cube is split and `j`, holding its anchor, is its first
        // leaf: its leaves are the run from `j` on, up to the cube's key
        // range end. A short run is scanned for the leaves against the
        // side; a long one (an unbalanced tree) is descended instead.
        let end = self.keys[j] + (1u64 << (3 * s.trailing_zeros()));
        let from = out.len();
        for m in j..(j + SCAN_RUN).min(self.len()) {
            if self.keys[m] >= end {
                return;
            }
            let b = self.anchor(m);
            let t = self.size_units(m);
            let against = (0..3).all(|k| match d[k] {
                1 => b[k] == q[k],
                -1 => b[k] + t == q[k] + s,
                _ => true,
            });
            if against {
                out.push(m);
            }
        }
        if j + SCAN_RUN >= self.len() {
            return;
        }
        out.truncate(from);
        let h = s / 2;
        for c in 0..8u32 {
            let mut ok = true;
            let mut p = q;
            for k in 0..3 {
                let bit = (c >> k) & 1;
                // The child must lie against the leaf we came from.
                ok &= match d[k] {
                    1 => bit == 0,
                    -1 => bit == 1,
                    _ => true,
                };
                p[k] += bit * h;
            }
            if ok {
                self.touching(p, h, d, j, out);
            }
        }
    }

    /// True when every pair of leaves touching across a face, edge or
    /// corner differs by at most one level (checked leaf by leaf).
    pub fn is_balanced(&self) -> bool {
        let mut nb = Vec::new();
        (0..self.len()).all(|i| {
            all_dirs().all(|d| {
                nb.clear();
                self.neighbours(i, d, &mut nb);
                nb.iter()
                    .all(|&j| self.levels[j].abs_diff(self.levels[i]) <= 1)
            })
        })
    }
}

/// Leaves per parallel task of [`Octree::face_sets`].
const BLOCK_RUN: usize = 4096;

/// Leaves of a split neighbour cube scanned in key order before the search
/// descends into it instead: 8 children and the grandchildren of a few of
/// them, as in a balanced tree.
const SCAN_RUN: usize = 32;

/// The 26 neighbour directions.
pub fn all_dirs() -> impl Iterator<Item = [i32; 3]> {
    (0..27)
        .filter(|&c| c != 13)
        .map(|c| [c % 3 - 1, (c / 3) % 3 - 1, c / 9 - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_sets_match_leaf_by_leaf_unions() {
        let grid =
            RootGrid::fit_box(Aabb::new(DVec3::ZERO, DVec3::new(3.0, 2.0, 2.0)), 1.0).unwrap();
        let mut t = Octree::roots(grid);
        let mut r = crate::geom::pseudo_random::uniform(5);
        for _ in 0..4 {
            let split: Vec<usize> = (0..t.len()).filter(|_| r() < 2.0 / 3.0).collect();
            crate::octree::balance::split_leaves(&mut t, &split);
        }
        for share in [1, 4, 20, 1000] {
            let keep: Vec<bool> = (0..t.len()).map(|_| r() * 1000.0 >= share as f64).collect();
            let mut want = UnionFind::new(t.len());
            let mut nb = Vec::new();
            for i in (0..t.len()).filter(|&i| keep[i]) {
                for d in FACE_DIRS {
                    nb.clear();
                    t.neighbours(i, d, &mut nb);
                    for &j in nb.iter().filter(|&&j| keep[j]) {
                        want.union(i, j);
                    }
                }
            }
            let mut got = t.face_sets(|i| keep[i]);
            for i in 0..t.len() {
                assert_eq!(got.find(i), want.find(i), "leaf {i}, share {share}");
            }
        }
    }

    #[test]
    fn find_near_agrees_with_find() {
        let grid =
            RootGrid::fit_box(Aabb::new(DVec3::ZERO, DVec3::new(3.0, 2.0, 1.0)), 1.0).unwrap();
        let mut t = Octree::roots(grid);
        // Split a few leaves twice to get mixed sizes.
        crate::octree::balance::split_leaves(&mut t, &[0, 3, 5]);
        crate::octree::balance::split_leaves(&mut t, &[1, 2, 9, 20]);
        let s = t.n_units;
        let mut r = crate::geom::pseudo_random::uniform(7);
        for _ in 0..5000 {
            let p = [
                (r() * (s[0] + 3) as f64) as u32,
                (r() * s[1] as f64) as u32,
                (r() * s[2] as f64) as u32,
            ];
            let hint = (r() * t.len() as f64) as usize;
            assert_eq!(t.find_near(p, hint), t.find(p), "{p:?} from {hint}");
        }
    }
}
