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
use crate::geom::predicates::{insphere, orient3d};
use glam::DVec3;

/// Sweeps over the faces a carve left open: one may close once its
/// neighbours have, or with a new point.
const CARVE_SWEEPS: usize = 32;

impl Mesher<'_> {
    /// Carve pocket `comp` (see the module comment); true if it closed.
    /// Sweeps take the pocket's own points only while they make tets; a
    /// sweep that makes none is followed by one that may add new points;
    /// the carve stops once two sweeps with new points leave more faces
    /// open than the best so far (new points growing the front).
    pub(crate) fn carve_pocket(&mut self, comp: &[u32]) -> bool {
        let mut vset = self.pocket_points(comp);
        let mut new_points = false;
        let (mut best, mut worse) = (usize::MAX, 0);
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
            let left = self.open_on(&vset).len();
            if left == 0 || self.out_of_work() {
                break;
            }
            if new_points {
                worse = if left < best { 0 } else { worse + 1 };
                best = best.min(left);
                if worse >= 2 {
                    break;
                }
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
    /// the faces its tets add; with `new_points`, a face no front point
    /// closes gets a new one (`steiner`).
    fn carve_sweep(&mut self, vset: &mut Vec<u32>, new_points: bool) {
        let mut near = Vec::new();
        let mut order = Vec::new();
        let mut queue: std::collections::VecDeque<u32> = self.open_on(vset).into();
        let all = self.front_box();
        // New points only where needed: a few per sweep, then the pocket's
        // points (with them) again.
        let mut allowed = if new_points { queue.len() / 8 + 8 } else { 0 };
        while let Some(f) = queue.pop_front() {
            if !self.front.faces[f as usize].alive || self.out_of_work() {
                continue;
            }
            let n0 = self.front.faces.len() as u32;
            let np = self.pts.len();
            match self.delaunay_apex(f, vset, all, &mut near, &mut order) {
                Some(p) => self.accept(f, p),
                None if allowed > 0 => {
                    if !self.steiner(f, &mut near) {
                        continue;
                    }
                    allowed -= 1;
                }
                None => continue,
            }
            // New points: ids only grow, so vset stays sorted.
            vset.extend(np as u32..self.pts.len() as u32);
            queue.extend(n0..self.front.faces.len() as u32);
        }
    }

    /// The box of the alive front.
    fn front_box(&self) -> (DVec3, DVec3) {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for f in &self.front.faces {
            if f.alive {
                (lo, hi) = (lo.min(f.lo), hi.max(f.hi));
            }
        }
        (lo, hi)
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

    /// The first front point, in the order the spheres through face `f`
    /// sweep its inner side (exact: `sweeps_before`), whose tet on `f` is
    /// positive and free, among the points of `vset`. The search starts in a box round the face and
    /// grows until it holds the winner's sphere, which holds every point
    /// the sweep reaches before it; `all` is the box of the whole front.
    fn delaunay_apex(
        &mut self,
        f: u32,
        vset: &[u32],
        all: (DVec3, DVec3),
        near: &mut Vec<u32>,
        order: &mut Vec<u32>,
    ) -> Option<u32> {
        let v = self.front.faces[f as usize].v;
        let [a, b, c] = v.map(|i| self.pts[i as usize]);
        let lmax = (b - a).length().max((c - b).length()).max((a - c).length());
        let (mut lo, mut hi) = (a.min(b).min(c) - lmax, a.max(b).max(c) + lmax);
        for _ in 0..64 {
            let whole = lo.cmple(all.0).all() && hi.cmpge(all.1).all();
            self.front_points_in_box(v, vset, (lo, hi), order);
            let pts = &self.pts;
            order.sort_unstable_by(|&p, &q| {
                if p == q {
                    std::cmp::Ordering::Equal
                } else if sweeps_before(pts, v, q, p) {
                    std::cmp::Ordering::Less
                } else {
                    std::cmp::Ordering::Greater
                }
            });
            self.stats.candidate_checks += order.len() / 20;
            let mut found = None;
            for &p in order.iter() {
                if self.out_of_work() {
                    return None;
                }
                self.stats.candidate_checks += 1;
                if self.free_tet(f, p, self.pts[p as usize], near) {
                    found = Some(p);
                    break;
                }
            }
            match found {
                Some(p) => {
                    let Some((cc, r)) = circumsphere(a, b, c, self.pts[p as usize]) else {
                        return Some(p);
                    };
                    let (slo, shi) = (cc - 1.01 * r, cc + 1.01 * r);
                    if whole || (slo.cmpge(lo).all() && shi.cmple(hi).all()) {
                        return Some(p);
                    }
                    (lo, hi) = (lo.min(slo), hi.max(shi));
                }
                None if whole => return None,
                None => {
                    let (m, h) = (0.5 * (lo + hi), hi - lo);
                    (lo, hi) = (m - h, m + h);
                }
            }
        }
        None
    }

    /// Points of `vset` on the front in the box `[lo, hi]` strictly on
    /// the inner side of face `v`, into `out`.
    fn front_points_in_box(
        &self,
        v: [u32; 3],
        vset: &[u32],
        (lo, hi): (DVec3, DVec3),
        out: &mut Vec<u32>,
    ) {
        let [a, b, c] = v.map(|i| self.pts[i as usize]);
        out.clear();
        out.extend(vset.iter().copied().filter(|&p| {
            let q = self.pts[p as usize];
            !v.contains(&p)
                && q.cmpge(lo).all()
                && q.cmple(hi).all()
                && !self.front.star[p as usize].is_empty()
                && orient3d(a, b, c, q) > 0.0
        }));
    }

    /// A new point over face `f` no front point closes: first the kernel
    /// centre of the open faces round it (one to three vertex rings), whose
    /// cone then closes every face of the patch it can; else a point over
    /// the face's incentre, as high as its tet is free. Returns whether a
    /// tet was made.
    fn steiner(&mut self, f: u32, near: &mut Vec<u32>) -> bool {
        for rings in (1..=3).rev() {
            let patch = self.front_rings(f, rings);
            let tris: Vec<[DVec3; 3]> = patch
                .iter()
                .map(|&g| self.front.faces[g as usize].v.map(|i| self.pts[i as usize]))
                .collect();
            let Some((x, d)) = chebyshev_centre(&tris) else {
                continue;
            };
            let apex = self.pts.len() as u32;
            if d.is_nan() || d <= 0.0 || !self.free_tet(f, apex, x, near) {
                continue;
            }
            let id = self.add_point(x);
            self.accept(f, id);
            for g in patch {
                let fg = self.front.faces[g as usize];
                if fg.alive && !fg.v.contains(&id) && self.free_tet(g, id, x, near) {
                    self.accept(g, id);
                }
            }
            return true;
        }
        let [a, b, c] = self.front.faces[f as usize].v.map(|i| self.pts[i as usize]);
        let (la, lb, lc) = ((c - b).length(), (a - c).length(), (b - a).length());
        let inc = (la * a + lb * b + lc * c) / (la + lb + lc);
        let n = (b - a).cross(c - a);
        let area2 = n.length();
        if area2.is_nan() || area2 <= 0.0 {
            return false;
        }
        let (nh, lmax) = (n / area2, la.max(lb).max(lc));
        let hmin = 1e-6 * area2 / lmax;
        let apex = self.pts.len() as u32;
        let mut h = lmax;
        while h > hmin {
            let x = inc + nh * h;
            self.stats.candidate_checks += 1;
            if self.free_tet(f, apex, x, near) {
                let id = self.add_point(x);
                self.accept(f, id);
                return true;
            }
            h *= 0.5;
        }
        false
    }

    /// Alive front faces within `rings` vertex rings of face `f`.
    fn front_rings(&self, f: u32, rings: usize) -> Vec<u32> {
        let mut faces = vec![f];
        let mut pts: Vec<u32> = self.front.faces[f as usize].v.to_vec();
        for _ in 0..rings {
            let mut next: Vec<u32> = pts
                .iter()
                .flat_map(|&p| self.front.star[p as usize].iter().copied())
                .collect();
            next.sort_unstable();
            next.dedup();
            faces = next;
            pts = faces
                .iter()
                .flat_map(|&g| self.front.faces[g as usize].v)
                .collect();
            pts.sort_unstable();
            pts.dedup();
        }
        faces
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

/// Whether point `q` comes before point `p` in the sweep of face `v`
/// (both strictly on its inner side): `q` strictly inside the sphere
/// through the face and `p` (exact `insphere`). Ties (cospherical points:
/// octant faces are full of them) are broken by a symbolic perturbation of
/// the points' lifts to the paraboloid, larger ids perturbed more, so
/// every face sees one consistent order and the carve one tiling.
fn sweeps_before(pts: &[DVec3], v: [u32; 3], p: u32, q: u32) -> bool {
    let ids = [v[0], v[1], v[2], p, q];
    let x = ids.map(|i| pts[i as usize]);
    let s = insphere(x[0], x[1], x[2], x[3], x[4]);
    if s != 0.0 {
        return s > 0.0;
    }
    // Lifting point k by ε changes the determinant by ε times (-1)^(k+1)
    // times the orientation of the other four, in order.
    let mut by_eps = [0usize, 1, 2, 3, 4];
    by_eps.sort_unstable_by_key(|&k| std::cmp::Reverse(ids[k]));
    for k in by_eps {
        let o: Vec<DVec3> = (0..5).filter(|&j| j != k).map(|j| x[j]).collect();
        let d = orient3d(o[0], o[1], o[2], o[3]);
        if d != 0.0 {
            return if k % 2 == 0 { d < 0.0 } else { d > 0.0 };
        }
    }
    false
}

/// Centre and radius of the sphere through `a, b, c, d`; `None` if flat.
fn circumsphere(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Option<(DVec3, f64)> {
    let (u, v, w) = (b - a, c - a, d - a);
    let det = 2.0 * u.dot(v.cross(w));
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let x = (u.length_squared() * v.cross(w)
        + v.length_squared() * w.cross(u)
        + w.length_squared() * u.cross(v))
        / det;
    Some((a + x, x.length()))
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

    /// The faces of the box `[0, n]^3` split into unit squares, each cut
    /// on a diagonal that alternates, normals into the box: every cube's
    /// corners are cospherical, the worst case for the sweep's ties.
    fn gridded_box(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut ids: rustc_hash::FxHashMap<[i64; 3], u32> = Default::default();
        let mut pts = Vec::new();
        let mut id = |p: DVec3, pts: &mut Vec<DVec3>| {
            *ids.entry(p.to_array().map(|c| c.round() as i64))
                .or_insert_with(|| {
                    pts.push(p);
                    (pts.len() - 1) as u32
                })
        };
        let mut tris = Vec::new();
        let e = [DVec3::X, DVec3::Y, DVec3::Z];
        for axis in 0..3 {
            let (u, v) = (e[(axis + 1) % 3], e[(axis + 2) % 3]);
            for side in [0.0, n as f64] {
                let o = e[axis] * side;
                for i in 0..n {
                    for j in 0..n {
                        let q = |a: usize, b: usize| o + u * a as f64 + v * b as f64;
                        let [a, b, c, d] = [q(i, j), q(i + 1, j), q(i + 1, j + 1), q(i, j + 1)]
                            .map(|x| id(x, &mut pts));
                        let mut t = if (i + j) % 2 == 0 {
                            [[a, b, c], [a, c, d]]
                        } else {
                            [[a, b, d], [b, c, d]]
                        };
                        // u × v is +axis: inward on the low side only.
                        if side > 0.0 {
                            t = t.map(|[x, y, z]| [x, z, y]);
                        }
                        tris.extend(t);
                    }
                }
            }
        }
        (pts, tris)
    }

    #[test]
    fn cospherical_gridded_box_is_carved_from_its_own_points() {
        // Every square's diagonal is a tie for the sweep, broken against
        // the given one on half of them: the carve must still close the
        // box, exactly (`carve_alone` checks the fill and its volume).
        let (pts, tris) = gridded_box(3);
        assert!(enclosed_volume(&pts, &tris) > 0.0, "normals point out");
        carve_alone(&pts, &tris);
    }

    #[test]
    fn sweep_order_is_strict_and_transitive_on_cospherical_points() {
        // Face on the bottom of a unit cube, the cube's other corners and
        // points of the same sphere: all cospherical with the face.
        let mut pts = vec![DVec3::ZERO, DVec3::Y, DVec3::X];
        pts.extend([
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::Z,
            DVec3::new(1.0, 0.0, 1.0),
        ]);
        pts.extend([DVec3::new(0.0, 1.0, 1.0), DVec3::ONE]);
        let v = [0, 2, 1];
        let [a, b, c] = v.map(|i| pts[i as usize]);
        let cand: Vec<u32> = (3..pts.len() as u32)
            .filter(|&p| orient3d(a, b, c, pts[p as usize]) > 0.0)
            .collect();
        assert_eq!(cand.len(), 4);
        for &p in &cand {
            for &q in &cand {
                if p != q {
                    assert_ne!(sweeps_before(&pts, v, p, q), sweeps_before(&pts, v, q, p));
                }
                for &r in &cand {
                    if sweeps_before(&pts, v, p, q) && sweeps_before(&pts, v, q, r) {
                        assert!(sweeps_before(&pts, v, p, r), "{p} {q} {r}");
                    }
                }
            }
        }
    }
}
