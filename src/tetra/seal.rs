//! The last resort after the restarts: what is still open is closed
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
//! hole is tried again, then re-advanced (the ordinary advance, with its
//! escalation), and the rounds repeat with a wider ball. It runs after the
//! restarts; what it leaves open gets the relaxed rounds, then the cones
//! once more, and what stays open after that is `Stuck`.

use super::advance::Mesher;
use super::kernel::chebyshev_centre;
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// Candidate checks allowed per open face and round, beyond the fill's
/// own work bound (which the restarts may have used up).
const SEAL_WORK: usize = 600;
/// Passes of cones and carves over the open pockets: each partial carve
/// leaves smaller pockets to the next.
const CARVE_PASSES: usize = 6;

impl Mesher<'_> {
    /// Close what is still open (see the module comment).
    pub(crate) fn seal(&mut self) {
        // The rounds' extra work is theirs only: what follows (the relaxed
        // rounds) gets what is left of the fill's own bound.
        let budget = self.work_budget;
        self.seal_rounds();
        self.work_budget = budget;
    }

    fn seal_rounds(&mut self) {
        for round in 0..self.params.seal_rounds as usize {
            if self.seal_pockets() {
                return;
            }
            self.delete_around_open(1 + round);
            if self.seal_pockets() {
                return;
            }
            self.work_budget = self
                .work_budget
                .max(self.stats.candidate_checks + SEAL_WORK * (self.front.n_alive + 64));
            self.readvance_while_growing();
            self.trace("seal round");
        }
        self.seal_pockets();
    }

    /// Passes over the open pockets, cones first, then the carve
    /// (`carve`) of all the front no cone closed, in one piece: an open
    /// component is not always a pocket (one facing outward bounds an
    /// island of tets inside another's hole, and only the island's points
    /// can fill round it). A partial carve leaves smaller pockets, which
    /// the next pass tries again. True when the front is closed.
    pub(crate) fn seal_pockets(&mut self) -> bool {
        for _ in 0..CARVE_PASSES {
            let made = self.tets.len();
            let mut left = 0;
            for comp in self.open_components() {
                if comp.iter().any(|&f| !self.front.faces[f as usize].alive) {
                    continue;
                }
                if self.seal_from_kernel(&comp) || self.seal_from_vertex(&comp) {
                    self.stats.sealed_pockets += 1;
                } else {
                    tracing::debug!("tetra pocket: {}", self.pocket_figures(&comp));
                    left += 1;
                }
            }
            if left > 0 && self.params.carve {
                let before = self.tets.len();
                let closed = self.carve_pocket(&self.front.alive_ids());
                if self.tets.len() > before {
                    self.stats.carved_pockets += left;
                }
                tracing::debug!("tetra carve of {left} pockets: closed {closed}");
            }
            if self.front.n_alive == 0 || self.tets.len() == made || self.out_of_work() {
                break;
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

#[cfg(test)]
pub(crate) mod tests {
    use super::super::{enclosed_volume, verify, TetFill, TetParams};
    use super::*;

    /// Run the last resort alone on a cavity (the front is its boundary,
    /// nothing advanced) and check the fill.
    fn seal_alone(points: &[DVec3], boundary: &[[u32; 3]]) -> TetFill {
        let params = TetParams::default();
        let size = |_: DVec3| 1.0;
        let mut m = Mesher::new(points, boundary, &size, &params);
        assert!(m.seal_pockets(), "the pocket stays open");
        let fill = checked_fill(points, boundary, m);
        assert_eq!(fill.stats.sealed_pockets, 1);
        fill
    }

    /// The fill `m` made, checked: exact positivity, every boundary
    /// triangle one tet face, every other face two, the volume to 1e-9.
    pub(crate) fn checked_fill(points: &[DVec3], boundary: &[[u32; 3]], m: Mesher) -> TetFill {
        let (pts, tets, stats) = m.finish();
        let fill = TetFill {
            new_points: pts[points.len()..].to_vec(),
            tets,
            stats,
        };
        verify(points, boundary, &fill).unwrap();
        let p = |i: u32| pts[i as usize];
        let vol: f64 = fill
            .tets
            .iter()
            .map(|t| orient3d(p(t[0]), p(t[1]), p(t[2]), p(t[3])) / 6.0)
            .sum();
        let want = enclosed_volume(points, boundary);
        assert!(((vol - want) / want).abs() < 1e-9, "{vol} vs {want}");
        fill
    }

    /// The Schönhardt prism: a triangular prism twisted by 30°, normals
    /// into it, each side quad split on the diagonal p_i - q_{i+1}, which
    /// the twist makes reflex.
    pub(crate) fn schoenhardt() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let phi = 30f64.to_radians();
        let ang = |i: usize| std::f64::consts::TAU * i as f64 / 3.0;
        let mut pts: Vec<DVec3> = (0..3)
            .map(|i| DVec3::new(ang(i).cos(), ang(i).sin(), 0.0))
            .collect();
        pts.extend((0..3).map(|i| DVec3::new((ang(i) + phi).cos(), (ang(i) + phi).sin(), 1.0)));
        let mut tris = vec![[0, 1, 2], [3, 5, 4]];
        for i in 0..3u32 {
            let j = (i + 1) % 3;
            tris.push([i, 3 + j, j]);
            tris.push([i, 3 + i, 3 + j]);
        }
        (pts, tris)
    }

    #[test]
    fn schoenhardt_prism_is_sealed_with_one_interior_point() {
        let (pts, tris) = schoenhardt();
        for i in 0..3u32 {
            let j = (i + 1) % 3;
            let t = [i, 3 + j, j].map(|k| pts[k as usize]);
            assert!(orient3d(t[0], t[1], t[2], pts[3 + i as usize]) < 0.0);
        }
        // No tet of its own six points lies inside it: each of the 15
        // meets a boundary face in more than the points they share.
        use super::super::check::{face_conflicts_tet, Tet};
        for s in 0u32..64 {
            if s.count_ones() != 4 {
                continue;
            }
            let mut v: Vec<u32> = (0..6).filter(|&k| s & (1 << k) != 0).collect();
            let o = |v: &[u32]| {
                let q = [v[0], v[1], v[2], v[3]].map(|k| pts[k as usize]);
                orient3d(q[0], q[1], q[2], q[3])
            };
            if o(&v) < 0.0 {
                v.swap(0, 1);
            }
            let tv = [v[0], v[1], v[2], v[3]];
            let tet = Tet::new(tv, tv.map(|k| pts[k as usize]));
            assert!(
                tris.iter()
                    .any(|t| face_conflicts_tet(*t, t.map(|k| pts[k as usize]), &tet)),
                "tet {tv:?} fits inside"
            );
        }
        let fill = seal_alone(&pts, &tris);
        assert_eq!(fill.new_points.len(), 1);
        assert_eq!(fill.tets.len(), 8);
    }

    #[test]
    fn random_non_convex_pocket_is_sealed() {
        // An octahedron refined three times, each vertex pushed to a
        // random radius: star-shaped from its centre, far from convex.
        let mut pts = vec![
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        let mut tris: Vec<[u32; 3]> = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        for _ in 0..3 {
            let mut mid: rustc_hash::FxHashMap<(u32, u32), u32> = Default::default();
            let mut m = |a: u32, b: u32, pts: &mut Vec<DVec3>| {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    pts.push((pts[a as usize] + pts[b as usize]).normalize());
                    (pts.len() - 1) as u32
                })
            };
            let mut next = Vec::new();
            for [a, b, c] in tris {
                let (ab, bc, ca) = (m(a, b, &mut pts), m(b, c, &mut pts), m(c, a, &mut pts));
                next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
            }
            tris = next;
        }
        let mut u = crate::geom::pseudo_random::uniform(0x2545_f491_4f6c_dd1d);
        for p in pts.iter_mut() {
            *p *= 0.4 + 0.8 * u();
        }
        // Outward as built: reverse so the normals point into the pocket.
        let tris: Vec<[u32; 3]> = tris.into_iter().map(|[a, b, c]| [a, c, b]).collect();
        let reflex = tris
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| pts[i as usize]);
                pts.iter().any(|&x| orient3d(a, b, c, x) < 0.0)
            })
            .count();
        assert!(reflex > 100, "not far from convex: {reflex}");
        let fill = seal_alone(&pts, &tris);
        assert_eq!(fill.tets.len(), tris.len());
    }
}
