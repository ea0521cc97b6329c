//! The Delaunay tetrahedralization of the cavity's own points, the fill's
//! resort when the advance ends stuck. Bowyer–Watson insertion in Morton
//! order inside a far enclosing tetrahedron: each point deletes the tets
//! whose circumsphere holds it strictly (exact `insphere`) and joins the
//! hole's faces to itself. With strict conflicts the hole is star-shaped
//! from the point even among cospherical points (a point in a face's plane
//! is inside the face's circumcircle for both tets of the face or for
//! neither), so every new tet is positive without perturbation.
//!
//! A cavity is mostly Delaunay already: its gap is slim and its spacings
//! matched, so nearly every boundary triangle is a face of this
//! tetrahedralization. The ones that are not are recovered by edge
//! removal (`recover`); the tets inside the boundary are then found by a
//! flood from the boundary faces' inner sides.

use crate::geom::predicates::{insphere, orient3d};
use glam::DVec3;
use rustc_hash::FxHashMap;

/// No tet (the far side of the enclosing tetrahedron).
pub(crate) const NONE: u32 = u32::MAX;

/// A tetrahedralization with neighbours: `nbr[t][i]` is the tet across the
/// face of `tets[t]` opposite its vertex `i`. Tets are positive
/// (`orient3d > 0`); `dead` ones are free slots.
pub(crate) struct Delaunay {
    pub pts: Vec<DVec3>,
    pub tets: Vec<[u32; 4]>,
    pub nbr: Vec<[u32; 4]>,
    pub dead: Vec<bool>,
    free: Vec<u32>,
    /// Points before the four far corners (`pts.len() - 4`).
    pub n_input: usize,
    /// A live tet near the last insertion (where walks start).
    last: u32,
    /// Each point's place in (x, y, z) order: its symbolic weight.
    rank: Vec<u32>,
    /// A tet at each point, maybe stale (checked where used).
    pub vt: Vec<u32>,
    /// Per-tet mark of the current insertion (`epoch`).
    mark: Vec<u32>,
    epoch: u32,
    rng: u64,
}

/// Why a point could not be inserted.
#[derive(Debug, thiserror::Error)]
pub(crate) enum InsertError {
    /// The point is equal to an existing one.
    #[error("a cavity point coincides with point {0}")]
    Duplicate(u32),
    /// The walk left the enclosing tetrahedron (a NaN coordinate), or a
    /// degenerate tie would have left a point out.
    #[error("a point fell outside the enclosing tetrahedron or out of the tetrahedralization")]
    Outside,
}

impl Delaunay {
    /// The Delaunay tetrahedralization of `points` (in Morton order), with
    /// the far corners at ids `points.len()..points.len() + 4`.
    pub(crate) fn new(points: &[DVec3]) -> Result<Self, InsertError> {
        let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
        for p in points {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if points.is_empty() || !(lo.is_finite() && hi.is_finite()) {
            return Err(InsertError::Outside);
        }
        let c = (lo + hi) * 0.5;
        let r = (hi - lo).length().max(f64::MIN_POSITIVE) * 1.0e4;
        // A regular tetrahedron of circumradius `r` round the box.
        let s = r / 3f64.sqrt();
        let far = [
            c + DVec3::new(s, s, s),
            c + DVec3::new(s, -s, -s),
            c + DVec3::new(-s, s, -s),
            c + DVec3::new(-s, -s, s),
        ];
        let n = points.len() as u32;
        let mut pts = points.to_vec();
        pts.extend_from_slice(&far);
        let mut t0 = [n, n + 1, n + 2, n + 3];
        if orient3d(far[0], far[1], far[2], far[3]) < 0.0 {
            t0.swap(0, 1);
        }
        let mut d = Delaunay {
            pts,
            tets: vec![t0],
            nbr: vec![[NONE; 4]],
            dead: vec![false],
            free: Vec::new(),
            n_input: points.len(),
            last: 0,
            vt: vec![NONE; points.len() + 4],
            rank: lex_rank(points),
            mark: vec![0],
            epoch: 0,
            rng: 0x9e37_79b9_7f4a_7c15,
        };
        for x in t0 {
            d.vt[x as usize] = 0;
        }
        for i in morton_order(points, lo, hi) {
            d.insert(i)?;
        }
        Ok(d)
    }

    fn next_rand(&mut self) -> u64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        self.rng
    }

    pub(crate) fn orient(&self, v: [u32; 4]) -> f64 {
        let p = v.map(|i| self.pts[i as usize]);
        orient3d(p[0], p[1], p[2], p[3])
    }

    /// A live tet that holds `p` in its closure: a visibility walk with a
    /// random first face (so degenerate cases cannot cycle).
    fn locate(&mut self, p: u32) -> Result<u32, InsertError> {
        let mut t = self.last;
        if self.dead[t as usize] {
            t = (0..self.tets.len() as u32)
                .find(|&i| !self.dead[i as usize])
                .unwrap_or(0);
        }
        let mut steps = 0usize;
        'walk: loop {
            steps += 1;
            if steps > 4 * self.tets.len() + 64 {
                return Err(InsertError::Outside);
            }
            let start = (self.next_rand() % 4) as usize;
            for k in 0..4 {
                let i = (start + k) % 4;
                let mut q = self.tets[t as usize];
                q[i] = p;
                if self.orient(q) < 0.0 {
                    let n = self.nbr[t as usize][i];
                    if n == NONE {
                        return Err(InsertError::Outside);
                    }
                    t = n;
                    continue 'walk;
                }
            }
            return Ok(t);
        }
    }

    /// Point `p` is strictly inside the circumsphere of tet `t`; a tie
    /// (cospherical) is broken by symbolic weights, the lowest point in
    /// (x, y, z) order the heaviest (see the module comment).
    fn in_conflict(&self, t: u32, p: u32) -> bool {
        let ids = {
            let v = self.tets[t as usize];
            [v[0], v[1], v[2], v[3], p]
        };
        let q = ids.map(|i| self.pts[i as usize]);
        let s = insphere(q[0], q[1], q[2], q[3], q[4]);
        if s != 0.0 {
            return s > 0.0;
        }
        // The lifted determinant with weight w_i on point i gains
        // sum_i (-1)^i w_i orient3d(the other four): with w_i infinitesimal
        // and ordered by rank, the heaviest term with a non-zero orientation
        // decides.
        let mut order = [0usize, 1, 2, 3, 4];
        order.sort_unstable_by_key(|&i| self.rank[ids[i] as usize]);
        for i in order {
            let mut o = [DVec3::ZERO; 4];
            let mut m = 0;
            for (j, &x) in q.iter().enumerate() {
                if j != i {
                    o[m] = x;
                    m += 1;
                }
            }
            let v = orient3d(o[0], o[1], o[2], o[3]);
            if v != 0.0 {
                return if i % 2 == 0 { v > 0.0 } else { v < 0.0 };
            }
        }
        false
    }

    /// A new live tet `v` (no neighbours yet), in a free slot if any.
    pub(crate) fn add_tet(&mut self, v: [u32; 4]) -> u32 {
        let t = self.new_slot(v);
        for x in v {
            self.vt[x as usize] = t;
        }
        t
    }

    /// Give the slots of dead tets back.
    pub(crate) fn release(&mut self, dead: &[u32]) {
        self.free.extend_from_slice(dead);
    }

    fn new_slot(&mut self, v: [u32; 4]) -> u32 {
        if let Some(t) = self.free.pop() {
            self.tets[t as usize] = v;
            self.nbr[t as usize] = [NONE; 4];
            self.dead[t as usize] = false;
            t
        } else {
            self.tets.push(v);
            self.nbr.push([NONE; 4]);
            self.dead.push(false);
            self.mark.push(0);
            (self.tets.len() - 1) as u32
        }
    }

    /// Insert point `p` (Bowyer–Watson, strict conflicts).
    fn insert(&mut self, p: u32) -> Result<(), InsertError> {
        let t = self.locate(p)?;
        let pp = self.pts[p as usize];
        if let Some(&v) = self.tets[t as usize]
            .iter()
            .find(|&&v| self.pts[v as usize] == pp)
        {
            return Err(InsertError::Duplicate(v));
        }
        let (region, faces) = self.conflict_region(t, p)?;
        if !self.corners_on_boundary(&region, &faces) {
            for &c in &region {
                self.mark[c as usize] = 0;
            }
            return Err(InsertError::Outside);
        }
        self.star_from(p, &region, &faces);
        self.release(&region);
        Ok(())
    }

    /// The tets whose circumsphere holds `p`, grown from `t`, marked with a
    /// new epoch, and the region's boundary faces as (tet, face). A face the
    /// point does not see strictly (a degenerate tie) takes the tet beyond
    /// it into the region too; such a face on the hull means `p` is outside.
    fn conflict_region(&mut self, t: u32, p: u32) -> Result<ConflictRegion, InsertError> {
        self.epoch += 1;
        let epoch = self.epoch;
        let mut region = vec![t];
        self.mark[t as usize] = epoch;
        let mut faces: Vec<(u32, usize)>;
        let mut k = 0;
        loop {
            while k < region.len() {
                let c = region[k];
                k += 1;
                for i in 0..4 {
                    let n = self.nbr[c as usize][i];
                    if n != NONE && self.mark[n as usize] != epoch && self.in_conflict(n, p) {
                        self.mark[n as usize] = epoch;
                        region.push(n);
                    }
                }
            }
            faces = Vec::new();
            let mut grew = false;
            for ci in 0..region.len() {
                let c = region[ci];
                for i in 0..4 {
                    let n = self.nbr[c as usize][i];
                    if n != NONE && self.mark[n as usize] == epoch {
                        continue;
                    }
                    let mut v = self.tets[c as usize];
                    v[i] = p;
                    if self.orient(v) <= 0.0 {
                        if n == NONE {
                            return Err(InsertError::Outside);
                        }
                        self.mark[n as usize] = epoch;
                        region.push(n);
                        grew = true;
                    } else {
                        faces.push((c, i));
                    }
                }
            }
            if !grew {
                return Ok((region, faces));
            }
        }
    }

    /// Whether every corner of the region's tets lies on one of its
    /// boundary `faces` (a corner inside would be lost by the star).
    fn corners_on_boundary(&self, region: &[u32], faces: &[(u32, usize)]) -> bool {
        let mut on: FxHashMap<u32, bool> = FxHashMap::default();
        for &c in region {
            for x in self.tets[c as usize] {
                on.entry(x).or_insert(false);
            }
        }
        for &(c, i) in faces {
            for (j, x) in self.tets[c as usize].iter().enumerate() {
                if j != i {
                    on.insert(*x, true);
                }
            }
        }
        !on.values().any(|&b| !b)
    }

    /// Replaces the conflict `region` by the star of `p` over its boundary
    /// `faces`: one new tet per face, linked to the tet beyond the face and
    /// to each other. The region's tets are marked dead, not yet released.
    fn star_from(&mut self, p: u32, region: &[u32], faces: &[(u32, usize)]) {
        // A neighbour tested as not in conflict may be reached again from
        // another region tet: that is another of its faces, kept as is.
        let mut edge_of: FxHashMap<(u32, u32), (u32, usize)> = FxHashMap::default();
        let mut made = Vec::with_capacity(faces.len());
        for &(c, i) in faces {
            let mut v = self.tets[c as usize];
            v[i] = p;
            let outer = self.nbr[c as usize][i];
            made.push((v, outer, c));
        }
        // The region's slots are freed only after: a new tet in one of
        // them would be mistaken for it when the outer pointers are moved.
        for &c in region {
            self.dead[c as usize] = true;
        }
        for (v, outer, old) in made {
            let nt = self.add_tet(v);
            let i = v.iter().position(|&x| x == p).unwrap_or(0);
            self.nbr[nt as usize][i] = outer;
            if outer != NONE {
                if let Some(s) = self.nbr[outer as usize].iter().position(|&x| x == old) {
                    self.nbr[outer as usize][s] = nt;
                }
            }
            for j in 0..4 {
                if j == i {
                    continue;
                }
                // Face opposite `j` holds `p` and the two corners other than v[j].
                let mut e = [0u32; 2];
                let mut m = 0;
                for (l, &x) in v.iter().enumerate() {
                    if l != i && l != j {
                        e[m] = x;
                        m += 1;
                    }
                }
                let key = (e[0].min(e[1]), e[0].max(e[1]));
                if let Some((ot, oj)) = edge_of.remove(&key) {
                    self.nbr[nt as usize][j] = ot;
                    self.nbr[ot as usize][oj] = nt;
                } else {
                    edge_of.insert(key, (nt, j));
                }
            }
            self.last = nt;
        }
    }

    /// The live tets (far corners included).
    pub(crate) fn live(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.tets.len() as u32).filter(|&t| !self.dead[t as usize])
    }

    /// Sorted face -> (tet, local face) for every live tet.
    pub(crate) fn face_map(&self) -> FxHashMap<[u32; 3], (u32, usize)> {
        let mut m = FxHashMap::default();
        m.reserve(self.tets.len() * 2);
        for t in self.live() {
            let v = self.tets[t as usize];
            for i in 0..4 {
                m.entry(face_of(v, i)).or_insert((t, i));
            }
        }
        m
    }
}

/// The face of tet `v` opposite its corner `i`, its corners sorted.
pub(crate) fn face_of(v: [u32; 4], i: usize) -> [u32; 3] {
    super::check::sorted3([v[(i + 1) % 4], v[(i + 2) % 4], v[(i + 3) % 4]])
}

/// Each point's rank in (x, y, z) order; the far corners come last.
fn lex_rank(points: &[DVec3]) -> Vec<u32> {
    let mut ids: Vec<u32> = (0..points.len() as u32).collect();
    ids.sort_unstable_by(|&a, &b| {
        let (p, q) = (points[a as usize], points[b as usize]);
        (p.x, p.y, p.z)
            .partial_cmp(&(q.x, q.y, q.z))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut rank = vec![0u32; points.len() + 4];
    for (r, &i) in ids.iter().enumerate() {
        rank[i as usize] = r as u32;
    }
    for (k, r) in rank.iter_mut().skip(points.len()).enumerate() {
        *r = (points.len() + k) as u32;
    }
    rank
}

/// Point ids in Morton order of their box-scaled coordinates.
fn morton_order(points: &[DVec3], lo: DVec3, hi: DVec3) -> Vec<u32> {
    use crate::octree::morton::encode;
    let ext = (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
    let scale = ((1u32 << 20) - 1) as f64;
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let q = ((*p - lo) / ext * scale).clamp(DVec3::ZERO, DVec3::splat(scale));
            (encode([q.x as u32, q.y as u32, q.z as u32]), i as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// A conflict region's tets, and its boundary faces as (tet, face).
type ConflictRegion = (Vec<u32>, Vec<(u32, usize)>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_points_give_a_delaunay_tetrahedralization() {
        let mut s = 12345u64;
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 1_000_000) as f64 / 1.0e6
        };
        let pts: Vec<DVec3> = (0..2000).map(|_| DVec3::new(r(), r(), r())).collect();
        let d = Delaunay::new(&pts).unwrap();
        let live: Vec<u32> = d.live().collect();
        // Positive, neighbours mutual, empty circumspheres (checked on a sample).
        for &t in &live {
            assert!(d.orient(d.tets[t as usize]) > 0.0);
            for i in 0..4 {
                let n = d.nbr[t as usize][i];
                if n != NONE {
                    assert!(d.nbr[n as usize].contains(&t));
                }
            }
        }
        for &t in live.iter().step_by(37) {
            for q in 0..pts.len() as u32 {
                assert!(!d.in_conflict(t, q), "tet {t} holds point {q}");
            }
        }
        // The points' convex hull, here nearly the unit cube, is tiled.
        let n = pts.len() as u32;
        let vol: f64 = live
            .iter()
            .map(|&t| d.tets[t as usize])
            .filter(|v| v.iter().all(|&x| x < n))
            .map(|v| d.orient(v) / 6.0)
            .sum();
        assert!(vol > 0.95 && vol < 1.0, "hull volume {vol}");
    }

    #[test]
    fn the_grid_points_of_a_cube_fill_it() {
        // Cospherical and coplanar points everywhere: a 4x4x4 lattice.
        let mut pts = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    pts.push(DVec3::new(i as f64, j as f64, k as f64));
                }
            }
        }
        let d = Delaunay::new(&pts).unwrap();
        let n = pts.len() as u32;
        let vol: f64 = d
            .live()
            .map(|t| d.tets[t as usize])
            .filter(|v| v.iter().all(|&x| x < n))
            .map(|v| d.orient(v) / 6.0)
            .sum();
        assert!((vol - 27.0).abs() < 1e-9, "volume {vol}");
        // Every lattice square is split through its lowest corner, as the
        // cavity's octant faces are (`cavity::polygon`).
        let faces = d.face_map();
        let id = |i: usize, j: usize, k: usize| (i * 16 + j * 4 + k) as u32;
        for i in 0..3 {
            for j in 0..3 {
                let (a, b, c, e) = (
                    id(i, j, 0),
                    id(i + 1, j, 0),
                    id(i + 1, j + 1, 0),
                    id(i, j + 1, 0),
                );
                let mut f1 = [a, b, c];
                let mut f2 = [a, c, e];
                f1.sort_unstable();
                f2.sort_unstable();
                assert!(
                    faces.contains_key(&f1) && faces.contains_key(&f2),
                    "square {i} {j}"
                );
            }
        }
    }
}
