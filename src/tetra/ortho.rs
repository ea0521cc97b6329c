//! Non-orthogonality repair, after the mean-ratio quality pass: goes after
//! the worst faces shared by two tets, worst first, and tries local changes
//! that lower the excess non-orthogonality of the faces they touch (sum of
//! squared degrees above a threshold) without raising the largest.
//!
//! Across a face shared by tets `abcd` and `abce` the centroids differ by
//! `(e - d) / 4`, so the face's non-orthogonality is the angle between its
//! normal and the segment joining the two apexes: every change is judged on
//! that, over all faces of the tets it makes (partners outside the change
//! included). The changes, in order: a 2-3 flip of the face, a 3-2 flip of
//! one of its edges, moving an interior corner (pattern search), and as a
//! last resort inserting an interior point in the bipyramid of the two tets
//! (2 tets → 6 around the new point). Boundary points never move and
//! boundary faces are never removed (flips remove interior faces only;
//! the bipyramid keeps its six outer faces). Every tet made is positive by
//! the exact `orient3d`, and none is allowed to fall below a mean-ratio
//! floor (or the worst of the tets it replaces, if that is lower).

use super::check::TET_FACES;
use super::quality::{mean_ratio, non_orthogonality_cos};
use crate::geom::intersect::{segment_triangle, SegTri};
use crate::geom::predicates::orient3d;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// Faces above this (degrees) are worked on.
const TARGET_DEG: f64 = 50.0;
/// Sweeps over the bad faces.
const PASSES: usize = 10;
/// Mean-ratio floor for tets made by a change.
const Q_FLOOR: f64 = 0.08;
/// Faces above this (degrees) count in the local excess score.
const EXCESS_FROM: f64 = 55.0;
/// Required drop of the excess score (degrees squared).
const GAIN: f64 = 0.05;
/// Vertex opposite each face of `TET_FACES`.
const OPP: [usize; 4] = [3, 2, 0, 1];
const NONE: u32 = u32::MAX;
/// Largest ring of tets around an edge that edge removal tries.
const MAX_RING: usize = 6;

/// All triangulations of a convex `n`-gon with corners `0..n`, as corner
/// triples (Catalan many: 5 for n = 5, 14 for n = 6).
fn polygon_triangulations(n: usize) -> Vec<Vec<[usize; 3]>> {
    fn rec(lo: usize, hi: usize) -> Vec<Vec<[usize; 3]>> {
        // Triangulations of the sub-polygon lo..=hi (edge lo-hi closes it).
        if hi < lo + 2 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for m in lo + 1..hi {
            for l in rec(lo, m) {
                for r in rec(m, hi) {
                    let mut t = l.clone();
                    t.extend_from_slice(&r);
                    t.push([lo, m, hi]);
                    out.push(t);
                }
            }
        }
        out
    }
    rec(0, n - 1)
}

/// `(worst, excess)` `a` improves on `b`: a lower excess score without
/// raising the worst angle (above the target).
fn better(a: (f64, f64), b: (f64, f64)) -> bool {
    a.1 < b.1 - GAIN && a.0 <= b.0.max(TARGET_DEG)
}

fn key3(mut v: [u32; 3]) -> [u32; 3] {
    v.sort_unstable();
    v
}

/// Tets with face adjacency, edited in place.
struct Mesh<'a> {
    pts: &'a mut Vec<DVec3>,
    n_fixed: usize,
    tets: Vec<[u32; 4]>,
    alive: Vec<bool>,
    faces: FxHashMap<[u32; 3], [u32; 2]>,
    /// Tets (alive or not) per point.
    vt: Vec<Vec<u32>>,
    /// `cos(TARGET_DEG)`.
    cos_target: f64,
}

impl<'a> Mesh<'a> {
    fn new(pts: &'a mut Vec<DVec3>, n_fixed: usize, tets: &[[u32; 4]]) -> Self {
        let mut m = Mesh {
            vt: vec![Vec::new(); pts.len()],
            pts,
            n_fixed,
            tets: Vec::with_capacity(tets.len()),
            alive: Vec::with_capacity(tets.len()),
            faces: FxHashMap::default(),
            cos_target: TARGET_DEG.to_radians().cos(),
        };
        for &t in tets {
            m.add(t);
        }
        m
    }

    fn p(&self, i: u32) -> DVec3 {
        self.pts[i as usize]
    }

    fn add(&mut self, t: [u32; 4]) -> u32 {
        let id = self.tets.len() as u32;
        self.tets.push(t);
        self.alive.push(true);
        for fc in TET_FACES {
            let s = self
                .faces
                .entry(key3(fc.map(|k| t[k])))
                .or_insert([NONE; 2]);
            if s[0] == NONE {
                s[0] = id;
            } else {
                s[1] = id;
            }
        }
        for &v in &t {
            if self.vt.len() <= v as usize {
                self.vt.resize(v as usize + 1, Vec::new());
            }
            self.vt[v as usize].push(id);
        }
        id
    }

    fn kill(&mut self, id: u32) {
        self.alive[id as usize] = false;
        let t = self.tets[id as usize];
        for fc in TET_FACES {
            let k = key3(fc.map(|j| t[j]));
            if let Some(s) = self.faces.get_mut(&k) {
                if s[0] == id {
                    s[0] = s[1];
                }
                s[1] = NONE;
                if s[0] == NONE {
                    self.faces.remove(&k);
                }
            }
        }
        for &v in &t {
            self.vt[v as usize].retain(|&x| x != id);
        }
    }

    /// Non-orthogonality of face `fc` (local indices) of tet `t` against its
    /// partner: another tet of `set` with that face, else an alive tet
    /// outside `removed`; `None` on the boundary; 0 when below `TARGET_DEG`.
    /// `set_faces` is `set`'s faces as sorted (key, tet index) pairs.
    fn face_angle(
        &self,
        t: [u32; 4],
        k: usize,
        set: &[[u32; 4]],
        set_faces: &[([u32; 3], u32)],
        removed: &[u32],
    ) -> Option<f64> {
        let fv = TET_FACES[k].map(|j| t[j]);
        let key = key3(fv);
        let d = t[OPP[k]];
        let apex_of = |o: &[u32; 4]| o.iter().copied().find(|x| !fv.contains(x));
        let mut e = None;
        let from = set_faces.partition_point(|f| f.0 < key);
        for f in set_faces[from..].iter().take_while(|f| f.0 == key) {
            let o = &set[f.1 as usize];
            if *o != t {
                e = apex_of(o);
                break;
            }
        }
        if e.is_none() {
            let s = self.faces.get(&key)?;
            for &o in s {
                if o != NONE
                    && !removed.contains(&o)
                    && self.alive[o as usize]
                    && self.tets[o as usize] != t
                {
                    e = apex_of(&self.tets[o as usize]);
                    break;
                }
            }
        }
        let e = e?;
        let [a, b, c] = fv.map(|i| self.p(i));
        let cos = non_orthogonality_cos(a, b, c, self.p(d), self.p(e));
        // Below the target neither the worst angle (compared only above the
        // target, see `better`) nor the excess depends on the figure.
        if cos >= self.cos_target {
            return Some(0.0);
        }
        Some(cos.acos().to_degrees())
    }

    /// Worst non-orthogonality over the faces of `set`, which replaces the
    /// tets `removed`; the excess score (sum of squared degrees above
    /// `EXCESS_FROM`); and the worst mean ratio of `set`.
    fn judge(&self, set: &[[u32; 4]], removed: &[u32]) -> (f64, f64, f64) {
        let mut worst: f64 = 0.0;
        let mut excess = 0.0;
        let mut q = f64::INFINITY;
        // The faces of `set`, sorted, so that a partner inside the set is
        // found by bisection rather than a scan of the set per face.
        let mut set_faces: Vec<([u32; 3], u32)> = Vec::with_capacity(4 * set.len());
        for (i, t) in set.iter().enumerate() {
            for fc in TET_FACES {
                set_faces.push((key3(fc.map(|j| t[j])), i as u32));
            }
        }
        set_faces.sort_unstable();
        for &t in set {
            q = q.min(mean_ratio(
                self.p(t[0]),
                self.p(t[1]),
                self.p(t[2]),
                self.p(t[3]),
            ));
            for k in 0..4 {
                if let Some(a) = self.face_angle(t, k, set, &set_faces, removed) {
                    worst = worst.max(a);
                    excess += (a - EXCESS_FROM).max(0.0).powi(2);
                }
            }
        }
        (worst, excess, q)
    }

    fn positive(&self, t: [u32; 4]) -> bool {
        orient3d(self.p(t[0]), self.p(t[1]), self.p(t[2]), self.p(t[3])) > 0.0
    }

    /// Replace tets `old` by `new` if that lowers the local worst angle
    /// without dropping below the quality floor.
    fn try_replace(&mut self, old: &[u32], new: &[[u32; 4]]) -> bool {
        if !new.iter().all(|&t| self.positive(t)) {
            return false;
        }
        let old_set: Vec<[u32; 4]> = old.iter().map(|&i| self.tets[i as usize]).collect();
        let (w0, s0, q0) = self.judge(&old_set, old);
        let (w1, s1, q1) = self.judge(new, old);
        if better((w1, s1), (w0, s0)) && q1 > Q_FLOOR.min(q0) {
            for &i in old {
                self.kill(i);
            }
            for &t in new {
                self.add(t);
            }
            true
        } else {
            false
        }
    }

    /// 2-3 flip of the face shared by `t1` (face index `k`) and `t2`.
    fn flip23(&mut self, t1: u32, k: usize, t2: u32) -> bool {
        let tv = self.tets[t1 as usize];
        let [a, b, c] = TET_FACES[k].map(|j| tv[j]);
        let d = tv[OPP[k]];
        let Some(&e) = self.tets[t2 as usize]
            .iter()
            .find(|&&x| x != a && x != b && x != c)
        else {
            return false;
        };
        if segment_triangle(self.p(d), self.p(e), self.p(a), self.p(b), self.p(c)) != SegTri::Proper
        {
            return false;
        }
        self.try_replace(&[t1, t2], &[[a, b, e, d], [b, c, e, d], [c, a, e, d]])
    }

    /// Edge removal: replace the closed ring of 4 to `MAX_RING` tets around
    /// edge `uw` by the tets joining `u` and `w` to a triangulation of the
    /// ring's equator polygon (4-4, 5-6, 6-8 flips), the best of all such
    /// triangulations by the local angle score. Every new tet must be
    /// positive, so the new tets fill exactly the old ring.
    fn remove_edge(&mut self, u: u32, w: u32) -> bool {
        let ring: Vec<u32> = self.vt[u as usize]
            .iter()
            .copied()
            .filter(|&t| self.alive[t as usize] && self.tets[t as usize].contains(&w))
            .collect();
        let n = ring.len();
        if !(4..=MAX_RING).contains(&n) {
            return false;
        }
        // Equator: each ring tet contributes the pair of its other corners;
        // chain the pairs into one cycle (an open chain is a boundary edge).
        let pairs: Vec<[u32; 2]> = ring
            .iter()
            .map(|&t| {
                let mut o = self.tets[t as usize]
                    .iter()
                    .copied()
                    .filter(|&x| x != u && x != w);
                [o.next().unwrap_or(NONE), o.next().unwrap_or(NONE)]
            })
            .collect();
        let mut cyc = vec![pairs[0][0], pairs[0][1]];
        let mut used = vec![false; n];
        used[0] = true;
        while cyc.len() < n {
            let last = cyc[cyc.len() - 1];
            let Some(j) = (0..n).find(|&j| !used[j] && pairs[j].contains(&last)) else {
                return false;
            };
            used[j] = true;
            cyc.push(if pairs[j][0] == last {
                pairs[j][1]
            } else {
                pairs[j][0]
            });
        }
        let closes = (0..n)
            .any(|j| !used[j] && pairs[j].contains(&cyc[n - 1]) && pairs[j].contains(&cyc[0]));
        if !closes {
            return false;
        }
        let mut uniq = cyc.clone();
        uniq.sort_unstable();
        uniq.dedup();
        if uniq.len() != n {
            return false;
        }
        // Orient the cycle so that u sees it counter-clockwise.
        let (pu, pw) = (self.p(u), self.p(w));
        let axis = pw - pu;
        let c = cyc.iter().map(|&x| self.p(x)).sum::<DVec3>() / n as f64;
        let turn: f64 = (0..n)
            .map(|i| {
                let a = self.p(cyc[i]) - c;
                let b = self.p(cyc[(i + 1) % n]) - c;
                a.cross(b).dot(axis)
            })
            .sum();
        if turn > 0.0 {
            cyc.reverse();
        }
        let mut best: Option<(f64, f64, Vec<[u32; 4]>)> = None;
        let old_set: Vec<[u32; 4]> = ring.iter().map(|&i| self.tets[i as usize]).collect();
        let (w0, s0, q0) = self.judge(&old_set, &ring);
        for tri in polygon_triangulations(n) {
            let mut new = Vec::with_capacity(2 * tri.len());
            for [i, j, k] in tri {
                let (a, b, cc) = (cyc[i], cyc[j], cyc[k]);
                new.push([a, b, cc, u]);
                new.push([a, cc, b, w]);
            }
            if !new.iter().all(|&t| self.positive(t)) {
                continue;
            }
            let (w1, s1, q1) = self.judge(&new, &ring);
            if q1 > Q_FLOOR.min(q0)
                && better((w1, s1), (w0, s0))
                && best.as_ref().is_none_or(|b| better((w1, s1), (b.0, b.1)))
            {
                best = Some((w1, s1, new));
            }
        }
        let Some((_, _, new)) = best else {
            return false;
        };
        for &i in &ring {
            self.kill(i);
        }
        for t in new {
            self.add(t);
        }
        true
    }

    /// 3-2 flip removing edge `uw` if exactly three tets surround it.
    fn flip32(&mut self, u: u32, w: u32) -> bool {
        let ring: Vec<u32> = self.vt[u as usize]
            .iter()
            .copied()
            .filter(|&t| self.alive[t as usize] && self.tets[t as usize].contains(&w))
            .collect();
        if ring.len() != 3 {
            return false;
        }
        let mut others: Vec<u32> = ring
            .iter()
            .flat_map(|&t| self.tets[t as usize])
            .filter(|&x| x != u && x != w)
            .collect();
        others.sort_unstable();
        others.dedup();
        if others.len() != 3 {
            return false; // open ring: the edge is on the boundary
        }
        let [x, y, z] = [others[0], others[1], others[2]];
        if segment_triangle(self.p(u), self.p(w), self.p(x), self.p(y), self.p(z)) != SegTri::Proper
        {
            return false;
        }
        let (a, b) = if orient3d(self.p(x), self.p(y), self.p(z), self.p(u)) > 0.0 {
            ([x, y, z, u], [x, z, y, w])
        } else {
            ([x, z, y, u], [x, y, z, w])
        };
        self.try_replace(&ring, &[a, b])
    }

    /// Pattern search on interior point `v`: keep moves that lower the worst
    /// angle over its tets' faces.
    fn smooth(&mut self, v: u32) -> bool {
        if (v as usize) < self.n_fixed {
            return false;
        }
        let ring: Vec<u32> = self.vt[v as usize]
            .iter()
            .copied()
            .filter(|&t| self.alive[t as usize])
            .collect();
        if ring.is_empty() {
            return false;
        }
        let set: Vec<[u32; 4]> = ring.iter().map(|&i| self.tets[i as usize]).collect();
        let x0 = self.p(v);
        let mut l: f64 = 0.0;
        for t in &set {
            for &u in t {
                l = l.max((self.p(u) - x0).length());
            }
        }
        let (w0, s0, q0) = self.judge(&set, &ring);
        let floor = Q_FLOOR.min(q0);
        let steps = [0.15, 0.06, 0.025, 0.01];
        let best = self.pattern_search(v, &set, &ring, steps, l, floor, (w0, s0));
        best != (w0, s0)
    }

    /// Compass search on the position of point `v`: steps of `steps[i] · l`
    /// along ±x, ±y, ±z, each size repeated while it helps (at most six
    /// times), keeping a move when `set` (the tets round `v`, judged with
    /// partners outside `ring`) gets `better` and every tet stays above
    /// `floor`. `best` is the score to beat (infinite: take the first valid
    /// place). Leaves `v` at the best place; returns its score.
    #[allow(clippy::too_many_arguments)]
    fn pattern_search(
        &mut self,
        v: u32,
        set: &[[u32; 4]],
        ring: &[u32],
        steps: [f64; 4],
        l: f64,
        floor: f64,
        mut best: (f64, f64),
    ) -> (f64, f64) {
        let dirs = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        let mut x_best = self.p(v);
        for step in steps {
            let mut improved = true;
            let mut iters = 0;
            while improved && iters < 6 {
                improved = false;
                iters += 1;
                for dir in dirs {
                    let x = x_best + dir * (step * l);
                    self.pts[v as usize] = x;
                    let (w, sc, q) = self.judge(set, ring);
                    // mean_ratio ≤ 0 for a tet that is not exactly positive,
                    // so q > floor ≥ 0 keeps every tet positive.
                    let start = best.0 == f64::INFINITY;
                    if (start || better((w, sc), best)) && q > floor && q > 0.0 {
                        best = (w, sc);
                        x_best = x;
                        improved = true;
                    }
                }
            }
        }
        self.pts[v as usize] = x_best;
        best
    }

    /// Split the bipyramid of `t1` and `t2` (sharing face `k` of `t1`) at a
    /// new interior point, placed by pattern search.
    fn insert(&mut self, t1: u32, k: usize, t2: u32) -> bool {
        let tv = self.tets[t1 as usize];
        let [a, b, c] = TET_FACES[k].map(|j| tv[j]);
        let d = tv[OPP[k]];
        let Some(&e) = self.tets[t2 as usize]
            .iter()
            .find(|&&x| x != a && x != b && x != c)
        else {
            return false;
        };
        let old_set = [tv, self.tets[t2 as usize]];
        let (w0, s0, q0) = self.judge(&old_set, &[t1, t2]);
        // Outer faces oriented into the bipyramid: (a,b,c) faces d, so
        // t1's side faces with d replaced by the new point, and t2's.
        let np = self.pts.len() as u32;
        let mut new = Vec::with_capacity(6);
        for t in old_set {
            let apex_k = if t == tv { d } else { e };
            for fc in TET_FACES {
                let f = fc.map(|j| t[j]);
                if !f.contains(&apex_k) {
                    continue;
                }
                // The side face keeps its corners; the new point takes the
                // place of the base corner opposite it, which keeps the tet
                // positive while the point is on the inner side of the face.
                let opp = t.iter().copied().find(|x| !f.contains(x)).unwrap();
                let mut nt = t;
                for x in nt.iter_mut() {
                    if *x == opp {
                        *x = np;
                    }
                }
                new.push(nt);
            }
        }
        let c0 = (self.p(a) + self.p(b) + self.p(c) + self.p(d) + self.p(e)) / 5.0;
        self.pts.push(c0);
        let mut l: f64 = 0.0;
        for x in [a, b, c, d, e] {
            l = l.max((self.p(x) - c0).length());
        }
        let floor = Q_FLOOR.min(q0);
        let (w, sc, q) = self.judge(&new, &[t1, t2]);
        let mut best = (w, sc);
        if !(q > 0.0 && new.iter().all(|&t| self.positive(t))) {
            best = (f64::INFINITY, f64::INFINITY);
        }
        let best =
            self.pattern_search(np, &new, &[t1, t2], [0.2, 0.08, 0.03, 0.01], l, floor, best);
        let ok = better(best, (w0, s0)) && new.iter().all(|&t| self.positive(t));
        if ok {
            let (_, _, q) = self.judge(&new, &[t1, t2]);
            if q > floor {
                self.kill(t1);
                self.kill(t2);
                for t in new {
                    self.add(t);
                }
                return true;
            }
        }
        self.pts.pop();
        false
    }
}

/// What the pass did.
#[derive(Clone, Copy, Debug, Default)]
pub struct OrthoStats {
    pub flips23: usize,
    pub flips32: usize,
    pub moves: usize,
    pub inserted: usize,
    pub edge_removals: usize,
}

/// Lower the worst non-orthogonality of faces between tets in `tets` over
/// `pts` (points below `n_fixed` never move; new interior points are
/// appended to `pts`). Keeps every tet positive and every boundary face.
pub fn repair(pts: &mut Vec<DVec3>, n_fixed: usize, tets: &mut Vec<[u32; 4]>) -> OrthoStats {
    let mut st = OrthoStats::default();
    let mut m = Mesh::new(pts, n_fixed, tets);
    // Faces every change failed on, with their two tets: skipped in later
    // passes while both tets are unchanged (ids are never reused), which
    // keeps the later passes to the faces whose surroundings changed.
    let mut hopeless: FxHashMap<[u32; 3], (u32, u32)> = FxHashMap::default();
    for _ in 0..PASSES {
        // Bad faces, worst first: (angle, tet, face index, partner).
        let mut bad: Vec<(f64, u32, usize, u32)> = Vec::new();
        for (key, s) in &m.faces {
            if s[1] == NONE {
                continue;
            }
            let t = m.tets[s[0] as usize];
            let k = (0..4)
                .find(|&k| key3(TET_FACES[k].map(|j| t[j])) == *key)
                .unwrap_or(0);
            if let Some(a) = m.face_angle(t, k, &[], &[], &[]) {
                if a > TARGET_DEG {
                    bad.push((a, s[0], k, s[1]));
                }
            }
        }
        if bad.is_empty() {
            break;
        }
        bad.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        let mut changed = 0;
        for (_, t1, k, t2) in bad {
            if !m.alive[t1 as usize] || !m.alive[t2 as usize] {
                continue;
            }
            let fkey = key3(TET_FACES[k].map(|j| m.tets[t1 as usize][j]));
            if hopeless.get(&fkey) == Some(&(t1, t2)) {
                continue;
            }
            if m.flip23(t1, k, t2) {
                st.flips23 += 1;
                changed += 1;
                continue;
            }
            let tv = m.tets[t1 as usize];
            let f = TET_FACES[k].map(|j| tv[j]);
            if (0..3).any(|i| m.flip32(f[i], f[(i + 1) % 3])) {
                st.flips32 += 1;
                changed += 1;
                continue;
            }
            let d0 = tv[OPP[k]];
            let e0 = m.tets[t2 as usize]
                .iter()
                .copied()
                .find(|x| !f.contains(x))
                .unwrap_or(d0);
            let edges = [
                (f[0], f[1]),
                (f[1], f[2]),
                (f[2], f[0]),
                (d0, f[0]),
                (d0, f[1]),
                (d0, f[2]),
                (e0, f[0]),
                (e0, f[1]),
                (e0, f[2]),
            ];
            if edges.iter().any(|&(a, b)| m.remove_edge(a, b)) {
                st.edge_removals += 1;
                changed += 1;
                continue;
            }
            let d = tv[OPP[k]];
            let e = m.tets[t2 as usize]
                .iter()
                .copied()
                .find(|x| !f.contains(x))
                .unwrap_or(d);
            let mut moved = false;
            for v in [d, e, f[0], f[1], f[2]] {
                if m.smooth(v) {
                    moved = true;
                }
            }
            if moved {
                st.moves += 1;
                changed += 1;
                continue;
            }
            if m.insert(t1, k, t2) {
                st.inserted += 1;
                changed += 1;
            } else {
                hopeless.insert(fkey, (t1, t2));
            }
        }
        if changed == 0 {
            break;
        }
    }
    let out: Vec<[u32; 4]> = m
        .tets
        .iter()
        .zip(&m.alive)
        .filter(|(_, &a)| a)
        .map(|(t, _)| *t)
        .collect();
    *tets = out;
    st
}
