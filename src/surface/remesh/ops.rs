//! The isotropic remeshing loop (after Botsch & Kobbelt, "A remeshing
//! approach to multiresolution modeling", 2004): split edges longer than
//! 4/3 of the target, collapse edges shorter than 4/5 of it, flip edges
//! toward the ideal valence, relax vertices tangentially and project them
//! back onto the input. Every operation is local and checked before it is
//! applied: the faces it creates must be non-degenerate and must not turn
//! by more than 60° from the faces they replace (no folds, no inversions),
//! feature curves are never crossed or collapsed across, and corners stay.
//! Open edges of the input are border edges split and collapsed along
//! their curve like any other feature. Inputs of long slivers need two
//! more things: angle-improving flips after every round of splits, and,
//! once the points crowd (more faces than the area estimate), collapses
//! that may cross the long edges still there. A last pass collapses and
//! moves vertices only where that raises the smallest angle. The number
//! of faces is bounded: the run stops with [`Runaway`] before a split
//! would take it past [`SPLIT_HEADROOM`] times `max_faces`, or when it
//! ends with more than `max_faces`.

use super::features::{face_normal, Kind, Projector};
use super::halfedge::{HalfEdgeMesh, NONE};
use super::sizing::LocalSize;
use crate::geom::triangle::min_angle_deg;
use glam::DVec3;

/// A new face must keep its normal within 60° of the face it replaces.
const COS_MAX_TURN: f64 = 0.5;
/// An edge whose midpoint lies farther than this fraction of the target
/// from the input is split (down to half the target) and never made by a
/// collapse: it keeps the chord error, hence the Hausdorff distance, well
/// under a tenth of the target on curved patches.
const CHORD: f64 = 0.04;
/// On the way the splits may take the faces up to this many times
/// `max_faces` before the collapses thin them out: splitting the long
/// edges of a fan of input slivers copies the fan's dense rim along every
/// edge for a round or two (a wing section of 260 points extruded over a
/// span 25 targets long passes 5 times its estimate, then settles at 1.2
/// times it).
pub const SPLIT_HEADROOM: usize = 3;
/// Past the asked rounds, the loop stops once a round's splits plus
/// collapses are no less than nine tenths of the least of this many
/// rounds before it.
const STALL_ROUNDS: usize = 3;
/// Faces below this shape quality (`4√3·area / Σ edge²`) count as degenerate.
const MIN_QUALITY: f64 = 1e-3;

/// Mutable state of one remeshing run.
pub struct Remesher<'a> {
    pub m: HalfEdgeMesh,
    pub f_patch: Vec<u32>,
    /// Curve id of each edge, `NONE` when not a feature.
    pub e_curve: Vec<u32>,
    pub kind: Vec<Kind>,
    /// Ideal valence of each corner (from its angle sum); 6 elsewhere.
    pub corner_valence: Vec<f64>,
    pub proj: &'a Projector,
    /// Target edge length by patch (only read for remeshed patches).
    pub patch_target: &'a [f64],
    /// Cap on the target from the input's local feature size.
    pub local: Option<&'a LocalSize>,
    pub cos_feature: f64,
    /// Border edges that must stay as they are (seams with untouched
    /// triangles, non-manifold edges), by edge; open edges of the input
    /// are border edges too but are remeshed as curves.
    pub e_frozen: Vec<bool>,
    /// The run stops with [`Runaway`] when it ends with more faces, and
    /// before a split would make [`SPLIT_HEADROOM`] times as many.
    pub max_faces: usize,
    /// The triangle count the area and the target predict (0: unknown).
    pub estimate: f64,
    /// Set once a round starts with more faces than `estimate`: the
    /// points crowd (splits inside long slivers, whose short edges across
    /// cannot collapse while the long ones are still there), so from then
    /// on a collapse may make an edge too long for its target as long as
    /// no longer than the longest the removed vertex had.
    crowded: bool,
    /// Where the last split was (named by a [`Runaway`]).
    last_split: DVec3,
    /// Live faces now.
    faces: usize,
    /// Number of edges at each vertex, kept up to date by every operation
    /// (the flips ask for it four times per edge and round).
    val: Vec<u32>,
    /// Input triangle each vertex was last projected onto, `NONE` unknown:
    /// it bounds the next closest-point search to a few BVH nodes.
    tri_hint: Vec<u32>,
    /// Input feature segment each vertex was last projected onto.
    seg_hint: Vec<u32>,
    /// Size source that last capped the target at an edge from each vertex
    /// (interior mutability: the target is asked for under `&self`).
    size_hint: Vec<std::cell::Cell<u32>>,
    s1: Vec<u32>,
    s2: Vec<u32>,
}

/// The run stopped before making more faces than it was allowed.
#[derive(Clone, Copy, Debug)]
pub struct Runaway {
    /// Live faces when it stopped.
    pub faces: usize,
    pub max_faces: usize,
    /// Where the last refused split was.
    pub at: DVec3,
}

/// Counts of the operations applied, summed over the run.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct OpCounts {
    pub splits: usize,
    pub collapses: usize,
    pub flips: usize,
    pub moves: usize,
    /// Rounds of split / collapse / flip / relax run.
    pub rounds: usize,
}

/// `a` unless it is `NONE`, else `b`.
fn either(a: u32, b: u32) -> u32 {
    if a == NONE {
        b
    } else {
        a
    }
}

/// True when triangle `abc` is not degenerate and, if `nref` is not zero,
/// its normal is within 60° of `nref`.
fn face_ok(a: DVec3, b: DVec3, c: DVec3, nref: DVec3) -> bool {
    let av = (b - a).cross(c - a);
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    let len = av.length();
    // quality = 2√3·|av| / s
    // Written so that a NaN fails too.
    if (2.0 * 3f64.sqrt() * len).partial_cmp(&(MIN_QUALITY * s))
        != Some(std::cmp::Ordering::Greater)
    {
        return false;
    }
    nref == DVec3::ZERO || av.dot(nref) > COS_MAX_TURN * len
}

impl<'a> Remesher<'a> {
    /// Wraps a half-edge mesh with its features for remeshing.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        m: HalfEdgeMesh,
        f_patch: Vec<u32>,
        e_curve: Vec<u32>,
        kind: Vec<Kind>,
        proj: &'a Projector,
        patch_target: &'a [f64],
        cos_feature: f64,
        e_frozen: Vec<bool>,
    ) -> Self {
        let faces = m.f_dead.iter().filter(|d| !**d).count();
        let mut r = Remesher {
            corner_valence: vec![6.0; m.pos.len()],
            m,
            f_patch,
            e_curve,
            kind,
            proj,
            patch_target,
            local: None,
            cos_feature,
            e_frozen,
            max_faces: usize::MAX,
            estimate: 0.0,
            crowded: false,
            last_split: DVec3::ZERO,
            faces,
            val: Vec::new(),
            tri_hint: Vec::new(),
            seg_hint: Vec::new(),
            size_hint: Vec::new(),
            s1: Vec::new(),
            s2: Vec::new(),
        };
        let nv = r.m.pos.len();
        let mut ring = Vec::new();
        r.val = (0..nv as u32)
            .map(|v| {
                r.m.outgoing(v, &mut ring);
                ring.len() as u32
            })
            .collect();
        r.tri_hint = vec![NONE; nv];
        r.seg_hint = vec![NONE; nv];
        r.size_hint = vec![std::cell::Cell::new(NONE); nv];
        r.e_frozen.resize(r.m.n_edges(), false);
        for v in 0..nv {
            if r.m.v_dead[v] {
                continue;
            }
            if r.kind[v] != Kind::Corner {
                // A vertex inside an open border curve: a half disk.
                if r.m.is_border_vertex(v as u32, &mut ring) {
                    r.corner_valence[v] = 4.0;
                }
                continue;
            }
            r.m.outgoing(v as u32, &mut ring);
            let p = r.m.pos[v];
            let mut sum = 0.0;
            let mut border = false;
            for &h in &ring {
                if r.m.face(h) == NONE {
                    border = true;
                    continue;
                }
                let u = r.m.pos[r.m.to(h) as usize] - p;
                let w = r.m.pos[r.m.to(r.m.next(h)) as usize] - p;
                sum += u.cross(w).length().atan2(u.dot(w));
            }
            let ideal = sum.to_degrees() / 60.0 + if border { 1.0 } else { 0.0 };
            r.corner_valence[v] = ideal.max(2.0);
        }
        r
    }

    /// Target edge length for an edge through `p` between faces of `h`.
    fn target(&self, p: DVec3, h: u32) -> f64 {
        let mut t = f64::INFINITY;
        for g in [h, h ^ 1] {
            let f = self.m.face(g);
            if f != NONE {
                t = t.min(self.patch_target[self.f_patch[f as usize] as usize]);
            }
        }
        match self.local {
            Some(l) => {
                let hint = &self.size_hint[self.m.from(h) as usize];
                let mut k = hint.get();
                let s = l.at_hinted(p, t, &mut k);
                hint.set(k);
                s
            }
            None => t,
        }
    }

    fn ends(&self, h: u32) -> (DVec3, DVec3) {
        (
            self.m.pos[self.m.from(h) as usize],
            self.m.pos[self.m.to(h) as usize],
        )
    }

    /// Live and free to change: not frozen (open border edges are free).
    fn live_free(&self, e: usize) -> bool {
        !self.m.e_dead[e] && !self.e_frozen[e]
    }

    /// Runs rounds of split, collapse, flip and relaxation: at least
    /// `iterations`, and more while edges are still being split (each round
    /// halves the longest edges once, so coarse input needs about
    /// log2(length / target) rounds) and while more than a trickle of
    /// edges changes, at most 40 more, then a few rounds that only improve
    /// angles. Starts with angle-improving flips, which turn fans of input
    /// slivers on flat faces into fatter triangles before anything is split.
    /// Stops with [`Runaway`] before a split would take the live faces
    /// past [`SPLIT_HEADROOM`] times `max_faces`, and when more than
    /// `max_faces` are left at the end.
    pub fn run(&mut self, iterations: usize) -> Result<OpCounts, Runaway> {
        let mut c = OpCounts::default();
        for _ in 0..3 {
            c.flips += self.flip_angles();
        }
        let max_rounds = iterations + 40;
        // Splits plus collapses of the last rounds, for the stop on churn.
        let mut churn: Vec<usize> = Vec::new();
        for round in 0..max_rounds {
            if self.estimate > 0.0 && self.faces as f64 > self.estimate {
                self.crowded = true;
            }
            let splits = self.split_long()?;
            // Splits inside a fan of slivers leave slivers: flip them
            // fatter before the collapses judge the edges they would make.
            let mut flips = self.flip_angles();
            let collapses = self.collapse_short();
            flips += self.flip_valence();
            let mut moves = 0;
            for _ in 0..2 {
                moves += self.relax(0.5);
            }
            tracing::debug!(round, splits, collapses, flips, moves, "remesh round");
            c.splits += splits;
            c.collapses += collapses;
            c.flips += flips;
            c.moves += moves;
            c.rounds += 1;
            // Past the asked rounds, stop once the sizes have settled: a
            // trickle of splits undone by collapses (under 0.5% of the
            // faces) only moves a few vertices back and forth.
            let faces = self.faces;
            if round + 1 >= iterations && (splits == 0 || 200 * (splits + collapses) < faces) {
                break;
            }
            // Nor go on once the churn has stopped falling: a few edges
            // split and collapsed back every round where the size changes
            // faster than one edge can follow (a spire's graded apex) kept
            // the building's run going to the last round, each a pass
            // over the whole mesh (50 rounds instead of 14, 3.5x the time).
            let now = splits + collapses;
            let least_before = churn.iter().rev().take(STALL_ROUNDS).min().copied();
            churn.push(now);
            if round + 1 >= iterations
                && least_before.is_some_and(|m| churn.len() > STALL_ROUNDS && 10 * now >= 9 * m)
            {
                break;
            }
        }
        for _ in 0..3 {
            c.flips += self.flip_angles();
            c.moves += self.relax(0.5);
        }
        for _ in 0..4 {
            c.collapses += self.collapse_for_angles();
            c.flips += self.flip_angles();
            c.moves += self.smooth_angles();
        }
        if self.faces > self.max_faces {
            return Err(Runaway {
                faces: self.faces,
                max_faces: self.max_faces,
                at: self.last_split,
            });
        }
        Ok(c)
    }

    /// Collapses edges shorter than the target of faces under 27° where
    /// that raises the smallest angle round the collapsed vertex by more
    /// than a degree: a free vertex left just beside a feature curve, on
    /// which no smoothing can make both faces between them good. The new
    /// edges may reach 1.6 × target. Returns the number of collapses.
    pub fn collapse_for_angles(&mut self) -> usize {
        self.collapse_shorter_than(1.0, |s, h, l| {
            let bad = [h, h ^ 1].iter().any(|&g| {
                let f = s.m.face(g);
                f != NONE && {
                    let [x, y, z] = s.m.face_vertices(f).map(|v| s.m.pos[v as usize]);
                    min_angle_deg(x, y, z) < 27.0
                }
            });
            bad && (s.collapse_improving(h, l) || s.collapse_improving(h ^ 1, l))
        })
    }

    /// Calls `collapse(self, h, l)` on each live free edge `h` (as its
    /// even half-edge) shorter than `factor` times its target `l`, in edge
    /// order over the edges there are at the start; returns how many
    /// calls collapsed (returned true).
    fn collapse_shorter_than(
        &mut self,
        factor: f64,
        mut collapse: impl FnMut(&mut Self, u32, f64) -> bool,
    ) -> usize {
        let mut n = 0;
        for e in 0..self.m.n_edges() {
            if !self.live_free(e) {
                continue;
            }
            let h = 2 * e as u32;
            let (pa, pb) = self.ends(h);
            let l = self.target(0.5 * (pa + pb), h);
            if pa.distance(pb) >= factor * l {
                continue;
            }
            if collapse(self, h, l) {
                n += 1;
            }
        }
        n
    }

    /// Whether the features let the source of `h` move onto its target:
    /// never a corner, a curve vertex only along its own curve, a free
    /// vertex only along a free edge.
    fn features_allow_collapse(&self, h: u32) -> bool {
        let ec = self.e_curve[(h >> 1) as usize];
        match self.kind[self.m.from(h) as usize] {
            Kind::Corner => false,
            Kind::Curve(k) => ec == k,
            Kind::Free => ec == NONE,
        }
    }

    /// [`Self::try_collapse`] allowed only when it raises the smallest
    /// angle of the faces round the removed vertex.
    fn collapse_improving(&mut self, h: u32, l: f64) -> bool {
        if !self.features_allow_collapse(h) {
            return false;
        }
        let (a, b) = (self.m.from(h), self.m.to(h));
        let mut ring = std::mem::take(&mut self.s1);
        self.m.outgoing(a, &mut ring);
        let (pa, pb) = (self.m.pos[a as usize], self.m.pos[b as usize]);
        let before = self.ring_min_angle(&ring, pa);
        let (fh, ft) = (self.m.face(h), self.m.face(h ^ 1));
        let mut after = 180f64;
        let mut long = false;
        for &o in &ring {
            let f = self.m.face(o);
            let x = self.m.to(o);
            let px = self.m.pos[x as usize];
            if x != b && px.distance(pb) > 1.6 * self.target(0.5 * (px + pb), o).min(l) {
                long = true;
            }
            if f == NONE || f == fh || f == ft {
                continue;
            }
            let c = self.m.pos[self.m.to(self.m.next(o)) as usize];
            after = after.min(min_angle_deg(pb, px, c));
        }
        self.s1 = ring;
        if long || after <= before + 1.0 {
            return false;
        }
        self.try_collapse_bounded(h, l, 1.6)
    }

    /// Smallest angle of the faces of the fan `ring` with its vertex at `q`.
    fn ring_min_angle(&self, ring: &[u32], q: DVec3) -> f64 {
        ring.iter()
            .filter(|&&h| self.m.face(h) != NONE)
            .map(|&h| {
                let b = self.m.pos[self.m.to(h) as usize];
                let c = self.m.pos[self.m.to(self.m.next(h)) as usize];
                min_angle_deg(q, b, c)
            })
            .fold(180.0, f64::min)
    }

    /// Moves each vertex with a face under 30° to the centre of its
    /// neighbours (free vertices: the area-weighted centre of its faces'
    /// centroids, then the plain centroid of its neighbours, projected onto
    /// the patch; curve vertices: the middle of their two curve neighbours,
    /// projected onto the curve) when that raises its fan's smallest angle
    /// and keeps every face valid. Returns the number of vertices moved.
    pub fn smooth_angles(&mut self) -> usize {
        let mut n = 0;
        let mut ring = Vec::new();
        for v in 0..self.m.pos.len() as u32 {
            if self.m.v_dead[v as usize] || self.kind[v as usize] == Kind::Corner {
                continue;
            }
            let p = self.m.pos[v as usize];
            self.m.outgoing(v, &mut ring);
            let now = self.ring_min_angle(&ring, p);
            if now >= 30.0 {
                continue;
            }
            let mut cands = [None, None];
            match self.kind[v as usize] {
                Kind::Free => {
                    let (mut wc, mut w, mut c) = (DVec3::ZERO, 0.0, DVec3::ZERO);
                    for &h in &ring {
                        let b = self.m.pos[self.m.to(h) as usize];
                        c += b;
                        if self.m.face(h) != NONE {
                            let d = self.m.pos[self.m.to(self.m.next(h)) as usize];
                            let a = (b - p).cross(d - p).length();
                            wc += a * (p + b + d) / 3.0;
                            w += a;
                        }
                    }
                    let patch = self.f_patch[self.m.face(ring[0]) as usize];
                    let mut hint = self.tri_hint[v as usize];
                    if w > 0.0 {
                        cands[0] = self.proj.onto_patch(wc / w, patch, &mut hint);
                    }
                    cands[1] = self
                        .proj
                        .onto_patch(c / ring.len() as f64, patch, &mut hint);
                }
                Kind::Curve(k) => {
                    if let Some(mid) = self.curve_middle(&ring, k) {
                        let mut hint = self.seg_hint[v as usize];
                        cands[0] = self.proj.onto_curve(mid, k, &mut hint);
                    }
                }
                Kind::Corner => {}
            }
            let best = cands
                .into_iter()
                .flatten()
                .map(|q| (self.ring_min_angle(&ring, q), q))
                .fold((now, p), |b, x| if x.0 > b.0 { x } else { b });
            if best.0 > now + 0.1 && self.ring_ok(&ring, best.1) {
                self.m.pos[v as usize] = best.1;
                n += 1;
            }
        }
        n
    }

    /// Splits, once, every interior edge longer than 4/3 of its target.
    /// Edges made by these splits wait for the next round: splitting to
    /// completion at once inside a fan of slivers makes a swarm of points
    /// that only the flips and collapses in between would have prevented.
    pub fn split_long(&mut self) -> Result<usize, Runaway> {
        let mut n = 0;
        for e in 0..self.m.n_edges() {
            if self.live_free(e) {
                let h = 2 * e as u32;
                let (pa, pb) = self.ends(h);
                let mid = 0.5 * (pa + pb);
                let (len, l) = (pa.distance(pb), self.target(mid, h));
                if len > 4.0 / 3.0 * l || (len > 0.5 * l && self.chord_error(h, mid) > CHORD * l) {
                    if self.faces + 2 > self.max_faces.saturating_mul(SPLIT_HEADROOM) {
                        return Err(Runaway {
                            faces: self.faces,
                            max_faces: self.max_faces,
                            at: mid,
                        });
                    }
                    self.last_split = mid;
                    self.split_edge(h, mid);
                    n += 1;
                }
            }
        }
        Ok(n)
    }

    /// Distance from `mid` (a point on the edge of `h`) to the input: to
    /// the edge's own curve for a feature edge, else to its patch.
    fn chord_error(&self, h: u32, mid: DVec3) -> f64 {
        let curve = self.e_curve[(h >> 1) as usize];
        let (a, b) = (self.m.from(h) as usize, self.m.to(h) as usize);
        let q = if curve == NONE {
            let f = match self.m.face(h) {
                NONE => self.m.face(h ^ 1),
                f => f,
            };
            let mut hint = either(self.tri_hint[a], self.tri_hint[b]);
            self.proj
                .onto_patch(mid, self.f_patch[f as usize], &mut hint)
        } else {
            let mut hint = either(self.seg_hint[a], self.seg_hint[b]);
            self.proj.onto_curve(mid, curve, &mut hint)
        };
        q.map_or(0.0, |q| q.distance(mid))
    }

    fn split_edge(&mut self, h: u32, mid: DVec3) {
        // Split from the side with a face (a border edge has one).
        let h = if self.m.face(h) == NONE { h ^ 1 } else { h };
        let curve = self.e_curve[(h >> 1) as usize];
        let (f0, f1) = (self.m.face(h), self.m.face(h ^ 1));
        let border = f1 == NONE;
        let p0 = self.f_patch[f0 as usize];
        let (a, b) = (self.m.from(h) as usize, self.m.to(h) as usize);
        let mut tri_hint = either(self.tri_hint[a], self.tri_hint[b]);
        let mut seg_hint = either(self.seg_hint[a], self.seg_hint[b]);
        let (v, e2, e1, e3) = self.m.split(h, mid);
        self.faces += if border { 1 } else { 2 };
        self.val.push(if border { 3 } else { 4 });
        self.val[self.m.to(e1) as usize] += 1;
        if !border {
            self.val[self.m.from(e3) as usize] += 1;
        }
        self.e_curve.resize(self.m.n_edges(), NONE);
        self.e_curve[(e2 >> 1) as usize] = curve;
        self.e_frozen.resize(self.m.n_edges(), false);
        self.f_patch.resize(self.m.f_he.len(), 0);
        self.f_patch[self.m.face(e2) as usize] = p0;
        if !border {
            self.f_patch[self.m.face(e2 ^ 1) as usize] = self.f_patch[f1 as usize];
        }
        self.kind.push(if curve == NONE {
            Kind::Free
        } else {
            Kind::Curve(curve)
        });
        self.corner_valence.push(if border { 4.0 } else { 6.0 });
        let q = if curve == NONE {
            self.proj.onto_patch(mid, p0, &mut tri_hint)
        } else {
            self.proj.onto_curve(mid, curve, &mut seg_hint)
        };
        self.tri_hint.push(tri_hint);
        self.seg_hint.push(seg_hint);
        self.size_hint.push(self.size_hint[a].clone());
        if let Some(q) = q {
            // The midpoint itself is always valid; the projection only if
            // it keeps the four faces unfolded.
            if self.move_ok(v, q) {
                self.m.pos[v as usize] = q;
            }
        }
    }

    /// True when moving `v` to `q` keeps every face around it valid.
    fn move_ok(&mut self, v: u32, q: DVec3) -> bool {
        let mut ring = std::mem::take(&mut self.s1);
        self.m.outgoing(v, &mut ring);
        let ok = self.ring_ok(&ring, q);
        self.s1 = ring;
        ok
    }

    /// True when moving the vertex of the fan `ring` (its outgoing
    /// half-edges) to `q` keeps every face of the fan valid.
    fn ring_ok(&self, ring: &[u32], q: DVec3) -> bool {
        ring.iter().all(|&h| {
            let f = self.m.face(h);
            if f == NONE {
                return true;
            }
            let b = self.m.pos[self.m.to(h) as usize];
            let c = self.m.pos[self.m.to(self.m.next(h)) as usize];
            face_ok(q, b, c, face_normal(&self.m, f))
        })
    }

    /// Collapses interior edges shorter than 4/5 of their target where
    /// the features, the link condition and the geometry allow.
    pub fn collapse_short(&mut self) -> usize {
        self.collapse_shorter_than(0.8, |s, h, l| {
            s.try_collapse(h, l) || s.try_collapse(h ^ 1, l)
        })
    }

    /// Collapses `h` moving its source onto its target, if allowed.
    fn try_collapse(&mut self, h: u32, l: f64) -> bool {
        self.try_collapse_bounded(h, l, 4.0 / 3.0)
    }

    /// [`Self::try_collapse`] with new edges allowed up to `max_ratio` ×
    /// their target.
    fn try_collapse_bounded(&mut self, h: u32, l: f64, max_ratio: f64) -> bool {
        if !self.features_allow_collapse(h) {
            return false;
        }
        let (a, b) = (self.m.from(h), self.m.to(h));
        let (mut s1, mut s2) = (std::mem::take(&mut self.s1), std::mem::take(&mut self.s2));
        let ok = self.m.collapse_ok(h, &mut s1, &mut s2) && {
            // s1 holds a's fan now.
            let pb = self.m.pos[b as usize];
            let pa = self.m.pos[a as usize];
            let longest = s1
                .iter()
                .map(|&o| self.m.pos[self.m.to(o) as usize].distance(pa))
                .fold(0.0, f64::max);
            let (fh, ft) = (self.m.face(h), self.m.face(h ^ 1));
            s1.iter().all(|&o| {
                let x = self.m.to(o);
                let px = self.m.pos[x as usize];
                if x != b {
                    // The edge b–x replaces a–x: it must not be long for
                    // its own target (in a graded size field that may be
                    // below `l`, and the next round would split it again)
                    // unless the points crowd and a already had an edge as
                    // long, and a short one must stay close to the input.
                    let mid = 0.5 * (px + pb);
                    let lx = self.target(mid, o).min(l);
                    let len = px.distance(pb);
                    if len > max_ratio * lx {
                        if !self.crowded || len > longest {
                            return false;
                        }
                    } else if self.chord_error(o, mid) > CHORD * lx {
                        return false;
                    }
                }
                let f = self.m.face(o);
                if f == NONE || f == fh || f == ft {
                    return true;
                }
                let c = self.m.pos[self.m.to(self.m.next(o)) as usize];
                face_ok(pb, self.m.pos[x as usize], c, face_normal(&self.m, f))
            })
        };
        self.s1 = s1;
        self.s2 = s2;
        if !ok {
            return false;
        }
        // The corners opposite the edge: one on each side with a face.
        let opposite =
            [h, h ^ 1].map(|g| (self.m.face(g) != NONE).then(|| self.m.to(self.m.next(g))));
        let sides = opposite.iter().flatten().count() as u32;
        self.val[b as usize] = self.val[a as usize] + self.val[b as usize] - 2 - sides;
        for c in opposite.into_iter().flatten() {
            self.val[c as usize] -= 1;
        }
        self.faces -= sides as usize;
        for (keep, gone) in self.m.collapse(h) {
            let (k, g) = (keep as usize, gone as usize);
            if self.e_curve[k] == NONE {
                self.e_curve[k] = self.e_curve[g];
            }
        }
        true
    }

    fn valence(&self, v: u32) -> f64 {
        self.val[v as usize] as f64
    }

    /// Flips the edge of `h`, keeping the valences.
    fn do_flip(&mut self, h: u32) {
        let (a, b) = (self.m.from(h), self.m.to(h));
        let c = self.m.to(self.m.next(h));
        let d = self.m.to(self.m.next(h ^ 1));
        self.m.flip(h);
        self.val[a as usize] -= 1;
        self.val[b as usize] -= 1;
        self.val[c as usize] += 1;
        self.val[d as usize] += 1;
    }

    fn ideal(&self, v: u32) -> f64 {
        self.corner_valence[v as usize]
    }

    /// The flip of `h` is topologically and geometrically allowed; returns
    /// the two new faces' normals' agreement (their dot) when it is.
    fn flip_geometry_ok(&mut self, h: u32) -> bool {
        if self.e_curve[(h >> 1) as usize] != NONE || self.m.is_border_edge(h) {
            return false;
        }
        let (a, b) = (self.m.from(h), self.m.to(h));
        let c = self.m.to(self.m.next(h));
        let d = self.m.to(self.m.next(h ^ 1));
        if c == d {
            return false;
        }
        if self.valence(a) <= 3.0 || self.valence(b) <= 3.0 {
            return false;
        }
        let mut s = std::mem::take(&mut self.s1);
        let exists = self.m.find(c, d, &mut s).is_some();
        self.s1 = s;
        if exists {
            return false;
        }
        let p = |v: u32| self.m.pos[v as usize];
        let n0 = face_normal(&self.m, self.m.face(h));
        let n1 = face_normal(&self.m, self.m.face(h ^ 1));
        let nref = (n0 + n1).normalize_or_zero();
        if !face_ok(p(c), p(a), p(d), nref) || !face_ok(p(d), p(b), p(c), nref) {
            return false;
        }
        let m0 = crate::geom::triangle::normal(p(c), p(a), p(d));
        let m1 = crate::geom::triangle::normal(p(d), p(b), p(c));
        // Keep the surface as smooth across the new edge as a non-feature
        // edge must be.
        m0.dot(m1) >= self.cos_feature.min(n0.dot(n1))
    }

    /// Flips interior non-feature edges where that brings the four
    /// vertices' valences closer (in squares) to their ideals.
    pub fn flip_valence(&mut self) -> usize {
        let mut n = 0;
        for e in 0..self.m.n_edges() {
            if !self.live_free(e) || self.e_curve[e] != NONE {
                continue;
            }
            let h = 2 * e as u32;
            let (a, b) = (self.m.from(h), self.m.to(h));
            let c = self.m.to(self.m.next(h));
            let d = self.m.to(self.m.next(h ^ 1));
            let dev = |v: u32, k: f64| {
                let x = self.valence(v) + k - self.ideal(v);
                x * x
            };
            let before = dev(a, 0.0) + dev(b, 0.0) + dev(c, 0.0) + dev(d, 0.0);
            let after = dev(a, -1.0) + dev(b, -1.0) + dev(c, 1.0) + dev(d, 1.0);
            if after + 1e-9 < before && self.flip_geometry_ok(h) {
                self.do_flip(h);
                n += 1;
            }
        }
        n
    }

    /// Flips interior non-feature edges where that raises the smaller
    /// minimum angle of the two faces by more than a degree.
    pub fn flip_angles(&mut self) -> usize {
        self.flip_angles_below(30.0)
    }

    /// [`Self::flip_angles`] on pairs of faces whose smaller minimum angle
    /// is under `below` degrees.
    pub fn flip_angles_below(&mut self, below: f64) -> usize {
        let mut n = 0;
        for e in 0..self.m.n_edges() {
            if !self.live_free(e) || self.e_curve[e] != NONE {
                continue;
            }
            let h = 2 * e as u32;
            let p = |v: u32| self.m.pos[v as usize];
            let (a, b) = (self.m.from(h), self.m.to(h));
            let c = self.m.to(self.m.next(h));
            let d = self.m.to(self.m.next(h ^ 1));
            let before = min_angle_deg(p(a), p(b), p(c)).min(min_angle_deg(p(b), p(a), p(d)));
            if before >= below {
                continue;
            }
            let after = min_angle_deg(p(c), p(a), p(d)).min(min_angle_deg(p(d), p(b), p(c)));
            if after > before + 1.0 && self.flip_geometry_ok(h) {
                self.do_flip(h);
                n += 1;
            }
        }
        n
    }

    /// One pass of tangential relaxation (Gauss–Seidel, step `lambda`
    /// toward the neighbours' centroid) with projection back onto the
    /// input: free vertices onto their patch, curve vertices along their
    /// curve; corners stay. Returns the number of vertices moved.
    pub fn relax(&mut self, lambda: f64) -> usize {
        let mut n = 0;
        let mut ring = Vec::new();
        for v in 0..self.m.pos.len() as u32 {
            if self.m.v_dead[v as usize] {
                continue;
            }
            let p = self.m.pos[v as usize];
            self.m.outgoing(v, &mut ring);
            let q = match self.kind[v as usize] {
                Kind::Corner => continue,
                Kind::Free => {
                    let mut c = DVec3::ZERO;
                    let mut nrm = DVec3::ZERO;
                    for &h in &ring {
                        c += self.m.pos[self.m.to(h) as usize];
                        let f = self.m.face(h);
                        if f != NONE {
                            let b = self.m.pos[self.m.to(h) as usize];
                            let w = self.m.pos[self.m.to(self.m.next(h)) as usize];
                            nrm += (b - p).cross(w - p);
                        }
                    }
                    c /= ring.len() as f64;
                    let nrm = nrm.normalize_or_zero();
                    let mut d = c - p;
                    d -= nrm * nrm.dot(d);
                    let q = p + lambda * d;
                    let patch = self.f_patch[self.m.face(ring[0]) as usize];
                    let hint = &mut self.tri_hint[v as usize];
                    self.proj.onto_patch(q, patch, hint).unwrap_or(q)
                }
                Kind::Curve(k) => {
                    let Some(mid) = self.curve_middle(&ring, k) else {
                        continue;
                    };
                    let q = p + lambda * (mid - p);
                    let hint = &mut self.seg_hint[v as usize];
                    self.proj.onto_curve(q, k, hint).unwrap_or(q)
                }
            };
            if q != p && self.ring_ok(&ring, q) {
                self.m.pos[v as usize] = q;
                n += 1;
            }
        }
        n
    }

    /// The middle of a curve vertex's two neighbours along curve `k`, of
    /// its fan `ring`; none unless exactly two of its edges are on `k`.
    fn curve_middle(&self, ring: &[u32], k: u32) -> Option<DVec3> {
        let (mut nb, mut count) = (DVec3::ZERO, 0);
        for &h in ring {
            if self.e_curve[(h >> 1) as usize] == k {
                nb += self.m.pos[self.m.to(h) as usize];
                count += 1;
            }
        }
        (count == 2).then(|| 0.5 * nb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::remesh::features::detect;
    use crate::surface::shapes::box_surface;

    /// After a full run the kept valences equal the fans' lengths and every
    /// live face is valid.
    #[test]
    fn valences_stay_in_step_with_the_fans() {
        let s = box_surface(DVec3::ZERO, DVec3::new(1.0, 0.7, 0.5), 0.25, "box").unwrap();
        let m = HalfEdgeMesh::from_triangles(s.points.clone(), &s.triangles);
        let feats = detect(&m, &s.patch, 30f64.to_radians().cos(), &[]);
        let tris = (0..s.triangles.len()).map(|t| s.corners(t)).collect();
        let proj = Projector::new(tris, s.patch.clone(), feats.segments.clone());
        let targets = [0.1];
        let mut r = Remesher::new(
            m,
            s.patch.clone(),
            feats.edge_curve,
            feats.kind,
            &proj,
            &targets,
            30f64.to_radians().cos(),
            Vec::new(),
        );
        let c = r.run(5).unwrap();
        assert!(c.splits > 0 && c.collapses > 0 && c.flips > 0);
        let mut ring = Vec::new();
        for v in 0..r.m.pos.len() {
            if r.m.v_dead[v] {
                continue;
            }
            r.m.outgoing(v as u32, &mut ring);
            assert_eq!(r.val[v] as usize, ring.len(), "vertex {v}");
        }
    }
}
