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
use super::prism::prism_is_valid;
use super::proximity::Free;
use super::topology::{Topology, NONE};
use super::{LayerParams, LayerReport, Layers};
use crate::geom::intersect::triangles_intersect;
use crate::geom::{Aabb, Bvh};
use crate::mesh::cells::{CellSoup, NO_PATCH};
use crate::surface::Surface;
use glam::DVec3;
use rayon::prelude::*;

/// Shrink factor of a column's thickness per failed validity round.
const SHRINK: f64 = 0.7;
/// Validity rounds before a face is cut down to its valid layers.
const MAX_ROUNDS: usize = 40;
/// Rounds of the front self-intersection check that shrink columns...
const FRONT_ROUNDS: usize = 6;
/// ...and then rounds that take the layers off the faces still crossing.
const DROP_ROUNDS: usize = 3;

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
    /// Per-face layer cap (lowered when a prism cannot be made valid).
    cap: Vec<u32>,
}

impl State<'_> {
    fn update_col(&mut self, c: usize, scratch: &mut Vec<f64>) {
        let n = self.plan.limited(c, self.allowed[c], scratch);
        self.n_col[c] = n;
        self.cum[c * self.stride..c * self.stride + scratch.len()].copy_from_slice(scratch);
    }

    fn n_face(&self, f: usize) -> u32 {
        let of = &self.topo.faces[f];
        of.col
            .iter()
            .map(|&c| self.n_col[c as usize])
            .min()
            .unwrap()
            .min(self.cap[f])
    }

    /// Position of level `k` of column `c`.
    fn pos(&self, c: usize, k: usize) -> DVec3 {
        let base = self.surface.points[self.topo.col_vertex[c] as usize];
        if k == 0 {
            return base;
        }
        let h = self.cum[c * self.stride + k] * self.dirs.scale[c];
        let mut p = base + self.dirs.dir[c] * h;
        snap(&self.dirs.slide[c], base, &mut p);
        p
    }

    /// The first layer of face `f` whose prism is not valid, if any.
    fn first_invalid(&self, f: usize) -> Option<u32> {
        let of = &self.topo.faces[f];
        let n = self.n_face(f);
        let c = of.col.map(|c| c as usize);
        let mut lo = c.map(|c| self.pos(c, 0));
        for k in 0..n as usize {
            let hi = c.map(|c| self.pos(c, k + 1));
            let p = [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]];
            if !prism_is_valid(&p) {
                return Some(k as u32);
            }
            lo = hi;
        }
        None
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

/// Runs the validity loop and emits the cells, front and report.
pub fn assemble(
    surface: &Surface,
    topo: &Topology,
    dirs: &Directions,
    plan: &Plan,
    free: &Free,
    params: &LayerParams,
) -> Layers {
    let nc = topo.n_cols();
    let nf = topo.faces.len();
    let stride = plan.layers.iter().copied().max().unwrap_or(0) as usize + 1;
    let mut st = State {
        surface,
        topo,
        dirs,
        plan,
        allowed: free.allowed.clone(),
        stride,
        cum: vec![0.0; nc * stride],
        n_col: vec![0; nc],
        cap: vec![u32::MAX; nf],
    };
    let mut scratch = Vec::new();
    for c in 0..nc {
        st.update_col(c, &mut scratch);
    }
    let mut cut_valid = vec![false; nc];
    let mut cut_front = vec![false; nc];

    let mut dirty: Vec<u32> = (0..nf as u32).collect();
    let mut crossings = 0;
    for round in 0..FRONT_ROUNDS + DROP_ROUNDS {
        let t0 = std::time::Instant::now();
        validity_loop(&mut st, &mut dirty, &mut cut_valid, &mut scratch);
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
            dirty = faces_around(topo, &bad);
        } else {
            // Shrinking did not untangle them: the faces there get no layers.
            for f in faces_around(topo, &bad) {
                st.cap[f as usize] = 0;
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
    layers
}

/// Shrinks columns under invalid prisms until all prisms of the `dirty`
/// faces are valid; faces still invalid after `MAX_ROUNDS` are capped at
/// their valid layers.
fn validity_loop(st: &mut State, dirty: &mut Vec<u32>, cut: &mut [bool], scratch: &mut Vec<f64>) {
    for round in 0..=MAX_ROUNDS {
        if dirty.is_empty() {
            return;
        }
        let bad: Vec<(u32, u32)> = dirty
            .par_iter()
            .filter_map(|&f| st.first_invalid(f as usize).map(|k| (f, k)))
            .collect();
        if bad.is_empty() {
            return;
        }
        if round == MAX_ROUNDS {
            for &(f, k) in &bad {
                st.cap[f as usize] = k;
            }
            return;
        }
        let mut cols: Vec<u32> = bad
            .iter()
            .flat_map(|&(f, _)| st.topo.faces[f as usize].col)
            .collect();
        cols.sort_unstable();
        cols.dedup();
        for &c in &cols {
            st.allowed[c as usize] *= SHRINK;
            cut[c as usize] = true;
            st.update_col(c as usize, scratch);
        }
        *dirty = faces_around(st.topo, &cols);
    }
}

fn faces_around(topo: &Topology, cols: &[u32]) -> Vec<u32> {
    let mut fs: Vec<u32> = cols
        .iter()
        .flat_map(|&c| topo.faces_of(c as usize).iter().map(|&(f, _)| f))
        .collect();
    fs.sort_unstable();
    fs.dedup();
    fs
}

/// A front triangle by (column, level) corners.
type FrontTri = [(u32, u32); 3];

/// The front: each face's top at its layer count, the exposed step quads
/// (two triangles each), and open side quads when the cavity closes them.
fn build_front(st: &State, params: &LayerParams) -> Vec<FrontTri> {
    let topo = st.topo;
    let mut out = Vec::with_capacity(topo.faces.len());
    for (f, of) in topo.faces.iter().enumerate() {
        let n = st.n_face(f);
        out.push(of.col.map(|c| (c, n)));
        for j in 0..3 {
            let g = of.nbr[j];
            let lo = if g != NONE {
                st.n_face(g as usize)
            } else if side_patch(st, params, f, j).0 == NO_PATCH {
                0
            } else {
                continue;
            };
            let (a, b) = (of.col[j], of.col[(j + 1) % 3]);
            for k in lo..n {
                let [t1, t2] = split_quad([(a, k), (b, k), (b, k + 1), (a, k + 1)]);
                out.push(t1);
                out.push(t2);
            }
        }
    }
    out
}

fn split_quad<T: Copy>(q: [T; 4]) -> [[T; 3]; 2] {
    [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
}

/// Patch of the open side faces on edge `j` of face `f`, and whether it is
/// a slide plane's patch.
fn side_patch(st: &State, params: &LayerParams, f: usize, j: usize) -> (u32, bool) {
    let of = &st.topo.faces[f];
    let (a, b) = (of.col[j] as usize, of.col[(j + 1) % 3] as usize);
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
    let topo = st.topo;
    let s = st.surface;
    // Point identity: a wall point is its surface id; a layer point is
    // (column, level).
    let key = |(c, k): (u32, u32)| -> u64 {
        if k == 0 {
            topo.col_vertex[c as usize] as u64
        } else {
            (1u64 << 63) | ((c as u64) << 24) | k as u64
        }
    };
    let fpos: Vec<[DVec3; 3]> = front
        .par_iter()
        .map(|t| t.map(|(c, k)| st.pos(c as usize, k as usize)))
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
            let ki = front[i].map(key);
            let mut hit = Vec::new();
            bvh.query_box(&boxes[i], |j| {
                let j = j as usize;
                if j < nfr {
                    if j <= i {
                        return;
                    }
                    let kj = front[j].map(key);
                    if ki.iter().any(|x| kj.contains(x)) {
                        return;
                    }
                    if triangles_intersect(fpos[i], fpos[j]) {
                        hit.extend(front[i].iter().chain(front[j].iter()).map(|p| p.0));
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
                        hit.extend(front[i].iter().map(|p| p.0));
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
    let nc = topo.n_cols();
    let n_face: Vec<u32> = (0..nf).map(|f| st.n_face(f)).collect();
    let mut used = vec![0u32; nc];
    for (f, of) in topo.faces.iter().enumerate() {
        for &c in &of.col {
            used[c as usize] = used[c as usize].max(n_face[f]);
        }
    }
    let mut cells = CellSoup::new();
    cells.points = s.points.clone();
    let mut first_id = vec![0u32; nc];
    for (c, &u) in used.iter().enumerate() {
        first_id[c] = cells.points.len() as u32;
        for k in 1..=u as usize {
            cells.points.push(st.pos(c, k));
        }
    }
    let id = |c: u32, k: u32| -> u32 {
        if k == 0 {
            topo.col_vertex[c as usize]
        } else {
            first_id[c as usize] + k - 1
        }
    };

    let mut front: Vec<[u32; 3]> = Vec::with_capacity(nf);
    let mut plane_side_faces = Vec::new();
    let mut bare_wall = Vec::new();
    // Faces of one prism as (vertices, count, patch): no allocation per prism.
    let mut faces: Vec<([u32; 4], usize, u32)> = Vec::with_capacity(8);
    let n_prisms: usize = n_face.iter().map(|&n| n as usize).sum();
    cells.face_verts.reserve(n_prisms * 18);
    cells.face_start.reserve(n_prisms * 5);
    cells.face_patch.reserve(n_prisms * 5);
    cells.cell_start.reserve(n_prisms);
    cells.cell_zone.reserve(n_prisms);
    for (f, of) in topo.faces.iter().enumerate() {
        let n = n_face[f];
        let c = of.col;
        for k in 0..n {
            faces.clear();
            let b = c.map(|c| id(c, k));
            let t = c.map(|c| id(c, k + 1));
            let wall = if k == 0 { of.patch } else { NO_PATCH };
            faces.push(([b[0], b[2], b[1], 0], 3, wall));
            let top = if k + 1 == n {
                params.front_patch
            } else {
                NO_PATCH
            };
            faces.push(([t[0], t[1], t[2], 0], 3, top));
            for j in 0..3 {
                let jn = (j + 1) % 3;
                let quad = [b[j], b[jn], t[jn], t[j]];
                let g = of.nbr[j];
                if g != NONE {
                    if k < n_face[g as usize] {
                        faces.push((quad, 4, NO_PATCH));
                    } else {
                        for tri in split_quad(quad) {
                            faces.push(([tri[0], tri[1], tri[2], 0], 3, params.front_patch));
                            front.push(tri);
                        }
                    }
                } else {
                    let (patch, on_plane) = side_patch(st, params, f, j);
                    if patch == NO_PATCH {
                        for tri in split_quad(quad) {
                            faces.push(([tri[0], tri[1], tri[2], 0], 3, NO_PATCH));
                            front.push(tri);
                        }
                    } else {
                        if on_plane {
                            let fid = cells.n_faces() + faces.len();
                            plane_side_faces.push((fid as u32, patch));
                        }
                        faces.push((quad, 4, patch));
                    }
                }
            }
            cells.add_cell(faces.iter().map(|(v, n, p)| (&v[..*n], *p)), params.zone);
        }
        front.push(c.map(|c| id(c, n)));
        if n == 0 {
            bare_wall.push((front.len() - 1) as u32);
        }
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
    for (c, &u) in used.iter().enumerate() {
        for k in 1..=u {
            let i = id(c as u32, k) as usize;
            last_h[i] = (cells.points[i] - cells.points[id(c as u32, k - 1) as usize]).length();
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

    let report = report(st, params, free, cuts, &n_face, &cells, &id);
    Layers {
        cells,
        front,
        front_points,
        front_size,
        front_last_height,
        plane_side_faces,
        bare_wall,
        front_crossings: 0,
        report,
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
    id: &dyn Fn(u32, u32) -> u32,
) -> Vec<LayerReport> {
    let topo = st.topo;
    let s = st.surface;
    let mut reps: Vec<Option<LayerReport>> = vec![None; params.specs.len()];
    let mut sum_layers = vec![0u64; params.specs.len()];
    let mut sum_thick = vec![0.0f64; params.specs.len()];
    let mut sum_req = vec![0.0f64; params.specs.len()];
    let at = |c: u32, k: u32| cells.points[id(c, k) as usize];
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
        let w = of.col.map(|c| at(c, 0));
        let nrm = st.dirs.face_normal[f];
        let thick = if n == 0 {
            0.0
        } else {
            r.faces_extruded += 1;
            let h1 = height_over(w, nrm, of.col.map(|c| at(c, 1)));
            r.first_height_min = r.first_height_min.min(h1);
            r.first_height_max = r.first_height_max.max(h1);
            height_over(w, nrm, of.col.map(|c| at(c, n)))
        };
        sum_thick[p] += thick;
        r.thickness_min = r.thickness_min.min(thick);
        let cols = of.col.map(|c| c as usize);
        let by_prox = cols.iter().any(|&c| free.cut[c]);
        let by_valid = cols.iter().any(|&c| cut_valid[c]) || st.cap[f] != u32::MAX;
        let by_front = cols.iter().any(|&c| cut_front[c]);
        let by_scale = cols.iter().any(|&c| st.dirs.scale_limited[c]);
        r.cut_by_proximity += by_prox as usize;
        r.cut_by_validity += by_valid as usize;
        r.cut_by_front += by_front as usize;
        r.cut_by_scale_limit += by_scale as usize;
        let why = [
            (by_prox, "proximity"),
            (by_front, "front crossing"),
            (by_valid, "prism validity"),
            (by_scale, "edge scale limit"),
        ]
        .into_iter()
        .find(|w| w.0)
        .map(|w| w.1);
        if let Some(why) = why {
            let ratio = thick / req;
            if r.worst_cut.is_none_or(|w| ratio < w.1) {
                r.worst_cut = Some(((w[0] + w[1] + w[2]) / 3.0, ratio, why));
            }
        }
    }
    reps.into_iter()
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
        .collect()
}
