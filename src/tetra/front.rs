//! The advancing front: the triangles that bound the region still to fill,
//! each oriented with its normal pointing into that region. It keeps a
//! priority queue (escalation class first, then smallest face first), the
//! loose grid over face boxes, and each point's star of front faces, which
//! answers "which front faces use edge uv" and "is triangle uvw on the front".

use super::grid::FaceGrid;
use glam::DVec3;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// One front face.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Face {
    pub v: [u32; 3],
    pub alive: bool,
    /// Escalation class: 0 = strict; each failure bumps it.
    pub class: u8,
    pub lo: DVec3,
    pub hi: DVec3,
}

/// The front.
pub(crate) struct Front {
    pub faces: Vec<Face>,
    /// Alive front faces per point.
    pub star: Vec<Vec<u32>>,
    pub grid: FaceGrid,
    heap: BinaryHeap<Reverse<(u8, u64, u32)>>,
    pub n_alive: usize,
    /// Restart round: from round 1 on, priorities get a pseudo-random
    /// factor so that a re-advance takes the faces in another order.
    pub jitter: u32,
}

impl Front {
    /// Empty front for `n_points` points; `s0` is the finest grid cell.
    pub(crate) fn new(n_points: usize, s0: f64, origin: DVec3) -> Self {
        Front {
            faces: Vec::new(),
            star: vec![Vec::new(); n_points],
            grid: FaceGrid::new(s0, origin),
            heap: BinaryHeap::new(),
            n_alive: 0,
            jitter: 0,
        }
    }

    /// Make room for point ids up to `n`.
    pub(crate) fn ensure_points(&mut self, n: usize) {
        if self.star.len() < n {
            self.star.resize(n, Vec::new());
        }
    }

    /// Priority key: squared longest edge. Small faces first: they sit where
    /// the front is most constrained (the fine side of the gap), and closing
    /// them before large tets grow over them avoids pinching.
    fn key(&self, pts: &[DVec3], v: [u32; 3]) -> u64 {
        let [a, b, c] = v.map(|i| pts[i as usize]);
        let l = (a - b)
            .length_squared()
            .max((b - c).length_squared())
            .max((c - a).length_squared());
        if self.jitter == 0 {
            return l.to_bits();
        }
        let mut z = (v[0] as u64) ^ ((v[1] as u64) << 21) ^ ((v[2] as u64) << 42);
        z = (z ^ self.jitter as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z ^= z >> 29;
        let r = (z >> 11) as f64 / (1u64 << 53) as f64;
        (l * (1.0 + 3.0 * r)).to_bits()
    }

    /// Add face `v` (normal into the unfilled region) and queue it.
    pub(crate) fn add(&mut self, pts: &[DVec3], v: [u32; 3], class: u8) -> u32 {
        let [a, b, c] = v.map(|i| pts[i as usize]);
        let lo = a.min(b).min(c);
        let hi = a.max(b).max(c);
        let id = self.faces.len() as u32;
        self.faces.push(Face {
            v,
            alive: true,
            class,
            lo,
            hi,
        });
        for &p in &v {
            self.star[p as usize].push(id);
        }
        self.grid.insert(id, v, lo, hi);
        self.heap.push(Reverse((class, self.key(pts, v), id)));
        self.n_alive += 1;
        id
    }

    /// Remove face `id` from the front.
    pub(crate) fn remove(&mut self, id: u32) {
        let f = &mut self.faces[id as usize];
        if !f.alive {
            return;
        }
        f.alive = false;
        let v = f.v;
        for &p in &v {
            let s = &mut self.star[p as usize];
            if let Some(pos) = s.iter().position(|&x| x == id) {
                s.swap_remove(pos);
            }
        }
        self.grid.remove(id);
        self.n_alive -= 1;
    }

    /// Re-queue face `id` with escalation class `class`.
    pub(crate) fn requeue(&mut self, pts: &[DVec3], id: u32, class: u8) {
        let f = &mut self.faces[id as usize];
        f.class = class;
        let v = f.v;
        self.heap.push(Reverse((class, self.key(pts, v), id)));
    }

    /// Next alive face to advance, skipping stale queue entries.
    pub(crate) fn pop(&mut self) -> Option<u32> {
        while let Some(Reverse((class, _, id))) = self.heap.pop() {
            let f = &self.faces[id as usize];
            if f.alive && f.class == class {
                return Some(id);
            }
        }
        None
    }

    /// The alive front face with vertex set `{a, b, c}`, in any order.
    pub(crate) fn find(&self, a: u32, b: u32, c: u32) -> Option<u32> {
        let s = self.star.get(a as usize)?;
        s.iter().copied().find(|&f| {
            let v = self.faces[f as usize].v;
            v.contains(&b) && v.contains(&c)
        })
    }

    /// Alive front faces using edge `{a, b}`.
    pub(crate) fn on_edge(&self, a: u32, b: u32) -> impl Iterator<Item = u32> + '_ {
        // A point not yet on the front (a new candidate) has no faces.
        self.star
            .get(a as usize)
            .into_iter()
            .flatten()
            .copied()
            .filter(move |&f| self.faces[f as usize].v.contains(&b))
    }

    /// Ids of all alive faces.
    pub(crate) fn alive_ids(&self) -> Vec<u32> {
        (0..self.faces.len() as u32)
            .filter(|&i| self.faces[i as usize].alive)
            .collect()
    }
}
