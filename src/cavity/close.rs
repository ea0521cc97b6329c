//! Points of a cavity boundary that nearly coincide: two fronts meeting
//! round a baffle's free edge, a cap point landing on a front point. A
//! tetrahedral mesh can only join such points with slivers (or not at all),
//! so the cavity is refused before the fill.
//!
//! The local size of a point is the longest cavity edge at it: a tiny edge
//! between two nearly equal points does not shrink it.

use glam::DVec3;
use rustc_hash::FxHashMap;

/// Two distinct points closer than `ratio` times the smaller local size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosePair {
    pub points: (u32, u32),
    pub distance: f64,
    /// The smaller of the two points' local sizes.
    pub local_size: f64,
}

/// The pairs of points used by `tris` closer than `ratio` × local size
/// (sorted by point ids, at most `limit`). Linear time: a hash grid whose
/// cell is the largest tolerance, so each point looks at 27 cells.
pub fn close_points(
    points: &[DVec3],
    tris: &[[u32; 3]],
    ratio: f64,
    limit: usize,
) -> Vec<ClosePair> {
    let mut size: FxHashMap<u32, f64> = FxHashMap::default();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let l = points[a as usize].distance(points[b as usize]);
            for v in [a, b] {
                let s = size.entry(v).or_insert(0.0);
                *s = s.max(l);
            }
        }
    }
    let mut ids: Vec<u32> = size.keys().copied().collect();
    ids.sort_unstable();
    let cell = ids.iter().map(|v| ratio * size[v]).fold(0.0f64, f64::max);
    if !(cell > 0.0 && cell.is_finite()) {
        return Vec::new();
    }
    let key = |p: DVec3| (p / cell).floor().as_i64vec3().to_array();
    let mut grid: FxHashMap<[i64; 3], Vec<u32>> = FxHashMap::default();
    for &v in &ids {
        grid.entry(key(points[v as usize])).or_default().push(v);
    }
    let mut out = Vec::new();
    for &v in &ids {
        let p = points[v as usize];
        let [x, y, z] = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(near) = grid.get(&[x + dx, y + dy, z + dz]) else {
                        continue;
                    };
                    for &w in near.iter().filter(|&&w| w > v) {
                        let local_size = size[&v].min(size[&w]);
                        let distance = p.distance(points[w as usize]);
                        if distance < ratio * local_size {
                            out.push(ClosePair {
                                points: (v, w),
                                distance,
                                local_size,
                            });
                        }
                    }
                }
            }
        }
    }
    out.sort_by_key(|c| c.points);
    out.truncate(limit);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_only_the_nearly_equal_pair() {
        // Two triangles whose far corners almost meet (1e-9 apart at size 1).
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(1.0, 1.0, 1e-9),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(1.0, 2.0, 0.0),
        ];
        let tris = [[0, 1, 2], [3, 4, 5]];
        assert!(close_points(&p, &tris, 1e-3, 10).is_empty());
        let mut q = p.clone();
        q[3] = DVec3::new(1e-9, 1.0, 0.0); // next to point 2
        let c = close_points(&q, &tris, 1e-3, 10);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].points, (2, 3));
        assert!(c[0].distance < 2e-9);
    }
}
