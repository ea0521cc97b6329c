//! The tet adjacency both quality passes edit (`improve`, `ortho`) and the
//! final non-orthogonality measure reads: the tets by id, which are alive,
//! the (at most two) tets on each face, and the alive tets round each point.
//!
//! Topology only: no coordinates. Ids are never reused, so a killed tet's id
//! stays dead and a new tet always gets an id above every other; the tets on
//! a face and round a point are therefore kept in ascending id order, which
//! is the order of [`TetAdjacency::into_alive`]'s output (what makes a pass
//! over this structure give the same result as one over the compacted list).

use super::check::{sorted3, TET_FACES};
use rustc_hash::FxHashMap;

/// No tet (an empty slot of a face).
pub const NONE: u32 = u32::MAX;

/// Tets with face and point adjacency, edited in place by [`add`] and
/// [`kill`].
///
/// [`add`]: TetAdjacency::add
/// [`kill`]: TetAdjacency::kill
#[derive(Clone, Debug, Default)]
pub struct TetAdjacency {
    tets: Vec<[u32; 4]>,
    alive: Vec<bool>,
    /// The tets on each face (sorted corner ids), the lower id first;
    /// `NONE` in the second slot on the cavity boundary.
    faces: FxHashMap<[u32; 3], [u32; 2]>,
    /// Alive tets per point, ascending.
    around: Vec<Vec<u32>>,
}

impl TetAdjacency {
    /// The adjacency of `tets` (ids `0..tets.len()` in order) over
    /// `n_points` points (more are added as tets name them).
    pub fn new(n_points: usize, tets: &[[u32; 4]]) -> Self {
        let mut m = TetAdjacency {
            tets: Vec::with_capacity(tets.len()),
            alive: Vec::with_capacity(tets.len()),
            faces: FxHashMap::default(),
            around: vec![Vec::new(); n_points],
        };
        for &t in tets {
            m.add(t);
        }
        m
    }

    /// Tet ids handed out so far, dead ones included.
    pub fn id_count(&self) -> usize {
        self.tets.len()
    }

    /// The corners of tet `id` (alive or not).
    #[inline]
    pub fn tet(&self, id: u32) -> [u32; 4] {
        self.tets[id as usize]
    }

    /// Whether tet `id` has not been killed.
    #[inline]
    pub fn alive(&self, id: u32) -> bool {
        self.alive[id as usize]
    }

    /// Add tet `t`; returns its id.
    pub fn add(&mut self, t: [u32; 4]) -> u32 {
        let id = self.tets.len() as u32;
        self.tets.push(t);
        self.alive.push(true);
        for fc in TET_FACES {
            let s = self
                .faces
                .entry(sorted3(fc.map(|k| t[k])))
                .or_insert([NONE; 2]);
            if s[0] == NONE {
                s[0] = id;
            } else {
                s[1] = id;
            }
        }
        for &v in &t {
            if self.around.len() <= v as usize {
                self.around.resize(v as usize + 1, Vec::new());
            }
            self.around[v as usize].push(id);
        }
        id
    }

    /// Remove tet `id` from every face and point it is on.
    pub fn kill(&mut self, id: u32) {
        self.alive[id as usize] = false;
        let t = self.tets[id as usize];
        for fc in TET_FACES {
            let k = sorted3(fc.map(|j| t[j]));
            if let Some(s) = self.faces.get_mut(&k) {
                if s[0] == id {
                    s[0] = s[1];
                }
                s[1] = NONE;
                if s[0] == NONE {
                    self.faces.remove(&k);
                }
            }
        }
        for &v in &t {
            self.around[v as usize].retain(|&x| x != id);
        }
    }

    /// The tets on face `key` (sorted corners), the lower id first, `NONE`
    /// for an empty slot; `None` if no alive tet has the face.
    #[inline]
    pub fn face(&self, key: &[u32; 3]) -> Option<[u32; 2]> {
        self.faces.get(key).copied()
    }

    /// Every face with its tets, in the map's order.
    pub fn faces(&self) -> impl Iterator<Item = (&[u32; 3], [u32; 2])> + '_ {
        self.faces.iter().map(|(k, &s)| (k, s))
    }

    /// The alive tet other than `t` on face `key`, if any.
    pub fn partner(&self, key: &[u32; 3], t: u32) -> Option<u32> {
        let s = self.faces.get(key)?;
        s.iter()
            .copied()
            .find(|&o| o != NONE && o != t && self.alive[o as usize])
    }

    /// The alive tets with corner `v`, ascending.
    #[inline]
    pub fn around(&self, v: u32) -> &[u32] {
        self.around.get(v as usize).map_or(&[], |r| r.as_slice())
    }

    /// The alive tets with edge `uw`, ascending.
    pub fn edge_ring(&self, u: u32, w: u32) -> Vec<u32> {
        self.around(u)
            .iter()
            .copied()
            .filter(|&t| self.tets[t as usize].contains(&w))
            .collect()
    }

    /// Index in `TET_FACES` of the face of tet `id` with sorted corners
    /// `key` (0 if it has none).
    pub fn face_index(&self, id: u32, key: &[u32; 3]) -> usize {
        let t = self.tets[id as usize];
        (0..4)
            .find(|&k| sorted3(TET_FACES[k].map(|j| t[j])) == *key)
            .unwrap_or(0)
    }

    /// The alive tets in id order.
    pub fn into_alive(self) -> Vec<[u32; 4]> {
        self.tets
            .into_iter()
            .zip(self.alive)
            .filter(|&(_, a)| a)
            .map(|(t, _)| t)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets on face 0-1-2, then the first replaced by one on the same
    /// face: the face keeps two tets, lower id first, and the point lists
    /// stay ascending and alive-only.
    #[test]
    fn add_kill_keep_faces_and_points_in_id_order() {
        let mut m = TetAdjacency::new(6, &[[0, 1, 2, 3], [0, 2, 1, 4]]);
        assert_eq!(m.face(&[0, 1, 2]), Some([0, 1]));
        assert_eq!(m.face(&[0, 1, 3]), Some([0, NONE]));
        assert_eq!(m.partner(&[0, 1, 2], 0), Some(1));
        assert_eq!(m.edge_ring(0, 1), vec![0, 1]);
        m.kill(0);
        assert_eq!(m.face(&[0, 1, 2]), Some([1, NONE]));
        assert_eq!(m.face(&[0, 1, 3]), None);
        assert_eq!(m.partner(&[0, 1, 2], 1), None);
        let id = m.add([0, 1, 2, 5]);
        assert_eq!(id, 2);
        assert_eq!(m.face(&[0, 1, 2]), Some([1, 2]));
        assert_eq!(m.around(0), &[1, 2]);
        assert_eq!(m.around(3), &[] as &[u32]);
        assert_eq!(m.face_index(2, &[0, 1, 5]), 1);
        assert!(!m.alive(0) && m.alive(1));
        assert_eq!(m.id_count(), 3);
        assert_eq!(m.into_alive(), vec![[0, 2, 1, 4], [0, 1, 2, 5]]);
    }
}
