//! Non-orthogonality repair, after the mean-ratio quality pass: goes after
//! the worst faces, worst first, and tries local changes that lower the
//! excess non-orthogonality of the faces they touch (sum of squared degrees
//! above a threshold) without raising the largest.
//!
//! Across a face shared by tets `abcd` and `abce` the centroids differ by
//! `(e - d) / 4`, so the face's non-orthogonality is the angle between its
//! normal and the segment joining the two apexes. A boundary face with a
//! known cell beyond it (`OuterCells`: the last prism of a layer stack, an
//! octant) is judged the same way, against the segment from that cell's
//! centre to the tet's centroid. Every change is judged on that, over all
//! faces of the tets it makes (partners outside the change included). The
//! changes, in order: a 2-3 flip of the face (of a boundary face: of the
//! tet's other faces), a 3-2 flip or an edge removal of one of the tets'
//! edges, moving an interior corner (pattern search), and as a last resort
//! inserting an interior point in the bipyramid of the two tets (2 tets → 6
//! around the new point; a boundary face's tet alone is split 1 → 4).
//! Boundary points never move and
//! boundary faces are never removed (flips remove interior faces only;
//! the bipyramid keeps its six outer faces). Every tet made is positive by
//! the exact `orient3d`, and none is allowed to fall below a mean-ratio
//! floor (or the worst of the tets it replaces, if that is lower).

use super::adjacency::{TetAdjacency, NONE};
use super::check::{sorted3 as key3, TET_FACES};
use super::flips::{self, OPP};
use super::quality::{mean_ratio, non_orthogonality_cos, non_orthogonality_deg};
use crate::geom::predicates::orient3d;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// Faces above this (degrees) are worked on.
const TARGET_DEG: f64 = 50.0;
/// Sweeps over the bad faces.
const PASSES: usize = 10;
/// Mean-ratio floor for tets made by a change.
const Q_FLOOR: f64 = 0.08;
/// checkMesh's limit (degrees): the faces still over it after the repair
/// are listed at debug level (`HEXDOM_LOG=hexdom::tetra::ortho=debug`)
/// and counted by [`non_orthogonality`].
const SEVERE_DEG: f64 = 70.0;
/// Faces above this (degrees) count in the local excess score.
const EXCESS_FROM: f64 = 55.0;
/// Required drop of the excess score (degrees squared).
const GAIN: f64 = 0.05;
/// Above this worst angle (degrees), a drop of the worst by `WORST_GAIN`
/// counts as an improvement even if the excess score rises.
const HIGH_DEG: f64 = 62.0;
const WORST_GAIN: f64 = 0.5;
/// Largest ring of tets around an edge that edge removal tries.
const MAX_RING: usize = 6;

/// `(worst, excess)` `a` improves on `b`: a lower excess score without
/// raising the worst angle (above the target), or, where the worst is high,
/// a clearly lower worst whatever the excess (the worst face is what a
/// solver feels; more faces a little over the target are the lesser harm).
fn better(a: (f64, f64), b: (f64, f64)) -> bool {
    (a.1 < b.1 - GAIN && a.0 <= b.0.max(TARGET_DEG)) || (b.0 > HIGH_DEG && a.0 < b.0 - WORST_GAIN)
}

/// Boundary faces with a known cell beyond them, by sorted corner ids:
/// the outer cell's centre and the face's normal into the cavity
/// (unnormalised).
#[derive(Clone, Debug, Default)]
pub struct OuterCells {
    map: FxHashMap<[u32; 3], (DVec3, DVec3)>,
}

impl OuterCells {
    /// From the boundary triangles (normals into the cavity) and the outer
    /// centre of each (`outer_centres` empty, or one per triangle; entries
    /// that are not finite mean no cell and are left out).
    pub fn new(points: &[DVec3], boundary: &[[u32; 3]], outer_centres: &[DVec3]) -> Self {
        let mut map = FxHashMap::default();
        for (t, o) in boundary.iter().zip(outer_centres) {
            if o.is_finite() {
                let [a, b, c] = t.map(|i| points[i as usize]);
                map.insert(key3(*t), (*o, (b - a).cross(c - a)));
            }
        }
        OuterCells { map }
    }

    /// Outer centre and inward normal of the boundary face with corners `key`
    /// (sorted), if it has an outer cell.
    pub fn get(&self, key: &[u32; 3]) -> Option<(DVec3, DVec3)> {
        self.map.get(key).copied()
    }

    /// Boundary faces with an outer cell.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether no boundary face has an outer cell.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// The faces, as `(sorted corners, outer centre, inward normal)`.
    pub fn iter(&self) -> impl Iterator<Item = ([u32; 3], DVec3, DVec3)> + '_ {
        self.map.iter().map(|(k, &(o, n))| (*k, o, n))
    }
}

/// Cosine of the non-orthogonality of a boundary face with inward normal
/// `n` between the outer cell centre `outer` and the centroid `inner` of the
/// tet on it. Signed: below 0 (past 90 degrees) when the tet's centroid is
/// behind the outer centre, as OpenFOAM counts it.
pub fn boundary_cos(n: DVec3, outer: DVec3, inner: DVec3) -> f64 {
    let d = inner - outer;
    let l = n.length() * d.length();
    if l == 0.0 {
        return -1.0;
    }
    (n.dot(d) / l).clamp(-1.0, 1.0)
}

/// Largest non-orthogonality (degrees) across faces shared by two tets and
/// across the boundary faces of `outer` (between the outer cell's centre
/// and the centroid of the tet on the face).
pub fn max_non_orthogonality(pts: &[DVec3], tets: &[[u32; 4]], outer: &OuterCells) -> f64 {
    non_orthogonality(pts, tets, outer).0
}

/// The largest non-orthogonality (degrees) of [`max_non_orthogonality`]
/// and how many of those faces are over checkMesh's limit of 70 degrees.
pub fn non_orthogonality(pts: &[DVec3], tets: &[[u32; 4]], outer: &OuterCells) -> (f64, usize) {
    let adj = TetAdjacency::new(pts.len(), tets);
    let centroid = |t: u32| adj.tet(t).iter().map(|&i| pts[i as usize]).sum::<DVec3>() / 4.0;
    let (mut worst, mut severe): (f64, usize) = (0.0, 0);
    let mut count = |deg: f64| {
        worst = worst.max(deg);
        severe += usize::from(deg > SEVERE_DEG);
    };
    for (key, [t1, t2]) in adj.faces() {
        if t2 != NONE {
            let [a, b, c] = key.map(|i| pts[i as usize]);
            count(non_orthogonality_deg(a, b, c, centroid(t1), centroid(t2)));
        }
    }
    for (key, o, n) in outer.iter() {
        if let Some([t, _]) = adj.face(&key) {
            count(boundary_cos(n, o, centroid(t)).acos().to_degrees());
        }
    }
    (worst, severe)
}

/// The tets being repaired, with their adjacency and the points they move.
struct Mesh<'a> {
    pts: &'a mut Vec<DVec3>,
    n_fixed: usize,
    adj: TetAdjacency,
    /// `cos(TARGET_DEG)`.
    cos_target: f64,
    outer: &'a OuterCells,
    /// Tets added or killed, and interior points moved, since the last
    /// rescan (`changed_tets`).
    touched: Vec<u32>,
    moved: Vec<u32>,
}

impl<'a> Mesh<'a> {
    fn new(
        pts: &'a mut Vec<DVec3>,
        n_fixed: usize,
        tets: &[[u32; 4]],
        outer: &'a OuterCells,
    ) -> Self {
        Mesh {
            outer,
            adj: TetAdjacency::new(pts.len(), tets),
            pts,
            n_fixed,
            cos_target: TARGET_DEG.to_radians().cos(),
            touched: Vec::new(),
            moved: Vec::new(),
        }
    }

    fn p(&self, i: u32) -> DVec3 {
        self.pts[i as usize]
    }

    /// Add tet `t`, logged for the rescan.
    fn add(&mut self, t: [u32; 4]) {
        let id = self.adj.add(t);
        self.touched.push(id);
    }

    /// Kill tet `id`, logged for the rescan.
    fn kill(&mut self, id: u32) {
        self.adj.kill(id);
        self.touched.push(id);
    }

    /// The tets added or killed and the alive tets round the points moved
    /// since the last call, ascending: every face whose angle may have
    /// changed is a face of one of them. Clears the logs.
    fn changed_tets(&mut self) -> Vec<u32> {
        let mut out = std::mem::take(&mut self.touched);
        for v in std::mem::take(&mut self.moved) {
            out.extend_from_slice(self.adj.around(v));
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Rate face `key` as it is now into `bad` (the faces over
    /// `TARGET_DEG`): entered with its angle, tets and face index, or
    /// removed (gone, fine, or on the boundary with no outer cell).
    fn rate_face(&self, key: [u32; 3], bad: &mut FxHashMap<[u32; 3], (f64, u32, usize, u32)>) {
        bad.remove(&key);
        let Some(s) = self.adj.face(&key) else {
            return;
        };
        if s[1] == NONE && self.outer.get(&key).is_none() {
            return;
        }
        let t = self.adj.tet(s[0]);
        let k = self.adj.face_index(s[0], &key);
        let partner = self.partner(t, k, &[], &[], &[]);
        if let Some(a) = self.face_angle(t, k, partner) {
            if a > TARGET_DEG {
                bad.insert(key, (a, s[0], k, s[1]));
            }
        }
    }

    /// What face `k` of tet `t` is judged against: another tet of `set`
    /// with that face, else an alive tet outside `removed`, else the outer
    /// cell of a boundary face (`Partner::None` on the boundary with no
    /// outer cell). `set_faces` is `set`'s faces as sorted (key, tet index)
    /// pairs. Topology only: it holds while points move.
    fn partner(
        &self,
        t: [u32; 4],
        k: usize,
        set: &[[u32; 4]],
        set_faces: &[([u32; 3], u32)],
        removed: &[u32],
    ) -> Partner {
        let fv = TET_FACES[k].map(|j| t[j]);
        let key = key3(fv);
        let apex_of = |o: &[u32; 4]| o.iter().copied().find(|x| !fv.contains(x));
        let from = set_faces.partition_point(|f| f.0 < key);
        for f in set_faces[from..].iter().take_while(|f| f.0 == key) {
            let o = &set[f.1 as usize];
            if *o != t {
                if let Some(e) = apex_of(o) {
                    return Partner::Apex(e);
                }
                break;
            }
        }
        let s = self.adj.face(&key).unwrap_or([NONE; 2]);
        for o in s {
            if o != NONE && !removed.contains(&o) && self.adj.alive(o) && self.adj.tet(o) != t {
                if let Some(e) = apex_of(&self.adj.tet(o)) {
                    return Partner::Apex(e);
                }
                break;
            }
        }
        match self.outer.get(&key) {
            Some((o, n)) => Partner::Outer(o, n),
            None => Partner::None,
        }
    }

    /// Non-orthogonality (degrees) of face `k` of tet `t` against `partner`;
    /// `None` for no partner; 0 when below `TARGET_DEG`.
    fn face_angle(&self, t: [u32; 4], k: usize, partner: Partner) -> Option<f64> {
        let cos = match partner {
            Partner::Apex(e) => {
                let [a, b, c] = TET_FACES[k].map(|j| self.p(t[j]));
                non_orthogonality_cos(a, b, c, self.p(t[OPP[k]]), self.p(e))
            }
            Partner::Outer(o, n) => {
                let centroid = t.iter().map(|&i| self.p(i)).sum::<DVec3>() / 4.0;
                boundary_cos(n, o, centroid)
            }
            Partner::None => return None,
        };
        // Below the target neither the worst angle (compared only above the
        // target, see `better`) nor the excess depends on the figure.
        if cos >= self.cos_target {
            return Some(0.0);
        }
        Some(cos.acos().to_degrees())
    }

    /// The partners of every face of `set`, which replaces the tets
    /// `removed` (see `partner`): what `judge_planned` needs, fixed while
    /// points move.
    fn plan(&self, set: &[[u32; 4]], removed: &[u32]) -> Vec<[Partner; 4]> {
        // The faces of `set`, sorted, so that a partner inside the set is
        // found by bisection rather than a scan of the set per face.
        let mut set_faces: Vec<([u32; 3], u32)> = Vec::with_capacity(4 * set.len());
        for (i, t) in set.iter().enumerate() {
            for fc in TET_FACES {
                set_faces.push((key3(fc.map(|j| t[j])), i as u32));
            }
        }
        set_faces.sort_unstable();
        set.iter()
            .map(|&t| std::array::from_fn(|k| self.partner(t, k, set, &set_faces, removed)))
            .collect()
    }

    /// Worst non-orthogonality over the faces of `set`, which replaces the
    /// tets `removed`; the excess score (sum of squared degrees above
    /// `EXCESS_FROM`); and the worst mean ratio of `set`.
    fn judge(&self, set: &[[u32; 4]], removed: &[u32]) -> (f64, f64, f64) {
        self.judge_planned(set, &self.plan(set, removed))
    }

    /// `judge` with the partners of `set`'s faces given (`plan`).
    fn judge_planned(&self, set: &[[u32; 4]], plan: &[[Partner; 4]]) -> (f64, f64, f64) {
        self.judge_until(set, plan, None)
            .unwrap_or((f64::INFINITY, f64::INFINITY, 0.0))
    }

    /// `judge_planned`, given up (`None`) as soon as the result can no
    /// longer be `better` than `bound.0` with a mean ratio above `bound.1`:
    /// the worst angle and the excess only grow and the mean ratio only
    /// falls as tets are added, so the verdict is the full judge's.
    fn judge_until(
        &self,
        set: &[[u32; 4]],
        plan: &[[Partner; 4]],
        bound: Option<((f64, f64), f64)>,
    ) -> Option<(f64, f64, f64)> {
        let mut worst: f64 = 0.0;
        let mut excess = 0.0;
        let mut q = f64::INFINITY;
        // Checked after each tet's quality and after each face, so that a
        // place that cannot win is given up at the first figure that shows it.
        let can_beat = |worst: f64, excess: f64, b: (f64, f64)| {
            (excess < b.1 - GAIN && worst <= b.0.max(TARGET_DEG))
                || (b.0 > HIGH_DEG && worst < b.0 - WORST_GAIN)
        };
        for (&t, partners) in set.iter().zip(plan) {
            q = q.min(mean_ratio(
                self.p(t[0]),
                self.p(t[1]),
                self.p(t[2]),
                self.p(t[3]),
            ));
            if let Some((_, floor)) = bound {
                if q <= floor || q <= 0.0 {
                    return None;
                }
            }
            for (k, &partner) in partners.iter().enumerate() {
                if let Some(a) = self.face_angle(t, k, partner) {
                    worst = worst.max(a);
                    excess += (a - EXCESS_FROM).max(0.0).powi(2);
                    if let Some((b, _)) = bound {
                        if !can_beat(worst, excess, b) {
                            return None;
                        }
                    }
                }
            }
            if let Some((b, _)) = bound {
                if !can_beat(worst, excess, b) {
                    return None;
                }
            }
        }
        Some((worst, excess, q))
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
        let old_set: Vec<[u32; 4]> = old.iter().map(|&i| self.adj.tet(i)).collect();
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
        match flips::flip23(self.pts, &self.adj, t1, k, t2) {
            Some(new) => self.try_replace(&[t1, t2], &new),
            None => false,
        }
    }

    /// Edge removal: replace the closed ring of 4 to `MAX_RING` tets around
    /// edge `uw` by the tets joining `u` and `w` to a triangulation of the
    /// ring's equator polygon (4-4, 5-6, 6-8 flips), the best of all such
    /// triangulations by the local angle score. Every new tet must be
    /// positive, so the new tets fill exactly the old ring.
    fn remove_edge(&mut self, u: u32, w: u32) -> bool {
        let ring: Vec<u32> = self.adj.edge_ring(u, w);
        let n = ring.len();
        if !(4..=MAX_RING).contains(&n) {
            return false;
        }
        let Some(cyc) = flips::equator(self.pts, &self.adj, u, w, &ring) else {
            return false;
        };
        let mut best: Option<(f64, f64, Vec<[u32; 4]>)> = None;
        let old_set: Vec<[u32; 4]> = ring.iter().map(|&i| self.adj.tet(i)).collect();
        let (w0, s0, q0) = self.judge(&old_set, &ring);
        let floor = Q_FLOOR.min(q0);
        for tri in flips::polygon_triangulations(n) {
            let mut new = Vec::with_capacity(2 * tri.len());
            for [i, j, k] in tri {
                let (a, b, cc) = (cyc[i], cyc[j], cyc[k]);
                new.push([a, b, cc, u]);
                new.push([a, cc, b, w]);
            }
            if !new.iter().all(|&t| self.positive(t)) {
                continue;
            }
            // Judged only as far as it can still beat the best so far.
            let bound = best.as_ref().map_or((w0, s0), |b| (b.0, b.1));
            let plan = self.plan(&new, &ring);
            let Some((w1, s1, q1)) = self.judge_until(&new, &plan, Some((bound, floor))) else {
                continue;
            };
            if q1 > floor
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
        match flips::flip32(self.pts, &self.adj, u, w) {
            Some((ring, new)) => self.try_replace(&ring, &new),
            None => false,
        }
    }

    /// Pattern search on interior point `v`: keep moves that lower the worst
    /// angle over its tets' faces.
    fn smooth(&mut self, v: u32) -> bool {
        if (v as usize) < self.n_fixed {
            return false;
        }
        let ring: Vec<u32> = self.adj.around(v).to_vec();
        if ring.is_empty() {
            return false;
        }
        let set: Vec<[u32; 4]> = ring.iter().map(|&i| self.adj.tet(i)).collect();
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
        let moved = best != (w0, s0);
        if moved {
            self.moved.push(v);
        }
        moved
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
        // The axes and the cube diagonals: a move along a diagonal is often
        // the one that helps a face without hurting its neighbours.
        let mut dirs = [DVec3::ZERO; 14];
        for k in 0..3 {
            dirs[2 * k] = DVec3::AXES[k];
            dirs[2 * k + 1] = -DVec3::AXES[k];
        }
        for (i, d) in dirs[6..].iter_mut().enumerate() {
            let s = |b: usize| if i >> b & 1 == 0 { 1.0 } else { -1.0 };
            *d = DVec3::new(s(0), s(1), s(2)) / 3f64.sqrt();
        }
        let plan = self.plan(set, ring);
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
                    // mean_ratio ≤ 0 for a tet that is not exactly positive,
                    // so q > floor ≥ 0 keeps every tet positive.
                    let start = best.0 == f64::INFINITY;
                    let bound = (!start).then_some((best, floor));
                    let Some((w, sc, q)) = self.judge_until(set, &plan, bound) else {
                        continue;
                    };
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

    /// Split the union of tets `old` (one tet, or the bipyramid of two
    /// sharing a face) at a new interior point placed by pattern search:
    /// every face of `old` not shared inside it gets a tet to the point.
    fn insert(&mut self, old: &[u32]) -> bool {
        let old_set: Vec<[u32; 4]> = old.iter().map(|&i| self.adj.tet(i)).collect();
        let (w0, s0, q0) = self.judge(&old_set, old);
        let np = self.pts.len() as u32;
        let mut new = Vec::with_capacity(6);
        let mut corners: Vec<u32> = Vec::with_capacity(5);
        for &t in &old_set {
            for (k, fc) in TET_FACES.iter().enumerate() {
                let key = key3(fc.map(|j| t[j]));
                let inner = old_set
                    .iter()
                    .any(|o| *o != t && key.iter().all(|x| o.contains(x)));
                if inner {
                    continue;
                }
                // The face keeps its corners; the new point takes the place
                // of the corner opposite it, which keeps the tet positive
                // while the point is on the inner side of the face.
                let mut nt = t;
                nt[OPP[k]] = np;
                new.push(nt);
            }
            for &v in &t {
                if !corners.contains(&v) {
                    corners.push(v);
                }
            }
        }
        // The new tets tile the union exactly when all are positive (the
        // cone over its closed boundary), but each of their faces must also
        // be shared by two: every boundary edge of the union in two faces.
        if old.len() > 2 {
            let mut edges: FxHashMap<(u32, u32), u32> = FxHashMap::default();
            for t in &new {
                let f: Vec<u32> = t.iter().copied().filter(|&x| x != np).collect();
                for (u, w) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                    *edges.entry((u.min(w), u.max(w))).or_default() += 1;
                }
            }
            if edges.values().any(|&n| n != 2) {
                return false;
            }
        }
        let centroid =
            |m: &Self, vs: &[u32]| vs.iter().map(|&x| m.p(x)).sum::<DVec3>() / vs.len() as f64;
        let c0 = centroid(self, &corners);
        // Start from the best valid one of: the centroid of all corners, of
        // the first two tets' corners, of each of those two tets (a wider
        // union need not be star-shaped from its centroid, but is from
        // places near the two tets it grew from).
        let mut starts = vec![c0];
        if old.len() > 2 {
            let mut two: Vec<u32> = old_set[0].to_vec();
            two.extend(old_set[1].iter().filter(|x| !old_set[0].contains(x)));
            starts.push(centroid(self, &two));
        }
        if old.len() > 1 {
            starts.push(centroid(self, &old_set[0]));
            starts.push(centroid(self, &old_set[1]));
        }
        self.pts.push(c0);
        let mut l: f64 = 0.0;
        for &x in &corners {
            l = l.max((self.p(x) - c0).length());
        }
        let floor = Q_FLOOR.min(q0);
        let mut best = (f64::INFINITY, f64::INFINITY);
        let mut x0 = c0;
        for x in starts {
            let Some(x) = self.kernel_point(np, &new, x, l) else {
                continue;
            };
            self.pts[np as usize] = x;
            let (w, sc, q) = self.judge(&new, old);
            if q > 0.0 && (sc, w) < (best.1, best.0) {
                best = (w, sc);
                x0 = x;
            }
        }
        self.pts[np as usize] = x0;
        let best = self.pattern_search(np, &new, old, [0.2, 0.08, 0.03, 0.01], l, floor, best);
        let ok = better(best, (w0, s0)) && new.iter().all(|&t| self.positive(t));
        if ok {
            let (_, _, q) = self.judge(&new, old);
            if q > floor {
                for &t in old {
                    self.kill(t);
                }
                for t in new {
                    self.add(t);
                }
                return true;
            }
        }
        self.pts.pop();
        false
    }

    /// A place for point `v` from which every tet of `set` (all having `v`
    /// as a corner) is positive with some room: `x` moved by cyclic
    /// projections onto the half-spaces the tets' other faces bound, keeping
    /// a margin of a few hundredths of `l` where it can. `None` if the
    /// projections do not settle (the union is not star-shaped).
    fn kernel_point(&self, v: u32, set: &[[u32; 4]], x: DVec3, l: f64) -> Option<DVec3> {
        // Each tet's orientation is linear in the place of `v`: `g · x + h`.
        let planes: Vec<(DVec3, f64)> = set
            .iter()
            .map(|t| {
                let j = t.iter().position(|&u| u == v).unwrap_or(0);
                let mut p = t.map(|u| self.p(u));
                let vol = |p: &[DVec3; 4]| (p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]);
                p[j] = DVec3::ZERO;
                let h = vol(&p);
                let mut g = DVec3::ZERO;
                for k in 0..3 {
                    p[j] = DVec3::AXES[k];
                    g[k] = vol(&p) - h;
                }
                let gl = g.length();
                (g / gl.max(f64::MIN_POSITIVE), h / gl.max(f64::MIN_POSITIVE))
            })
            .collect();
        for margin in [0.05 * l, 0.01 * l] {
            let mut x = x;
            for _ in 0..100 {
                let (d, k) = planes
                    .iter()
                    .enumerate()
                    .map(|(k, &(g, h))| (g.dot(x) + h, k))
                    .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
                if d >= margin {
                    return Some(x);
                }
                x += planes[k].0 * (1.5 * margin - d);
            }
        }
        None
    }

    /// Every change for the bad boundary face `k` of tet `t1`, in order;
    /// returns the kind of change made.
    fn fix_boundary(&mut self, t1: u32, k: usize) -> Option<Change> {
        let tv = self.adj.tet(t1);
        // 2-3 flips of the tet's other faces: the boundary face stays, on a
        // new tet with the neighbour's apex.
        for j in (0..4).filter(|&j| j != k) {
            let key = key3(TET_FACES[j].map(|i| tv[i]));
            if let Some(t2) = self.adj.partner(&key, t1) {
                if self.flip23(t1, j, t2) {
                    return Some(Change::Flip23);
                }
            }
        }
        let edges: Vec<(u32, u32)> = (0..4)
            .flat_map(|a| (a + 1..4).map(move |b| (a, b)))
            .map(|(a, b)| (tv[a], tv[b]))
            .collect();
        if edges.iter().any(|&(a, b)| self.flip32(a, b)) {
            return Some(Change::Flip32);
        }
        if edges.iter().any(|&(a, b)| self.remove_edge(a, b)) {
            return Some(Change::EdgeRemoval);
        }
        let mut moved = false;
        for v in tv {
            if self.smooth(v) {
                moved = true;
            }
        }
        if moved {
            return Some(Change::Move);
        }
        if self.insert(&[t1]) {
            return Some(Change::Insert);
        }
        for j in (0..4).filter(|&j| j != k) {
            let key = key3(TET_FACES[j].map(|i| tv[i]));
            if let Some(t2) = self.adj.partner(&key, t1) {
                if self.insert(&[t1, t2]) {
                    return Some(Change::Insert);
                }
            }
        }
        self.insert_wider(&[t1])
    }

    /// Point insertion into `set` grown by its neighbours, ring by ring, at
    /// most two rings.
    fn insert_wider(&mut self, set: &[u32]) -> Option<Change> {
        let mut grown = set.to_vec();
        for _ in 0..2 {
            grown = self.with_neighbours(&grown);
            if self.insert(&grown) {
                return Some(Change::Insert);
            }
        }
        None
    }

    /// `set` and the tets across the faces of its tets.
    fn with_neighbours(&self, set: &[u32]) -> Vec<u32> {
        let mut out = set.to_vec();
        for &t in set {
            let tv = self.adj.tet(t);
            for fc in TET_FACES {
                if let Some(o) = self.adj.partner(&key3(fc.map(|i| tv[i])), t) {
                    if !out.contains(&o) {
                        out.push(o);
                    }
                }
            }
        }
        out
    }

    /// Every change for the bad face `k` of tet `t1` shared with `t2`, in
    /// order; returns the kind of change made.
    fn fix_interior(&mut self, t1: u32, k: usize, t2: u32) -> Option<Change> {
        if self.flip23(t1, k, t2) {
            return Some(Change::Flip23);
        }
        let tv = self.adj.tet(t1);
        let f = TET_FACES[k].map(|j| tv[j]);
        if (0..3).any(|i| self.flip32(f[i], f[(i + 1) % 3])) {
            return Some(Change::Flip32);
        }
        let d = tv[OPP[k]];
        let e = self
            .adj
            .tet(t2)
            .iter()
            .copied()
            .find(|x| !f.contains(x))
            .unwrap_or(d);
        let edges = [
            (f[0], f[1]),
            (f[1], f[2]),
            (f[2], f[0]),
            (d, f[0]),
            (d, f[1]),
            (d, f[2]),
            (e, f[0]),
            (e, f[1]),
            (e, f[2]),
        ];
        if edges.iter().any(|&(a, b)| self.remove_edge(a, b)) {
            return Some(Change::EdgeRemoval);
        }
        let mut moved = false;
        for v in [d, e, f[0], f[1], f[2]] {
            if self.smooth(v) {
                moved = true;
            }
        }
        if moved {
            return Some(Change::Move);
        }
        if self.insert(&[t1, t2]) {
            return Some(Change::Insert);
        }
        self.insert_wider(&[t1, t2])
    }
}

/// What a face is judged against (`Mesh::partner`): the far apex of the
/// tet across it, the outer cell beyond a boundary face (centre, inward
/// normal), or nothing.
#[derive(Clone, Copy)]
enum Partner {
    Apex(u32),
    Outer(DVec3, DVec3),
    None,
}

/// The kinds of change the pass makes.
enum Change {
    Flip23,
    Flip32,
    EdgeRemoval,
    Move,
    Insert,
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
/// `pts`, and of the boundary faces in `outer` against their outer cells
/// (points below `n_fixed` never move; new interior points are appended to
/// `pts`). Keeps every tet positive and every boundary face.
pub fn repair(
    pts: &mut Vec<DVec3>,
    n_fixed: usize,
    tets: &mut Vec<[u32; 4]>,
    outer: &OuterCells,
) -> OrthoStats {
    let mut st = OrthoStats::default();
    let mut m = Mesh::new(pts, n_fixed, tets, outer);
    // Faces every change failed on, with their two tets: skipped in later
    // passes while both tets are unchanged (ids are never reused), which
    // keeps the later passes to the faces whose surroundings changed.
    let mut hopeless: FxHashMap<[u32; 3], (u32, u32)> = FxHashMap::default();
    // Bad faces by key: (angle, tet, face index, partner or NONE for a
    // boundary face with an outer cell). Scanned in full once, then kept
    // up to date where a pass changed something (`Mesh::changed_tets`).
    let mut bad_map: FxHashMap<[u32; 3], (f64, u32, usize, u32)> = FxHashMap::default();
    let keys: Vec<[u32; 3]> = m.adj.faces().map(|(k, _)| *k).collect();
    for key in keys {
        m.rate_face(key, &mut bad_map);
    }
    passes(&mut m, &mut bad_map, &mut hopeless, &mut st);
    let mut left: Vec<_> = bad_map.iter().filter(|(_, b)| b.0 > SEVERE_DEG).collect();
    left.sort_unstable_by_key(|(k, _)| **k);
    for (key, b) in left {
        let at = key.iter().map(|&i| m.p(i)).sum::<DVec3>() / 3.0;
        tracing::debug!(
            "ortho: face over {SEVERE_DEG} deg left at {at} ({:.2} deg, {})",
            b.0,
            if b.3 == NONE { "boundary" } else { "interior" }
        );
    }
    *tets = m.adj.into_alive();
    st
}

/// Up to `PASSES` sweeps over the faces of `bad` (worst first), each face
/// given every change in order (`fix_boundary`, `fix_interior`), `bad`
/// rescanned after each sweep where it changed something.
fn passes(
    m: &mut Mesh,
    bad_map: &mut FxHashMap<[u32; 3], (f64, u32, usize, u32)>,
    hopeless: &mut FxHashMap<[u32; 3], (u32, u32)>,
    st: &mut OrthoStats,
) {
    for pass in 0..PASSES {
        let mut bad: Vec<(f64, u32, usize, u32)> = bad_map.values().copied().collect();
        tracing::debug!(
            "ortho pass {pass}: {} faces over {TARGET_DEG} deg, the worst {:.2} deg",
            bad.len(),
            bad.iter().map(|b| b.0).fold(0.0, f64::max)
        );
        if bad.is_empty() {
            break;
        }
        bad.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let mut changed = 0;
        for (_, t1, k, t2) in bad {
            if !m.adj.alive(t1) || (t2 != NONE && !m.adj.alive(t2)) {
                continue;
            }
            let fkey = key3(TET_FACES[k].map(|j| m.adj.tet(t1)[j]));
            if hopeless.get(&fkey) == Some(&(t1, t2)) {
                continue;
            }
            let change = if t2 == NONE {
                m.fix_boundary(t1, k)
            } else {
                m.fix_interior(t1, k, t2)
            };
            match change {
                Some(Change::Flip23) => st.flips23 += 1,
                Some(Change::Flip32) => st.flips32 += 1,
                Some(Change::EdgeRemoval) => st.edge_removals += 1,
                Some(Change::Move) => st.moves += 1,
                Some(Change::Insert) => st.inserted += 1,
                None => {
                    hopeless.insert(fkey, (t1, t2));
                    continue;
                }
            }
            changed += 1;
        }
        let mut keys: Vec<[u32; 3]> = Vec::new();
        for t in m.changed_tets() {
            let tv = m.adj.tet(t);
            keys.extend(TET_FACES.iter().map(|fc| key3(fc.map(|j| tv[j]))));
        }
        keys.sort_unstable();
        keys.dedup();
        for key in keys {
            m.rate_face(key, bad_map);
        }
        if changed == 0 {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A jittered 5×5×5 lattice, each cube split into the six tets round
    /// its main diagonal, all positive; interior points moved by up to
    /// `jitter` of the spacing (a fixed pseudo-random sequence).
    fn lattice(jitter: f64) -> (Vec<DVec3>, Vec<[u32; 4]>) {
        let n = 5usize;
        let id = |i: usize, j: usize, k: usize| (i + n * (j + n * k)) as u32;
        let mut u = crate::geom::pseudo_random::uniform(0x2545_f491_4f6c_dd1d);
        let mut rnd = move || u() - 0.5;
        let mut pts = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let inner = [i, j, k].iter().all(|&c| c > 0 && c < n - 1);
                    let mut p = DVec3::new(i as f64, j as f64, k as f64);
                    if inner {
                        p += DVec3::new(rnd(), rnd(), rnd()) * (2.0 * jitter);
                    }
                    pts.push(p);
                }
            }
        }
        let perms = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut tets = Vec::new();
        for k in 0..n - 1 {
            for j in 0..n - 1 {
                for i in 0..n - 1 {
                    for perm in perms {
                        let mut c = [i, j, k];
                        let mut t = [id(c[0], c[1], c[2]); 4];
                        for (s, &axis) in perm.iter().enumerate() {
                            c[axis] += 1;
                            t[s + 1] = id(c[0], c[1], c[2]);
                        }
                        let [a, b, cc, d] = t.map(|v| pts[v as usize]);
                        if orient3d(a, b, cc, d) < 0.0 {
                            t.swap(0, 1);
                        }
                        tets.push(t);
                    }
                }
            }
        }
        (pts, tets)
    }

    /// The bounded judge (`judge_until`) answers exactly as the full one
    /// would be compared: `Some` with the full judge's figures when they
    /// beat the bound above the floor, `None` otherwise, over every point's
    /// ring at its place and at moved places, against bounds on both sides
    /// of its own figures.
    #[test]
    fn bounded_judge_agrees_with_the_full_judge() {
        let (mut pts, tets) = lattice(0.3);
        let outer = OuterCells::default();
        let m = Mesh::new(&mut pts, 0, &tets, &outer);
        let (mut over_target, mut wins, mut losses) = (0, 0, 0);
        for v in 0..m.pts.len() as u32 {
            let ring: Vec<u32> = m.adj.around(v).to_vec();
            let set: Vec<[u32; 4]> = ring.iter().map(|&i| m.adj.tet(i)).collect();
            let plan = m.plan(&set, &ring);
            let x0 = m.p(v);
            for dx in [
                DVec3::ZERO,
                DVec3::new(0.1, -0.05, 0.02),
                DVec3::new(-0.2, 0.1, 0.15),
            ] {
                m.pts[v as usize] = x0 + dx;
                let full = m.judge_planned(&set, &plan);
                if full.0 > TARGET_DEG {
                    over_target += 1;
                }
                let bounds = [
                    (full.0 + 1.0, full.1 + 1.0),
                    (full.0, full.1),
                    (full.0 - 1.0, full.1 - 1.0),
                    (full.0.max(TARGET_DEG), full.1 + 2.0 * GAIN),
                    (HIGH_DEG + 5.0, 0.0),
                    (70.0, 1e9),
                ];
                for b in bounds {
                    for floor in [0.0, full.2 * 0.99, full.2 * 1.01] {
                        let got = m.judge_until(&set, &plan, Some((b, floor)));
                        let wins_bound =
                            better((full.0, full.1), b) && full.2 > floor && full.2 > 0.0;
                        assert_eq!(
                            got.is_some(),
                            wins_bound,
                            "point {v}, bound {b:?}, floor {floor}"
                        );
                        if let Some(g) = got {
                            assert_eq!(g, full);
                            wins += 1;
                        } else {
                            losses += 1;
                        }
                    }
                }
            }
            m.pts[v as usize] = x0;
        }
        assert!(
            over_target > 0 && wins > 0 && losses > 0,
            "{over_target} {wins} {losses}"
        );
    }
}
