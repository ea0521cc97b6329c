//! Zipping hanging nodes: inserts into every face each mesh point that lies
//! strictly inside one of the face's edges, as OpenFOAM's `zipUpMesh` does.
//!
//! It runs on the [`CellSoup`] before face matching, so that a face shared
//! by a big and a small cell gets the same vertex set from both sides.
//! Zipping only adds points on edges: a big face beside four small faces is
//! not one face, and the caller must split it into the four.
//!
//! Each undirected edge is examined once. Candidates for an edge `a - b`
//! are found by walking edges of the soup:
//! a hanging point on `ab` is the end of a chain of collinear edges of the
//! smaller cells starting at `a` (or `b`), so only the points adjacent to
//! `a`, then to those, are tested. Collinearity is exact (`orient2d` on
//! the three axis projections), betweenness is an exact coordinate
//! comparison on the edge's dominant axis. Most points have no two
//! neighbours in one direction (a floating filter with a wide margin says
//! so, `has_aligned_pair`); an edge seen both ways between two such points
//! can hold no other point and is not walked.

use super::cells::CellSoup;
use crate::geom::incidence::pair_runs;
use crate::geom::predicates::orient2d_dropped;
use crate::geom::{dominant_axis, Incidence};
use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Inserts hanging points into the faces of `soup` in place. Returns the
/// number of points inserted (over all faces). Precondition: faces are
/// given with distinct vertices; points are not duplicated (two points at
/// the same position would both be inserted).
pub fn zip_soup(soup: &mut CellSoup) -> usize {
    let t0 = std::time::Instant::now();
    let adj = adjacency(soup);
    let t_adj = t0.elapsed().as_secs_f64();
    let points = &soup.points;
    let n_faces = soup.n_faces();

    // Each undirected edge once: the points strictly inside it, ordered
    // from its lower to its higher end.
    const PBLOCK: usize = 1 << 12;
    let n_points = points.len();
    // Points with two neighbours in one direction: only at such a point can
    // an edge leaving it hold another of its neighbours.
    let forks: Vec<bool> = (0..n_points)
        .into_par_iter()
        .with_min_len(1024)
        .map_init(Vec::new, |dirs, a| {
            let row = &adj.1[adj.0[a] as usize..adj.0[a + 1] as usize];
            has_aligned_pair(points, a as u32, row, dirs)
        })
        .collect();
    let hanging: FxHashMap<u64, Vec<u32>> = (0..n_points.div_ceil(PBLOCK))
        .into_par_iter()
        .flat_map_iter(|blk| {
            let mut found = Vec::new();
            let mut on_edge: Vec<u32> = Vec::new();
            let mut stack: Vec<u32> = Vec::new();
            for a in blk * PBLOCK..((blk + 1) * PBLOCK).min(n_points) {
                let (s, e) = (adj.0[a] as usize, adj.0[a + 1] as usize);
                for &b in &adj.1[s..e] {
                    // Each edge once: from its lower end, or from its
                    // higher end when only that direction exists (an
                    // unzipped cell's edge beside a split face).
                    let (bs, be) = (adj.0[b as usize] as usize, adj.0[b as usize + 1] as usize);
                    let both_ways = adj.1[bs..be].binary_search(&(a as u32)).is_ok();
                    if (b as usize) < a && both_ways {
                        continue;
                    }
                    // A point of the open edge reachable from `a` (or `b`)
                    // is a neighbour of `a` in `b`'s direction (or of `b` in
                    // `a`'s, when `a` is `b`'s neighbour too): with no such
                    // pair at either end there is nothing to find.
                    if both_ways && !forks[a] && !forks[b as usize] {
                        continue;
                    }
                    on_edge.clear();
                    points_on_edge(points, &adj, a as u32, b, &mut on_edge, &mut stack);
                    if !on_edge.is_empty() {
                        let (lo, hi) = ((a as u32).min(b), (a as u32).max(b));
                        sort_along(points, lo, hi, &mut on_edge);
                        found.push((((lo as u64) << 32) | hi as u64, on_edge.clone()));
                    }
                }
            }
            found
        })
        .collect();
    drop(adj);
    tracing::debug!(
        adjacency = t_adj,
        edges = t0.elapsed().as_secs_f64(),
        "zip_soup"
    );
    if hanging.is_empty() {
        return 0;
    }

    // Per face, the new vertex list if it changes.
    const BLOCK: usize = 1 << 14;
    let changed: Vec<Vec<(u32, Vec<u32>)>> = (0..n_faces.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let mut out = Vec::new();
            for f in b * BLOCK..((b + 1) * BLOCK).min(n_faces) {
                let verts = soup.face(f);
                let mut new: Option<Vec<u32>> = None;
                for i in 0..verts.len() {
                    let (a, c) = (verts[i], verts[(i + 1) % verts.len()]);
                    let key = ((a.min(c) as u64) << 32) | a.max(c) as u64;
                    let on_edge = hanging.get(&key);
                    if on_edge.is_some() || new.is_some() {
                        let nv = new.get_or_insert_with(|| verts[..i].to_vec());
                        nv.push(a);
                        if let Some(pts) = on_edge {
                            let fresh = |v: &&u32| !verts.contains(v);
                            if a < c {
                                nv.extend(pts.iter().filter(fresh));
                            } else {
                                nv.extend(pts.iter().rev().filter(fresh));
                            }
                        }
                    }
                }
                if let Some(nv) = new {
                    if nv.len() > verts.len() {
                        out.push((f as u32, nv));
                    }
                }
            }
            out
        })
        .collect();
    let n_changed: usize = changed.iter().map(|c| c.len()).sum();
    if n_changed == 0 {
        return 0;
    }
    let mut inserted = 0;
    let mut verts = Vec::with_capacity(soup.face_verts.len() + 4 * n_changed);
    let mut starts = Vec::with_capacity(soup.face_start.len());
    starts.push(0u32);
    let mut it = changed.iter().flatten().peekable();
    for f in 0..n_faces {
        match it.peek() {
            Some((g, nv)) if *g as usize == f => {
                inserted += nv.len() - soup.face(f).len();
                verts.extend_from_slice(nv);
                it.next();
            }
            _ => verts.extend_from_slice(soup.face(f)),
        }
        starts.push(verts.len() as u32);
    }
    soup.face_verts = verts;
    soup.face_start = starts;
    inserted
}

/// Undirected point adjacency (CSR) from the edges of all faces.
fn adjacency(soup: &CellSoup) -> (Vec<u32>, Vec<u32>) {
    // Every edge of a closed cell appears in both directions within the
    // cell, so recording a -> b for each directed face edge covers both.
    // An edge is in the faces of every cell round it: a small table of the
    // edges just recorded drops most of those repeats before the grouping
    // (the rows are deduplicated anyway, so they do not depend on it).
    const SEEN_BITS: u32 = 12;
    let (n_faces, n_runs) = (soup.n_faces(), pair_runs());
    let mut adj = Incidence::from_pair_runs(soup.points.len(), n_runs, |k| {
        let mut seen = vec![u64::MAX; 1 << SEEN_BITS];
        (k * n_faces / n_runs..(k + 1) * n_faces / n_runs)
            .flat_map(|f| {
                let v = soup.face(f);
                (0..v.len()).map(move |i| (v[i], v[(i + 1) % v.len()]))
            })
            .filter(move |&(a, b)| {
                let e = ((a as u64) << 32) | b as u64;
                let slot = (e.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - SEEN_BITS)) as usize;
                let fresh = seen[slot] != e;
                seen[slot] = e;
                fresh
            })
    });
    adj.sort_dedup_rows();
    (adj.start, adj.items)
}

/// The open segment `ab` set up for many [`OpenSegment::holds`] tests:
/// its dominant axis and its range along it.
struct OpenSegment {
    a: DVec3,
    b: DVec3,
    k: usize,
    lo: f64,
    hi: f64,
}

impl OpenSegment {
    fn new(a: DVec3, b: DVec3) -> OpenSegment {
        let k = dominant_axis(b - a);
        let (lo, hi) = if a[k] < b[k] {
            (a[k], b[k])
        } else {
            (b[k], a[k])
        };
        OpenSegment { a, b, k, lo, hi }
    }

    /// True when `x` lies on the open segment, decided exactly.
    #[inline]
    fn holds(&self, x: DVec3) -> bool {
        if !(x[self.k] > self.lo && x[self.k] < self.hi) {
            return false;
        }
        (0..3).all(|drop| orient2d_dropped(self.a, self.b, x, drop) == 0.0)
    }
}

/// True when `x` lies on the open segment `ab`, decided exactly.
#[cfg(test)]
fn strictly_inside(a: DVec3, b: DVec3, x: DVec3) -> bool {
    OpenSegment::new(a, b).holds(x)
}

/// Collects the points strictly inside edge `ab` reachable from `a` or `b`
/// by chains of edges lying on `ab`.
fn points_on_edge(
    points: &[DVec3],
    adj: &(Vec<u32>, Vec<u32>),
    a: u32,
    b: u32,
    out: &mut Vec<u32>,
    stack: &mut Vec<u32>,
) {
    let seg = OpenSegment::new(points[a as usize], points[b as usize]);
    stack.clear();
    stack.extend([a, b]);
    while let Some(p) = stack.pop() {
        let (s, e) = (adj.0[p as usize] as usize, adj.0[p as usize + 1] as usize);
        for &x in &adj.1[s..e] {
            if x == a || x == b || out.contains(&x) {
                continue;
            }
            if seg.holds(points[x as usize]) {
                out.push(x);
                stack.push(x);
            }
        }
    }
}

/// True when two of `a`'s neighbours `row` may lie in the same direction
/// from `a` (exactly: one of them on the ray through the other). A
/// conservative floating filter: exactly aligned neighbours have unit
/// directions within a few rounding errors of each other, far below
/// `ALIGNED`; a non-finite direction counts as aligned.
fn has_aligned_pair(points: &[DVec3], a: u32, row: &[u32], dirs: &mut Vec<DVec3>) -> bool {
    const ALIGNED: f64 = 1e-9;
    let pa = points[a as usize];
    dirs.clear();
    for &x in row {
        let n = (points[x as usize] - pa).normalize();
        if !n.is_finite() {
            return true;
        }
        dirs.push(n);
    }
    dirs.sort_unstable_by(|u, v| u.x.total_cmp(&v.x));
    for i in 0..dirs.len() {
        for v in &dirs[i + 1..] {
            if v.x - dirs[i].x > ALIGNED {
                break;
            }
            if (*v - dirs[i]).abs().max_element() <= ALIGNED {
                return true;
            }
        }
    }
    false
}

/// Sorts points on segment `ab` by their distance from `a`, exactly (by the
/// dominant-axis coordinate, which is monotone along the segment).
fn sort_along(points: &[DVec3], a: u32, b: u32, v: &mut [u32]) {
    let (pa, pb) = (points[a as usize], points[b as usize]);
    let k = dominant_axis(pb - pa);
    let up = pb[k] > pa[k];
    v.sort_by(|&x, &y| {
        let (cx, cy) = (points[x as usize][k], points[y as usize][k]);
        if up {
            cx.total_cmp(&cy)
        } else {
            cy.total_cmp(&cx)
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_is_exact() {
        let a = DVec3::new(0.0, 0.0, 0.0);
        let b = DVec3::new(0.3, 0.6, 0.9);
        // 0.1, 0.2, 0.3 are not exactly a third of 0.3, 0.6, 0.9 in binary.
        let x = DVec3::new(0.1, 0.2, 0.3);
        let exact = (0..3).all(|d| orient2d_dropped(a, b, x, d) == 0.0);
        assert_eq!(strictly_inside(a, b, x), exact);
        assert!(strictly_inside(
            a,
            DVec3::new(0.5, 1.0, 1.5),
            DVec3::new(0.25, 0.5, 0.75)
        ));
        assert!(strictly_inside(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 0.0, 0.0)
        ));
        assert!(!strictly_inside(DVec3::ZERO, DVec3::X, DVec3::X));
        assert!(!strictly_inside(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 1e-300, 0.0)
        ));
    }

    #[test]
    fn aligned_neighbours_are_flagged() {
        let points = vec![
            DVec3::ZERO,
            DVec3::new(0.5, 1.0, 1.5),
            DVec3::new(0.25, 0.5, 0.75),
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::X,
            DVec3::new(1.0, 1e-7, 0.0),
        ];
        let mut dirs = Vec::new();
        // 2 lies on the ray through 1.
        assert!(has_aligned_pair(&points, 0, &[3, 1, 4, 2], &mut dirs));
        // Opposite, crossing and nearly (not exactly) aligned directions.
        assert!(!has_aligned_pair(&points, 0, &[3, 4, 5, 6, 1], &mut dirs));
        assert!(!has_aligned_pair(&points, 0, &[3, 7], &mut dirs));
        // A neighbour at the point itself has no direction: flagged.
        assert!(has_aligned_pair(&points, 0, &[0, 3], &mut dirs));
    }
}
