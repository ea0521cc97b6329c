//! Boundary recovery in the Delaunay resort: a boundary triangle that is
//! not a face of the tetrahedralization is made one by edge removals. An
//! edge that blocks it (its open segment meets the open triangle, or
//! crosses one of the triangle's missing edges) is removed by replacing
//! the ring of tets round it with the tets from its two ends over a
//! triangulation of the ring polygon (Shewchuk's edge removal; a ring of
//! three is the 3-2 flip, four round a flat quad the 4-4 flip). The ring's
//! triangulation is the one of best worst quality, by dynamic programming
//! over the polygon, among those whose new edges block neither the
//! triangle nor a boundary triangle at the ring's points, so each removal
//! takes one blocking edge away and adds none. Boundary edges are never
//! removed, so a triangle once recovered stays. Where a ring has no valid
//! triangulation (a ring point near the plane of a flat quad makes it
//! non-convex seen from the edge), an edge from the edge's ends to a ring
//! point is removed first, the same way and two levels deep (the n-m
//! flips of the ring's link), which takes that point out of the ring.
//! Exact tests whose answer follows from shared point ids (a segment
//! from a triangle's corner) are decided by the ids, the rest behind a
//! box test.
//!
//! When no blocking edge is left and its three edges are present, the
//! triangle is a face: the tets it cuts would have an edge through it. The
//! cospherical octant quads of a cavity (the Delaunay choice of diagonal is
//! a tie) are the common case; a triangle whose blocking edges all refuse
//! removal stays missing, and the caller falls back.

use super::check::{projection_axis, sorted3};
use super::delaunay::{face_of, Delaunay, NONE};
use super::quality::mean_ratio;
use crate::geom::predicates::{orient2d_dropped, orient3d, sign};
use glam::DVec3;
use rustc_hash::{FxHashMap, FxHashSet};

/// Removals tried per missing triangle before it is given up.
const MAX_REMOVALS: usize = 64;
/// Largest ring an edge removal triangulates.
const MAX_RING: usize = 16;
/// Levels of the ring's link an edge removal may flip first.
const REMOVAL_DEPTH: u32 = 2;
/// Edge removals tried for one triangle in one pass, deep ones included.
const TRIANGLE_BUDGET: usize = 400;

fn key2(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// The open segment `pq` meets the open triangle `abc` (exact).
fn segment_blocks(p: DVec3, q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> bool {
    let sp = sign(orient3d(a, b, c, p));
    let sq = sign(orient3d(a, b, c, q));
    if sp * sq > 0 || (sp == 0) != (sq == 0) {
        return false;
    }
    if sp != 0 {
        // Opposite sides: the crossing point is inside the open triangle.
        let s1 = sign(orient3d(p, q, a, b));
        let s2 = sign(orient3d(p, q, b, c));
        let s3 = sign(orient3d(p, q, c, a));
        return s1 != 0 && s1 == s2 && s2 == s3;
    }
    // Coplanar: not separated by an edge line of the triangle nor by the
    // segment's line.
    let Some(d) = projection_axis(a, b, c) else {
        return false;
    };
    let s = sign(orient2d_dropped(a, b, c, d));
    for (x, y) in [(a, b), (b, c), (c, a)] {
        if sign(orient2d_dropped(x, y, p, d)) * s <= 0
            && sign(orient2d_dropped(x, y, q, d)) * s <= 0
        {
            return false;
        }
    }
    let o = [a, b, c].map(|x| sign(orient2d_dropped(p, q, x, d)));
    !(o.iter().all(|&x| x >= 0) || o.iter().all(|&x| x <= 0))
}

/// The open segments `pq` and `ac` cross at one point (coplanar, exact).
fn segments_cross(p: DVec3, q: DVec3, a: DVec3, c: DVec3) -> bool {
    if orient3d(p, q, a, c) != 0.0 {
        return false;
    }
    // Any axis whose projection keeps both segments non-degenerate.
    for d in 0..3 {
        let o1 = sign(orient2d_dropped(p, q, a, d));
        let o2 = sign(orient2d_dropped(p, q, c, d));
        let o3 = sign(orient2d_dropped(a, c, p, d));
        let o4 = sign(orient2d_dropped(a, c, q, d));
        if o1 == 0 && o2 == 0 && o3 == 0 && o4 == 0 {
            continue; // collinear in this view
        }
        return o1 * o2 < 0 && o3 * o4 < 0;
    }
    false
}

/// What keeps a boundary triangle from being a face.
struct Blocking {
    /// Edges through it or across its missing edges, each with a tet of it.
    edges: Vec<(u32, u32, u32)>,
    /// Its edges that are not edges of the tetrahedralization.
    missing: Vec<(u32, u32)>,
    /// Faces (tet, local face) a missing edge pierces.
    pierced: Vec<(u32, usize)>,
}

/// Boundary triangles with their lookups.
struct Constraints<'a> {
    boundary: &'a [[u32; 3]],
    faces: FxHashSet<[u32; 3]>,
    edges: FxHashSet<(u32, u32)>,
    /// Boundary triangles at each point.
    at: FxHashMap<u32, Vec<u32>>,
}

impl<'a> Constraints<'a> {
    fn new(boundary: &'a [[u32; 3]]) -> Self {
        let mut edges = FxHashSet::default();
        let mut at: FxHashMap<u32, Vec<u32>> = FxHashMap::default();
        for (i, b) in boundary.iter().enumerate() {
            for k in 0..3 {
                edges.insert(key2(b[k], b[(k + 1) % 3]));
                at.entry(b[k]).or_default().push(i as u32);
            }
        }
        Constraints {
            boundary,
            faces: boundary.iter().map(|&b| sorted3(b)).collect(),
            edges,
            at,
        }
    }
}

impl Delaunay {
    fn pt(&self, i: u32) -> DVec3 {
        self.pts[i as usize]
    }

    /// `segment_blocks` for the segment between points `s` and the
    /// triangle on points `t`, its common cases decided by the ids first:
    /// the segment is an edge of the triangle, or leaves it from a corner
    /// off its plane (no exact zero worked out), or the boxes are apart.
    fn seg_blocks(&self, s: [u32; 2], t: [u32; 3]) -> bool {
        let shared = s.iter().filter(|x| t.contains(x)).count();
        if shared == 2 {
            return false;
        }
        let [a, b, c] = t.map(|i| self.pt(i));
        let (p, q) = (self.pt(s[0]), self.pt(s[1]));
        let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
        if p.max(q).cmplt(lo).any() || p.min(q).cmpgt(hi).any() {
            return false;
        }
        if shared == 1 {
            let far = if t.contains(&s[0]) { q } else { p };
            if orient3d(a, b, c, far) != 0.0 {
                return false;
            }
        }
        segment_blocks(p, q, a, b, c)
    }

    /// Live tets with corner `v`, by a walk over the faces at `v` from any
    /// one of them (`start`).
    pub(crate) fn star(&self, v: u32, start: u32) -> Vec<u32> {
        let mut out = vec![start];
        let mut seen = FxHashSet::default();
        seen.insert(start);
        let mut k = 0;
        while k < out.len() {
            let t = out[k];
            k += 1;
            let tv = self.tets[t as usize];
            for (&x, &n) in tv.iter().zip(&self.nbr[t as usize]) {
                if x != v && n != NONE && seen.insert(n) {
                    out.push(n);
                }
            }
        }
        out
    }

    /// The ring round edge `uv`: its tets and the ring points in order.
    fn edge_ring(&self, u: u32, v: u32, t0: u32) -> Option<(Vec<u32>, Vec<u32>)> {
        let others = |t: u32| -> [u32; 2] {
            let tv = self.tets[t as usize];
            let mut o = [0u32; 2];
            let mut m = 0;
            for x in tv {
                if x != u && x != v && m < 2 {
                    o[m] = x;
                    m += 1;
                }
            }
            o
        };
        let [w0, w1] = others(t0);
        let (mut tets, mut ring) = (vec![t0], vec![w0, w1]);
        let (mut t, mut prev, mut cur) = (t0, w0, w1);
        loop {
            // Cross the face (u, v, cur): the one opposite `prev`.
            let i = self.tets[t as usize].iter().position(|&x| x == prev)?;
            let n = self.nbr[t as usize][i];
            if n == NONE {
                return None;
            }
            if n == t0 {
                break;
            }
            let o = others(n);
            let next = if o[0] == cur { o[1] } else { o[0] };
            tets.push(n);
            ring.push(next);
            if tets.len() > MAX_RING {
                return None;
            }
            (t, prev, cur) = (n, cur, next);
        }
        // The last point pushed closes the ring back onto w0.
        if ring.last() == Some(&w0) {
            ring.pop();
        }
        (ring.len() == tets.len()).then_some((tets, ring))
    }

    /// Replace tets `old` by `new` covering the same region: new faces are
    /// matched to each other or to the old region's outer neighbours.
    fn replace(&mut self, old: &[u32], new: &[[u32; 4]]) {
        let old_set: FxHashSet<u32> = old.iter().copied().collect();
        let mut ext: FxHashMap<[u32; 3], u32> = FxHashMap::default();
        for &t in old {
            for i in 0..4 {
                let n = self.nbr[t as usize][i];
                if !old_set.contains(&n) {
                    ext.insert(face_of(self.tets[t as usize], i), n);
                }
            }
            self.dead[t as usize] = true;
        }
        let mut inner: FxHashMap<[u32; 3], (u32, usize)> = FxHashMap::default();
        for &v in new {
            let nt = self.add_tet(v);
            for j in 0..4 {
                let f = face_of(v, j);
                if let Some(&n) = ext.get(&f) {
                    self.nbr[nt as usize][j] = n;
                    if n != NONE {
                        let nv = self.tets[n as usize];
                        if let Some(l) = (0..4).find(|&l| face_of(nv, l) == f) {
                            self.nbr[n as usize][l] = nt;
                        }
                    }
                } else if let Some((ot, oj)) = inner.remove(&f) {
                    self.nbr[nt as usize][j] = ot;
                    self.nbr[ot as usize][oj] = nt;
                } else {
                    inner.insert(f, (nt, j));
                }
            }
        }
        debug_assert!(inner.is_empty(), "replace: unmatched inner faces");
        self.release(old);
    }

    /// Remove edge `uv` (ring in `t0`'s star) by the best triangulation of
    /// its ring whose new edges `forbidden` allows; false if none is valid.
    fn remove_edge(
        &mut self,
        u: u32,
        v: u32,
        t0: u32,
        want: &[(u32, u32)],
        forbidden: &dyn Fn(&Delaunay, u32, u32) -> bool,
    ) -> bool {
        let Some((tets, ring)) = self.edge_ring(u, v, t0) else {
            return false;
        };
        let k = ring.len();
        if k < 3 {
            return false;
        }
        // A wanted edge with both ends on the ring is forced: no diagonal
        // may cross it (tried first; then without).
        let pos = |x: u32| ring.iter().position(|&r| r == x);
        let forced: Vec<(usize, usize)> = want
            .iter()
            .filter_map(|&(x, y)| {
                let (i, j) = (pos(x)?, pos(y)?);
                let (i, j) = (i.min(j), i.max(j));
                (j >= i + 2 && !(i == 0 && j == k - 1)).then_some((i, j))
            })
            .collect();
        // Whether a diagonal is allowed, worked out when first asked.
        let memo: Vec<std::cell::Cell<Option<bool>>> = vec![std::cell::Cell::new(None); k * k];
        let allowed = |i: usize, j: usize| -> bool {
            if j <= i + 1 || (i == 0 && j == k - 1) {
                return true;
            }
            let m = &memo[i * k + j];
            let ok = m
                .get()
                .unwrap_or_else(|| !forbidden(self, ring[i], ring[j]));
            m.set(Some(ok));
            ok
        };
        for force in [true, false] {
            if !force && forced.is_empty() {
                break;
            }
            let diag_ok = |i: usize, j: usize| -> bool {
                !(force
                    && forced
                        .iter()
                        .any(|&(a, c)| (i < a && a < j && j < c) || (a < i && i < c && c < j)))
                    && allowed(i, j)
            };
            if let Some(new) = self.ring_triangulation(&ring, u, v, &diag_ok) {
                self.replace(&tets, &new);
                return true;
            }
        }
        false
    }

    /// The best triangulation of edge ring `ring` round `uv` (see
    /// `remove_edge`) as the tets over it, if any is valid: the two tets
    /// over each ring triangle must be strictly positive, the worst mean
    /// ratio is maximised.
    fn ring_triangulation(
        &self,
        ring: &[u32],
        u: u32,
        v: u32,
        diag_ok: &dyn Fn(usize, usize) -> bool,
    ) -> Option<Vec<[u32; 4]>> {
        let k = ring.len();
        let (pu, pv) = (self.pt(u), self.pt(v));
        let sigma = -sign(orient3d(pu, pv, self.pt(ring[0]), self.pt(ring[1]))) as f64;
        let tri = |i: usize, j: usize, l: usize| -> Option<(f64, [[u32; 4]; 2])> {
            let (a, b, c) = (ring[i], ring[j], ring[l]);
            let (tu, tv) = if sigma > 0.0 {
                ([a, b, c, u], [b, a, c, v])
            } else {
                ([b, a, c, u], [a, b, c, v])
            };
            let q1 = mean_ratio(
                self.pt(tu[0]),
                self.pt(tu[1]),
                self.pt(tu[2]),
                self.pt(tu[3]),
            );
            let q2 = mean_ratio(
                self.pt(tv[0]),
                self.pt(tv[1]),
                self.pt(tv[2]),
                self.pt(tv[3]),
            );
            (q1 > 0.0 && q2 > 0.0).then_some((q1.min(q2), [tu, tv]))
        };
        // best[i][j]: worst quality of the best triangulation of i..=j.
        let mut best = vec![vec![f64::NEG_INFINITY; k]; k];
        let mut pick = vec![vec![usize::MAX; k]; k];
        for i in 0..k - 1 {
            best[i][i + 1] = f64::INFINITY;
        }
        for len in 2..k {
            for i in 0..k - len {
                let j = i + len;
                for m in i + 1..j {
                    let q = best[i][m].min(best[m][j]);
                    if q <= best[i][j] {
                        continue;
                    }
                    if let Some((qt, _)) = tri(i, m, j) {
                        let q = q.min(qt);
                        if q > best[i][j] {
                            best[i][j] = q;
                            pick[i][j] = m;
                        }
                    }
                }
                // Checked last: the diagonal's test costs more than the
                // tets' (and is not needed where no tets fit).
                if best[i][j] > f64::NEG_INFINITY && !diag_ok(i, j) {
                    best[i][j] = f64::NEG_INFINITY;
                }
            }
        }
        if !(best[0][k - 1] > 0.0 && best[0][k - 1].is_finite()) {
            return None;
        }
        let mut new = Vec::with_capacity(2 * (k - 2));
        let mut stack = vec![(0usize, k - 1)];
        while let Some((i, j)) = stack.pop() {
            if j < i + 2 {
                continue;
            }
            let m = pick[i][j];
            if let Some((_, t)) = tri(i, m, j) {
                new.extend(t);
            }
            stack.push((i, m));
            stack.push((m, j));
        }
        Some(new)
    }

    /// A live tet with corner `v`.
    fn tet_at(&self, v: u32) -> Option<u32> {
        let t = self.vt[v as usize];
        (t != NONE && !self.dead[t as usize] && self.tets[t as usize].contains(&v)).then_some(t)
    }

    /// True if triangle `f` is a face of a live tet.
    fn has_face(&self, f: [u32; 3]) -> bool {
        let Some(t) = self.tet_at(f[0]) else {
            return false;
        };
        let key = sorted3(f);
        self.star(f[0], t).into_iter().any(|s| {
            let v = self.tets[s as usize];
            (0..4).any(|i| face_of(v, i) == key)
        })
    }

    /// The edges that block triangle `f` (see the module comment), each with
    /// a tet it is an edge of.
    fn blocking_edges(&self, f: [u32; 3], cons: &Constraints) -> Blocking {
        let missing: Vec<(u32, u32)> = (0..3)
            .map(|k| (f[k], f[(k + 1) % 3]))
            .filter(|&(x, y)| !self.has_edge(x, y))
            .collect();
        let blocks = |x: u32, y: u32| -> bool {
            self.seg_blocks([x, y], f)
                || missing.iter().any(|&(m0, m1)| {
                    m0 != x && m0 != y && m1 != x && m1 != y && {
                        segments_cross(self.pt(x), self.pt(y), self.pt(m0), self.pt(m1))
                    }
                })
        };
        let mut seen: FxHashSet<u32> = FxHashSet::default();
        let mut queue: Vec<u32> = Vec::new();
        for &x in &f {
            if let Some(t) = self.tet_at(x) {
                for s in self.star(x, t) {
                    if seen.insert(s) {
                        queue.push(s);
                    }
                }
            }
        }
        let mut found: FxHashMap<(u32, u32), u32> = FxHashMap::default();
        let mut pierced = Vec::new();
        let mut k = 0;
        while k < queue.len() {
            let t = queue[k];
            k += 1;
            let v = self.tets[t as usize];
            let mut any = false;
            // The edges of a face a missing edge pierces.
            for i in 0..4 {
                let fc = [v[(i + 1) % 4], v[(i + 2) % 4], v[(i + 3) % 4]];
                for &(m0, m1) in &missing {
                    if fc.contains(&m0) || fc.contains(&m1) {
                        continue;
                    }
                    if self.seg_blocks([m0, m1], fc) {
                        any = true;
                        pierced.push((t, i));
                        for l in 0..3 {
                            let e = key2(fc[l], fc[(l + 1) % 3]);
                            if !cons.edges.contains(&e) {
                                found.entry(e).or_insert(t);
                            }
                        }
                    }
                }
            }
            for i in 0..4 {
                for j in i + 1..4 {
                    let e = key2(v[i], v[j]);
                    if cons.edges.contains(&e) {
                        continue;
                    }
                    if let std::collections::hash_map::Entry::Vacant(slot) = found.entry(e) {
                        if blocks(e.0, e.1) {
                            slot.insert(t);
                            any = true;
                        }
                    } else {
                        any = true;
                    }
                }
            }
            if any {
                for &n in &self.nbr[t as usize] {
                    if n != NONE && seen.insert(n) {
                        queue.push(n);
                    }
                }
            }
        }
        Blocking {
            edges: found.into_iter().map(|((x, y), t)| (x, y, t)).collect(),
            missing,
            pierced,
        }
    }

    /// The 2-3 flip of the face opposite corner `i` of tet `t`: the two
    /// tets on it become three round the edge joining their apexes; false
    /// if one of those would not be positive or the new edge is forbidden.
    fn flip23(
        &mut self,
        t: u32,
        i: usize,
        forbidden: &dyn Fn(&Delaunay, u32, u32) -> bool,
    ) -> bool {
        let n = self.nbr[t as usize][i];
        if n == NONE || self.dead[t as usize] || self.dead[n as usize] {
            return false;
        }
        let tv = self.tets[t as usize];
        let f = face_of(tv, i);
        let s = tv[i];
        let Some(r) = self.tets[n as usize]
            .iter()
            .copied()
            .find(|x| !f.contains(x))
        else {
            return false;
        };
        if forbidden(self, s, r) {
            return false;
        }
        // The three tets round the new edge must all turn the same way:
        // the edge then passes through the face and they tile the two.
        let mut new: Vec<[u32; 4]> = (0..3).map(|k| [s, r, f[k], f[(k + 1) % 3]]).collect();
        let o: Vec<i32> = new.iter().map(|&v| sign(self.orient(v))).collect();
        if o[0] == 0 || o.iter().any(|&x| x != o[0]) {
            return false;
        }
        if o[0] < 0 {
            for v in new.iter_mut() {
                v.swap(2, 3);
            }
        }
        self.replace(&[t, n], &new);
        true
    }

    fn has_edge(&self, x: u32, y: u32) -> bool {
        self.edge_tet(x, y).is_some()
    }

    /// A live tet with edge `xy`, if the edge exists.
    fn edge_tet(&self, x: u32, y: u32) -> Option<u32> {
        let t = self.tet_at(x)?;
        self.star(x, t)
            .into_iter()
            .find(|&s| self.tets[s as usize].contains(&y))
    }

    /// Remove edge `uv` for triangle `f` as `remove_edge` does. Where its
    /// ring has no valid triangulation (a ring point makes the ring
    /// non-convex seen from the edge), first remove an edge from `u` or
    /// `v` to a ring point, which takes that point out of the ring, and
    /// try again: the n-m flips of the ring's link, `depth` levels deep,
    /// each level's new edges kept from blocking `f` and the boundary
    /// triangles at their ends. `budget` bounds the removals tried.
    #[allow(clippy::too_many_arguments)]
    fn remove_edge_deep(
        &mut self,
        u: u32,
        v: u32,
        want: &[(u32, u32)],
        cons: &Constraints,
        f: [u32; 3],
        depth: u32,
        budget: &mut usize,
    ) -> bool {
        let forbid = |d: &Delaunay, p: u32, q: u32| forbidden(d, cons, f, [u, v], p, q);
        loop {
            let Some(t0) = self.edge_tet(u, v) else {
                return true; // taken away by a removal round it
            };
            if *budget == 0 {
                return false;
            }
            *budget -= 1;
            if self.remove_edge(u, v, t0, want, &forbid) {
                return true;
            }
            if depth == 0 {
                return false;
            }
            let Some((_, ring)) = self.edge_ring(u, v, t0) else {
                return false;
            };
            let changed = ring.iter().any(|&w| {
                [(u, w), (v, w)].into_iter().any(|(a, b)| {
                    !cons.edges.contains(&key2(a, b))
                        && self.has_edge(a, b)
                        && self.remove_edge_deep(a, b, want, cons, f, depth - 1, budget)
                })
            });
            if !changed {
                return false;
            }
        }
    }
}

/// A new edge `xy` of an edge removal round `uv` may not block the
/// triangle being recovered, nor a boundary triangle at `x`, `y`, `u`, `v`.
fn forbidden(d: &Delaunay, cons: &Constraints, f: [u32; 3], uv: [u32; 2], x: u32, y: u32) -> bool {
    if d.seg_blocks([x, y], f) {
        return true;
    }
    [x, y, uv[0], uv[1]].iter().any(|z| {
        cons.at.get(z).is_some_and(|l| {
            l.iter()
                .any(|&g| d.seg_blocks([x, y], cons.boundary[g as usize]))
        })
    })
}

/// Make every boundary triangle a face (see the module comment); returns
/// the ones still missing.
pub(crate) fn recover(d: &mut Delaunay, boundary: &[[u32; 3]]) -> Vec<usize> {
    let cons = Constraints::new(boundary);
    let faces = d.face_map();
    let mut missing: Vec<usize> = (0..boundary.len())
        .filter(|&i| !faces.contains_key(&sorted3(boundary[i])))
        .collect();
    drop(faces);
    let mut left = Vec::new();
    for pass in 0..4 {
        left.clear();
        let mut progress = false;
        for &bi in &missing {
            let f = boundary[bi];
            let mut ok = d.has_face(f);
            let mut removals = 0;
            let mut budget = TRIANGLE_BUDGET;
            while !ok && removals < MAX_REMOVALS && budget > 0 {
                let Blocking {
                    edges,
                    missing: want,
                    pierced,
                } = d.blocking_edges(f, &cons);
                let mut removed = false;
                for (t, i) in pierced {
                    if d.dead[t as usize] || cons.faces.contains(&face_of(d.tets[t as usize], i)) {
                        continue;
                    }
                    let nb = face_of(d.tets[t as usize], i);
                    let forbidden =
                        |d: &Delaunay, p: u32, q: u32| forbidden(d, &cons, f, [nb[0], nb[1]], p, q);
                    if d.flip23(t, i, &forbidden) {
                        removed = true;
                        removals += 1;
                        break;
                    }
                }
                for depth in 0..=REMOVAL_DEPTH {
                    for &(x, y, _) in &edges {
                        if removed {
                            break;
                        }
                        if d.remove_edge_deep(x, y, &want, &cons, f, depth, &mut budget) {
                            removed = true;
                            removals += 1;
                        }
                    }
                }
                if !removed {
                    break;
                }
                progress = true;
                ok = d.has_face(f);
            }
            if !ok {
                left.push(bi);
            }
        }
        tracing::debug!(
            "tetra delaunay recovery pass {pass}: {} of {} still missing",
            left.len(),
            missing.len()
        );
        std::mem::swap(&mut missing, &mut left);
        if missing.is_empty() || !progress {
            break;
        }
    }
    missing
}
