//! Surface repair after reading: merge coincident vertices (a tolerance
//! relative to the bounding-box diagonal, found with a hash grid), drop
//! degenerate triangles (a repeated vertex, or three exactly collinear
//! corners), and drop vertices no triangle uses.

use super::Surface;
use crate::geom::predicates::orient2d_dropped;
use crate::geom::Aabb;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// Default merge tolerance, as a fraction of the bounding-box diagonal.
pub const DEFAULT_MERGE_TOLERANCE: f64 = 1e-9;

/// What [`repair`] changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RepairReport {
    /// Vertices replaced by an earlier one within tolerance.
    pub vertices_merged: usize,
    /// Triangles dropped because two corners became the same vertex.
    pub repeated_vertex_dropped: usize,
    /// Triangles dropped because their three corners are exactly collinear.
    pub collinear_dropped: usize,
    /// Vertices removed because no remaining triangle uses them.
    pub unused_vertices_removed: usize,
}

impl RepairReport {
    /// All degenerate triangles dropped.
    pub fn degenerate_dropped(&self) -> usize {
        self.repeated_vertex_dropped + self.collinear_dropped
    }
}

/// Merges vertices, drops degenerate triangles and unused vertices, in that
/// order. `rel_tol` is the merge distance as a fraction of the bounding-box
/// diagonal (0: merge identical coordinates only).
pub fn repair(surface: &mut Surface, rel_tol: f64) -> RepairReport {
    let vertices_merged = merge_vertices(surface, rel_tol);
    let (repeated_vertex_dropped, collinear_dropped) = drop_degenerate(surface);
    let unused_vertices_removed = remove_unused_vertices(surface);
    RepairReport {
        vertices_merged,
        repeated_vertex_dropped,
        collinear_dropped,
        unused_vertices_removed,
    }
}

/// Merges every vertex lying within `rel_tol × diagonal` of an earlier kept
/// vertex into that one (greedy, in input order) and renumbers triangles.
/// Returns the number of vertices merged away. Expected O(n) with a hash
/// grid of cell size equal to the tolerance.
pub fn merge_vertices(surface: &mut Surface, rel_tol: f64) -> usize {
    let n = surface.points.len();
    if n == 0 {
        return 0;
    }
    let bbox = Aabb::from_points(&surface.points);
    let tol = rel_tol * bbox.diagonal();
    let mut remap = vec![0u32; n];
    let mut kept: Vec<DVec3> = Vec::with_capacity(n);
    if !(tol > 0.0 && tol.is_finite()) {
        let mut index: FxHashMap<[u64; 3], u32> = FxHashMap::default();
        index.reserve(n);
        for (i, p) in surface.points.iter().enumerate() {
            // +0.0 turns -0.0 into 0.0 so that both hash alike.
            let key = [
                (p.x + 0.0).to_bits(),
                (p.y + 0.0).to_bits(),
                (p.z + 0.0).to_bits(),
            ];
            remap[i] = *index.entry(key).or_insert_with(|| {
                kept.push(*p);
                (kept.len() - 1) as u32
            });
        }
    } else {
        let inv = 1.0 / tol;
        let tol2 = tol * tol;
        let cell = |p: DVec3| -> [i64; 3] {
            let q = (p - bbox.min) * inv;
            [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64]
        };
        // Kept vertices per grid cell as linked lists: `head[cell]` is the
        // first, `next[k]` the one after kept vertex `k`.
        let mut head: FxHashMap<[i64; 3], u32> = FxHashMap::default();
        head.reserve(n);
        let mut next: Vec<u32> = Vec::with_capacity(n);
        let find =
            |head: &FxHashMap<[i64; 3], u32>, next: &[u32], kept: &[DVec3], c: [i64; 3], p| {
                let mut k = *head.get(&c)?;
                loop {
                    if kept[k as usize].distance_squared(p) <= tol2 {
                        return Some(k);
                    }
                    k = next[k as usize];
                    if k == u32::MAX {
                        return None;
                    }
                }
            };
        for (i, &p) in surface.points.iter().enumerate() {
            let c = cell(p);
            // Exact duplicates, the common case, are found in their own cell.
            let mut hit = find(&head, &next, &kept, c, p);
            if hit.is_none() {
                'search: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            if dx == 0 && dy == 0 && dz == 0 {
                                continue;
                            }
                            let cc = [c[0] + dx, c[1] + dy, c[2] + dz];
                            if let Some(k) = find(&head, &next, &kept, cc, p) {
                                hit = Some(k);
                                break 'search;
                            }
                        }
                    }
                }
            }
            remap[i] = match hit {
                Some(k) => k,
                None => {
                    let k = kept.len() as u32;
                    kept.push(p);
                    let old = head.insert(c, k).unwrap_or(u32::MAX);
                    next.push(old);
                    k
                }
            };
        }
    }
    let merged = n - kept.len();
    surface.points = kept;
    for t in &mut surface.triangles {
        *t = t.map(|v| remap[v as usize]);
    }
    merged
}

/// True when `a`, `b`, `c` lie exactly on one line: the three components of
/// `(b - a) × (c - a)` are the orientations of the three coordinate-plane
/// projections, so all three must vanish exactly.
pub fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    (0..3).all(|drop| orient2d_dropped(a, b, c, drop) == 0.0)
}

/// Drops triangles with a repeated vertex id or exactly collinear corners.
/// Returns `(repeated, collinear)` counts.
pub fn drop_degenerate(surface: &mut Surface) -> (usize, usize) {
    let (mut repeated, mut flat) = (0, 0);
    let mut keep = Vec::with_capacity(surface.triangles.len());
    for (i, &[a, b, c]) in surface.triangles.iter().enumerate() {
        if a == b || b == c || c == a {
            repeated += 1;
            continue;
        }
        let [pa, pb, pc] = surface.corners(i);
        if collinear(pa, pb, pc) {
            flat += 1;
            continue;
        }
        keep.push(i);
    }
    if keep.len() != surface.triangles.len() {
        surface.triangles = keep.iter().map(|&i| surface.triangles[i]).collect();
        surface.patch = keep.iter().map(|&i| surface.patch[i]).collect();
    }
    (repeated, flat)
}

/// Removes vertices that no triangle uses, renumbering the rest in order.
/// Returns how many were removed.
pub fn remove_unused_vertices(surface: &mut Surface) -> usize {
    let mut new_id = vec![u32::MAX; surface.points.len()];
    for t in &surface.triangles {
        for &v in t {
            new_id[v as usize] = 0;
        }
    }
    let mut kept = Vec::with_capacity(surface.points.len());
    for (i, id) in new_id.iter_mut().enumerate() {
        if *id == 0 {
            *id = kept.len() as u32;
            kept.push(surface.points[i]);
        }
    }
    let removed = surface.points.len() - kept.len();
    if removed > 0 {
        surface.points = kept;
        for t in &mut surface.triangles {
            *t = t.map(|v| new_id[v as usize]);
        }
    }
    removed
}

/// Back-to-back pairs removed by [`remove_back_to_back_pairs`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BackToBack {
    pub pairs: usize,
    /// The centroid of each pair's triangle (at most the first ten).
    pub at: Vec<DVec3>,
}

/// Removes every pair of triangles over the same three vertices with
/// opposite orientations (the same triangle twice, back to back): the two
/// bound no volume between them and would make their edges non-manifold.
/// Both are dropped. Same-direction copies and triples are left for the
/// region finder to report.
pub fn remove_back_to_back_pairs(surface: &mut Surface) -> BackToBack {
    // Triangles sorted by vertex set: copies are neighbours.
    let mut keyed: Vec<([u32; 3], usize)> = surface
        .triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut k = *tri;
            k.sort_unstable();
            (k, t)
        })
        .collect();
    keyed.sort_unstable();
    // Even permutations of the sorted corners are one orientation.
    let parity = |tri: [u32; 3]| {
        let m = (0..3).min_by_key(|&k| tri[k]).unwrap();
        tri[(m + 1) % 3] < tri[(m + 2) % 3]
    };
    let mut drop = vec![false; surface.triangles.len()];
    let mut out = BackToBack::default();
    let mut pairs: Vec<[usize; 2]> = Vec::new();
    for group in keyed.chunk_by(|x, y| x.0 == y.0) {
        if let [(_, a), (_, b)] = group {
            if parity(surface.triangles[*a]) != parity(surface.triangles[*b]) {
                pairs.push([*a, *b]);
            }
        }
    }
    pairs.sort_unstable();
    for [a, b] in pairs {
        drop[a] = true;
        drop[b] = true;
        out.pairs += 1;
        if out.at.len() < 10 {
            let [p, q, r] = surface.corners(a);
            out.at.push((p + q + r) / 3.0);
        }
    }
    if out.pairs > 0 {
        let mut k = 0;
        surface.triangles.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        let mut k = 0;
        surface.patch.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        remove_unused_vertices(surface);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_within_tolerance_only() {
        let mut s = Surface {
            points: vec![
                DVec3::ZERO,
                DVec3::X,
                DVec3::Y,
                DVec3::new(1.0 + 1e-12, 0.0, 0.0),
                DVec3::new(0.0, 1.0 + 1e-6, 0.0),
                DVec3::new(1.0, 1.0, 0.0),
            ],
            triangles: vec![[0, 1, 2], [3, 5, 4]],
            patch: vec![0, 0],
            patch_names: vec!["p".into()],
        };
        let merged = merge_vertices(&mut s, 1e-9);
        assert_eq!(merged, 1);
        assert_eq!(s.triangles[1], [1, 4, 3]);
    }

    #[test]
    fn merges_across_cell_borders() {
        // Two points a hair apart on either side of a grid-cell boundary
        // must still merge: neighbours cells are searched.
        let pts: Vec<DVec3> = (0..200)
            .map(|i| DVec3::new(i as f64 * 0.37, (i as f64 * 0.11).sin(), 0.0))
            .collect();
        let mut all = pts.clone();
        all.extend(pts.iter().map(|p| *p + DVec3::splat(1e-13)));
        let mut s = Surface {
            points: all,
            ..Default::default()
        };
        assert_eq!(merge_vertices(&mut s, 1e-9), 200);
    }

    #[test]
    fn drops_repeated_and_collinear() {
        let mut s = Surface {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(2.0, 0.0, 0.0)],
            triangles: vec![[0, 1, 2], [0, 1, 1], [0, 1, 3], [0, 2, 3]],
            patch: vec![0, 1, 2, 3],
            patch_names: vec![],
        };
        let r = repair(&mut s, 0.0);
        assert_eq!((r.repeated_vertex_dropped, r.collinear_dropped), (1, 1));
        assert_eq!(s.patch, vec![0, 3]);
        assert_eq!(r.unused_vertices_removed, 0);
        assert!(collinear(DVec3::ZERO, DVec3::ONE, DVec3::splat(2.0)));
        // Off the line by one unit in the last place: not collinear.
        let off = DVec3::new(2.0, 2.0, f64::from_bits(2.0f64.to_bits() + 1));
        assert!(!collinear(DVec3::ZERO, DVec3::ONE, off));
    }

    #[test]
    fn back_to_back_pair_is_removed_and_same_direction_copy_kept() {
        let mut s = Surface {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 1, 2], [1, 0, 2], [0, 1, 3], [1, 3, 0]],
            patch: vec![0, 1, 0, 0],
            patch_names: vec!["a".into(), "b".into()],
        };
        let r = remove_back_to_back_pairs(&mut s);
        assert_eq!(r.pairs, 1);
        assert!((r.at[0] - DVec3::new(1.0, 1.0, 0.0) / 3.0).length() < 1e-15);
        assert_eq!(s.triangles, vec![[0, 1, 2], [1, 2, 0]]);
        assert_eq!(s.patch, vec![0, 0]);
    }
}
