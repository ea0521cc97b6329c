//! Tet-only quality pass, boundary points fixed: 3-2 and 2-3 flips and
//! optimisation-based smoothing of interior points, both driven by the
//! worst mean ratio of the tets they touch (max-min optimisation). A flip
//! or a move is taken only if every tet it makes is positive by the exact
//! `orient3d` and the local worst quality strictly improves, so nothing can
//! invert. Flips remove only faces shared by two tets and edges with a
//! closed ring of tets, so the boundary triangles are never touched.

use super::adjacency::{TetAdjacency, NONE};
use super::check::{sorted3, TET_FACES};
use super::flips;
use super::quality::{mean_ratio, tet_quality};
use super::{TetParams, TetStats};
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
    let mut adj = TetAdjacency::new(pts.len(), tets);
    let passes = params.smooth_sweeps.max(params.flip_passes);
    for pass in 0..passes {
        if pass < params.flip_passes {
            flip_pass(pts, &mut adj, stats);
        }
        if pass < params.smooth_sweeps {
            smooth_sweep(pts, n_fixed, &adj, stats);
        }
    }
    *tets = adj.into_alive();
    stats.min_quality_after = min_quality(pts, tets);
}

/// Worst mean ratio over `tets` (1 when empty).
pub fn min_quality(pts: &[DVec3], tets: &[[u32; 4]]) -> f64 {
    tets.iter()
        .map(|&t| tet_quality(pts, t))
        .fold(1.0, f64::min)
}

fn min_q(pts: &[DVec3], ts: &[[u32; 4]]) -> f64 {
    ts.iter()
        .map(|&t| tet_quality(pts, t))
        .fold(f64::INFINITY, f64::min)
}

/// One pass of 3-2 then 2-3 flips over the tets alive at its start and not
/// yet touched in it; the tets it makes wait for the next pass.
fn flip_pass(pts: &[DVec3], adj: &mut TetAdjacency, stats: &mut TetStats) {
    let n = adj.id_count();
    // Dead tets count as touched and never as poor.
    let q: Vec<f64> = (0..n as u32)
        .map(|i| {
            if adj.alive(i) {
                tet_quality(pts, adj.tet(i))
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let dirty: Vec<bool> = (0..n as u32).map(|i| !adj.alive(i)).collect();
    let mut pass = FlipPass {
        pts,
        adj,
        q,
        dirty,
        added: Vec::new(),
        stats,
    };
    pass.flips32();
    pass.flips23();
    let FlipPass { dirty, added, .. } = pass;
    for i in 0..n as u32 {
        if dirty[i as usize] && adj.alive(i) {
            adj.kill(i);
        }
    }
    for t in added {
        adj.add(t);
    }
}

/// What one flip pass reads (the points, the adjacency at its start and
/// each tet's quality then) and what it gathers: the tets it replaces
/// (`dirty`, dead ones included) and the tets it makes (`added`).
struct FlipPass<'a> {
    pts: &'a [DVec3],
    adj: &'a TetAdjacency,
    q: Vec<f64>,
    dirty: Vec<bool>,
    added: Vec<[u32; 4]>,
    stats: &'a mut TetStats,
}

impl FlipPass<'_> {
    /// The 3-2 flips of the pass: an edge of a poor tet with a closed ring
    /// of exactly three tets.
    fn flips32(&mut self) {
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for (i, &qi) in self.q.iter().enumerate() {
            if qi >= TRY_BELOW {
                continue;
            }
            let t = self.adj.tet(i as u32);
            for a in 0..4 {
                for b in a + 1..4 {
                    edges.push((t[a].min(t[b]), t[a].max(t[b])));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        for (u, w) in edges {
            let Some((ring, [a, b])) = flips::flip32(self.pts, self.adj, u, w) else {
                continue;
            };
            if ring.iter().any(|&t| self.dirty[t as usize]) {
                continue;
            }
            let q_old = ring
                .iter()
                .map(|&t| self.q[t as usize])
                .fold(f64::INFINITY, f64::min);
            let q_new = min_q(self.pts, &[a, b]);
            if q_new > q_old + GAIN {
                for &t in &ring {
                    self.dirty[t as usize] = true;
                }
                self.added.push(a);
                self.added.push(b);
                self.stats.flips32 += 1;
            }
        }
    }

    /// The 2-3 flips of the pass, over tets no 3-2 flip touched.
    fn flips23(&mut self) {
        // A face of a poor tet shared with a second tet, the two apexes
        // seeing each other through it.
        let mut poor_faces: Vec<[u32; 3]> = Vec::new();
        for (i, &qi) in self.q.iter().enumerate() {
            if !self.dirty[i] && qi < TRY_BELOW {
                let t = self.adj.tet(i as u32);
                for fc in TET_FACES {
                    poor_faces.push(sorted3(fc.map(|m| t[m])));
                }
            }
        }
        poor_faces.sort_unstable();
        poor_faces.dedup();
        for key in &poor_faces {
            let Some([t1, t2]) = self.adj.face(key) else {
                continue;
            };
            if t2 == NONE || self.dirty[t1 as usize] || self.dirty[t2 as usize] {
                continue;
            }
            let (t1, t2) = (t1 as usize, t2 as usize);
            let q_old = self.q[t1].min(self.q[t2]);
            if q_old >= TRY_BELOW {
                continue;
            }
            let k = self.adj.face_index(t1 as u32, key);
            let Some(new) = flips::flip23(self.pts, self.adj, t1 as u32, k, t2 as u32) else {
                continue;
            };
            let q_new = min_q(self.pts, &new);
            if q_new > q_old + GAIN {
                self.dirty[t1] = true;
                self.dirty[t2] = true;
                self.added.extend_from_slice(&new);
                self.stats.flips23 += 1;
            }
        }
    }
}

/// One sweep of smoothing: each interior point tries the centroid of its
/// neighbours (full and half way) and a step up the gradient of its worst
/// tet, and keeps the best position if it raises the worst incident quality.
fn smooth_sweep(pts: &mut [DVec3], n_fixed: usize, adj: &TetAdjacency, stats: &mut TetStats) {
    let np = pts.len();
    let worst = |pts: &[DVec3], ring: &[u32]| -> (f64, usize) {
        let mut w = (f64::INFINITY, 0);
        for (k, &t) in ring.iter().enumerate() {
            let q = tet_quality(pts, adj.tet(t));
            if q < w.0 {
                w = (q, k);
            }
        }
        w
    };
    for v in n_fixed..np {
        let ring = adj.around(v as u32);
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
            for u in adj.tet(t) {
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
        let tw = adj.tet(ring[wk]);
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
