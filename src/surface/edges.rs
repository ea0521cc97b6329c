//! Edge → triangle incidence of a triangle soup: the topology every surface
//! diagnostic and the region finder stand on. Pure connectivity: no
//! coordinates.

use rustc_hash::FxHashMap;

/// One use of an undirected edge by a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeUse {
    pub triangle: u32,
    /// True when the triangle runs along the edge from `lo` to `hi`.
    pub forward: bool,
}

/// The undirected edges of a triangle set and the triangles using each.
#[derive(Clone, Debug, Default)]
pub struct EdgeMap {
    /// Edge `e` joins `ends[e].0 < ends[e].1`.
    pub ends: Vec<(u32, u32)>,
    /// Uses of edge `e` are `uses[start[e]..start[e + 1]]`, in triangle order.
    pub start: Vec<u32>,
    pub uses: Vec<EdgeUse>,
    /// The three edges of each triangle: edge `k` runs from corner `k` to `k + 1`.
    pub tri_edges: Vec<[u32; 3]>,
}

impl EdgeMap {
    /// Builds the incidence of `triangles` (vertex ids).
    pub fn build(triangles: &[[u32; 3]]) -> EdgeMap {
        let mut index: FxHashMap<(u32, u32), u32> = FxHashMap::default();
        index.reserve(triangles.len() * 3 / 2 + 1);
        let mut ends = Vec::new();
        let mut tri_edges = Vec::with_capacity(triangles.len());
        let mut count: Vec<u32> = Vec::new();
        for t in triangles {
            let mut te = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                let e = *index.entry(key).or_insert_with(|| {
                    ends.push(key);
                    count.push(0);
                    (ends.len() - 1) as u32
                });
                count[e as usize] += 1;
                te[k] = e;
            }
            tri_edges.push(te);
        }
        let mut start = Vec::with_capacity(ends.len() + 1);
        start.push(0u32);
        for c in &count {
            start.push(start.last().unwrap() + c);
        }
        let mut fill = start.clone();
        let mut uses = vec![
            EdgeUse {
                triangle: 0,
                forward: true
            };
            *start.last().unwrap() as usize
        ];
        for (ti, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let e = tri_edges[ti][k] as usize;
                let forward = t[k] < t[(k + 1) % 3];
                uses[fill[e] as usize] = EdgeUse {
                    triangle: ti as u32,
                    forward,
                };
                fill[e] += 1;
            }
        }
        EdgeMap {
            ends,
            start,
            uses,
            tri_edges,
        }
    }

    pub fn n_edges(&self) -> usize {
        self.ends.len()
    }

    /// The triangles using edge `e`.
    #[inline]
    pub fn uses_of(&self, e: usize) -> &[EdgeUse] {
        &self.uses[self.start[e] as usize..self.start[e + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tetrahedron_edges() {
        let tris = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let m = EdgeMap::build(&tris);
        assert_eq!(m.n_edges(), 6);
        for e in 0..6 {
            let u = m.uses_of(e);
            assert_eq!(u.len(), 2);
            // Consistently oriented closed surface: each edge used once each way.
            assert_ne!(u[0].forward, u[1].forward);
        }
    }
}
