//! Incidence lists in compressed rows: items grouped by a row id (faces by
//! vertex, corners by point, neighbours by point), built by a counting
//! sort in two passes over the (row, item) pairs, each row keeping the
//! pairs' order. The one builder of such lists in hexdom.

/// Items grouped by row: row `r` holds `items[start[r]..start[r + 1]]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Incidence<T> {
    pub start: Vec<u32>,
    pub items: Vec<T>,
}

impl<T: Copy + Default> Incidence<T> {
    /// Groups the pairs `pairs()` yields by row (`0..n_rows`). `pairs` is
    /// called twice (a count, then the fill) and must yield the same pairs
    /// both times.
    pub fn from_pairs<I>(n_rows: usize, pairs: impl Fn() -> I) -> Incidence<T>
    where
        I: Iterator<Item = (u32, T)>,
    {
        let mut start = vec![0u32; n_rows + 1];
        for (r, _) in pairs() {
            start[r as usize + 1] += 1;
        }
        for r in 0..n_rows {
            start[r + 1] += start[r];
        }
        let mut fill = start.clone();
        let mut items = vec![T::default(); start[n_rows] as usize];
        for (r, x) in pairs() {
            let k = &mut fill[r as usize];
            items[*k as usize] = x;
            *k += 1;
        }
        Incidence { start, items }
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.start.len() - 1
    }

    /// The items of row `r`.
    #[inline]
    pub fn row(&self, r: usize) -> &[T] {
        &self.items[self.start[r] as usize..self.start[r + 1] as usize]
    }
}

impl<T: Copy + Ord + Default> Incidence<T> {
    /// Sorts each row and drops repeated items within it, compacting the
    /// lists in place.
    pub fn sort_dedup_rows(&mut self) {
        let n = self.n_rows();
        let mut w = 0usize;
        let mut s = self.start[0] as usize;
        for r in 0..n {
            let e = self.start[r + 1] as usize;
            // Compacting in place is safe: the write cursor never passes `s`.
            self.items[s..e].sort_unstable();
            let row_start = w;
            for i in s..e {
                let x = self.items[i];
                if w == row_start || self.items[w - 1] != x {
                    self.items[w] = x;
                    w += 1;
                }
            }
            s = e;
            self.start[r + 1] = w as u32;
        }
        self.items.truncate(w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangles_by_vertex_keep_order_and_dedup() {
        let tris = [[0u32, 1, 2], [2, 1, 3], [3, 0, 2]];
        let by_vertex = Incidence::from_pairs(4, || {
            tris.iter()
                .enumerate()
                .flat_map(|(t, tri)| tri.iter().map(move |&v| (v, t as u32)))
        });
        assert_eq!(by_vertex.row(0), &[0, 2]);
        assert_eq!(by_vertex.row(2), &[0, 1, 2]);
        assert_eq!(by_vertex.row(3), &[1, 2]);
        let mut nbrs = Incidence::from_pairs(4, || {
            tris.iter().flat_map(|t| {
                (0..3).flat_map(move |k| [(t[k], t[(k + 1) % 3]), (t[(k + 1) % 3], t[k])])
            })
        });
        nbrs.sort_dedup_rows();
        assert_eq!(nbrs.row(0), &[1, 2, 3]);
        assert_eq!(nbrs.row(1), &[0, 2, 3]);
        assert_eq!(nbrs.n_rows(), 4);
        assert_eq!(nbrs.items.len(), nbrs.start[4] as usize);
    }
}
