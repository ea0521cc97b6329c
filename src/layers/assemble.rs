//! From directions and thickness limits to cells: the validity loop (shrink
//! a column until every prism on it is exactly positive and the front does
//! not cross itself or the wall), then the prisms as a `CellSoup`, the
//! front, and the per-patch report.
//!
//! Each face gets as many layers as the shortest of its three columns
//! allows. Where neighbouring faces have different counts, the taller
//! face's side quads above the shorter face are exposed: they become front
//! (split into two triangles, so the cavity's tetrahedra can meet them).

use super::directions::{Directions, SlidePlane};
use super::heights::Plan;
use super::prism::{cell_is_valid_from_face_centres, polyhedron_is_valid, prism_is_valid};
use super::proximity::Free;
use super::pyramids::{PyramidSite, PyramidSites};
use super::topology::{Topology, NONE};
use super::{LayerParams, LayerReport, Layers};
use crate::geom::intersect::triangles_intersect;
use crate::geom::predicates::orient3d;
use crate::geom::Incidence;
use crate::geom::{Aabb, Bvh};
use crate::mesh::cells::{CellSoup, NO_PATCH};
use crate::surface::Surface;
use glam::DVec3;
use rayon::prelude::*;

/// Shrink factor of a column's thickness per failed validity round.
const SHRINK: f64 = 0.7;
/// Validity rounds before an element is cut down to its valid layers.
const MAX_ROUNDS: usize = 40;
/// Fold (degrees between the two triangles' normals) past which an exposed
/// side quad split as a valley takes its other diagonal (`side_triangles`).
const DEEP_VALLEY_DEG: f64 = 20.0;
/// Rounds of the front self-intersection check that shrink columns...
const FRONT_ROUNDS: usize = 6;
/// ...and then rounds that take the layers off the elements still crossing.
const DROP_ROUNDS: usize = 3;

/// A corner of a cell face: (ray, level).
type Corner = (u32, u32);
/// A cell face polygon of 3 or 4 corners.
type Poly = ([Corner; 4], usize);

/// What a face of a layer cell is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Bottom,
    Top,
    /// The side from the element's ray `i` to ray `i + 1`.
    Side(usize),
}

/// Column heights under their current thickness limits.
struct State<'a> {
    surface: &'a Surface,
    topo: &'a Topology,
    dirs: &'a Directions,
    plan: &'a Plan,
    allowed: Vec<f64>,
    /// Cumulative heights per column, stride `stride`.
    stride: usize,
    cum: Vec<f64>,
    n_col: Vec<u32>,
    /// Per-element layer cap (lowered when a cell cannot be made valid).
    cap: Vec<u32>,
    /// Per-element layer cap that keeps the front manifold (see [`unpinch`]).
    pinch: Vec<u32>,
    /// Elements round each column: `ce[ce_start[c]..ce_start[c + 1]]`.
    ce_start: Vec<u32>,
    ce: Vec<u32>,
    /// The face each face makes a quad with, or [`NONE`] (fans: always).
    mate: Vec<u32>,
    /// Side of each paired face along its quad's dropped edge.
    mate_side: Vec<u8>,
}

impl State<'_> {
    fn update_col(&mut self, c: usize, scratch: &mut Vec<f64>) {
        let n = self.plan.limited(c, self.allowed[c], scratch);
        self.n_col[c] = n;
        self.cum[c * self.stride..c * self.stride + scratch.len()].copy_from_slice(scratch);
    }

    fn col(&self, ray: u32) -> usize {
        self.dirs.ray_col[ray as usize] as usize
    }

    /// Layers of element `e`: the fewest of its columns, under its caps,
    /// and no more than its quad partner's (a quad's two faces make one
    /// column of hexahedra, so they rise together).
    fn n_elem(&self, e: usize) -> u32 {
        let n = self.n_own(e);
        match self.mate[e] {
            NONE => n,
            g => n.min(self.n_own(g as usize)),
        }
    }

    /// Layers of element `e` on its own: the fewest of its columns, under
    /// its caps.
    fn n_own(&self, e: usize) -> u32 {
        self.dirs.elems[e]
            .rays()
            .iter()
            .map(|&r| self.n_col[self.col(r)])
            .min()
            .unwrap()
            .min(self.cap[e])
            .min(self.pinch[e])
    }

    /// Position of level `k` of ray `r`.
    fn pos(&self, r: u32, k: usize) -> DVec3 {
        let c = self.col(r);
        let base = self.surface.points[self.topo.col_vertex[c] as usize];
        if k == 0 {
            return base;
        }
        let h = self.cum[c * self.stride + k] * self.dirs.scale[r as usize];
        let mut p = base + self.dirs.dir[r as usize] * h;
        snap(&self.dirs.slide[c], base, &mut p);
        p
    }

    /// Point identity: a wall point is its surface id (all rays of a
    /// column start there); a layer point is (ray, level).
    fn key(&self, (r, k): Corner) -> u64 {
        if k == 0 {
            self.topo.col_vertex[self.col(r)] as u64
        } else {
            (1u64 << 63) | ((r as u64) << 24) | k as u64
        }
    }

    /// `p` with consecutive corners at one point merged.
    fn merge(&self, p: Poly) -> Poly {
        let mut out = [(0, 0); 4];
        let mut n = 0;
        for &q in &p.0[..p.1] {
            if n > 0 && self.key(out[n - 1]) == self.key(q) {
                continue;
            }
            out[n] = q;
            n += 1;
        }
        while n > 1 && self.key(out[n - 1]) == self.key(out[0]) {
            n -= 1;
        }
        (out, n)
    }

    /// Side `i` of element `e` between levels `k` and `k + 1`.
    fn side(&self, e: usize, i: usize, k: u32) -> Poly {
        let el = &self.dirs.elems[e];
        let (r, s) = (el.rays[i], el.rays[(i + 1) % el.n as usize]);
        self.merge(([(r, k), (s, k), (s, k + 1), (r, k + 1)], 4))
    }

    /// Top of element `e` at level `k`.
    fn top(&self, e: usize, k: u32) -> Poly {
        let el = &self.dirs.elems[e];
        let mut p = [(0, 0); 4];
        for (i, &r) in el.rays().iter().enumerate() {
            p[i] = (r, k);
        }
        self.merge((p, el.n as usize))
    }

    /// The faces of element `e`'s cell between levels `k` and `k + 1`,
    /// outward: bottom, top, sides; faces merged to fewer than three
    /// corners (a fan's wall edge or point) are left out.
    fn cell(&self, e: usize, k: u32, out: &mut Vec<(Poly, Role)>) {
        out.clear();
        let (mut b, n) = self.top(e, k);
        b[1..n].reverse();
        out.push(((b, n), Role::Bottom));
        out.push((self.top(e, k + 1), Role::Top));
        for i in 0..self.dirs.elems[e].n as usize {
            out.push((self.side(e, i, k), Role::Side(i)));
        }
        out.retain(|(p, _)| p.1 >= 3);
    }

    /// The faces of the hexahedron of quad face `f` (and its partner)
    /// between levels `k` and `k + 1`, outward, each with the element whose
    /// side (or top and bottom) it is: the quad's bottom and top (corners
    /// a, d, b, c with a-b the dropped edge) and the four sides. The top of
    /// the outermost layer is front: the caller splits it along the
    /// diagonal [`State::top_diagonal`] picks.
    fn hex_cell(&self, f: usize, k: u32, out: &mut Vec<(usize, Poly, Role)>) {
        out.clear();
        let g = self.mate[f] as usize;
        let (i, j) = (self.mate_side[f] as usize, self.mate_side[g] as usize);
        let (ef, eg) = (&self.dirs.elems[f], &self.dirs.elems[g]);
        let (a, b, c) = (ef.rays[i], ef.rays[(i + 1) % 3], ef.rays[(i + 2) % 3]);
        let d = eg.rays[(j + 2) % 3];
        let quad = |l: u32| -> Poly { ([(a, l), (d, l), (b, l), (c, l)], 4) };
        let (mut bottom, _) = quad(k);
        bottom[1..4].reverse();
        out.push((f, (bottom, 4), Role::Bottom));
        out.push((f, quad(k + 1), Role::Top));
        for s in (0..3).filter(|&s| s != i) {
            out.push((f, self.side(f, s, k), Role::Side(s)));
        }
        for s in (0..3).filter(|&s| s != j) {
            out.push((g, self.side(g, s, k), Role::Side(s)));
        }
    }

    /// The corner positions of each of `polys`.
    fn poly_points<'p>(&self, polys: impl Iterator<Item = &'p Poly>) -> Vec<Vec<DVec3>> {
        polys
            .map(|p| {
                p.0[..p.1]
                    .iter()
                    .map(|&(r, l)| self.pos(r, l as usize))
                    .collect()
            })
            .collect()
    }

    /// True when the quad of face `f` may carry hexahedra: every layer is
    /// a valid hexahedron (exactly positive face pyramids from its centre,
    /// each face fanned from its own centre: see
    /// `cell_is_valid_from_face_centres`; the two-diagonal star test would
    /// refuse every first layer thinner than the wall quad's warp). The
    /// outermost top needs no test of its own: [`State::top_diagonal`]
    /// always finds a split that is a ridge or flat.
    fn hex_is_valid(&self, f: usize) -> bool {
        let n = self.n_elem(f);
        let mut polys = Vec::with_capacity(6);
        (0..n).all(|k| {
            self.hex_cell(f, k, &mut polys);
            let pts = self.poly_points(polys.iter().map(|(_, p, _)| p));
            let refs: Vec<&[DVec3]> = pts.iter().map(|v| &v[..]).collect();
            cell_is_valid_from_face_centres(&refs)
        })
    }

    /// True when the outermost layer of quad face `f`'s column is at least
    /// `min_ratio` of its top's mean edge thick (the mean of its four
    /// corners' last steps; `f` has layers).
    fn top_is_thick(&self, f: usize, min_ratio: f64) -> bool {
        let top = self.hex_top(f);
        let hi = top.map(|(r, l)| self.pos(r, l as usize));
        let lo = top.map(|(r, l)| self.pos(r, l as usize - 1));
        let h: f64 = (0..4).map(|i| hi[i].distance(lo[i])).sum();
        let e: f64 = (0..4).map(|i| hi[i].distance(hi[(i + 1) % 4])).sum();
        h >= min_ratio * e
    }

    /// Whether the front split of the top of quad face `f`'s hexahedral
    /// column (corners 0..4 as [`State::hex_cell`] gives them) runs along
    /// corners 1-3, the other diagonal, rather than 0-2, the pair's own
    /// (its two faces' own top triangles, the front they would have as
    /// prisms). The split must be a ridge or flat seen from the cavity:
    /// across a valley the frontal mesher may close the fold with one flat
    /// tetrahedron on both triangles, two faces shared by the same two
    /// cells, which OpenFOAM refuses. Of four points not coplanar exactly
    /// one diagonal is a ridge (the two folds' orientations are opposite),
    /// so the pair's own is kept where it is a ridge or flat, the other
    /// taken where it is a valley; a flat square's top, coplanar up to
    /// round-off, is a valley half the time.
    fn top_diagonal(&self, f: usize) -> bool {
        let [a, d, b, c] = self.hex_top(f).map(|(r, l)| self.pos(r, l as usize));
        orient3d(a, d, b, c) > 0.0
    }

    /// The outermost top of quad face `f`'s column, corners a, d, b, c as
    /// in [`State::hex_cell`].
    fn hex_top(&self, f: usize) -> [Corner; 4] {
        let n = self.n_elem(f);
        let g = self.mate[f] as usize;
        let (i, j) = (self.mate_side[f] as usize, self.mate_side[g] as usize);
        let (ef, eg) = (&self.dirs.elems[f], &self.dirs.elems[g]);
        [
            ef.rays[i],
            eg.rays[(j + 2) % 3],
            ef.rays[(i + 1) % 3],
            ef.rays[(i + 2) % 3],
        ]
        .map(|r| (r, n))
    }

    /// The first layer of element `e` whose cell is not valid, if any.
    fn first_invalid(&self, e: usize) -> Option<u32> {
        let n = self.n_elem(e);
        if e < self.topo.faces.len() {
            let r = self.dirs.elems[e].rays;
            let mut lo = [0, 1, 2].map(|i| self.pos(r[i], 0));
            for k in 0..n as usize {
                let hi = [0, 1, 2].map(|i| self.pos(r[i], k + 1));
                let p = [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]];
                if !prism_is_valid(&p) {
                    return Some(k as u32);
                }
                lo = hi;
            }
            return None;
        }
        let mut polys = Vec::with_capacity(6);
        for k in 0..n {
            self.cell(e, k, &mut polys);
            let pts = self.poly_points(polys.iter().map(|(p, _)| p));
            let refs: Vec<&[DVec3]> = pts.iter().map(|v| &v[..]).collect();
            if !polyhedron_is_valid(&refs) {
                return Some(k);
            }
        }
        None
    }

    /// Elements round the columns `cols`.
    fn elems_around(&self, cols: &[u32]) -> Vec<u32> {
        let mut es: Vec<u32> = cols
            .iter()
            .flat_map(|&c| {
                self.ce[self.ce_start[c as usize] as usize..self.ce_start[c as usize + 1] as usize]
                    .iter()
                    .copied()
            })
            .collect();
        es.sort_unstable();
        es.dedup();
        es
    }

    /// Columns of element `e`.
    fn cols_of(&self, e: usize) -> impl Iterator<Item = usize> + '_ {
        self.dirs.elems[e].rays().iter().map(|&r| self.col(r))
    }
}

/// The triangles of a polygon of 3 or 4 corners, and how many.
fn triangles(p: Poly) -> ([[Corner; 3]; 2], usize) {
    let q = p.0;
    match p.1 {
        3 => ([[q[0], q[1], q[2]], [q[0], q[1], q[2]]], 1),
        4 => (split_quad([q[0], q[1], q[2], q[3]]), 2),
        _ => ([[q[0]; 3]; 2], 0),
    }
}

/// Keeps a slid point's plane coordinate bit for bit when the plane is an
/// axis plane.
fn snap(planes: &[SlidePlane], base: DVec3, p: &mut DVec3) {
    for pl in planes {
        if let Some(a) = pl.axis {
            p[a] = base[a];
        }
    }
}

/// Runs the validity loop and emits the cells, front and report. `mate`
/// pairs faces into quads (see `quads`; empty for none): a pair gets one
/// layer count and, where its hexahedra are valid, hexahedra.
pub fn assemble(
    surface: &Surface,
    topo: &Topology,
    dirs: &Directions,
    plan: &Plan,
    free: &Free,
    params: &LayerParams,
    mate: &[u32],
) -> Layers {
    let nc = topo.n_cols();
    let ne = dirs.elems.len();
    let (mate, mate_side) = pair_elements(dirs, topo.faces.len(), mate);
    let stride = plan.layers.iter().copied().max().unwrap_or(0) as usize + 1;
    // Elements round each column.
    let cols_of = |e: &super::fans::Elem| {
        let mut c: Vec<u32> = e.rays().iter().map(|&r| dirs.ray_col[r as usize]).collect();
        c.sort_unstable();
        c.dedup();
        c
    };
    let Incidence {
        start: ce_start,
        items: ce,
    } = Incidence::from_pairs(nc, || {
        dirs.elems
            .iter()
            .enumerate()
            .flat_map(|(i, e)| cols_of(e).into_iter().map(move |c| (c, i as u32)))
    });
    let mut st = State {
        surface,
        topo,
        dirs,
        plan,
        allowed: free.allowed.clone(),
        stride,
        cum: vec![0.0; nc * stride],
        n_col: vec![0; nc],
        // Faces the caller keeps bare start (and stay) at no layer.
        cap: (0..ne)
            .map(|e| match params.bare_faces.get(e) {
                Some(true) => 0,
                _ => u32::MAX,
            })
            .collect(),
        pinch: vec![u32::MAX; ne],
        ce_start,
        ce,
        mate,
        mate_side,
    };
    let mut scratch = Vec::new();
    for c in 0..nc {
        st.update_col(c, &mut scratch);
    }
    let mut cut_valid = vec![false; nc];
    let mut cut_front = vec![false; nc];

    let mut dirty: Vec<u32> = (0..ne as u32).collect();
    let mut crossings = 0;
    for round in 0..FRONT_ROUNDS + DROP_ROUNDS {
        let t0 = std::time::Instant::now();
        validity_loop(&mut st, &mut dirty, &mut cut_valid, &mut scratch);
        unpinch(&mut st);
        let t1 = std::time::Instant::now();
        let front = build_front(&st, params);
        let bad = front_conflicts(&st, &front);
        tracing::debug!(
            "layers round {round}: validity {:.2} s, front check {:.2} s, {} columns on crossing fronts",
            (t1 - t0).as_secs_f64(),
            t1.elapsed().as_secs_f64(),
            bad.len()
        );
        crossings = bad.len();
        if bad.is_empty() || round + 1 == FRONT_ROUNDS + DROP_ROUNDS {
            break;
        }
        for &c in &bad {
            cut_front[c as usize] = true;
        }
        if round < FRONT_ROUNDS {
            for &c in &bad {
                st.allowed[c as usize] *= SHRINK;
                st.update_col(c as usize, &mut scratch);
            }
            dirty = st.elems_around(&bad);
        } else {
            // Shrinking did not untangle them: the elements there get no layers.
            for e in st.elems_around(&bad) {
                st.cap[e as usize] = 0;
            }
            dirty.clear();
        }
    }
    if crossings > 0 {
        tracing::warn!(
            "layers: {crossings} columns still on crossing front triangles (does the surface intersect itself?)"
        );
    }

    let mut layers = emit(&st, params, free, [&cut_valid, &cut_front]);
    layers.front_crossings = crossings;
    layers.thin_fan_columns = thin_fans(&st);
    layers
}

/// The quad pairing of the faces as elements: a pair is kept only where
/// the two faces are still neighbours across the dropped edge after the
/// fans (a fanned edge puts fan elements between them) and use the same
/// two rays there. Returns the partner and the shared side of each element.
fn pair_elements(dirs: &Directions, nf: usize, mate: &[u32]) -> (Vec<u32>, Vec<u8>) {
    let ne = dirs.elems.len();
    let mut out = vec![NONE; ne];
    let mut side = vec![0u8; ne];
    for (f, &g) in mate.iter().enumerate().take(nf) {
        if g == NONE || (g as usize) < f {
            continue;
        }
        let (ef, eg) = (&dirs.elems[f], &dirs.elems[g as usize]);
        let Some(i) = (0..3).find(|&i| ef.nbr[i] == g) else {
            continue;
        };
        let Some(j) = (0..3).find(|&j| eg.nbr[j] == f as u32) else {
            continue;
        };
        // Side i of f runs a -> b, side j of g runs b -> a.
        if ef.rays[i] != eg.rays[(j + 1) % 3] || ef.rays[(i + 1) % 3] != eg.rays[j] {
            continue;
        }
        out[f] = g;
        out[g as usize] = f as u32;
        side[f] = i as u8;
        side[g as usize] = j as u8;
    }
    (out, side)
}

/// Shortest over longest edge of a fan element's outer face below which
/// its fan is dropped (see [`thin_fans`]).
const THIN_FAN: f64 = 0.2;

/// Columns of fan elements cut below their planned layers whose outer
/// face came out as a sliver: the layers there were cut so thin (a narrow
/// ledge, layers meeting across a gap) that the fan's arc steps are far
/// shorter than the wall edge. The frontal mesher cannot close a front of
/// such strips with good tetrahedra, so the caller regrows the layers with
/// those columns unfanned (one averaged ray, as on a smooth edge). Fans
/// that got all their layers stay, however thin: that is what was asked.
fn thin_fans(st: &State) -> Vec<u32> {
    let nf = st.topo.faces.len();
    let mut cols: Vec<u32> = (nf..st.dirs.elems.len())
        .filter(|&e| {
            let k = st.n_elem(e) as usize;
            let planned = st
                .cols_of(e)
                .map(|c| st.plan.layers[c] as usize)
                .min()
                .unwrap_or(0);
            if k == 0 || k >= planned {
                return false;
            }
            let rays = st.dirs.elems[e].rays();
            let p: Vec<DVec3> = rays.iter().map(|&r| st.pos(r, k)).collect();
            // Sides between two distinct rays (a side on one ray twice has
            // no length by construction).
            let lens: Vec<f64> = (0..p.len())
                .filter(|&i| rays[i] != rays[(i + 1) % p.len()])
                .map(|i| p[i].distance(p[(i + 1) % p.len()]))
                .collect();
            let (lo, hi) = lens
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
            lo < THIN_FAN * hi
        })
        .flat_map(|e| st.cols_of(e).map(|c| c as u32).collect::<Vec<_>>())
        .collect();
    cols.sort_unstable();
    cols.dedup();
    cols
}

/// Shrinks columns under invalid cells until all cells of the `dirty`
/// elements are valid; elements still invalid after `MAX_ROUNDS` are
/// capped at their valid layers.
fn validity_loop(st: &mut State, dirty: &mut Vec<u32>, cut: &mut [bool], scratch: &mut Vec<f64>) {
    for round in 0..=MAX_ROUNDS {
        if dirty.is_empty() {
            return;
        }
        let bad: Vec<(u32, u32)> = dirty
            .par_iter()
            .filter_map(|&e| st.first_invalid(e as usize).map(|k| (e, k)))
            .collect();
        if bad.is_empty() {
            return;
        }
        if round == MAX_ROUNDS {
            for &(e, k) in &bad {
                st.cap[e as usize] = k;
            }
            return;
        }
        let mut cols: Vec<u32> = bad
            .iter()
            .flat_map(|&(e, _)| st.cols_of(e as usize).map(|c| c as u32).collect::<Vec<_>>())
            .collect();
        cols.sort_unstable();
        cols.dedup();
        for &c in &cols {
            st.allowed[c as usize] *= SHRINK;
            cut[c as usize] = true;
            st.update_col(c as usize, scratch);
        }
        *dirty = st.elems_around(&cols);
    }
}

/// Lowers elements until the front is manifold along every ray.
///
/// Between levels `k` and `k + 1` of ray `r`, the elements on `r` taller
/// than `k` must be one connected run (through neighbours on `r`): two
/// runs separated by shorter elements on both sides would touch only
/// along that ray segment, and four exposed step quads would share it (a
/// non-manifold front edge the cavity cannot be closed over). Every run
/// but the largest is cut down to `k` layers; cutting changes the runs
/// elsewhere, so this repeats until nothing changes. Lowering never makes
/// a valid cell invalid.
fn unpinch(st: &mut State) {
    let elems = &st.dirs.elems;
    let nr = st.dirs.dir.len();
    // Elements on each ray: `re[re_start[r]..re_start[r + 1]]`.
    let Incidence {
        start: re_start,
        items: re,
    } = Incidence::from_pairs(nr, || {
        elems
            .iter()
            .enumerate()
            .flat_map(|(e, el)| el.rays().iter().map(move |&r| (r, e as u32)))
    });
    let mut comp: Vec<u32> = Vec::new();
    let mut stack: Vec<u32> = Vec::new();
    loop {
        let mut changed = false;
        for r in 0..nr {
            let on = &re[re_start[r] as usize..re_start[r + 1] as usize];
            if on.len() < 2 {
                continue;
            }
            let top = on.iter().map(|&e| st.n_elem(e as usize)).max().unwrap();
            for k in 0..top {
                // Runs of the elements on `r` taller than `k`: a
                // component label per element of `on`.
                comp.clear();
                comp.resize(on.len(), u32::MAX);
                let mut sizes: Vec<(usize, u32)> = Vec::new();
                for start in 0..on.len() {
                    if comp[start] != u32::MAX || st.n_elem(on[start] as usize) <= k {
                        continue;
                    }
                    let label = sizes.len() as u32;
                    comp[start] = label;
                    let mut size = 0;
                    stack.clear();
                    stack.push(start as u32);
                    while let Some(i) = stack.pop() {
                        size += 1;
                        let el = &elems[on[i as usize] as usize];
                        let m = el.n as usize;
                        for s in 0..m {
                            // Only sides through ray `r` join runs round it.
                            if el.rays[s] != r as u32 && el.rays[(s + 1) % m] != r as u32 {
                                continue;
                            }
                            let g = el.nbr[s];
                            if g == NONE || st.n_elem(g as usize) <= k {
                                continue;
                            }
                            if let Some(j) = on.iter().position(|&x| x == g) {
                                if comp[j] == u32::MAX {
                                    comp[j] = label;
                                    stack.push(j as u32);
                                }
                            }
                        }
                    }
                    sizes.push((size, label));
                }
                if sizes.len() < 2 {
                    continue;
                }
                // Keep the largest run (the first found on a tie).
                let keep = sizes
                    .iter()
                    .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))
                    .unwrap()
                    .1;
                for (i, &e) in on.iter().enumerate() {
                    if comp[i] != u32::MAX && comp[i] != keep {
                        st.pinch[e as usize] = k;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            return;
        }
    }
}

/// A front triangle by (ray, level) corners.
type FrontTri = [Corner; 3];

/// Levels of side `i` of element `e` that are exposed (front or open
/// side), or `None` when the side is an open side with a patch.
fn exposed_from(st: &State, params: &LayerParams, e: usize, i: usize) -> Option<u32> {
    let g = st.dirs.elems[e].nbr[i];
    if g != NONE {
        Some(st.n_elem(g as usize))
    } else if side_patch(st, params, e, i).0 == NO_PATCH {
        Some(0)
    } else {
        None
    }
}

/// The front: each element's top at its layer count, the exposed step
/// quads (two triangles each), and open side quads when the cavity closes
/// them.
fn build_front(st: &State, params: &LayerParams) -> Vec<FrontTri> {
    let mut out = Vec::with_capacity(st.dirs.elems.len());
    for (e, el) in st.dirs.elems.iter().enumerate() {
        let n = st.n_elem(e);
        let (t, m) = triangles(st.top(e, n));
        out.extend_from_slice(&t[..m]);
        // A pair whose own split is a valley has its top split along the
        // other diagonal if it becomes a hexahedral column, which is
        // decided after the loop: both splits are checked.
        let g = st.mate[e];
        if g != NONE && e < g as usize && n > 0 && st.top_diagonal(e) {
            out.extend_from_slice(&split_quad_other(st.hex_top(e)));
        }
        for i in 0..el.n as usize {
            let Some(lo) = exposed_from(st, params, e, i) else {
                continue;
            };
            for k in lo..n {
                let (t, m) = side_triangles(st, e, k, st.side(e, i, k));
                out.extend_from_slice(&t[..m]);
            }
        }
    }
    out
}

fn split_quad<T: Copy>(q: [T; 4]) -> [[T; 3]; 2] {
    [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
}

/// The split of quad `q` along its other diagonal, corners 1-3.
fn split_quad_other<T: Copy>(q: [T; 4]) -> [[T; 3]; 2] {
    [[q[1], q[2], q[3]], [q[1], q[3], q[0]]]
}

/// The triangles of side `p` of the cell of element `e` at level `k`
/// where it is exposed to the cavity: split as [`split_quad`] does, unless
/// one of those two triangles has the cell's vertex centroid on its outer
/// side while both of the other diagonal's have it inside (the inner side
/// being the one at least three of the four triangles agree on) and that
/// diagonal is a ridge or flat seen from the cavity. A prism
/// at a concave corner whose columns splay (the building's spire foot) can
/// be exactly positive in all its decompositions and still have its
/// centre beyond one split triangle: OpenFOAM's face-pyramid check
/// refuses that face.
fn side_triangles(st: &State, e: usize, k: u32, p: Poly) -> ([[Corner; 3]; 2], usize) {
    let (t, m) = triangles(p);
    if m != 2 {
        return (t, m);
    }
    let rays = st.dirs.elems[e].rays();
    let corners = rays
        .iter()
        .flat_map(|&r| [st.pos(r, k as usize), st.pos(r, k as usize + 1)]);
    let x = corners.fold(DVec3::ZERO, |a, b| a + b) / (2 * rays.len()) as f64;
    let q = p.0;
    let other = split_quad_other(q);
    let side = |c: &[Corner; 3]| {
        let [a, b, d] = c.map(|(r, l)| st.pos(r, l as usize));
        orient3d(a, b, d, x).signum()
    };
    let (s0, s1) = (t.map(|c| side(&c)), other.map(|c| side(&c)));
    let sum: f64 = s0.iter().chain(&s1).sum();
    if sum.abs() < 2.0 {
        return (t, m);
    }
    let inner = sum.signum();
    // The other diagonal must fold as a ridge (or not at all) seen from
    // the cavity: across a valley the frontal mesher may lay one flat
    // tetrahedron on both triangles (two faces between the same cells).
    let [a, b, c, d] = q.map(|(r, l)| st.pos(r, l as usize));
    let fold = orient3d(b, c, d, a).signum();
    let ridge = fold != -inner;
    // A deep valley of the usual split (its halves more than
    // `DEEP_VALLEY_DEG` apart) invites one tetrahedron on both halves,
    // the two faces a flat cell joins twice: the building's crown ledge
    // had one at 78 degrees. The other diagonal is then a ridge, taken
    // where it keeps the centre inside.
    let deep = fold == inner && {
        let n0 = (b - a).cross(c - a);
        let n1 = (c - a).cross(d - a);
        n0.angle_between(n1) > DEEP_VALLEY_DEG.to_radians()
    };
    if ridge && (deep || s0.iter().any(|&v| v != inner)) && s1.iter().all(|&v| v == inner) {
        (other, 2)
    } else {
        (t, m)
    }
}

/// Patch of the open side faces on side `i` of element `e`, and whether
/// it is a slide plane's patch.
fn side_patch(st: &State, params: &LayerParams, e: usize, i: usize) -> (u32, bool) {
    let el = &st.dirs.elems[e];
    let (a, b) = (st.col(el.rays[i]), st.col(el.rays[(i + 1) % el.n as usize]));
    for p in &st.dirs.slide[a] {
        if st.dirs.slide[b]
            .iter()
            .any(|q| q.patch == p.patch && q.normal.dot(p.normal).abs() > 1.0 - 1e-12)
        {
            return (p.patch, true);
        }
    }
    (params.open_side_patch, false)
}

/// Columns of front triangles that cross another front triangle or a wall
/// triangle they share no point with (exact test).
fn front_conflicts(st: &State, front: &[FrontTri]) -> Vec<u32> {
    let s = st.surface;
    let fpos: Vec<[DVec3; 3]> = front
        .par_iter()
        .map(|t| t.map(|(r, k)| st.pos(r, k as usize)))
        .collect();
    let nfr = front.len();
    let mut boxes: Vec<Aabb> = fpos.iter().map(|p| Aabb::from_points(p.iter())).collect();
    // Wall triangles a column slides on lie under the layers by design.
    let mut planes: Vec<SlidePlane> = Vec::new();
    for pl in st.dirs.slide.iter().flatten() {
        if !planes
            .iter()
            .any(|q| q.patch == pl.patch && q.normal.dot(pl.normal).abs() > 1.0 - 1e-12)
        {
            planes.push(*pl);
        }
    }
    let slid: Vec<bool> = (0..s.triangles.len())
        .map(|t| {
            let c = s.corners(t);
            planes.iter().any(|pl| {
                c.iter()
                    .all(|&q| (pl.normal.dot(q - pl.point)).abs() <= 1e-12 * (1.0 + q.length()))
            })
        })
        .collect::<Vec<_>>();
    let any_slide = st.dirs.slide.iter().any(|s| !s.is_empty());
    boxes.extend((0..s.triangles.len()).map(|t| Aabb::from_points(s.corners(t).iter())));
    let bvh = Bvh::build(&boxes);
    let mut bad: Vec<u32> = (0..nfr)
        .into_par_iter()
        .flat_map_iter(|i| {
            let ki = front[i].map(|q| st.key(q));
            let mut hit = Vec::new();
            bvh.query_box(&boxes[i], |j| {
                let j = j as usize;
                if j < nfr {
                    if j <= i {
                        return;
                    }
                    let kj = front[j].map(|q| st.key(q));
                    if ki.iter().any(|x| kj.contains(x)) {
                        return;
                    }
                    if triangles_intersect(fpos[i], fpos[j]) {
                        hit.extend(
                            front[i]
                                .iter()
                                .chain(front[j].iter())
                                .map(|p| st.col(p.0) as u32),
                        );
                    }
                } else {
                    let t = j - nfr;
                    if any_slide && slid[t] {
                        return;
                    }
                    let kt = s.triangles[t].map(|v| v as u64);
                    if ki.iter().any(|x| kt.contains(x)) {
                        return;
                    }
                    if triangles_intersect(fpos[i], s.corners(t)) {
                        hit.extend(front[i].iter().map(|p| st.col(p.0) as u32));
                    }
                }
            });
            hit
        })
        .collect();
    bad.sort_unstable();
    bad.dedup();
    bad
}

/// Writes the cells, the front and the report.
fn emit(st: &State, params: &LayerParams, free: &Free, cuts: [&[bool]; 2]) -> Layers {
    let topo = st.topo;
    let s = st.surface;
    let nf = topo.faces.len();
    let ne = st.dirs.elems.len();
    let nr = st.dirs.dir.len();
    let n_elem: Vec<u32> = (0..ne).map(|e| st.n_elem(e)).collect();
    let mut used = vec![0u32; nr];
    for (e, el) in st.dirs.elems.iter().enumerate() {
        for &r in el.rays() {
            used[r as usize] = used[r as usize].max(n_elem[e]);
        }
    }
    let mut cells = CellSoup::new();
    cells.points = s.points.clone();
    let mut first_id = vec![0u32; nr];
    for (r, &u) in used.iter().enumerate() {
        first_id[r] = cells.points.len() as u32;
        for k in 1..=u as usize {
            cells.points.push(st.pos(r as u32, k));
        }
    }
    let id = |(r, k): Corner| -> u32 {
        if k == 0 {
            topo.col_vertex[st.col(r)]
        } else {
            first_id[r as usize] + k - 1
        }
    };

    let mut front: Vec<[u32; 3]> = Vec::with_capacity(nf);
    let mut plane_side_faces = Vec::new();
    let mut bare_wall = Vec::new();
    // Faces of one cell as (vertices, count, patch): no allocation per cell.
    let mut faces: Vec<([u32; 4], usize, u32)> = Vec::with_capacity(10);
    let mut polys = Vec::with_capacity(6);
    let n_cells: usize = n_elem.iter().map(|&n| n as usize).sum();
    cells.face_verts.reserve(n_cells * 18);
    cells.face_start.reserve(n_cells * 5);
    cells.face_patch.reserve(n_cells * 5);
    cells.cell_start.reserve(n_cells);
    cells.cell_zone.reserve(n_cells);
    // Quads whose every layer is a valid hexahedron are emitted as
    // hexahedra (from their lower-numbered face); the others stay prisms.
    // Under a top thinner than `min_top_ratio` of its size, too.
    let min_top = params.quads.as_ref().map_or(0.0, |q| q.min_top_ratio);
    // A thin top's valid hexahedra may go under a pyramid instead (see
    // `PyramidSites`): emitted last, as prisms, with the hexahedra beside.
    // Each pair's validity is tested once for both uses.
    let pyramids = params.quads.as_ref().is_some_and(|q| q.pyramids);
    let (hex_first, site_first): (Vec<bool>, Vec<bool>) = (0..ne)
        .into_par_iter()
        .map(|e| {
            let g = st.mate[e];
            if g == NONE || e >= g as usize || n_elem[e] == 0 {
                return (false, false);
            }
            let thick = st.top_is_thick(e, min_top);
            if !(thick || pyramids) || !st.hex_is_valid(e) {
                return (false, false);
            }
            (thick, !thick)
        })
        .unzip();
    // Each pair marked on both its faces.
    let both = |first: &[bool]| {
        let mut all = first.to_vec();
        for e in (0..ne).filter(|&e| first[e]) {
            all[st.mate[e] as usize] = true;
        }
        all
    };
    let (in_hex, in_site) = (both(&hex_first), both(&site_first));
    let hex_columns = hex_first.iter().filter(|&&h| h).count();
    let quads_as_prisms = (0..ne)
        .filter(|&e| {
            st.mate[e] != NONE && e < st.mate[e] as usize && !hex_first[e] && !site_first[e]
        })
        .count();
    if quads_as_prisms > 0 {
        let thin = (0..ne)
            .filter(|&e| {
                let g = st.mate[e];
                g != NONE
                    && e < g as usize
                    && n_elem[e] > 0
                    && !site_first[e]
                    && !st.top_is_thick(e, min_top)
            })
            .count();
        tracing::debug!(
            "layers: {quads_as_prisms} quads left as prisms, {thin} of them under a last layer thinner than {min_top} of their size"
        );
    }
    let mut cellp: Vec<(usize, Poly, Role)> = Vec::with_capacity(8);
    let mut col = Column {
        st,
        params,
        n_elem: &n_elem,
        id: &id,
        faces: &mut faces,
        polys: &mut polys,
        cellp: &mut cellp,
    };
    for e0 in 0..ne {
        let n = n_elem[e0];
        if (in_hex[e0] && !hex_first[e0]) || in_site[e0] {
            continue;
        }
        let kind = if hex_first[e0] {
            Kind::Hexahedra {
                flip_top: st.top_diagonal(e0),
            }
        } else {
            Kind::Prisms
        };
        col.emit(e0, kind, &mut cells, &mut front, &mut plane_side_faces);
        if n == 0 && e0 < nf {
            front.push(topo.faces[e0].col.map(|c| topo.col_vertex[c as usize]));
            bare_wall.push((front.len() - 1) as u32);
        }
    }
    // The sites of pyramids last, as prisms (what they stay where no
    // pyramid fits), each followed in `sites.hexes` by its hexahedra under
    // a quad top.
    let mut sites = PyramidSites {
        first_cell: cells.n_cells() as u32,
        hexes: CellSoup::new(),
        sites: Vec::new(),
    };
    let (mut no_front, mut no_plane) = (Vec::new(), Vec::new());
    for e0 in (0..ne).filter(|&e| site_first[e]) {
        let g = st.mate[e0] as usize;
        let c0 = cells.n_cells();
        let tops = [e0, g].map(|e| {
            col.emit(
                e,
                Kind::Prisms,
                &mut cells,
                &mut front,
                &mut plane_side_faces,
            )
            .expect("a site's columns have layers") as u32
        });
        let h0 = sites.hexes.n_cells();
        col.emit(
            e0,
            Kind::UnderPyramid,
            &mut sites.hexes,
            &mut no_front,
            &mut no_plane,
        );
        let quad = st.hex_top(e0).map(&id);
        debug_assert!(tops
            .iter()
            .all(|&t| front[t as usize].iter().all(|v| quad.contains(v))));
        sites.sites.push(PyramidSite {
            quad,
            tops,
            prisms: (cells.n_cells() - c0) as u32,
            hexes: (sites.hexes.n_cells() - h0) as u32,
        });
    }

    // Front points: tangential size and the last layer height under them.
    let npts = cells.points.len();
    let mut elen = vec![(0.0f64, 0u32); npts];
    for t in &front {
        for j in 0..3 {
            let (a, b) = (t[j] as usize, t[(j + 1) % 3] as usize);
            let l = (cells.points[a] - cells.points[b]).length();
            for v in [a, b] {
                elen[v].0 += l;
                elen[v].1 += 1;
            }
        }
    }
    let mut last_h = vec![0.0f64; npts];
    for (r, &u) in used.iter().enumerate() {
        for k in 1..=u {
            let i = id((r as u32, k)) as usize;
            last_h[i] = (cells.points[i] - cells.points[id((r as u32, k - 1)) as usize]).length();
        }
    }
    let front_points: Vec<u32> = (0..npts as u32)
        .filter(|&v| elen[v as usize].1 > 0)
        .collect();
    let front_size = front_points
        .iter()
        .map(|&v| elen[v as usize].0 / elen[v as usize].1 as f64)
        .collect();
    let front_last_height = front_points.iter().map(|&v| last_h[v as usize]).collect();

    let fan_cells = n_elem[nf..].iter().map(|&n| n as usize).sum();
    let (report, face_ratio) = report(st, params, free, cuts, &n_elem, &cells, &id);
    Layers {
        cells,
        front,
        front_points,
        front_size,
        front_last_height,
        plane_side_faces,
        bare_wall,
        front_crossings: 0,
        fan_edges: st.dirs.fan_edges,
        fan_cells,
        thin_fan_columns: Vec::new(),
        hex_columns,
        quads_as_prisms,
        pyramid_sites: sites,
        report,
        face_layers: n_elem[..nf].to_vec(),
        face_ratio,
    }
}

/// How [`Column::emit`] makes a column's cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// One prism (or fan cell) per layer.
    Prisms,
    /// One hexahedron per layer over the element's quad, the outermost top
    /// split into front triangles along the diagonal `flip_top` names
    /// (see [`State::top_diagonal`]).
    Hexahedra { flip_top: bool },
    /// Hexahedra whose outermost top is one quad face, a pyramid's base
    /// (nothing of it goes to the front).
    UnderPyramid,
}

/// What the cells of one column are made from, with scratch space reused
/// from column to column.
struct Column<'s, 'a> {
    st: &'s State<'a>,
    params: &'s LayerParams,
    n_elem: &'s [u32],
    id: &'s dyn Fn(Corner) -> u32,
    /// Faces of one cell as (vertices, count, patch).
    faces: &'s mut Vec<([u32; 4], usize, u32)>,
    polys: &'s mut Vec<(Poly, Role)>,
    cellp: &'s mut Vec<(usize, Poly, Role)>,
}

impl Column<'_, '_> {
    /// Adds the cells of element `e0`'s column to `cells` (its quad's,
    /// unless `kind` is [`Kind::Prisms`]), its exposed faces to `front`
    /// and its side faces on a plane to `plane_side_faces`. Returns the
    /// index in `front` of the outermost top's first triangle, if it has
    /// layers and its top went there.
    fn emit(
        &mut self,
        e0: usize,
        kind: Kind,
        cells: &mut CellSoup,
        front: &mut Vec<[u32; 3]>,
        plane_side_faces: &mut Vec<(u32, u32)>,
    ) -> Option<usize> {
        let (st, params, id) = (self.st, self.params, self.id);
        let (topo, nf) = (st.topo, st.topo.faces.len());
        let n = self.n_elem[e0];
        let ids = |p: Poly| -> [u32; 4] {
            let mut v = [0u32; 4];
            for (x, &q) in v.iter_mut().zip(&p.0[..p.1]) {
                *x = id(q);
            }
            v
        };
        let flip_top = kind == Kind::Hexahedra { flip_top: true };
        let mut top_at = None;
        for k in 0..n {
            let faces = &mut *self.faces;
            faces.clear();
            if kind == Kind::Prisms {
                st.cell(e0, k, self.polys);
                self.cellp.clear();
                self.cellp
                    .extend(self.polys.iter().map(|&(p, r)| (e0, p, r)));
            } else {
                st.hex_cell(e0, k, self.cellp);
            }
            for &(e, p, role) in self.cellp.iter() {
                let front_tris = |faces: &mut Vec<([u32; 4], usize, u32)>,
                                  front: &mut Vec<[u32; 3]>,
                                  patch: u32| {
                    let (t, m) = match role {
                        Role::Side(_) => side_triangles(st, e, k, p),
                        Role::Top if flip_top => (split_quad_other(p.0), 2),
                        _ => triangles(p),
                    };
                    for tri in &t[..m] {
                        let v = tri.map(id);
                        faces.push(([v[0], v[1], v[2], 0], 3, patch));
                        front.push(v);
                    }
                };
                match role {
                    Role::Bottom => {
                        let wall = if k == 0 && e < nf {
                            topo.faces[e].patch
                        } else {
                            NO_PATCH
                        };
                        faces.push((ids(p), p.1, wall));
                    }
                    Role::Top => {
                        if k + 1 == n && kind != Kind::UnderPyramid {
                            top_at = Some(front.len());
                            front_tris(faces, front, params.front_patch);
                        } else {
                            faces.push((ids(p), p.1, NO_PATCH));
                        }
                    }
                    Role::Side(i) => {
                        let g = st.dirs.elems[e].nbr[i];
                        if g != NONE {
                            if k < self.n_elem[g as usize] {
                                faces.push((ids(p), p.1, NO_PATCH));
                            } else {
                                front_tris(faces, front, params.front_patch);
                            }
                        } else {
                            let (patch, on_plane) = side_patch(st, params, e, i);
                            if patch == NO_PATCH {
                                front_tris(faces, front, NO_PATCH);
                            } else {
                                if on_plane {
                                    let fid = cells.n_faces() + faces.len();
                                    plane_side_faces.push((fid as u32, patch));
                                }
                                faces.push((ids(p), p.1, patch));
                            }
                        }
                    }
                }
            }
            cells.add_cell(faces.iter().map(|(v, n, p)| (&v[..*n], *p)), params.zone);
        }
        top_at
    }
}

/// Distance from the centre of triangle `w` along its unit normal `n` to
/// the plane of triangle `t`.
fn height_over(w: [DVec3; 3], n: DVec3, t: [DVec3; 3]) -> f64 {
    let c = (w[0] + w[1] + w[2]) / 3.0;
    let m = (t[1] - t[0]).cross(t[2] - t[0]);
    m.dot(t[0] - c) / m.dot(n)
}

fn report(
    st: &State,
    params: &LayerParams,
    free: &Free,
    [cut_valid, cut_front]: [&[bool]; 2],
    n_face: &[u32],
    cells: &CellSoup,
    id: &dyn Fn(Corner) -> u32,
) -> (Vec<LayerReport>, Vec<f64>) {
    let topo = st.topo;
    let s = st.surface;
    let mut reps: Vec<Option<LayerReport>> = vec![None; params.specs.len()];
    let mut sum_layers = vec![0u64; params.specs.len()];
    let mut sum_thick = vec![0.0f64; params.specs.len()];
    let mut sum_req = vec![0.0f64; params.specs.len()];
    let at = |r: u32, k: u32| cells.points[id((r, k)) as usize];
    let mut ratios = Vec::with_capacity(topo.faces.len());
    let capped = |v: u32, c: usize| {
        params
            .max_thickness
            .get(v as usize)
            .is_some_and(|&t| t < st.plan.total(c) * (1.0 - 1e-9))
    };
    for (f, of) in topo.faces.iter().enumerate() {
        let p = of.patch as usize;
        let spec = params.specs[p].as_ref().unwrap();
        let r = reps[p].get_or_insert_with(|| LayerReport {
            patch: p as u32,
            name: s.patch_names.get(p).cloned().unwrap_or_default(),
            layers_requested: spec.layers,
            layers_min: u32::MAX,
            first_height_requested: spec.first_height,
            first_height_min: f64::INFINITY,
            first_height_max: 0.0,
            thickness_min: f64::INFINITY,
            ..Default::default()
        });
        let n = n_face[f];
        r.faces_requested += 1;
        r.layers_min = r.layers_min.min(n);
        sum_layers[p] += n as u64;
        if n < spec.layers {
            r.faces_short_of_layers += 1;
        }
        // The face's own request (its columns may carry a neighbouring
        // patch's deeper layers), unless the last layer follows the surface.
        let req: f64 = if spec.last_layer_to_surface.is_some() {
            of.col
                .iter()
                .map(|&c| st.plan.total(c as usize))
                .sum::<f64>()
                / 3.0
        } else {
            let (h0, g) = super::heights::first_and_growth(spec);
            (0..spec.layers).map(|k| h0 * g.powi(k as i32)).sum()
        };
        sum_req[p] += req;
        let rays = [0, 1, 2].map(|i| st.dirs.elems[f].rays[i]);
        let w = rays.map(|r| at(r, 0));
        let nrm = st.dirs.face_normal[f];
        let thick = if n == 0 {
            0.0
        } else {
            r.faces_extruded += 1;
            let h1 = height_over(w, nrm, rays.map(|r| at(r, 1)));
            r.first_height_min = r.first_height_min.min(h1);
            r.first_height_max = r.first_height_max.max(h1);
            height_over(w, nrm, rays.map(|r| at(r, n)))
        };
        sum_thick[p] += thick;
        r.thickness_min = r.thickness_min.min(thick);
        let cols = of.col.map(|c| c as usize);
        let by_prox = cols.iter().any(|&c| free.cut[c]);
        let kept_bare = params.bare_faces.get(f).copied().unwrap_or(false);
        let by_valid = !kept_bare && (cols.iter().any(|&c| cut_valid[c]) || st.cap[f] != u32::MAX);
        let by_front = cols.iter().any(|&c| cut_front[c]);
        let by_scale = rays.iter().any(|&r| st.dirs.scale_limited[r as usize]);
        let by_narrow = kept_bare || (0..3).any(|i| capped(of.v[i], cols[i]));
        ratios.push(thick / req);
        r.cut_by_narrow += by_narrow as usize;
        r.cut_by_proximity += by_prox as usize;
        r.cut_by_validity += by_valid as usize;
        r.cut_by_front += by_front as usize;
        r.cut_by_scale_limit += by_scale as usize;
        let why = [
            (by_prox, "proximity"),
            (by_front, "front crossing"),
            (by_valid, "prism validity"),
            (by_scale, "edge scale limit"),
            (by_narrow, "narrow feature"),
        ]
        .into_iter()
        .find(|w| w.0)
        .map(|w| w.1);
        if let Some(why) = why {
            let ratio = thick / req;
            if r.worst_cut.as_ref().is_none_or(|w| ratio < w.ratio) {
                r.worst_cut = Some(super::WorstCut {
                    point: ((w[0] + w[1] + w[2]) / 3.0).to_array(),
                    ratio,
                    why: why.to_string(),
                });
            }
        }
    }
    let reps = reps
        .into_iter()
        .enumerate()
        .filter_map(|(p, r)| {
            let mut r = r?;
            let m = r.faces_requested as f64;
            r.layers_mean = sum_layers[p] as f64 / m;
            r.thickness_mean = sum_thick[p] / m;
            r.thickness_requested = sum_req[p] / m;
            if r.faces_extruded == 0 {
                r.first_height_min = 0.0;
            }
            Some(r)
        })
        .collect();
    (reps, ratios)
}
