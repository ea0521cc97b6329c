//! The carve, the resort after the cones of `seal`: a pocket that is not
//! star-shaped is filled with its constrained Delaunay tetrahedralization,
//! built face by face. For an open face, the spheres through its three
//! points, centred ever further along its inner normal, sweep its inner
//! side; the pocket's points are taken in the order the sweep reaches them,
//! and the first whose tet meets the front nowhere but where it may (the
//! exact checks every tet of the fill passes) closes the face. With every
//! front face a constraint, that tet is the face's tet in the constrained
//! Delaunay tetrahedralization whenever one exists, so the faces can be
//! taken in any order and the carve closes the pocket; the faces it adds
//! are tried in turn. A face no pocket point can close (a Schönhardt-like
//! twist, where no such tetrahedralization exists) gets a new point
//! strictly inside, over the face, and the pocket goes on; no point is
//! ever put on the boundary, and a partial carve leaves a valid front that
//! the cones and the carve try again.

use super::advance::Mesher;
use super::kernel::chebyshev_centre;
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// Heights of the new points tried over a face no pocket point closes, as
/// fractions of its circumradius (at most its longest edge).
const POLE_HEIGHTS: [f64; 7] = [1.0, 0.5, 0.25, 0.1, 0.03, 0.01, 0.003];
/// Sweeps over the faces a carve left open: one may close once its
/// neighbours have, or with a new point.
const CARVE_SWEEPS: usize = 8;

impl Mesher<'_> {
    /// Carve pocket `comp` (see the module comment); true if it closed.
    /// Sweeps take the pocket's own points only while they make tets; a
    /// sweep that makes none is followed by one that may add new points.
    pub(crate) fn carve_pocket(&mut self, comp: &[u32]) -> bool {
        let mut vset = self.pocket_points(comp);
        let mut new_points = false;
        for _ in 0..CARVE_SWEEPS {
            let (n_open, made) = (self.open_on(&vset).len(), self.tets.len());
            self.carve_sweep(&mut vset, new_points);
            tracing::debug!(
                "tetra carve: {n_open} open faces on {} points, {} tets made{}, {} left open",
                vset.len(),
                self.tets.len() - made,
                if new_points {
                    " (new points allowed)"
                } else {
                    ""
                },
                self.open_on(&vset).len()
            );
            if self.open_on(&vset).is_empty() || self.out_of_work() {
                break;
            }
            if self.tets.len() == made {
                if new_points {
                    break;
                }
                new_points = true;
            } else {
                new_points = false;
            }
        }
        self.open_on(&vset).is_empty()
    }

    /// One sweep of the carve over the open faces on `vset`'s points and
    /// the faces its tets add; with `new_points`, a face no point of
    /// `vset` closes gets a new one over it.
    fn carve_sweep(&mut self, vset: &mut Vec<u32>, new_points: bool) {
        let mut near = Vec::new();
        let mut order = Vec::new();
        let mut queue: std::collections::VecDeque<u32> = self.open_on(vset).into();
        // New points only where needed: a few per sweep, then the pocket's
        // points (with them) again.
        let mut allowed = if new_points { queue.len() / 8 + 8 } else { 0 };
        while let Some(f) = queue.pop_front() {
            if !self.front.faces[f as usize].alive || self.out_of_work() {
                continue;
            }
            let apex = match self.delaunay_apex(f, vset, &mut near, &mut order) {
                Some(p) => p,
                None if allowed > 0 => match self.new_apex(f, &mut near) {
                    Some(x) => {
                        allowed -= 1;
                        let id = self.add_point(x);
                        vset.push(id); // ids only grow: vset stays sorted
                        id
                    }
                    None => continue,
                },
                None => continue,
            };
            let n0 = self.front.faces.len() as u32;
            self.accept(f, apex);
            queue.extend(n0..self.front.faces.len() as u32);
        }
    }

    /// The points of faces `comp`, sorted, once each.
    pub(crate) fn pocket_points(&self, comp: &[u32]) -> Vec<u32> {
        let mut vset: Vec<u32> = comp
            .iter()
            .flat_map(|&f| self.front.faces[f as usize].v)
            .collect();
        vset.sort_unstable();
        vset.dedup();
        vset
    }

    /// Alive front faces on points of `vset` (sorted) only.
    pub(crate) fn open_on(&self, vset: &[u32]) -> Vec<u32> {
        let mut open: Vec<u32> = vset
            .iter()
            .flat_map(|&p| self.front.star[p as usize].iter().copied())
            .filter(|&f| {
                self.front.faces[f as usize]
                    .v
                    .iter()
                    .all(|x| vset.binary_search(x).is_ok())
            })
            .collect();
        open.sort_unstable();
        open.dedup();
        open
    }

    /// The first point of `vset`, in the order the spheres through face
    /// `f` sweep its inner side, whose tet on `f` is positive and free.
    fn delaunay_apex(
        &mut self,
        f: u32,
        vset: &[u32],
        near: &mut Vec<u32>,
        order: &mut Vec<(f64, u32)>,
    ) -> Option<u32> {
        let v = self.front.faces[f as usize].v;
        let [a, b, c] = v.map(|i| self.pts[i as usize]);
        let (cc, nh) = circumcentre(a, b, c)?;
        let r2 = (a - cc).length_squared();
        // Only the ranking is in floating point; the exact checks decide.
        order.clear();
        for &p in vset {
            let q = self.pts[p as usize];
            let h = nh.dot(q - cc);
            if h > 0.0 && !v.contains(&p) && !self.front.star[p as usize].is_empty() {
                order.push((((q - cc).length_squared() - r2) / (2.0 * h), p));
            }
        }
        order.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
        self.stats.candidate_checks += vset.len() / 20;
        for &(_, p) in order.iter() {
            if self.out_of_work() {
                return None;
            }
            self.stats.candidate_checks += 1;
            if self.free_tet(f, p, self.pts[p as usize], near) {
                return Some(p);
            }
        }
        None
    }

    /// A new point over face `f` whose tet on it is positive and free: over
    /// the circumcentre (or the centroid, when that lies far off the face)
    /// at the heights `POLE_HEIGHTS`.
    fn new_apex(&mut self, f: u32, near: &mut Vec<u32>) -> Option<DVec3> {
        let [a, b, c] = self.front.faces[f as usize].v.map(|i| self.pts[i as usize]);
        let (cc, nh) = circumcentre(a, b, c)?;
        let g = (a + b + c) / 3.0;
        let r = (cc - a).length();
        let lmax = (b - a).length().max((c - b).length()).max((a - c).length());
        let over = if (cc - g).length() < 0.5 * r.min(lmax) {
            cc
        } else {
            g
        };
        let apex = self.pts.len() as u32;
        POLE_HEIGHTS.iter().find_map(|&h| {
            let x = over + nh * (h * r.min(lmax));
            self.stats.candidate_checks += 1;
            self.free_tet(f, apex, x, near).then_some(x)
        })
    }

    /// Tet of face `f` and apex `p` at `x`: positive (exact) and meeting
    /// the front only where it may.
    fn free_tet(&self, f: u32, p: u32, x: DVec3, near: &mut Vec<u32>) -> bool {
        let v = self.front.faces[f as usize].v;
        let [a, b, c] = v.map(|i| self.pts[i as usize]);
        if orient3d(a, b, c, x) <= 0.0 {
            return false;
        }
        self.faces_in_box(a.min(b).min(c).min(x), a.max(b).max(c).max(x), near);
        self.tet_is_free([v[0], v[1], v[2], p], [a, b, c, x], near, f)
    }

    /// What a pocket the cones could not close looks like, for the debug
    /// log: faces, points, edge lengths, the worst aspect (longest edge
    /// over shortest height) and whether it has a kernel point.
    pub(crate) fn pocket_figures(&self, comp: &[u32]) -> String {
        let vs = self.pocket_points(comp);
        let (mut lmin, mut lmax, mut aspect) = (f64::INFINITY, 0f64, 0f64);
        let mut tris = Vec::new();
        for &f in comp {
            let t = self.front.faces[f as usize].v.map(|i| self.pts[i as usize]);
            let l = [t[1] - t[0], t[2] - t[1], t[0] - t[2]].map(|e| e.length());
            let lm = l[0].max(l[1]).max(l[2]);
            let area2 = (t[1] - t[0]).cross(t[2] - t[0]).length();
            lmin = lmin.min(l[0].min(l[1]).min(l[2]));
            lmax = lmax.max(lm);
            aspect = aspect.max(lm * lm / area2.max(f64::MIN_POSITIVE));
            tris.push(t);
        }
        let kernel = match chebyshev_centre(&tris) {
            Some((_, d)) if d > 0.0 => "a kernel point whose cone meets the front",
            _ => "no kernel point",
        };
        format!(
            "{} faces, {} points, edges {lmin:.3e} to {lmax:.3e}, aspect up to {aspect:.0}, {kernel}",
            comp.len(),
            vs.len()
        )
    }
}

/// Circumcentre of triangle `abc` and its unit normal; `None` if flat.
fn circumcentre(a: DVec3, b: DVec3, c: DVec3) -> Option<(DVec3, DVec3)> {
    let (u, v) = (b - a, c - a);
    let n = u.cross(v);
    let nn = n.length_squared();
    if nn == 0.0 || !nn.is_finite() {
        return None;
    }
    let cc = a + (v.length_squared() * n.cross(u) + u.length_squared() * v.cross(n)) / (2.0 * nn);
    Some((cc, n / nn.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::super::seal::tests::{checked_fill, schoenhardt};
    use super::super::{enclosed_volume, TetFill, TetParams};
    use super::*;

    /// Carve a cavity alone (the front is its boundary, nothing advanced)
    /// and check the fill as `seal`'s tests do.
    fn carve_alone(points: &[DVec3], boundary: &[[u32; 3]]) -> TetFill {
        let params = TetParams::default();
        let size = |_: DVec3| 1.0;
        let mut m = Mesher::new(points, boundary, &size, &params);
        let all = m.front.alive_ids();
        assert!(m.carve_pocket(&all), "the pocket stays open");
        checked_fill(points, boundary, m)
    }

    #[test]
    fn schoenhardt_prism_is_carved_with_interior_points() {
        // No tet of its own points fits, so the carve must add a point
        // strictly inside (never on the boundary: the boundary's points
        // are the six given).
        let (pts, tris) = schoenhardt();
        let fill = carve_alone(&pts, &tris);
        assert!(!fill.new_points.is_empty());
        for x in &fill.new_points {
            assert!(x.z > 0.0 && x.z < 1.0 && x.truncate().length() < 1.0, "{x}");
        }
    }

    #[test]
    fn comb_with_no_kernel_point_is_carved() {
        // A box with two slots cut down from its top (an E seen from the
        // side): no point sees all of it, yet the carve fills it.
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let (h_low, h_top, depth) = (1.0, 3.0, 1.5);
        let top = |i: usize| if i.is_multiple_of(2) { h_top } else { h_low };
        // The profile in the xz-plane, counter-clockwise, extruded in y.
        let mut prof: Vec<(f64, f64)> = vec![(xs[0], 0.0), (xs[5], 0.0)];
        for i in (0..5).rev() {
            prof.push((xs[i + 1], top(i)));
            prof.push((xs[i], top(i)));
        }
        prof.dedup();
        let n = prof.len() as u32;
        let mut pts: Vec<DVec3> = prof.iter().map(|&(x, z)| DVec3::new(x, 0.0, z)).collect();
        pts.extend(prof.iter().map(|&(x, z)| DVec3::new(x, depth, z)));
        let mut tris = Vec::new();
        for i in 0..n {
            let j = (i + 1) % n;
            // Side walls, normals inward (the profile is counter-clockwise
            // seen from -y, so inward is to its left).
            tris.push([i, j, n + j]);
            tris.push([i, n + j, n + i]);
        }
        // The two caps: a fan from each profile point is not valid for a
        // non-convex profile, so ear-clip the profile (exact orient2d).
        use crate::geom::predicates::orient2d;
        let q = |i: u32| glam::DVec2::new(prof[i as usize].0, prof[i as usize].1);
        let mut poly: Vec<u32> = (0..n).collect();
        let mut caps = Vec::new();
        while poly.len() > 3 {
            let m = poly.len();
            let k = (0..m)
                .find(|&k| {
                    let (a, b, c) = (poly[(k + m - 1) % m], poly[k], poly[(k + 1) % m]);
                    orient2d(q(a), q(b), q(c)) > 0.0
                        && poly.iter().all(|&d| {
                            [a, b, c].contains(&d)
                                || orient2d(q(a), q(b), q(d)) < 0.0
                                || orient2d(q(b), q(c), q(d)) < 0.0
                                || orient2d(q(c), q(a), q(d)) < 0.0
                        })
                })
                .expect("an ear");
            caps.push([poly[(k + m - 1) % m], poly[k], poly[(k + 1) % m]]);
            poly.remove(k);
        }
        caps.push([poly[0], poly[1], poly[2]]);
        for [a, b, c] in caps {
            // y = 0 cap: the profile's counter-clockwise order in (x, z)
            // has normal -y seen as (x, z) → inward is +y: reverse.
            tris.push([a, c, b]);
            tris.push([n + a, n + b, n + c]);
        }
        assert!(enclosed_volume(&pts, &tris) > 0.0, "normals point out");
        let corners: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|i| pts[i as usize])).collect();
        assert!(
            !matches!(chebyshev_centre(&corners), Some((_, d)) if d > 0.0),
            "the comb has a kernel point"
        );
        let fill = carve_alone(&pts, &tris);
        assert!(fill.tets.len() >= 10);
    }
}
