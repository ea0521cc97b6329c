//! Last-resort closing of small pockets: when a connected group of open
//! front faces keeps failing, look for one interior point that sees every
//! face of the group (the pocket is star-shaped from it) and connect all
//! faces to it. The point is found by maximising the smallest signed
//! distance to the faces' planes (the Chebyshev centre of the kernel) with
//! a subgradient ascent; the signs that decide are then checked exactly,
//! and every new tet is checked against the front like any other. Pockets
//! that are not star-shaped are, after the restarts, closed greedily with
//! tets between their own faces and points.
//!
//! What stays open after all that gets the last resort, `relaxed_rounds`:
//! the tets within a few vertex rings of the open front are deleted (never
//! a boundary face: they only toggle back onto the front) and the hole is
//! re-advanced with every face at the top class, a lowered quality floor
//! and no metric distance checks, so that only the exact validity checks
//! can refuse a tet; then the pockets again. Each round widens the ball and
//! lowers the floor.

use super::advance::Mesher;
use super::quality::{mean_ratio, MIN_QUALITY};
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// Quality floors of the last-resort rounds, one round each.
const RELAXED_Q: [f64; 3] = [1e-3, 1e-4, 1e-6];

impl Mesher<'_> {
    /// Smallest mean ratio a tet may have now: the global floor, or the
    /// relaxed one during the last resort.
    fn q_floor(&self) -> f64 {
        self.relaxed.unwrap_or(MIN_QUALITY)
    }

    /// The last resort after the restarts (see the module comment).
    pub(crate) fn relaxed_rounds(&mut self) {
        let n = (self.params.relaxed_rounds as usize).min(RELAXED_Q.len());
        for (k, &q) in RELAXED_Q[..n].iter().enumerate() {
            if self.front.n_alive == 0 || self.out_of_work() {
                break;
            }
            self.stats.relaxed_rounds += 1;
            self.delete_around_open(2 + k);
            self.relaxed = Some(q);
            self.readvance_while_growing();
            if self.front.n_alive > 0 {
                self.star_pockets(true);
            }
        }
        self.relaxed = None;
    }

    /// Re-advances every open face, again and again while that makes tets:
    /// a face that fails now may pass once its neighbours have closed. Stops
    /// when the front is closed, a pass makes nothing or the work is spent.
    pub(crate) fn readvance_while_growing(&mut self) {
        loop {
            let made = self.tets.len();
            for f in self.front.alive_ids() {
                self.front.requeue(&self.pts, f, 0);
            }
            self.advance_all();
            if self.front.n_alive == 0 || self.tets.len() == made || self.out_of_work() {
                break;
            }
        }
    }

    /// Connected groups (through shared edges) of the open front faces.
    pub(crate) fn open_components(&self) -> Vec<Vec<u32>> {
        let ids = self.front.alive_ids();
        let mut comp_of: rustc_hash::FxHashMap<u32, usize> = Default::default();
        let mut comps = Vec::new();
        for &s in &ids {
            if comp_of.contains_key(&s) {
                continue;
            }
            let ci = comps.len();
            let mut comp = vec![s];
            comp_of.insert(s, ci);
            let mut k = 0;
            while k < comp.len() {
                let f = comp[k];
                k += 1;
                let v = self.front.faces[f as usize].v;
                for (u, w) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
                    for g in self.front.on_edge(u, w) {
                        if let std::collections::hash_map::Entry::Vacant(e) = comp_of.entry(g) {
                            e.insert(ci);
                            comp.push(g);
                        }
                    }
                }
            }
            comps.push(comp);
        }
        comps
    }

    /// Try a star fill on every small open pocket; with `greedy`, close the
    /// pockets that are not star-shaped by `pocket_greedy`.
    pub(crate) fn star_pockets(&mut self, greedy: bool) {
        for comp in self.open_components() {
            if self.out_of_work() {
                return;
            }
            if comp.len() > self.params.star_max_faces {
                continue;
            }
            if self.star_fill(&comp) {
                self.stats.star_fills += 1;
            } else if greedy && self.pocket_greedy(&comp) {
                self.stats.pocket_fills += 1;
            }
        }
    }

    /// Close a pocket with tets between its own faces and points only (the
    /// last resort, after restarts): repeatedly take the valid tet of best
    /// quality (closing faces counts extra) over all pairs of pocket face
    /// and pocket point, retrying a star fill after each. Returns whether
    /// the pocket closed; a partial result is still a valid front.
    fn pocket_greedy(&mut self, comp: &[u32]) -> bool {
        let mut vset = self.pocket_points(comp);
        let mut near = Vec::new();
        let floor = self.q_floor();
        for _ in 0..4 * comp.len() + 16 {
            if self.out_of_work() {
                return false;
            }
            let open = self.open_on(&vset);
            if open.is_empty() {
                return true;
            }
            if self.star_fill(&open) {
                return true;
            }
            let mut cands: Vec<(f64, u32, u32)> = Vec::new();
            // Ranking every pair costs about a tenth of a checked candidate.
            self.stats.candidate_checks += open.len() * vset.len() / 10;
            for &f in &open {
                let v = self.front.faces[f as usize].v;
                let [a, b, c] = v.map(|i| self.pts[i as usize]);
                for &p in &vset {
                    if v.contains(&p) || self.front.star[p as usize].is_empty() {
                        continue;
                    }
                    let q = mean_ratio(a, b, c, self.pts[p as usize]);
                    if q < floor {
                        continue;
                    }
                    let closes = [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])]
                        .iter()
                        .filter(|&&(u, w)| self.front.find(u, w, p).is_some())
                        .count();
                    cands.push((q + 0.1 * closes as f64, f, p));
                }
            }
            cands.sort_by(|x, y| y.0.total_cmp(&x.0));
            // After the pocket's own points: new points above each face, for
            // pockets no tet of their own points can start (a Schönhardt-like
            // twist); the pocket then shrinks and the star fill is retried.
            let n_old = cands.len();
            let mut new_pos: Vec<DVec3> = Vec::new();
            for &f in &open {
                let v = self.front.faces[f as usize].v;
                let [a, b, c] = v.map(|i| self.pts[i as usize]);
                let n = (b - a).cross(c - a);
                let nl = n.length();
                if nl == 0.0 {
                    continue;
                }
                let g = (a + b + c) / 3.0;
                let e = ((a - b).length() + (b - c).length() + (c - a).length()) / 3.0;
                for h in [0.5, 0.3, 0.15, 0.07] {
                    let x = g + n * (h * e / nl);
                    let q = mean_ratio(a, b, c, x);
                    if q >= floor {
                        cands.push((q, f, u32::MAX - new_pos.len() as u32));
                        new_pos.push(x);
                    }
                }
            }
            cands[n_old..].sort_by(|x, y| y.0.total_cmp(&x.0));
            let mut done = false;
            for &(_, f, p) in &cands {
                self.stats.candidate_checks += 1;
                let v = self.front.faces[f as usize].v;
                let is_new = (p as usize) > u32::MAX as usize - new_pos.len();
                let (apex, x) = if is_new {
                    let x = new_pos[(u32::MAX - p) as usize];
                    (self.pts.len() as u32, x)
                } else {
                    (p, self.pts[p as usize])
                };
                let tv = [v[0], v[1], v[2], apex];
                let tp = [v[0], v[1], v[2]].map(|i| self.pts[i as usize]);
                let tp = [tp[0], tp[1], tp[2], x];
                let lo = tp[0].min(tp[1]).min(tp[2]).min(tp[3]);
                let hi = tp[0].max(tp[1]).max(tp[2]).max(tp[3]);
                self.faces_in_box(lo, hi, &mut near);
                if self.tet_is_free(tv, tp, &near, f) {
                    let apex = if is_new { self.add_point(x) } else { p };
                    if is_new {
                        vset.push(apex); // ids only grow: vset stays sorted
                    }
                    self.accept(f, apex);
                    done = true;
                    break;
                }
            }
            if !done {
                return false;
            }
        }
        false
    }

    /// Close pocket `comp` from one new centre point, if one sees all faces.
    fn star_fill(&mut self, comp: &[u32]) -> bool {
        let faces: Vec<[u32; 3]> = comp
            .iter()
            .map(|&f| self.front.faces[f as usize].v)
            .collect();
        let planes: Vec<(DVec3, DVec3)> = faces
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.pts[i as usize]);
                ((b - a).cross(c - a).normalize_or_zero(), a)
            })
            .collect();
        let phi = |x: DVec3| -> (f64, usize) {
            let mut best = (f64::INFINITY, 0);
            for (i, (n, a)) in planes.iter().enumerate() {
                let d = n.dot(x - *a);
                if d < best.0 {
                    best = (d, i);
                }
            }
            best
        };
        let (mut x, mut area, mut lsum) = (DVec3::ZERO, 0.0, 0.0);
        for t in &faces {
            let [a, b, c] = t.map(|i| self.pts[i as usize]);
            let ar = 0.5 * (b - a).cross(c - a).length();
            x += ar * (a + b + c) / 3.0;
            area += ar;
            lsum += (a - b).length() + (b - c).length() + (c - a).length();
        }
        if area <= 0.0 {
            return false;
        }
        x /= area;
        let l = lsum / (3 * faces.len()) as f64;
        let (mut best_x, mut best_phi) = (x, phi(x).0);
        let mut step = 0.25 * l;
        self.stats.candidate_checks += faces.len();
        for _ in 0..600 {
            let (_, i) = phi(x);
            x += planes[i].0 * step;
            let p = phi(x).0;
            if p > best_phi {
                best_phi = p;
                best_x = x;
            }
            step *= 0.99;
        }
        if best_phi.is_nan() || best_phi <= 0.0 {
            return false;
        }
        let c = best_x;
        let floor = self.q_floor();
        // Exact: every face must see the centre strictly on its inner side,
        // and no tet may be flatter than the floor.
        if faces.iter().any(|t| {
            let [a, b, cc] = t.map(|i| self.pts[i as usize]);
            orient3d(a, b, cc, c) <= 0.0 || mean_ratio(a, b, cc, c) < floor
        }) {
            return false;
        }
        let cid = self.pts.len() as u32;
        let mut near = Vec::new();
        for (k, t) in faces.iter().enumerate() {
            let tp = [t[0], t[1], t[2]].map(|i| self.pts[i as usize]);
            let tp = [tp[0], tp[1], tp[2], c];
            let lo = tp[0].min(tp[1]).min(tp[2]).min(tp[3]);
            let hi = tp[0].max(tp[1]).max(tp[2]).max(tp[3]);
            self.faces_in_box(lo, hi, &mut near);
            if !self.tet_is_free([t[0], t[1], t[2], cid], tp, &near, comp[k]) {
                return false;
            }
        }
        let cid2 = self.add_point(c);
        debug_assert_eq!(cid, cid2);
        for &f in comp {
            if self.front.faces[f as usize].alive {
                self.accept(f, cid2);
            }
        }
        true
    }
}
