//! A multi-level loose hash grid over front faces: the spatial index of the
//! advancing front. Each face lives in one cell of the level whose cell size
//! is at least twice its extent, keyed by the cell of its box's low corner,
//! so a box query visits a few cells per level whatever the local size.
//! Insertion and removal are O(1); memory grows with the faces, never with
//! the domain, so it scales to millions of faces with graded sizes.
//!
//! Each cell keeps copies of its faces (ids, corners, boxes), so a query
//! filters by box and hands the faces out without touching the front. Each
//! level has its own hash map: a level whose cells in the query range
//! outnumber its occupied cells (a fine level populated only far away, say
//! by a few tiny faces at a sharp tail) is scanned cell by cell instead.

use glam::DVec3;
use rustc_hash::FxHashMap;

type Cell = (i32, i32, i32);

/// A face as the grid stores it: id, corners and box.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GridFace {
    pub id: u32,
    pub v: [u32; 3],
    pub lo: DVec3,
    pub hi: DVec3,
}

impl GridFace {
    /// The face's box meets the closed box `[lo, hi]`.
    #[inline]
    pub(crate) fn overlaps(&self, lo: DVec3, hi: DVec3) -> bool {
        self.lo.cmple(hi).all() && self.hi.cmpge(lo).all()
    }
}

/// Number of levels; cell size doubles per level.
const LEVELS: usize = 40;

/// Loose multi-level grid of front faces.
pub(crate) struct FaceGrid {
    s0: f64,
    origin: DVec3,
    /// Occupied cells of each level.
    cells: Vec<FxHashMap<Cell, Vec<GridFace>>>,
    /// Level and cell of each inserted face id (index = face id).
    key_of: Vec<Option<(u8, Cell)>>,
    /// Position of each inserted face in its cell's list (index = face
    /// id): removal is O(1) even in a cell crowded with needles (long thin
    /// faces all stored at a coarse level).
    slot: Vec<u32>,
}

impl FaceGrid {
    /// Grid whose finest cell is `s0` (about the smallest face extent).
    pub(crate) fn new(s0: f64, origin: DVec3) -> Self {
        FaceGrid {
            s0: s0.max(1e-300),
            origin,
            cells: (0..LEVELS).map(|_| FxHashMap::default()).collect(),
            key_of: Vec::new(),
            slot: Vec::new(),
        }
    }

    fn cell_size(&self, level: usize) -> f64 {
        self.s0 * (1u64 << level.min(62)) as f64
    }

    fn level_for(&self, ext: f64) -> usize {
        let mut l = 0;
        while l + 1 < LEVELS && self.cell_size(l) < 2.0 * ext {
            l += 1;
        }
        l
    }

    fn cell_coord(&self, x: f64, s: f64) -> i32 {
        (x / s).floor().clamp(i32::MIN as f64, i32::MAX as f64) as i32
    }

    /// Insert face `id` with corners `v` and box `[lo, hi]`.
    pub(crate) fn insert(&mut self, id: u32, v: [u32; 3], lo: DVec3, hi: DVec3) {
        let ext = (hi - lo).max_element();
        let l = self.level_for(ext);
        let s = self.cell_size(l);
        let r = lo - self.origin;
        let cell = (
            self.cell_coord(r.x, s),
            self.cell_coord(r.y, s),
            self.cell_coord(r.z, s),
        );
        let list = self.cells[l].entry(cell).or_default();
        let pos = list.len() as u32;
        list.push(GridFace { id, v, lo, hi });
        let i = id as usize;
        if self.key_of.len() <= i {
            self.key_of.resize(i + 1, None);
            self.slot.resize(i + 1, 0);
        }
        self.key_of[i] = Some((l as u8, cell));
        self.slot[i] = pos;
    }

    /// Remove face `id` (no-op when absent).
    pub(crate) fn remove(&mut self, id: u32) {
        let Some((l, cell)) = self.key_of.get_mut(id as usize).and_then(|k| k.take()) else {
            return;
        };
        let map = &mut self.cells[l as usize];
        if let Some(v) = map.get_mut(&cell) {
            let pos = self.slot[id as usize] as usize;
            debug_assert_eq!(v.get(pos).map(|e| e.id), Some(id));
            if v.get(pos).is_some_and(|e| e.id == id) {
                // The same swap as before, so the cell's order (and with it
                // every query's) does not change.
                v.swap_remove(pos);
                if let Some(moved) = v.get(pos) {
                    self.slot[moved.id as usize] = pos as u32;
                }
            }
            if v.is_empty() {
                map.remove(&cell);
            }
        }
    }

    /// Append to `out` every face whose box meets box `[lo, hi]` (closed),
    /// in an order fixed by the grid's history (so runs repeat exactly).
    pub(crate) fn query_faces(&self, qlo: DVec3, qhi: DVec3, out: &mut Vec<GridFace>) {
        let lo = qlo - self.origin;
        let hi = qhi - self.origin;
        let mut take = |v: &[GridFace]| {
            out.extend(v.iter().filter(|e| e.overlaps(qlo, qhi)));
        };
        for (l, map) in self.cells.iter().enumerate() {
            if map.is_empty() {
                continue;
            }
            let s = self.cell_size(l);
            // A face stored at this level extends at most s/2 past its cell corner.
            let a = lo - DVec3::splat(0.5 * s);
            let (x0, y0, z0) = (
                self.cell_coord(a.x, s),
                self.cell_coord(a.y, s),
                self.cell_coord(a.z, s),
            );
            let (x1, y1, z1) = (
                self.cell_coord(hi.x, s),
                self.cell_coord(hi.y, s),
                self.cell_coord(hi.z, s),
            );
            let n = (x1 as i64 - x0 as i64 + 1)
                * (y1 as i64 - y0 as i64 + 1)
                * (z1 as i64 - z0 as i64 + 1);
            if n > map.len() as i64 {
                // More cells in range than occupied: scan the occupied ones.
                for (k, v) in map {
                    if (x0..=x1).contains(&k.0)
                        && (y0..=y1).contains(&k.1)
                        && (z0..=z1).contains(&k.2)
                    {
                        take(v);
                    }
                }
                continue;
            }
            for x in x0..=x1 {
                for y in y0..=y1 {
                    for z in z0..=z1 {
                        if let Some(v) = map.get(&(x, y, z)) {
                            take(v);
                        }
                    }
                }
            }
        }
    }

    /// Ids of the faces whose boxes meet box `[lo, hi]`, appended to `out`.
    pub(crate) fn query(&self, lo: DVec3, hi: DVec3, out: &mut Vec<u32>) {
        let mut faces = Vec::new();
        self.query_faces(lo, hi, &mut faces);
        out.extend(faces.iter().map(|f| f.id));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_finds_overlapping_faces_at_all_levels() {
        let mut g = FaceGrid::new(0.1, DVec3::ZERO);
        g.insert(0, [0, 1, 2], DVec3::ZERO, DVec3::splat(0.05));
        g.insert(1, [3, 4, 5], DVec3::splat(3.0), DVec3::splat(5.0));
        g.insert(2, [6, 7, 8], DVec3::splat(-9.0), DVec3::splat(-8.9));
        let mut out = Vec::new();
        g.query(DVec3::splat(0.04), DVec3::splat(3.5), &mut out);
        assert!(out.contains(&0) && out.contains(&1) && !out.contains(&2));
        g.remove(1);
        out.clear();
        g.query(DVec3::splat(0.04), DVec3::splat(3.5), &mut out);
        assert!(out.contains(&0) && !out.contains(&1));
    }

    #[test]
    fn sparse_fine_level_is_scanned_and_still_found() {
        // Many coarse faces and one tiny one: a large query must find the
        // tiny face whichever way its level is walked.
        let mut g = FaceGrid::new(0.001, DVec3::ZERO);
        for i in 0..50 {
            let lo = DVec3::new(i as f64, 10.0, 10.0);
            g.insert(i, [0, 1, 2], lo, lo + DVec3::splat(0.9));
        }
        g.insert(99, [3, 4, 5], DVec3::splat(10.2), DVec3::splat(10.2005));
        let mut out = Vec::new();
        g.query(DVec3::splat(9.0), DVec3::splat(12.0), &mut out);
        assert!(out.contains(&99));
        assert!(!out.contains(&0) && out.contains(&10));
    }
}
