//! Incidence lists in compressed rows: items grouped by a row id (faces by
//! vertex, corners by point, neighbours by point), built by a counting
//! sort in two passes over the (row, item) pairs, each row keeping the
//! pairs' order. The one builder of such lists in hexdom.

/// How many runs [`Incidence::from_pair_runs`] callers cut their pairs
/// into: two per thread (the lists do not depend on it).
pub fn pair_runs() -> usize {
    2 * rayon::current_num_threads().clamp(1, 8)
}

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

impl<T: Copy + Default + Send + Sync> Incidence<T> {
    /// [`Incidence::from_pairs`] over pairs given in `n_runs` consecutive
    /// runs (`pairs(k)` yields run `k`, and must yield the same pairs each
    /// time it is called): each run is grouped on its own thread, then each
    /// row joins the runs' rows in run order. The lists are exactly those of
    /// `from_pairs` over the runs one after another, whatever the threads.
    pub fn from_pair_runs<I>(
        n_rows: usize,
        n_runs: usize,
        pairs: impl Fn(usize) -> I + Sync,
    ) -> Incidence<T>
    where
        I: Iterator<Item = (u32, T)>,
    {
        use rayon::prelude::*;
        let parts: Vec<Incidence<T>> = (0..n_runs)
            .into_par_iter()
            .map(|k| Incidence::from_pairs(n_rows, || pairs(k)))
            .collect();
        Incidence::from_rows(
            n_rows,
            |r| parts.iter().map(|p| p.row(r).len()).sum(),
            |r, out| {
                let mut k = 0;
                for p in &parts {
                    let row = p.row(r);
                    out[k..k + row.len()].copy_from_slice(row);
                    k += row.len();
                }
            },
        )
    }

    /// Lists of `n_rows` rows, row `r` of `len(r)` items written by
    /// `fill(r, row)` into its own slice: the lengths are taken and blocks
    /// of rows filled on all threads.
    pub fn from_rows(
        n_rows: usize,
        len: impl Fn(usize) -> usize + Sync,
        fill: impl Fn(usize, &mut [T]) + Sync,
    ) -> Incidence<T> {
        use rayon::prelude::*;
        let lens: Vec<u32> = (0..n_rows).into_par_iter().map(|r| len(r) as u32).collect();
        let mut start = Vec::with_capacity(n_rows + 1);
        start.push(0u32);
        let mut total = 0u32;
        for &l in &lens {
            total += l;
            start.push(total);
        }
        let mut items = vec![T::default(); total as usize];
        // Blocks of rows are filled on all threads, each into its own slice.
        const ROWS: usize = 1 << 12;
        let mut blocks = Vec::with_capacity(n_rows.div_ceil(ROWS));
        let mut rest: &mut [T] = &mut items;
        for b in (0..n_rows).step_by(ROWS) {
            let e = (b + ROWS).min(n_rows);
            let (here, after) = rest.split_at_mut((start[e] - start[b]) as usize);
            blocks.push((b, e, here));
            rest = after;
        }
        blocks.into_par_iter().for_each(|(b, e, out)| {
            let mut k = 0;
            for r in b..e {
                let n = (start[r + 1] - start[r]) as usize;
                fill(r, &mut out[k..k + n]);
                k += n;
            }
        });
        Incidence { start, items }
    }
}

impl<T: Copy + Ord + Default + Send> Incidence<T> {
    /// Sorts each row and drops repeated items within it, compacting the
    /// lists in place. The rows are sorted on all threads.
    pub fn sort_dedup_rows(&mut self) {
        use rayon::prelude::*;
        let n = self.n_rows();
        let mut rows: Vec<&mut [T]> = Vec::with_capacity(n);
        let mut rest: &mut [T] = &mut self.items[self.start[0] as usize..];
        for r in 0..n {
            let len = (self.start[r + 1] - self.start[r]) as usize;
            let (row, after) = std::mem::take(&mut rest).split_at_mut(len);
            rows.push(row);
            rest = after;
        }
        // Each row sorted and deduplicated within its own slice: its first
        // `len` items are kept.
        let lens: Vec<u32> = rows
            .into_par_iter()
            .with_min_len(1 << 10)
            .map(|row| {
                row.sort_unstable();
                let mut w = 0;
                for i in 0..row.len() {
                    if w == 0 || row[w - 1] != row[i] {
                        row[w] = row[i];
                        w += 1;
                    }
                }
                w as u32
            })
            .collect();
        // Compacting in place is safe: the write cursor never passes a row's start.
        let mut w = 0usize;
        for (r, &len) in lens.iter().enumerate() {
            let s = self.start[r] as usize;
            self.items.copy_within(s..s + len as usize, w);
            self.start[r] = w as u32;
            w += len as usize;
        }
        self.start[n] = w as u32;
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

    #[test]
    fn runs_join_into_the_lists_of_one_pass() {
        // Pairs scattered over many rows, cut into runs of uneven length.
        let pairs: Vec<(u32, u32)> = (0..50_000u32)
            .map(|i| ((i.wrapping_mul(2_654_435_761) >> 7) % 9_000, i))
            .collect();
        let one = Incidence::from_pairs(9_000, || pairs.iter().copied());
        for n_runs in [1, 2, 3, 7] {
            // Consecutive runs covering every pair (the last one's end clipped).
            let cut = |k: usize| (k * pairs.len() / n_runs + k * k % 5).min(pairs.len());
            let runs = Incidence::from_pair_runs(9_000, n_runs, |k| {
                pairs[cut(k)..if k + 1 == n_runs {
                    pairs.len()
                } else {
                    cut(k + 1)
                }]
                    .iter()
                    .copied()
            });
            assert_eq!(runs, one, "{n_runs} runs");
        }
        let mut a = Incidence::from_pairs(9_000, || pairs.iter().map(|&(r, i)| (r, i % 3)));
        let mut b = a.clone();
        a.sort_dedup_rows();
        // The one-thread compaction this replaces, row by row.
        let mut items = Vec::new();
        let mut start = vec![0u32];
        for r in 0..b.n_rows() {
            let mut row = b.row(r).to_vec();
            row.sort_unstable();
            row.dedup();
            items.extend(row);
            start.push(items.len() as u32);
        }
        b.items = items;
        b.start = start;
        assert_eq!(a, b);
    }

    #[test]
    fn rows_by_length_and_fill_match_the_pairs() {
        // Row r holds r % 5 items r, r + 1, ...: over several blocks of rows.
        let n = 10_000;
        let by_rows: Incidence<u32> = Incidence::from_rows(
            n,
            |r| r % 5,
            |r, out| {
                for (k, x) in out.iter_mut().enumerate() {
                    *x = (r + k) as u32;
                }
            },
        );
        let by_pairs: Incidence<u32> = Incidence::from_pairs(n, || {
            (0..n).flat_map(|r| (0..r % 5).map(move |k| (r as u32, (r + k) as u32)))
        });
        assert_eq!(by_rows, by_pairs);
    }
}
