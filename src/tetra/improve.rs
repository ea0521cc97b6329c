//! Tet-only quality pass, boundary points fixed: 3-2 and 2-3 flips and
//! optimisation-based smoothing of interior points, both driven by the
//! worst mean ratio of the tets they touch (max-min optimisation). A flip
//! or a move is taken only if every tet it makes is positive by the exact
//! `orient3d` and the local worst quality strictly improves, so nothing can
//! invert. Flips remove only faces shared by two tets and edges with a
//! closed ring of tets, so the boundary triangles are never touched.

use super::check::{sorted3, TET_FACES};
use super::ortho::{boundary_cos, OuterCells};
use super::quality::{mean_ratio, non_orthogonality_deg, tet_quality};
use super::{TetParams, TetStats};
use crate::geom::intersect::{segment_triangle, SegTri};
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// Flips and moves are only tried where the worst tet is below this.
const TRY_BELOW: f64 = 0.6;
/// Required strict gain in worst quality.
const GAIN: f64 = 1e-4;

/// Improve `tets` over `pts` in place; points below `n_fixed` never move.
pub fn improve(
    pts: &mut [DVec3],
    n_fixed: usize,
    tets: &mut Vec<[u32; 4]>,
    params: &TetParams,
    stats: &mut TetStats,
) {
    stats.min_quality_before = min_quality(pts, tets);
    let passes = params.smooth_sweeps.max(params.flip_passes);
    for pass in 0..passes {
        if pass < params.flip_passes {
            flip_pass(pts, tets, stats);
        }
        if pass < params.smooth_sweeps {
            smooth_sweep(pts, n_fixed, tets, stats);
        }
    }
    stats.min_quality_after = min_quality(pts, tets);
}

/// Worst mean ratio over `tets` (1 when empty).
pub fn min_quality(pts: &[DVec3], tets: &[[u32; 4]]) -> f64 {
    tets.iter()
        .map(|&t| tet_quality(pts, t))
        .fold(1.0, f64::min)
}

/// Largest non-orthogonality (degrees) across faces shared by two tets and
/// across the boundary faces of `outer` (between the outer cell's centre
/// and the centroid of the tet on the face).
pub fn max_non_orthogonality(pts: &[DVec3], tets: &[[u32; 4]], outer: &OuterCells) -> f64 {
    let mut faces: Vec<([u32; 3], u32)> = Vec::with_capacity(4 * tets.len());
    for (i, t) in tets.iter().enumerate() {
        for fc in TET_FACES {
            faces.push((sorted3(fc.map(|k| t[k])), i as u32));
        }
    }
    faces.sort_unstable();
    let centroid = |t: [u32; 4]| t.iter().map(|&i| pts[i as usize]).sum::<DVec3>() / 4.0;
    let mut worst: f64 = 0.0;
    for w in faces.windows(2) {
        if w[0].0 == w[1].0 {
            let [a, b, c] = w[0].0.map(|i| pts[i as usize]);
            let c1 = centroid(tets[w[0].1 as usize]);
            let c2 = centroid(tets[w[1].1 as usize]);
            worst = worst.max(non_orthogonality_deg(a, b, c, c1, c2));
        }
    }
    for (key, o, n) in outer.iter() {
        let i = faces.partition_point(|f| f.0 < key);
        if let Some(&(k, t)) = faces.get(i) {
            if k == key {
                let c = centroid(tets[t as usize]);
                worst = worst.max(boundary_cos(n, o, c).acos().to_degrees());
            }
        }
    }
    worst
}

fn min_q(pts: &[DVec3], ts: &[[u32; 4]]) -> f64 {
    ts.iter()
        .map(|&t| tet_quality(pts, t))
        .fold(f64::INFINITY, f64::min)
}

/// One pass of 3-2 then 2-3 flips over tets not yet touched in this pass.
fn flip_pass(pts: &[DVec3], tets: &mut Vec<[u32; 4]>, stats: &mut TetStats) {
    let n = tets.len();
    let q: Vec<f64> = tets.iter().map(|&t| tet_quality(pts, t)).collect();
    let mut dirty = vec![false; n];
    let mut added: Vec<[u32; 4]> = Vec::new();

    flips32(pts, tets, &q, &mut dirty, &mut added, stats);
    flips23(pts, tets, &q, &mut dirty, &mut added, stats);
    let mut out: Vec<[u32; 4]> = tets
        .iter()
        .zip(&dirty)
        .filter(|(_, &d)| !d)
        .map(|(t, _)| *t)
        .collect();
    out.extend(added);
    *tets = out;
}

/// The 3-2 flips of a pass (see [`flip_pass`]): marks the tets they
/// replace in `dirty`, the new tets go to `added`.
fn flips32(
    pts: &[DVec3],
    tets: &[[u32; 4]],
    q: &[f64],
    dirty: &mut [bool],
    added: &mut Vec<[u32; 4]>,
    stats: &mut TetStats,
) {
    let n = tets.len();
    // 3-2: an edge with a closed ring of exactly three tets.
    let mut edges: Vec<(u64, u32)> = Vec::with_capacity(6 * n);
    for (i, t) in tets.iter().enumerate() {
        if q[i] >= TRY_BELOW {
            continue;
        }
        for a in 0..4 {
            for b in a + 1..4 {
                let (u, w) = (t[a].min(t[b]), t[a].max(t[b]));
                edges.push((((u as u64) << 32) | w as u64, i as u32));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    // Edges seen above come only from poor tets; gather the full ring below.
    let mut edge_tets: rustc_hash::FxHashMap<u64, Vec<u32>> = Default::default();
    for w in edges.chunk_by(|a, b| a.0 == b.0) {
        edge_tets.insert(w[0].0, Vec::new());
    }
    for (i, t) in tets.iter().enumerate() {
        for a in 0..4 {
            for b in a + 1..4 {
                let (u, w) = (t[a].min(t[b]), t[a].max(t[b]));
                if let Some(v) = edge_tets.get_mut(&(((u as u64) << 32) | w as u64)) {
                    v.push(i as u32);
                }
            }
        }
    }
    let mut keys: Vec<u64> = edge_tets.keys().copied().collect();
    keys.sort_unstable();
    for key in keys {
        let ring = &edge_tets[&key];
        if ring.len() != 3 || ring.iter().any(|&t| dirty[t as usize]) {
            continue;
        }
        let (u, w) = ((key >> 32) as u32, key as u32);
        let mut others: Vec<u32> = ring
            .iter()
            .flat_map(|&t| tets[t as usize])
            .filter(|&x| x != u && x != w)
            .collect();
        others.sort_unstable();
        others.dedup();
        if others.len() != 3 {
            continue;
        }
        let [x, y, z] = [others[0], others[1], others[2]];
        let p = |i: u32| pts[i as usize];
        let (a, b) = if orient3d(p(x), p(y), p(z), p(u)) > 0.0 {
            ([x, y, z, u], [x, z, y, w])
        } else {
            ([x, z, y, u], [x, y, z, w])
        };
        if orient3d(p(a[0]), p(a[1]), p(a[2]), p(a[3])) <= 0.0
            || orient3d(p(b[0]), p(b[1]), p(b[2]), p(b[3])) <= 0.0
            || segment_triangle(p(u), p(w), p(x), p(y), p(z)) != SegTri::Proper
        {
            continue;
        }
        let q_old = ring
            .iter()
            .map(|&t| q[t as usize])
            .fold(f64::INFINITY, f64::min);
        let q_new = min_q(pts, &[a, b]);
        if q_new > q_old + GAIN {
            for &t in ring {
                dirty[t as usize] = true;
            }
            added.push(a);
            added.push(b);
            stats.flips32 += 1;
        }
    }
}

/// The 2-3 flips of a pass, over tets no 3-2 flip touched.
fn flips23(
    pts: &[DVec3],
    tets: &[[u32; 4]],
    q: &[f64],
    dirty: &mut [bool],
    added: &mut Vec<[u32; 4]>,
    stats: &mut TetStats,
) {
    // 2-3: a face shared by two tets whose apexes see through it. Only
    // faces of poor tets qualify: gather those, then their other tet.
    let mut poor_faces: Vec<[u32; 3]> = Vec::new();
    for (i, t) in tets.iter().enumerate() {
        if !dirty[i] && q[i] < TRY_BELOW {
            for fc in TET_FACES {
                poor_faces.push(sorted3(fc.map(|m| t[m])));
            }
        }
    }
    poor_faces.sort_unstable();
    poor_faces.dedup();
    // Uses of each such face, (tet, face index), in tet order.
    let mut uses: rustc_hash::FxHashMap<[u32; 3], Vec<(u32, u8)>> = Default::default();
    for &f in &poor_faces {
        uses.insert(f, Vec::new());
    }
    for (i, t) in tets.iter().enumerate() {
        if dirty[i] {
            continue;
        }
        for (k, fc) in TET_FACES.iter().enumerate() {
            if let Some(u) = uses.get_mut(&sorted3(fc.map(|m| t[m]))) {
                u.push((i as u32, k as u8));
            }
        }
    }
    for key in &poor_faces {
        for w in uses[key].windows(2) {
            let (t1, t2) = (w[0].0 as usize, w[1].0 as usize);
            if dirty[t1] || dirty[t2] {
                continue;
            }
            let q_old = q[t1].min(q[t2]);
            if q_old >= TRY_BELOW {
                continue;
            }
            // Face (a,b,c) oriented towards t1's apex d; e is t2's apex.
            let k = w[0].1 as usize;
            let [a, b, c] = TET_FACES[k].map(|m| tets[t1][m]);
            let d = tets[t1][[3, 2, 0, 1][k]];
            let e = match tets[t2].iter().find(|&&x| x != a && x != b && x != c) {
                Some(&e) => e,
                None => continue,
            };
            let p = |i: u32| pts[i as usize];
            if segment_triangle(p(d), p(e), p(a), p(b), p(c)) != SegTri::Proper {
                continue;
            }
            let new = [[a, b, e, d], [b, c, e, d], [c, a, e, d]];
            if new
                .iter()
                .any(|t| orient3d(p(t[0]), p(t[1]), p(t[2]), p(t[3])) <= 0.0)
            {
                continue;
            }
            let q_new = min_q(pts, &new);
            if q_new > q_old + GAIN {
                dirty[t1] = true;
                dirty[t2] = true;
                added.extend_from_slice(&new);
                stats.flips23 += 1;
            }
        }
    }
}

/// One sweep of smoothing: each interior point tries the centroid of its
/// neighbours (full and half way) and a step up the gradient of its worst
/// tet, and keeps the best position if it raises the worst incident quality.
fn smooth_sweep(pts: &mut [DVec3], n_fixed: usize, tets: &[[u32; 4]], stats: &mut TetStats) {
    let np = pts.len();
    let mut start = vec![0u32; np + 1];
    for t in tets {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..np {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut inc = vec![0u32; 4 * tets.len()];
    for (i, t) in tets.iter().enumerate() {
        for &v in t {
            inc[fill[v as usize] as usize] = i as u32;
            fill[v as usize] += 1;
        }
    }
    let worst = |pts: &[DVec3], ring: &[u32]| -> (f64, usize) {
        let mut w = (f64::INFINITY, 0);
        for (k, &t) in ring.iter().enumerate() {
            let q = tet_quality(pts, tets[t as usize]);
            if q < w.0 {
                w = (q, k);
            }
        }
        w
    };
    for v in n_fixed..np {
        let ring = &inc[start[v] as usize..start[v + 1] as usize];
        if ring.is_empty() {
            continue;
        }
        let (q_old, wk) = worst(pts, ring);
        if q_old >= TRY_BELOW {
            continue;
        }
        let x0 = pts[v];
        let (mut c, mut cnt, mut l) = (DVec3::ZERO, 0.0, 0.0);
        for &t in ring {
            for &u in &tets[t as usize] {
                if u as usize != v {
                    c += pts[u as usize];
                    cnt += 1.0;
                    l += (pts[u as usize] - x0).length();
                }
            }
        }
        c /= cnt;
        l /= cnt;
        let mut trials = vec![c, 0.5 * (c + x0)];
        // Gradient of the worst tet's quality with respect to this point.
        let tw = tets[ring[wk] as usize];
        let h = 1e-5 * l;
        let qw = |x: DVec3| {
            let p = tw.map(|i| if i as usize == v { x } else { pts[i as usize] });
            mean_ratio(p[0], p[1], p[2], p[3])
        };
        let q0 = qw(x0);
        let grad = DVec3::new(
            qw(x0 + DVec3::X * h) - q0,
            qw(x0 + DVec3::Y * h) - q0,
            qw(x0 + DVec3::Z * h) - q0,
        ) / h;
        if grad.length() > 0.0 {
            let dir = grad.normalize();
            for s in [0.2, 0.08, 0.03, 0.01] {
                trials.push(x0 + dir * (s * l));
            }
        }
        let mut best = (q_old, x0);
        for x in trials {
            pts[v] = x;
            let (q, _) = worst(pts, ring);
            if q > best.0 + GAIN {
                best = (q, x);
            }
        }
        // mean_ratio is ≤ 0 for any tet that is not exactly positive, so a
        // best above q_old > 0 implies every incident tet stays positive.
        pts[v] = best.1;
        if best.1 != x0 {
            stats.smooth_moves += 1;
        }
    }
}
