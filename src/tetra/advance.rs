//! The advance loop: take the front face with the lowest (class, size), try
//! to close it with one tetrahedron, escalate it on failure. Candidate apexes
//! are the ideal point (from the local size, clamped to the face and its
//! neighbours) and the front points near it, ranked by tet quality; the
//! first that passes the metric distance checks (epsilons are fine there)
//! and the exact front-crossing checks (`check`) is taken.

use super::check::{face_conflicts_tet, Tet, TET_FACES};
use super::front::Front;
use super::grid::GridFace;
use super::quality::{mean_ratio, MIN_QUALITY};
use super::{TetParams, TetStats, TetraError};
use crate::geom::triangle::closest_point;
use glam::DVec3;

/// Minimum candidate quality per escalation class (the last accepts any
/// non-crossing tet above the global floor `MIN_QUALITY`).
const QMIN: [f64; 8] = [0.3, 0.2, 0.12, 0.06, 0.03, 0.02, 0.015, MIN_QUALITY];
/// From this class on, a tet below `QCLOSE` is only taken if it closes at
/// least one other front face: flat tets that close nothing open cracks
/// that the front then fills with ever flatter tets.
const CLOSE_FROM: usize = 4;
const QCLOSE: f64 = 0.06;
/// The quality thresholds above are scaled down for boundary faces whose
/// best tet is worse than this (needles: no tet on them can reach them).
const Q_REF: f64 = 0.25;
/// Candidates examined per face in the relaxed last resort.
const RELAXED_TRIES: usize = 256;
/// Bonus per other front face a candidate closes (matches).
const CLOSE_BONUS: f64 = 0.08;
/// Minimum distance (in local sizes) of a new point to other front faces.
const DFACE: [f64; 8] = [0.45, 0.35, 0.25, 0.18, 0.12, 0.1, 0.08, 0.06];
/// Minimum distance (in local sizes) of other front points to the new faces.
const DPT: [f64; 8] = [0.3, 0.22, 0.15, 0.1, 0.06, 0.03, 0.01, 0.0];
/// Minimum distance (in local sizes) between a new edge to an existing
/// point and a front edge it does not touch: an edge that skims another
/// (two diagonals of a nearly planar octant quad) can only be closed later
/// by a flat tet.
const DEDGE: [f64; 8] = [0.06, 0.05, 0.04, 0.03, 0.02, 0.01, 0.005, 0.002];
/// Heights of the new-point candidates, relative to the ideal height.
const SHRINK: [&[f64]; 8] = [
    &[1.0],
    &[1.0, 0.75],
    &[1.0, 0.75, 0.5],
    &[1.0, 0.7, 0.45, 0.25],
    &[1.0, 0.7, 0.45, 0.3],
    &[1.0, 0.7, 0.45, 0.3],
    &[1.0, 0.6, 0.4, 0.3],
    &[1.0, 0.6, 0.4, 0.3],
];
/// Smallest unfilled wedge angle (degrees) a new face may leave against a
/// front face across one of its edges: a thinner wedge can only be closed by
/// a sliver (two faces folded onto each other make a zero-volume pillow).
const WEDGE_MIN: [f64; 8] = [25.0, 20.0, 15.0, 12.0, 9.0, 6.0, 3.0, 0.0];
/// Heights of the new-point candidates in the relaxed last resort.
const RELAXED_SHRINK: &[f64] = &[1.0, 0.6, 0.4, 0.25];
/// Candidates examined per attempt: a face that fails fast at a low class
/// comes back later with more.
const MAX_TRIES: [usize; 8] = [10, 14, 20, 28, 40, 64, 128, usize::MAX];
/// A new point must score this much better than an existing point to win:
/// reusing front points closes the front and keeps the point count down.
const NEW_POINT_FACTOR: f64 = 0.8;

/// A front edge near the face being closed, with its ends and box.
#[derive(Clone, Copy)]
struct NearEdge {
    u: u32,
    w: u32,
    pu: DVec3,
    pw: DVec3,
    lo: DVec3,
    hi: DVec3,
}

/// What closing one face needs to know, from [`Mesher::face_setup`].
#[derive(Clone, Copy)]
struct FaceSetup {
    class: usize,
    v: [u32; 3],
    p: [DVec3; 3],
    /// Centroid and unit normal.
    g: DVec3,
    nh: DVec3,
    /// Local length and ideal height.
    l: f64,
    h: f64,
    ideal: DVec3,
    radius: f64,
    /// Box of the front faces a candidate could meet.
    qlo: DVec3,
    qhi: DVec3,
    qmin: f64,
    qclose: f64,
}

#[derive(Clone, Copy)]
struct Cand {
    score: f64,
    /// Existing point id, or `u32::MAX` for the new point `pos`.
    id: u32,
    pos: DVec3,
}

/// Restarts in a row that may leave the open front no smaller (see
/// `STALL_SHRINK`) before the advance gives way to the Delaunay resort.
const STALLED_RESTARTS: usize = 2;
/// The share of the fewest open faces seen that a restart must get under
/// to count as progress.
const STALL_SHRINK: f64 = 0.75;

/// State of one fill.
pub(crate) struct Mesher<'a> {
    pub pts: Vec<DVec3>,
    pub front: Front,
    pub tets: Vec<[u32; 4]>,
    pub tet_alive: Vec<bool>,
    size: &'a (dyn Fn(DVec3) -> f64 + Sync),
    pub params: &'a TetParams,
    pub stats: TetStats,
    /// Front faces, points and edges that a candidate tet of the face being
    /// closed could meet, gathered once per face.
    near: Vec<GridFace>,
    near_pts: Vec<(u32, DVec3)>,
    near_edges: Vec<NearEdge>,
    /// The part of `near` close to the candidate being checked.
    local: Vec<GridFace>,
    cands: Vec<Cand>,
    seen: Vec<u32>,
    stamp: u32,
    /// Restart round; varies the ideal height and the new-point preference
    /// so that a re-advance does not rebuild the same stuck pocket.
    round: u32,
    n_boundary: usize,
    /// Quality floor of the last-resort rounds (`rescue::relaxed_rounds`):
    /// when set, every face is tried at the top class with this floor and
    /// without the metric distance checks, only the exact ones.
    pub relaxed: Option<f64>,
    /// Candidate checks allowed over the whole fill (`stats.candidate_checks`).
    pub(crate) work_budget: usize,
}

impl<'a> Mesher<'a> {
    /// Front = the boundary triangles.
    pub(crate) fn new(
        points: &[DVec3],
        boundary: &[[u32; 3]],
        size: &'a (dyn Fn(DVec3) -> f64 + Sync),
        params: &'a TetParams,
    ) -> Self {
        let mut ext_min = f64::INFINITY;
        let mut lo = DVec3::splat(f64::INFINITY);
        for t in boundary {
            let [a, b, c] = t.map(|i| points[i as usize]);
            ext_min = ext_min.min((a.max(b).max(c) - a.min(b).min(c)).max_element());
            lo = lo.min(a).min(b).min(c);
        }
        let mut front = Front::new(points.len(), 0.5 * ext_min, lo);
        for t in boundary {
            front.add(points, *t, 0);
        }
        Mesher {
            pts: points.to_vec(),
            front,
            tets: Vec::new(),
            tet_alive: Vec::new(),
            size,
            params,
            stats: TetStats::default(),
            near: Vec::new(),
            near_pts: Vec::new(),
            near_edges: Vec::new(),
            local: Vec::new(),
            cands: Vec::new(),
            seen: vec![0; points.len()],
            stamp: 0,
            round: 0,
            n_boundary: boundary.len(),
            relaxed: None,
            work_budget: params.work_per_face.saturating_mul(boundary.len() + 2000),
        }
    }

    /// Advance, then rescue what is left: star fills of small pockets, and
    /// rounds of deleting the tets around the stuck region and re-advancing;
    /// then the last resorts (`last_resorts`).
    pub(crate) fn run(&mut self) -> Result<(), TetraError> {
        if self.run_restarts(false) {
            return Ok(());
        }
        self.last_resorts()
    }

    /// The advance with its star fills and restarts; true if it closed the
    /// front. With `give_up_on_stall` (a complete resort waits), the
    /// restarts stop once `STALLED_RESTARTS` in a row have not brought the
    /// open faces below `STALL_SHRINK` of the fewest seen before.
    pub(crate) fn run_restarts(&mut self, give_up_on_stall: bool) -> bool {
        self.advance_all();
        let (mut fewest, mut stalled) = (usize::MAX, 0);
        for round in 0..=self.params.max_restarts {
            if self.front.n_alive == 0 {
                return true;
            }
            self.star_pockets(round >= 2);
            let open = self.front.n_alive;
            if (open as f64) < STALL_SHRINK * fewest as f64 {
                stalled = 0;
            } else {
                stalled += 1;
            }
            fewest = fewest.min(open);
            // Half the work budget at most for the restarts: the rest is
            // the last resort's.
            if self.front.n_alive == 0
                || round == self.params.max_restarts
                || 2 * self.stats.candidate_checks > self.work_budget
                || (give_up_on_stall && stalled >= STALLED_RESTARTS)
            {
                break;
            }
            self.delete_around_open(1 + round as usize / 3);
            self.stats.restarts += 1;
            self.round = round + 1;
            self.front.jitter = self.round;
            for f in self.front.alive_ids() {
                self.front.requeue(&self.pts, f, 0);
            }
            self.advance_all();
            self.trace("after a restart");
        }
        self.trace("after the restarts");
        self.front.n_alive == 0
    }

    /// What follows the restarts when faces are still open: the seal's
    /// cones and carve, the relaxed rounds; else the `Stuck` error.
    pub(crate) fn last_resorts(&mut self) -> Result<(), TetraError> {
        // The cones of `seal` before the relaxed rounds: they cost no
        // candidate search, and the relaxed re-advance is slow where the
        // front is crowded with needles.
        if self.front.n_alive > 0 && self.params.seal_rounds > 0 {
            self.seal();
            self.trace("after the seal");
        }
        if self.front.n_alive > 0 {
            self.relaxed_rounds();
            if self.params.seal_rounds > 0 {
                self.seal_pockets();
            }
            self.trace("after the relaxed rounds");
        }
        if self.front.n_alive == 0 {
            return Ok(());
        }
        let faces: Vec<[DVec3; 3]> = self
            .front
            .alive_ids()
            .iter()
            .map(|&f| self.front.faces[f as usize].v.map(|i| self.pts[i as usize]))
            .collect();
        let at = faces
            .first()
            .map_or(DVec3::ZERO, |t| (t[0] + t[1] + t[2]) / 3.0);
        Err(TetraError::Stuck {
            at,
            faces,
            written: None,
        })
    }

    /// Where the fill stands (a debug log line: open faces, tets, work).
    pub(crate) fn trace(&self, stage: &str) {
        tracing::debug!(
            "tetra {stage}: {} open faces, {} tets made, {} candidate checks of {}",
            self.front.n_alive,
            self.tets.len(),
            self.stats.candidate_checks,
            self.work_budget
        );
    }

    /// Points and alive tets.
    pub(crate) fn finish(self) -> (Vec<DVec3>, Vec<[u32; 4]>, TetStats) {
        let tets = self
            .tets
            .iter()
            .zip(&self.tet_alive)
            .filter(|(_, &a)| a)
            .map(|(t, _)| *t)
            .collect();
        (self.pts, tets, self.stats)
    }

    /// Pop faces until the queue is empty.
    /// Gives up (leaving the front open, so `run` reports it) once the tets
    /// made exceed a budget far above any sane fill of the boundary: a
    /// guard against a front that keeps refining instead of closing.
    pub(crate) fn advance_all(&mut self) {
        let budget = 1000 * self.n_boundary + 1_000_000;
        while let Some(f) = self.front.pop() {
            if self.tets.len() > budget || self.out_of_work() {
                break;
            }
            if !self.try_face(f) {
                let class = self.front.faces[f as usize].class;
                if class == 0 {
                    self.stats.escalated_faces += 1;
                }
                self.stats.escalations += 1;
                if self.relaxed.is_none() && class < self.params.max_class.min(QMIN.len() as u8 - 1)
                {
                    self.front.requeue(&self.pts, f, class + 1);
                } else {
                    // Stuck at the top class: it stays open for the rescues.
                    self.front.faces[f as usize].class = u8::MAX;
                }
            }
        }
    }

    /// The fill has used up its work budget (`TetParams::work_per_face`):
    /// every loop stops, and `run` reports the open front as stuck.
    pub(crate) fn out_of_work(&self) -> bool {
        self.stats.candidate_checks >= self.work_budget
    }

    /// Add point `p`, returning its id.
    pub(crate) fn add_point(&mut self, p: DVec3) -> u32 {
        self.pts.push(p);
        self.seen.push(0);
        self.front.ensure_points(self.pts.len());
        (self.pts.len() - 1) as u32
    }

    /// Record tet `base + apex` and update the front: the base leaves it,
    /// each side face either closes a matching front face or joins it.
    pub(crate) fn accept(&mut self, f: u32, apex: u32) {
        let [a, b, c] = self.front.faces[f as usize].v;
        self.tets.push([a, b, c, apex]);
        self.tet_alive.push(true);
        self.front.remove(f);
        for (u, w) in [(a, b), (b, c), (c, a)] {
            if let Some(g) = self.front.find(u, w, apex) {
                self.front.remove(g);
            } else {
                self.front.add(&self.pts, [u, w, apex], 0);
            }
        }
    }

    /// Delete tet `t`: each of its faces toggles on or off the front.
    pub(crate) fn delete_tet(&mut self, t: usize) {
        if !self.tet_alive[t] {
            return;
        }
        self.tet_alive[t] = false;
        let tv = self.tets[t];
        for fc in TET_FACES {
            let v = fc.map(|i| tv[i]);
            if let Some(g) = self.front.find(v[0], v[1], v[2]) {
                self.front.remove(g);
            } else {
                self.front.add(&self.pts, v, 0);
            }
        }
        self.stats.tets_deleted += 1;
    }

    /// Delete every tet within `rings` vertex rings of the open front.
    pub(crate) fn delete_around_open(&mut self, rings: usize) {
        let mut mark = vec![false; self.pts.len()];
        for f in self.front.alive_ids() {
            for &v in &self.front.faces[f as usize].v {
                mark[v as usize] = true;
            }
        }
        for _ in 1..rings {
            let mut next = mark.clone();
            for (t, tv) in self.tets.iter().enumerate() {
                if self.tet_alive[t] && tv.iter().any(|&v| mark[v as usize]) {
                    for &v in tv {
                        next[v as usize] = true;
                    }
                }
            }
            mark = next;
        }
        for t in 0..self.tets.len() {
            if self.tet_alive[t] && self.tets[t].iter().any(|&v| mark[v as usize]) {
                self.delete_tet(t);
            }
        }
    }

    /// Alive front faces whose boxes overlap `[lo, hi]`, into `out`.
    pub(crate) fn faces_in_box(&self, lo: DVec3, hi: DVec3, out: &mut Vec<u32>) {
        // The grid holds alive faces only and filters by box itself.
        out.clear();
        self.front.grid.query(lo, hi, out);
    }

    /// Exact check of tet `tv` (coordinates `tp`) against the front faces in
    /// `near` that overlap its box, except face `skip`.
    pub(crate) fn tet_is_free(
        &self,
        tv: [u32; 4],
        tp: [DVec3; 4],
        near: &[u32],
        skip: u32,
    ) -> bool {
        let tet = Tet::new(tv, tp);
        let (lo, hi) = (tet.lo, tet.hi);
        near.iter().all(|&g| {
            if g == skip {
                return true;
            }
            let fg = &self.front.faces[g as usize];
            if !(fg.alive && fg.lo.cmple(hi).all() && fg.hi.cmpge(lo).all()) {
                return true;
            }
            !face_conflicts_tet(fg.v, fg.v.map(|i| self.pts[i as usize]), &tet)
        })
    }

    /// [`Self::tet_is_free`] over gathered near faces (all alive).
    fn tet_is_free_near(&self, tet: &Tet, near: &[GridFace], skip: u32) -> bool {
        let (lo, hi) = (tet.lo, tet.hi);
        near.iter().all(|fg| {
            fg.id == skip
                || !(fg.lo.cmple(hi).all() && fg.hi.cmpge(lo).all())
                || !face_conflicts_tet(fg.v, fg.v.map(|i| self.pts[i as usize]), tet)
        })
    }

    /// Gather `near_edges`, the edges of the faces in `near` (an edge
    /// shared by two near faces comes twice: cheaper than sorting them out).
    fn gather_near_edges(&mut self) {
        self.near_edges.clear();
        for fg in &self.near {
            for k in 0..3 {
                let (u, w) = (fg.v[k], fg.v[(k + 1) % 3]);
                let (pu, pw) = (self.pts[u as usize], self.pts[w as usize]);
                self.near_edges.push(NearEdge {
                    u,
                    w,
                    pu,
                    pw,
                    lo: pu.min(pw),
                    hi: pu.max(pw),
                });
            }
        }
    }

    fn mean_edge(&self, v: [u32; 3]) -> f64 {
        let [a, b, c] = v.map(|i| self.pts[i as usize]);
        ((a - b).length() + (b - c).length() + (c - a).length()) / 3.0
    }

    /// Try to close face `f` at its current class.
    fn try_face(&mut self, f: u32) -> bool {
        let Some(fc) = self.face_setup(f) else {
            return false;
        };
        let mut near = std::mem::take(&mut self.near);
        near.clear();
        self.front.grid.query_faces(fc.qlo, fc.qhi, &mut near);
        self.near = near;
        self.gather_cands(&fc);
        match self.first_free(f, &fc) {
            Some(c) => {
                let apex = if c.id == u32::MAX {
                    self.add_point(c.pos)
                } else {
                    c.id
                };
                self.accept(f, apex);
                true
            }
            None => false,
        }
    }

    /// The geometry and thresholds of closing face `f` at its class: the
    /// ideal point, the search ball and box, the quality floors. `None`
    /// for a face of zero area.
    fn face_setup(&self, f: u32) -> Option<FaceSetup> {
        let face = self.front.faces[f as usize];
        let relaxed = self.relaxed;
        let class = if relaxed.is_some() {
            QMIN.len() - 1
        } else {
            (face.class as usize).min(QMIN.len() - 1)
        };
        let v = face.v;
        let [pa, pb, pc] = v.map(|i| self.pts[i as usize]);
        let n = (pb - pa).cross(pc - pa);
        let nl = n.length();
        if nl == 0.0 {
            return None;
        }
        let nh = n / nl;
        let g = (pa + pb + pc) / 3.0;
        let e = self.mean_edge(v);
        // Neighbourhood size: the faces across the three edges.
        let (mut esum, mut cnt) = (0.0, 0);
        for (u, w) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
            for nf in self.front.on_edge(u, w) {
                if nf != f {
                    esum += self.mean_edge(self.front.faces[nf as usize].v);
                    cnt += 1;
                }
            }
        }
        let e_nb = if cnt > 0 {
            0.5 * (e + esum / cnt as f64)
        } else {
            e
        };
        let s = (self.size)(g);
        let l = if s.is_finite() && s > 0.0 {
            s.clamp(0.6 * e_nb, 1.6 * e_nb)
        } else {
            e_nb
        };
        let rv = [pa, pb, pc].map(|p| (p - g).length());
        let r_mean = (rv[0] + rv[1] + rv[2]) / 3.0;
        let vary = [1.0, 0.85, 1.15, 0.7, 1.0, 0.9, 1.2, 0.8][self.round as usize % 8];
        let h = vary * (l * l - r_mean * r_mean).max(0.1 * e * e).sqrt();
        // Existing points are sought in a ball around the ideal point; the
        // query box covers that ball, the face and the new-point candidates,
        // plus the metric margins, so it holds every face a candidate tet
        // could meet.
        let ideal = g + nh * h;
        let radius = l * (0.9 + 0.5 * class as f64);
        let margin = DFACE[class].max(DPT[class]) * l;
        let qlo = (ideal - DVec3::splat(radius)).min(face.lo).min(g) - DVec3::splat(margin);
        let qhi = (ideal + DVec3::splat(radius))
            .max(face.hi)
            .max(g + nh * (1.3 * h))
            + DVec3::splat(margin);
        // Thresholds relative to what the face allows, for boundary faces
        // only: a needle boundary face (beside a fan of a thin layer) has
        // no tet above a few hundredths, and absolute floors would leave it
        // without a single candidate. Faces the advance made keep the
        // absolute floors, or needles would beget needles.
        let rel = if (f as usize) < self.n_boundary {
            let q_best = [0.5, 0.8, 1.1]
                .iter()
                .map(|&t| mean_ratio(pa, pb, pc, g + nh * (t * e)))
                .fold(0.0, f64::max);
            (q_best / Q_REF).min(1.0)
        } else {
            1.0
        };
        let (qmin, qclose) = match relaxed {
            Some(q) => (q, 0.0),
            None => ((QMIN[class] * rel).max(MIN_QUALITY), QCLOSE * rel),
        };
        Some(FaceSetup {
            class,
            v,
            p: [pa, pb, pc],
            g,
            nh,
            l,
            h,
            ideal,
            radius,
            qlo,
            qhi,
            qmin,
            qclose,
        })
    }

    /// Candidate apexes of the face into `self.cands`, best first: front
    /// points of `self.near` in the ball round the ideal point (into
    /// `self.near_pts` too), then new points above the face.
    fn gather_cands(&mut self, fc: &FaceSetup) {
        let FaceSetup { class, v, p, .. } = *fc;
        let [pa, pb, pc] = p;
        let relaxed = self.relaxed.is_some();
        let new_factor = if self.round % 2 == 1 {
            0.6
        } else {
            NEW_POINT_FACTOR
        };
        let near = std::mem::take(&mut self.near);
        let mut near_pts = std::mem::take(&mut self.near_pts);
        near_pts.clear();
        let mut cands = std::mem::take(&mut self.cands);
        cands.clear();
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.iter_mut().for_each(|s| *s = 0);
            self.stamp = 1;
        }
        for &i in &v {
            self.seen[i as usize] = self.stamp;
        }
        for nf in &near {
            for &p in &nf.v {
                if self.seen[p as usize] == self.stamp {
                    continue;
                }
                self.seen[p as usize] = self.stamp;
                let x = self.pts[p as usize];
                near_pts.push((p, x));
                if (x - fc.ideal).length_squared() > fc.radius * fc.radius {
                    continue;
                }
                let q = mean_ratio(pa, pb, pc, x);
                if q > fc.qmin {
                    let closes = [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])]
                        .iter()
                        .filter(|&&(u, w)| self.front.find(u, w, p).is_some())
                        .count();
                    if class >= CLOSE_FROM && q < fc.qclose && closes == 0 {
                        continue;
                    }
                    cands.push(Cand {
                        score: q + CLOSE_BONUS * closes as f64,
                        id: p,
                        pos: x,
                    });
                }
            }
        }
        let shrink = if relaxed {
            RELAXED_SHRINK
        } else {
            SHRINK[class]
        };
        for &sh in shrink {
            let x = fc.g + fc.nh * (fc.h * sh);
            let q = mean_ratio(pa, pb, pc, x);
            if q > fc
                .qmin
                .max(if class >= CLOSE_FROM { fc.qclose } else { 0.0 })
            {
                cands.push(Cand {
                    score: q * new_factor,
                    id: u32::MAX,
                    pos: x,
                });
            }
        }
        cands.sort_by(|a, b| b.score.total_cmp(&a.score));
        self.near = near;
        self.near_pts = near_pts;
        self.cands = cands;
    }

    /// The first candidate of `self.cands` that passes the metric distance
    /// checks (not in the relaxed rounds, for existing points) and the
    /// exact front-crossing checks.
    fn first_free(&mut self, f: u32, fc: &FaceSetup) -> Option<Cand> {
        let FaceSetup { class, v, p, l, .. } = *fc;
        let [pa, pb, pc] = p;
        let relaxed = self.relaxed.is_some();
        // Relaxed: only the exact checks decide for existing points; a new
        // point keeps the top class's distances, so the front cannot keep
        // refining into ever smaller tets.
        let metric = if relaxed { 0.0 } else { 1.0 };
        let dface = DFACE[class] * l;
        let dpt = DPT[class] * l;
        let new_id = self.pts.len() as u32;
        let mut chosen = None;
        let dedge = metric * DEDGE[class] * l;
        let reach = DVec3::splat(dface.max(dpt).max(dedge));
        let cands = std::mem::take(&mut self.cands);
        if cands
            .iter()
            .take(MAX_TRIES[class])
            .any(|c| c.id != u32::MAX)
        {
            self.gather_near_edges();
        }
        let near = std::mem::take(&mut self.near);
        let mut local = std::mem::take(&mut self.local);
        let tries = if relaxed {
            RELAXED_TRIES
        } else {
            MAX_TRIES[class]
        };
        for cand in cands.iter().take(tries) {
            self.stats.candidate_checks += 1;
            let p = cand.pos;
            let apex = if cand.id == u32::MAX { new_id } else { cand.id };
            // Every check below looks only within `reach` of the tet's box:
            // gather those faces once per candidate.
            let tlo = pa.min(pb).min(pc).min(p) - reach;
            let thi = pa.max(pb).max(pc).max(p) + reach;
            local.clear();
            local.extend(
                near.iter()
                    .filter(|fg| fg.lo.cmple(thi).all() && fg.hi.cmpge(tlo).all()),
            );
            if cand.id == u32::MAX && dface > 0.0 && self.new_point_too_close(f, p, dface, &local) {
                continue;
            }
            let tv = [v[0], v[1], v[2], apex];
            let tp = [pa, pb, pc, p];
            if dpt > 0.0
                && (metric > 0.0 || cand.id == u32::MAX)
                && self.point_near_new_faces(tv, tp, dpt)
            {
                continue;
            }
            if cand.id != u32::MAX && dedge > 0.0 && self.edge_skims_front(tv, tp, dedge) {
                continue;
            }
            if metric > 0.0
                && WEDGE_MIN[class] > 0.0
                && !self.wedges_ok(f, tv, tp, WEDGE_MIN[class])
            {
                continue;
            }
            if self.tet_is_free_near(&Tet::new(tv, tp), &local, f) {
                chosen = Some(*cand);
                break;
            }
        }
        self.local = local;
        self.near = near;
        self.cands = cands;
        chosen
    }

    /// A new point at `p` lies within `dface` of a front face of `local`
    /// other than `f`.
    fn new_point_too_close(&self, f: u32, p: DVec3, dface: f64, local: &[GridFace]) -> bool {
        local.iter().any(|fr| {
            if fr.id == f
                || (fr.lo - p).max(p - fr.hi).max(DVec3::ZERO).length_squared() >= dface * dface
            {
                return false;
            }
            let [x, y, z] = fr.v.map(|i| self.pts[i as usize]);
            let n = (y - x).cross(z - x);
            let pd = n.dot(p - x);
            // Plane distance first: it bounds the face distance.
            pd * pd < dface * dface * n.length_squared()
                && (closest_point(p, x, y, z) - p).length_squared() < dface * dface
        })
    }

    /// Every side face of tet `tv` that stays on the front leaves an
    /// unfilled wedge of at least `min_deg` against each other front face
    /// across each of its edges.
    fn wedges_ok(&self, base: u32, tv: [u32; 4], tp: [DVec3; 4], min_deg: f64) -> bool {
        let min = min_deg.to_radians();
        for fc in [[0usize, 1, 3], [1, 2, 3], [2, 0, 3]] {
            let nv = fc.map(|i| tv[i]);
            if self.front.find(nv[0], nv[1], nv[2]).is_some() {
                continue; // closes a front face: no wedge left
            }
            let np = fc.map(|i| tp[i]);
            let n = (np[1] - np[0]).cross(np[2] - np[0]);
            for k in 0..3 {
                let (u, w, o) = (nv[k], nv[(k + 1) % 3], np[(k + 2) % 3]);
                let (pu, pw) = (np[k], np[(k + 1) % 3]);
                let t = (pw - pu).normalize_or_zero();
                let perp = |x: DVec3| {
                    let d = x - pu;
                    d - t * d.dot(t)
                };
                let vn = perp(o);
                for g in self.front.on_edge(u, w) {
                    if g == base {
                        continue;
                    }
                    let gv = self.front.faces[g as usize].v;
                    let Some(&x) = gv.iter().find(|&&x| x != u && x != w) else {
                        continue;
                    };
                    if tv.contains(&x) {
                        continue; // another face of this tet, or closed by it
                    }
                    let vf = perp(self.pts[x as usize]);
                    let a = vn.cross(vf).length().atan2(vn.dot(vf));
                    let wedge = if vf.dot(n) > 0.0 {
                        a
                    } else {
                        std::f64::consts::TAU - a
                    };
                    if wedge < min {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// A new edge of tet `tv` (apex `tv[3]` to a base corner, not yet a
    /// front edge) passes within `d` of a near front edge it shares no
    /// point with.
    fn edge_skims_front(&self, tv: [u32; 4], tp: [DVec3; 4], d: f64) -> bool {
        let apex = tv[3];
        // The new edges (base corner to apex) not yet on the front.
        let mut segs = [(0u32, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO); 3];
        let mut n = 0;
        for i in 0..3 {
            if self.front.on_edge(tv[i], apex).next().is_none() {
                let lo = tp[i].min(tp[3]) - DVec3::splat(d);
                segs[n] = (tv[i], tp[i], lo, tp[i].max(tp[3]) + DVec3::splat(d));
                n += 1;
            }
        }
        if n == 0 {
            return false;
        }
        let segs = &segs[..n];
        let (mut lo, mut hi) = (segs[0].2, segs[0].3);
        for sg in segs {
            lo = lo.min(sg.2);
            hi = hi.max(sg.3);
        }
        let q = tp[3];
        self.near_edges.iter().any(|e| {
            if !(e.lo.cmple(hi).all() && e.hi.cmpge(lo).all()) || e.u == apex || e.w == apex {
                return false;
            }
            segs.iter().any(|&(c, p, slo, shi)| {
                e.lo.cmple(shi).all()
                    && e.hi.cmpge(slo).all()
                    && e.u != c
                    && e.w != c
                    && segment_distance2(p, q, e.pu, e.pw) < d * d
            })
        })
    }

    /// Some front point other than the tet's own lies within `d` of one of
    /// the three new faces (a sliver in the making).
    /// Side faces that close an existing front face are skipped: what lies
    /// behind them is already filled.
    fn point_near_new_faces(&self, tv: [u32; 4], tp: [DVec3; 4], d: f64) -> bool {
        let lo = tp[0].min(tp[1]).min(tp[2]).min(tp[3]) - DVec3::splat(d);
        let hi = tp[0].max(tp[1]).max(tp[2]).max(tp[3]) + DVec3::splat(d);
        // New faces with their unit normals: a point farther than `d` from
        // a face's plane is farther than `d` from the face.
        let mut new_faces: [([usize; 3], DVec3); 3] = [([0; 3], DVec3::ZERO); 3];
        let mut n_new = 0;
        for fc in [[0usize, 1, 3], [1, 2, 3], [2, 0, 3]] {
            if self.front.find(tv[fc[0]], tv[fc[1]], tv[fc[2]]).is_none() {
                let [a, b, c] = fc.map(|i| tp[i]);
                new_faces[n_new] = (fc, (b - a).cross(c - a).normalize_or_zero());
                n_new += 1;
            }
        }
        if n_new == 0 {
            return false;
        }
        let new_faces = &new_faces[..n_new];
        self.near_pts.iter().any(|&(x, q)| {
            if !(q.cmpge(lo).all() && q.cmple(hi).all()) || tv.contains(&x) {
                return false;
            }
            new_faces.iter().any(|&(fc, n)| {
                let [a, b, c] = fc.map(|i| tp[i]);
                n.dot(q - a).abs() < d && (closest_point(q, a, b, c) - q).length_squared() < d * d
            })
        })
    }
}

/// Squared distance between segments `pq` and `xy`.
fn segment_distance2(p: DVec3, q: DVec3, x: DVec3, y: DVec3) -> f64 {
    let (d1, d2, r) = (q - p, y - x, p - x);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    let (c, b) = (d1.dot(r), d1.dot(d2));
    let den = a * e - b * b;
    // Closest parameters on the infinite lines, clamped to the segments
    // (then re-clamped on the other segment).
    let mut s = if den > 0.0 {
        ((b * f - c * e) / den).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = if e > 0.0 { (b * s + f) / e } else { 0.0 };
    if t < 0.0 {
        t = 0.0;
        s = if a > 0.0 {
            (-c / a).clamp(0.0, 1.0)
        } else {
            0.0
        };
    } else if t > 1.0 {
        t = 1.0;
        s = if a > 0.0 {
            ((b - c) / a).clamp(0.0, 1.0)
        } else {
            0.0
        };
    }
    ((p + d1 * s) - (x + d2 * t)).length_squared()
}

#[cfg(test)]
mod tests {
    use super::segment_distance2;
    use glam::DVec3;

    #[test]
    fn segment_distance_of_skew_and_parallel_segments() {
        let d = segment_distance2(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, -1.0, 0.2),
            DVec3::new(0.5, 1.0, 0.2),
        );
        assert!((d - 0.04).abs() < 1e-12);
        let d = segment_distance2(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(3.0, 1.0, 0.0),
        );
        assert!((d - 2.0).abs() < 1e-12);
    }
}
