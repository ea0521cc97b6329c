//! The last resort after the relaxed rounds: what is still open is closed
//! pocket by pocket from one point that sees the whole pocket. The point is
//! the pocket's Chebyshev kernel centre found by linear programming
//! (`kernel`), which exists whenever the pocket is star-shaped from an
//! interior point, or else one of the pocket's own vertices from which every
//! other face of the pocket is strictly visible (the pocket is a cone from
//! it). Every sign that decides is exact (`orient3d`) and every new tet is
//! checked against the rest of the front like any other; given those, the
//! tets tile the pocket: for a closed oriented surface the tets from one
//! point over its faces cover each point of the enclosed region as often as
//! the surface winds round it, once, and with all of them positive no two
//! overlap.
//!
//! A pocket that is neither is widened: the tets round it are deleted
//! (never a boundary face), merging it with its neighbours, the merged
//! hole is tried again, then re-advanced with only the exact checks, and
//! the rounds repeat with a wider ball. What still stays open is `Stuck`.

use super::advance::Mesher;
use super::kernel::chebyshev_centre;
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// Quality floor of the re-advance between the rounds (only the exact
/// checks and this floor refuse a tet).
const SEAL_Q: f64 = 1e-7;
/// Candidate checks allowed per open face and round, beyond the fill's
/// own work bound (which the relaxed rounds may have used up).
const SEAL_WORK: usize = 600;

impl Mesher<'_> {
    /// Close what is still open (see the module comment).
    pub(crate) fn seal(&mut self) {
        for round in 0..self.params.seal_rounds as usize {
            if self.seal_pockets() {
                return;
            }
            self.delete_around_open(1 + round);
            if self.seal_pockets() {
                return;
            }
            self.work_budget = self.stats.candidate_checks + SEAL_WORK * (self.front.n_alive + 64);
            self.relaxed = Some(SEAL_Q);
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
            self.relaxed = None;
        }
        self.seal_pockets();
    }

    /// One pass over the open pockets; true when the front is closed.
    fn seal_pockets(&mut self) -> bool {
        for comp in self.open_components() {
            if comp.iter().any(|&f| !self.front.faces[f as usize].alive) {
                continue;
            }
            if self.seal_from_kernel(&comp) || self.seal_from_vertex(&comp) {
                self.stats.sealed_pockets += 1;
            }
        }
        self.front.n_alive == 0
    }

    /// Tets from `apex` (at `x`) over every face of `comp` not using it,
    /// if each is positive (exact) and meets the front only where it may.
    fn cone_is_valid(&self, comp: &[u32], apex: u32, x: DVec3) -> bool {
        let mut near = Vec::new();
        for &f in comp {
            let v = self.front.faces[f as usize].v;
            if v.contains(&apex) {
                continue;
            }
            let [a, b, c] = v.map(|i| self.pts[i as usize]);
            if orient3d(a, b, c, x) <= 0.0 {
                return false;
            }
        }
        for &f in comp {
            let v = self.front.faces[f as usize].v;
            if v.contains(&apex) {
                continue;
            }
            let [a, b, c] = v.map(|i| self.pts[i as usize]);
            let lo = a.min(b).min(c).min(x);
            let hi = a.max(b).max(c).max(x);
            self.faces_in_box(lo, hi, &mut near);
            if !self.tet_is_free([v[0], v[1], v[2], apex], [a, b, c, x], &near, f) {
                return false;
            }
        }
        true
    }

    /// Close every face of `comp` with a tet to `apex`.
    fn close_cone(&mut self, comp: &[u32], apex: u32) {
        for &f in comp {
            let fc = self.front.faces[f as usize];
            if fc.alive && !fc.v.contains(&apex) {
                self.accept(f, apex);
            }
        }
    }

    /// Close pocket `comp` from a new point at its kernel centre, if any.
    fn seal_from_kernel(&mut self, comp: &[u32]) -> bool {
        let tris: Vec<[DVec3; 3]> = comp
            .iter()
            .map(|&f| self.front.faces[f as usize].v.map(|i| self.pts[i as usize]))
            .collect();
        let Some((x, d)) = chebyshev_centre(&tris) else {
            return false;
        };
        let apex = self.pts.len() as u32;
        if d.is_nan() || d <= 0.0 || !self.cone_is_valid(comp, apex, x) {
            return false;
        }
        let id = self.add_point(x);
        self.close_cone(comp, id);
        true
    }

    /// Close pocket `comp` as a cone from one of its own vertices, if one
    /// sees every face it is not on.
    fn seal_from_vertex(&mut self, comp: &[u32]) -> bool {
        let mut count: rustc_hash::FxHashMap<u32, usize> = Default::default();
        for &f in comp {
            for p in self.front.faces[f as usize].v {
                *count.entry(p).or_default() += 1;
            }
        }
        // Vertices on many faces first: their cone has the fewest tets to
        // check and fails soonest if it fails.
        let mut order: Vec<(usize, u32)> = count.into_iter().map(|(p, n)| (n, p)).collect();
        order.sort_unstable_by(|a, b| b.cmp(a));
        for (_, p) in order {
            if self.cone_is_valid(comp, p, self.pts[p as usize]) {
                self.close_cone(comp, p);
                return true;
            }
        }
        false
    }
}
