//! A multi-level loose hash grid over front faces: the spatial index of the
//! advancing front. Each face lives in one cell of the level whose cell size
//! is at least twice its extent, keyed by the cell of its box's low corner,
//! so a box query visits a few cells per level whatever the local size.
//! Insertion and removal are O(1); memory grows with the faces, never with
//! the domain, so it scales to millions of faces with graded sizes.

use glam::DVec3;
use rustc_hash::FxHashMap;

type Key = (u8, i32, i32, i32);

/// Number of levels; cell size doubles per level.
const LEVELS: usize = 40;

/// Loose multi-level grid of face ids with their boxes.
pub(crate) struct FaceGrid {
    s0: f64,
    origin: DVec3,
    cells: FxHashMap<Key, Vec<u32>>,
    per_level: [u32; LEVELS],
    /// Cell key of each inserted face id (index = face id).
    key_of: Vec<Option<Key>>,
}

impl FaceGrid {
    /// Grid whose finest cell is `s0` (about the smallest face extent).
    pub(crate) fn new(s0: f64, origin: DVec3) -> Self {
        FaceGrid {
            s0: s0.max(1e-300),
            origin,
            cells: FxHashMap::default(),
            per_level: [0; LEVELS],
            key_of: Vec::new(),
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

    /// Insert face `id` with box `[lo, hi]`.
    pub(crate) fn insert(&mut self, id: u32, lo: DVec3, hi: DVec3) {
        let ext = (hi - lo).max_element();
        let l = self.level_for(ext);
        let s = self.cell_size(l);
        let r = lo - self.origin;
        let key = (
            l as u8,
            self.cell_coord(r.x, s),
            self.cell_coord(r.y, s),
            self.cell_coord(r.z, s),
        );
        self.cells.entry(key).or_default().push(id);
        self.per_level[l] += 1;
        let i = id as usize;
        if self.key_of.len() <= i {
            self.key_of.resize(i + 1, None);
        }
        self.key_of[i] = Some(key);
    }

    /// Remove face `id` (no-op when absent).
    pub(crate) fn remove(&mut self, id: u32) {
        let Some(key) = self.key_of.get_mut(id as usize).and_then(|k| k.take()) else {
            return;
        };
        if let Some(v) = self.cells.get_mut(&key) {
            if let Some(pos) = v.iter().position(|&x| x == id) {
                v.swap_remove(pos);
            }
            if v.is_empty() {
                self.cells.remove(&key);
            }
        }
        self.per_level[key.0 as usize] -= 1;
    }

    /// Append to `out` every face whose cell may overlap box `[lo, hi]`
    /// (a superset: the caller filters by the exact box).
    pub(crate) fn query(&self, lo: DVec3, hi: DVec3, out: &mut Vec<u32>) {
        let lo = lo - self.origin;
        let hi = hi - self.origin;
        for l in 0..LEVELS {
            if self.per_level[l] == 0 {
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
            if n > 4 * self.cells.len() as i64 {
                // Query far larger than the occupied cells: scan them instead.
                for (k, v) in &self.cells {
                    if k.0 as usize == l
                        && (x0..=x1).contains(&k.1)
                        && (y0..=y1).contains(&k.2)
                        && (z0..=z1).contains(&k.3)
                    {
                        out.extend_from_slice(v);
                    }
                }
                continue;
            }
            for x in x0..=x1 {
                for y in y0..=y1 {
                    for z in z0..=z1 {
                        if let Some(v) = self.cells.get(&(l as u8, x, y, z)) {
                            out.extend_from_slice(v);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_finds_overlapping_faces_at_all_levels() {
        let mut g = FaceGrid::new(0.1, DVec3::ZERO);
        g.insert(0, DVec3::ZERO, DVec3::splat(0.05));
        g.insert(1, DVec3::splat(3.0), DVec3::splat(5.0));
        g.insert(2, DVec3::splat(-9.0), DVec3::splat(-8.9));
        let mut out = Vec::new();
        g.query(DVec3::splat(0.04), DVec3::splat(3.5), &mut out);
        assert!(out.contains(&0) && out.contains(&1) && !out.contains(&2));
        g.remove(1);
        out.clear();
        g.query(DVec3::splat(0.04), DVec3::splat(3.5), &mut out);
        assert!(out.contains(&0) && !out.contains(&1));
    }
}
