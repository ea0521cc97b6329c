//! Multi-normal fans at sharp convex edges and corners.
//!
//! One direction per vertex cannot see both faces of a convex edge well
//! once the angle between their normals is large (a trailing edge, a fin
//! tip, a box's edges). There each vertex grows one ray per group of faces
//! (the faces between two fanned edges round it), and the gap the rays
//! open along the edge is filled by a fan: a strip of quads between the
//! rays of the two ends, interpolated from one group's ray to the other's.
//! Where three or more groups meet (a box corner), the arcs of its edges
//! bound a spherical patch, filled by triangles round the vertex's single
//! max-min direction. Layered over, a fan quad gives hexahedra (an edge
//! prism on the wall edge in the first layer) and a corner triangle gives
//! prisms (a tetrahedron in the first layer), so the layers and the front
//! stay continuous round the edge.
//!
//! Which edges fan: convex (exact orientation of the neighbour's far vertex
//! under the face) with normals more than `fan_angle` apart, between two
//! columns whose faces close round them (no open edge, no slide plane),
//! or ending at a plane end: an open column on one domain plane, where
//! the fan's last arc slides on the plane (a trailing edge between the
//! span planes of a 2.5D wing).
//! A baffle's free edge layered on both sides (a fold) always qualifies:
//! its fan turns half round the edge, from one side's ray to the other's.
//! A vertex with a sharp concave edge (a saddle, like a notch's inner
//! corner) does not fan.
//! An edge chain must not end at a vertex where it fades into smooth faces
//! (one fanned edge there): such dangling edges are pruned until every
//! vertex has none or at least two, so the fans close on themselves.

use super::topology::{Topology, NONE};
use crate::geom::predicates::orient3d;
use crate::geom::{Incidence, UnionFind};
use glam::DVec3;
use rustc_hash::FxHashMap;

/// Largest angle between consecutive rays of a fan.
pub const FAN_STEP: f64 = std::f64::consts::PI / 6.0;

/// One element of the layered sheet: a face (3 rays, one per corner), a
/// fan quad along a fanned edge (4 rays, two per end), or a corner
/// triangle (3 rays of one column). Rays run counter-clockwise seen from
/// the layered side.
#[derive(Clone, Copy, Debug)]
pub struct Elem {
    pub rays: [u32; 4],
    pub n: u8,
    /// Element across side `i` (from ray `i` to ray `i + 1`), or [`NONE`].
    pub nbr: [u32; 4],
}

impl Elem {
    /// The element's rays.
    #[inline]
    pub fn rays(&self) -> &[u32] {
        &self.rays[..self.n as usize]
    }
}

/// A fanned edge: side `k` of face `f`, face `g` across it.
#[derive(Clone, Copy, Debug)]
pub struct FanEdge {
    pub f: u32,
    pub k: u8,
    pub g: u32,
    /// Segments of its fan.
    pub m: u32,
    /// Unit direction across the edge, away from both its faces: the
    /// middle of its fan.
    pub out: DVec3,
}

/// Where the fans go.
#[derive(Clone, Debug, Default)]
pub struct FanPlan {
    /// Group of each face corner (`3 f + k`) round its column (0 where the
    /// column does not fan).
    pub corner_group: Vec<u32>,
    /// Groups per column: 1 where it does not fan, else its fanned edges.
    pub n_groups: Vec<u32>,
    /// Columns whose fanned edges each get their own arc, the patch between
    /// the arcs closed by corner triangles: three or more groups, or two
    /// whose edges bend by more than [`BEND_ANGLE`] (a blade's corner).
    pub corner: Vec<bool>,
    /// Open columns on a domain plane where a fan ends: its end
    /// sides there stay open, to lie on the plane.
    pub plane_end: Vec<bool>,
    /// Away from the wall at each fanned column (its edges' `out` summed).
    pub col_out: Vec<DVec3>,
    pub edges: Vec<FanEdge>,
}

/// Two fanned edges through a column whose `out` directions differ by
/// more than this share no arc there: one arc in each edge's own plane, a
/// corner patch between.
pub const BEND_ANGLE: f64 = std::f64::consts::PI / 9.0;

/// The faces round column `c` in rotational order, each with its corner
/// at `c`; the edge crossed from entry `i` to `i + 1` is side `k_i` of
/// face `i`. `None` when the faces do not close round the column.
fn cycle(topo: &Topology, c: usize) -> Option<Vec<(u32, u8)>> {
    let fs = topo.faces_of(c);
    let (f0, k0) = fs[0];
    let mut out = vec![(f0, k0)];
    let (mut f, mut k) = (f0, k0);
    loop {
        let g = topo.faces[f as usize].nbr[k as usize];
        if g == NONE {
            return None;
        }
        let l = topo.faces[g as usize]
            .col
            .iter()
            .position(|&x| x == c as u32)? as u8;
        if (g, l) == (f0, k0) {
            break;
        }
        out.push((g, l));
        if out.len() > fs.len() {
            return None;
        }
        (f, k) = (g, l);
    }
    (out.len() == fs.len()).then_some(out)
}

/// The faces round an open column `c` in rotational order, from the face
/// whose edge into `c` is open to the face whose edge out of `c` is open;
/// the edge crossed from entry `i` to `i + 1` is side `k_i` of face `i`.
/// `None` when the faces do not make one such run.
fn open_run(topo: &Topology, c: usize) -> Option<Vec<(u32, u8)>> {
    let fs = topo.faces_of(c);
    let &(f0, k0) = fs
        .iter()
        .find(|&&(f, k)| topo.faces[f as usize].nbr[(k as usize + 2) % 3] == NONE)?;
    let mut out = vec![(f0, k0)];
    let (mut f, mut k) = (f0, k0);
    loop {
        let g = topo.faces[f as usize].nbr[k as usize];
        if g == NONE {
            break;
        }
        let l = topo.faces[g as usize]
            .col
            .iter()
            .position(|&x| x == c as u32)? as u8;
        out.push((g, l));
        if out.len() > fs.len() {
            return None;
        }
        (f, k) = (g, l);
    }
    (out.len() == fs.len()).then_some(out)
}

/// Finds the fanned edges and the face groups round each column.
/// `fan_angle` in radians; `fannable[c]` false keeps column `c` single;
/// `plane_end[c]` marks an open column on a domain plane, where one fanned
/// edge may end (its fan slid on the plane by the caller); `thick[c]` is the
/// layer thickness requested at column `c` (it sets the segments of a
/// fold's fan, see [`fold_segments`]).
pub fn detect(
    pts: &[DVec3],
    topo: &Topology,
    face_normal: &[DVec3],
    fannable: &[bool],
    plane_end: &[bool],
    fan_angle: f64,
    thick: &[f64],
) -> FanPlan {
    let nf = topo.faces.len();
    let nc = topo.n_cols();
    let mut plan = FanPlan {
        corner_group: vec![0; nf * 3],
        n_groups: vec![1; nc],
        corner: vec![false; nc],
        plane_end: vec![false; nc],
        col_out: vec![DVec3::ZERO; nc],
        edges: Vec::new(),
    };
    if fan_angle >= std::f64::consts::PI {
        return plan;
    }
    let cos_fan = fan_angle.cos();
    // A column with a sharp concave edge is a saddle (a notch's inner
    // corner): its convex edges' fans would fold into the concave side.
    let mut fannable = fannable.to_vec();
    // Sharp convex edges, each once (from its lower face), by side id 3f+k.
    let mut edge_id = vec![NONE; nf * 3];
    let mut edges: Vec<(u32, u8, u32, u8)> = Vec::new();
    for (f, of) in topo.faces.iter().enumerate() {
        for k in 0..3 {
            let g = of.nbr[k];
            if g == NONE
                || (g as usize) < f
                || face_normal[f].dot(face_normal[g as usize]) >= cos_fan
            {
                continue;
            }
            let og = &topo.faces[g as usize];
            let (a, b) = (of.v[k], of.v[(k + 1) % 3]);
            let Some(l) = (0..3).find(|&l| og.v[l] == b && og.v[(l + 1) % 3] == a) else {
                continue;
            };
            let y = og.v[(l + 2) % 3];
            let p = |v: u32| pts[v as usize];
            // Convex: the far vertex of g lies under f. A fold (the two
            // sides of one triangle, see `topology`) turns by a half-turn
            // and is convex by construction.
            let fold = og.tri == of.tri;
            if !fold && orient3d(p(a), p(b), p(of.v[(k + 2) % 3]), p(y)) >= 0.0 {
                fannable[of.col[k] as usize] = false;
                fannable[of.col[(k + 1) % 3] as usize] = false;
                continue;
            }
            let id = edges.len() as u32;
            edge_id[f * 3 + k] = id;
            edge_id[g as usize * 3 + l] = id;
            edges.push((f as u32, k as u8, g, l as u8));
        }
    }
    if edges.is_empty() {
        return plan;
    }
    // Across each edge, away from its faces: minus their far vertices'
    // offsets perpendicular to the edge.
    let outs: Vec<DVec3> = edges
        .iter()
        .map(|&(f, k, g, l)| {
            let (of, og) = (&topo.faces[f as usize], &topo.faces[g as usize]);
            let a = pts[of.v[k as usize] as usize];
            let t = (pts[of.v[(k as usize + 1) % 3] as usize] - a).normalize();
            let perp = |x: DVec3| {
                let d = x - a;
                (d - t * t.dot(d)).normalize_or_zero()
            };
            let o = -(perp(pts[of.v[(k as usize + 2) % 3] as usize])
                + perp(pts[og.v[(l as usize + 2) % 3] as usize]));
            o.try_normalize()
                .unwrap_or((face_normal[f as usize] + face_normal[g as usize]).normalize_or_zero())
        })
        .collect();
    let ends = |e: &(u32, u8, u32, u8)| {
        let of = &topo.faces[e.0 as usize];
        [of.col[e.1 as usize], of.col[(e.1 as usize + 1) % 3]]
    };
    // Fanned edges per column, then pruning of dangling ones.
    let mut alive = vec![true; edges.len()];
    let at = Incidence::from_pairs(nc, || {
        edges
            .iter()
            .enumerate()
            .flat_map(|(i, e)| ends(e).map(|c| (c, i as u32)))
    });
    let mut cycles: Vec<Option<Vec<(u32, u8)>>> = vec![None; nc];
    // Open runs of faces at plane ends: a fan may end there, slid on the
    // plane (the layers' side faces on the plane meet its last arc), so
    // one fanned edge is enough to keep it: a fold, or a sharp edge (a
    // trailing edge) running into the plane.
    let mut runs: Vec<Option<Vec<(u32, u8)>>> = vec![None; nc];
    for c in 0..nc {
        if !at.row(c).is_empty() && fannable[c] {
            cycles[c] = cycle(topo, c);
        }
        if !at.row(c).is_empty() && plane_end[c] {
            runs[c] = open_run(topo, c);
        }
    }
    let mut queue: Vec<u32> = (0..nc as u32)
        .filter(|&c| !at.row(c as usize).is_empty())
        .collect();
    while let Some(c) = queue.pop() {
        let c = c as usize;
        let live: Vec<u32> = at
            .row(c)
            .iter()
            .copied()
            .filter(|&e| alive[e as usize])
            .collect();
        if live.is_empty()
            || (live.len() >= 2 && cycles[c].is_some())
            || (live.len() == 1 && runs[c].is_some())
        {
            continue;
        }
        for e in live {
            alive[e as usize] = false;
            for d in ends(&edges[e as usize]) {
                if d as usize != c {
                    queue.push(d);
                }
            }
        }
    }

    // Groups: the cycle cut at its live fanned edges.
    let mut uf = UnionFind::new(edges.len());
    for (c, cyc) in cycles.iter().enumerate() {
        let Some(cyc) = cyc else { continue };
        let crossed = |i: usize| {
            let (f, k) = cyc[i];
            let e = edge_id[f as usize * 3 + k as usize];
            (e != NONE && alive[e as usize]).then_some(e)
        };
        let cuts: Vec<usize> = (0..cyc.len()).filter(|&i| crossed(i).is_some()).collect();
        if cuts.len() < 2 {
            continue;
        }
        plan.n_groups[c] = cuts.len() as u32;
        // Start just after a cut so every group is one run of the cycle.
        let s = cuts[0] + 1;
        let mut g = 0;
        for j in 0..cyc.len() {
            let i = (s + j) % cyc.len();
            let (f, k) = cyc[i];
            plan.corner_group[f as usize * 3 + k as usize] = g;
            if crossed(i).is_some() {
                g += 1;
            }
        }
        let mine: Vec<u32> = cuts.iter().map(|&i| crossed(i).unwrap()).collect();
        plan.col_out[c] = mine
            .iter()
            .map(|&e| outs[e as usize])
            .sum::<DVec3>()
            .normalize_or_zero();
        let (a, b) = (mine[0] as usize, mine[1] as usize);
        if mine.len() > 2 || outs[a].angle_between(outs[b]) > BEND_ANGLE {
            plan.corner[c] = true;
        } else {
            // Both edges share this column's one arc: same segment count.
            uf.union(a, b);
        }
    }
    // Plane ends: the run cut at its one fanned edge, two groups, one arc.
    for (c, run) in runs.iter().enumerate() {
        let Some(run) = run else { continue };
        let crossed: Vec<(usize, u32)> = (0..run.len())
            .filter_map(|i| {
                let (f, k) = run[i];
                let e = edge_id[f as usize * 3 + k as usize];
                (e != NONE && alive[e as usize]).then_some((i, e))
            })
            .collect();
        let [(cut, e)] = crossed[..] else { continue };
        plan.n_groups[c] = 2;
        plan.plane_end[c] = true;
        for (i, &(f, k)) in run.iter().enumerate() {
            plan.corner_group[f as usize * 3 + k as usize] = u32::from(i > cut);
        }
        plan.col_out[c] = outs[e as usize];
    }
    // Segments: enough for the widest edge sharing the arcs.
    let mut segs = vec![1u32; edges.len()];
    for (i, e) in edges.iter().enumerate() {
        if alive[i] {
            let (of, og) = (&topo.faces[e.0 as usize], &topo.faces[e.2 as usize]);
            let [ca, cb] = ends(e);
            let len = pts[of.v[e.1 as usize] as usize]
                .distance(pts[of.v[(e.1 as usize + 1) % 3] as usize]);
            let h = 0.5 * (thick[ca as usize] + thick[cb as usize]);
            let m = if of.tri == og.tri {
                fold_segments(h, len)
            } else {
                let ang = face_normal[e.0 as usize].angle_between(face_normal[e.2 as usize]);
                edge_segments(ang, h, len)
            };
            let r = uf.find(i);
            segs[r] = segs[r].max(m);
        }
    }
    for (i, e) in edges.iter().enumerate() {
        if alive[i] {
            let r = uf.find(i);
            let m = segs[r];
            plan.edges.push(FanEdge {
                f: e.0,
                k: e.1,
                g: e.2,
                m,
                out: outs[i],
            });
        }
    }
    plan
}

/// Segments of a fold's half-turn fan over layers `thick` thick along a
/// wall edge `len` long: its outer arc (π · thick) is cut into steps about
/// half the edge long, so the front round the free edge is made of
/// triangles the cavity's tetrahedra can meet well (thin layers under 30°
/// steps would give strips a tenth as wide as long); at least 2 (a step
/// of a half-turn makes a flat cell), at most the 30° steps of
/// [`FAN_STEP`].
pub fn fold_segments(thick: f64, len: f64) -> u32 {
    let most = (std::f64::consts::PI / FAN_STEP).round() as u32;
    thin_segments(std::f64::consts::PI, thick, len, most)
}

/// Sharp edges whose faces' normals turn by more than this (a trailing
/// edge, its wedge a few degrees) get the segments of their fan from the
/// layer thickness, as a fold's: [`edge_segments`].
pub const WIDE_FAN: f64 = 2.0 * std::f64::consts::PI / 3.0;

/// Segments of the fan of a sharp edge whose faces' normals are `ang`
/// apart: 30° steps ([`FAN_STEP`]), but past [`WIDE_FAN`] as few as the
/// layers `thick` thick along the wall edge `len` long need for outer
/// steps about half the edge long, at least 2 (steps under 90°): 30° steps
/// of thin layers round a trailing edge (six strips a quarter as wide as
/// long) left the cavity's tetrahedra there over 70° non-orthogonal.
pub fn edge_segments(ang: f64, thick: f64, len: f64) -> u32 {
    let most = (ang / FAN_STEP).ceil().max(1.0) as u32;
    if ang <= WIDE_FAN {
        most
    } else {
        thin_segments(ang, thick, len, most)
    }
}

/// Steps of about `len / 2` round the outer arc (`ang · thick`), from 2
/// to `most`.
fn thin_segments(ang: f64, thick: f64, len: f64, most: u32) -> u32 {
    let want = (2.0 * ang * thick / len.max(1e-300)).ceil();
    if want.is_finite() {
        (want as u32).clamp(2, most.max(2))
    } else {
        most
    }
}

/// Rays and their directions, as they grow: `dir`, `scale` and `limited`
/// per ray, `col` its column.
pub struct Rays<'a> {
    pub dir: &'a mut Vec<DVec3>,
    pub scale: &'a mut Vec<f64>,
    pub limited: &'a mut Vec<bool>,
    pub col: &'a mut Vec<u32>,
}

impl Rays<'_> {
    fn push(&mut self, c: u32, d: DVec3, s: f64, lim: bool) -> u32 {
        self.dir.push(d);
        self.scale.push(s);
        self.limited.push(lim);
        self.col.push(c);
        (self.dir.len() - 1) as u32
    }
}

/// Direction a fraction `t` of the way from `a` to `b` along the arc
/// through their mid direction. On a shared arc (`corner` false) the mid
/// is their bisector while they are less than 120° apart, turning toward
/// `out` (away from the wall there) as they near opposite, where the
/// bisector says nothing about which way round the edge the fan should go.
/// On a corner column's arc the mid always leans toward its edge's `out`,
/// so that two arcs between the same rays (a blade's corner) stay apart.
fn arc_dir(a: DVec3, b: DVec3, t: f64, out: DVec3, corner: bool) -> DVec3 {
    let s = a + b;
    // Keep the mid direction equally far from a and b.
    let u = (a - b).try_normalize().unwrap_or(DVec3::ZERO);
    let o = out - u * u.dot(out);
    let w = s - u * u.dot(s);
    let mid = if corner {
        (w.normalize_or_zero() + o)
            .try_normalize()
            .unwrap_or(s.normalize_or_zero())
    } else if s.length() >= 1.0 {
        s.normalize()
    } else {
        (w + o * (1.0 - s.length()))
            .try_normalize()
            .unwrap_or(s.normalize_or_zero())
    };
    let (from, to, u) = if t <= 0.5 {
        (a, mid, 2.0 * t)
    } else {
        (mid, b, 2.0 * t - 1.0)
    };
    let th = from.angle_between(to);
    if th < 1e-12 {
        return from;
    }
    ((from * ((1.0 - u) * th).sin() + to * (u * th).sin()) / th.sin()).normalize()
}

/// Builds the sheet: the faces as elements with their rays (`face_ray`),
/// then the fan quads of `plan.edges` with the arc rays between group rays
/// (`group_ray(c, g)`), then the corner triangles round main ray `c` of
/// each corner column.
pub fn sheet(
    topo: &Topology,
    plan: &FanPlan,
    face_ray: &[[u32; 3]],
    group_ray: impl Fn(u32, u32) -> u32,
    rays: &mut Rays,
) -> Vec<Elem> {
    let nf = topo.faces.len();
    let mut elems: Vec<Elem> = (0..nf)
        .map(|f| {
            let r = face_ray[f];
            Elem {
                rays: [r[0], r[1], r[2], NONE],
                n: 3,
                nbr: [
                    topo.faces[f].nbr[0],
                    topo.faces[f].nbr[1],
                    topo.faces[f].nbr[2],
                    NONE,
                ],
            }
        })
        .collect();
    if plan.edges.is_empty() {
        return elems;
    }
    // One arc per (column, pair of groups), listed from the lower group; at
    // a corner column one per edge.
    let mut arcs: FxHashMap<(u32, u32, u32, u32), Vec<u32>> = FxHashMap::default();
    let mut arc = |c: u32, gi: u32, gj: u32, e: usize, rays: &mut Rays| -> Vec<u32> {
        let (lo, hi) = (gi.min(gj), gi.max(gj));
        let corner = plan.corner[c as usize];
        let key = (c, lo, hi, if corner { e as u32 } else { NONE });
        let a = arcs
            .entry(key)
            .or_insert_with(|| {
                let (r0, r1) = (group_ray(c, lo), group_ray(c, hi));
                let (d0, d1) = (rays.dir[r0 as usize], rays.dir[r1 as usize]);
                let (s0, s1) = (rays.scale[r0 as usize], rays.scale[r1 as usize]);
                let out = if corner {
                    plan.edges[e].out
                } else {
                    plan.col_out[c as usize]
                };
                let m = plan.edges[e].m;
                let mut v = vec![r0];
                for j in 1..m {
                    let t = j as f64 / m as f64;
                    let d = arc_dir(d0, d1, t, out, corner);
                    v.push(rays.push(c, d, s0 + (s1 - s0) * t, false));
                }
                v.push(r1);
                v
            })
            .clone();
        if gi <= gj {
            a
        } else {
            a.into_iter().rev().collect()
        }
    };
    let corner = |f: u32, col: u32| -> u32 {
        let of = &topo.faces[f as usize];
        let k = of.col.iter().position(|&x| x == col).unwrap();
        plan.corner_group[f as usize * 3 + k]
    };
    for (ei, e) in plan.edges.iter().enumerate() {
        let of = &topo.faces[e.f as usize];
        let k = e.k as usize;
        let (ca, cb) = (of.col[k], of.col[(k + 1) % 3]);
        let a = arc(ca, corner(e.f, ca), corner(e.g, ca), ei, rays);
        let b = arc(cb, corner(e.f, cb), corner(e.g, cb), ei, rays);
        let first = elems.len() as u32;
        for j in 0..e.m as usize {
            let id = elems.len() as u32;
            elems.push(Elem {
                rays: [b[j], a[j], a[j + 1], b[j + 1]],
                n: 4,
                nbr: [
                    if j == 0 { e.f } else { id - 1 },
                    NONE,
                    if j + 1 == e.m as usize { e.g } else { id + 1 },
                    NONE,
                ],
            });
        }
        elems[e.f as usize].nbr[k] = first;
        let og = &topo.faces[e.g as usize];
        let l = (0..3)
            .find(|&l| og.nbr[l] == e.f && og.col[l] == cb)
            .unwrap();
        elems[e.g as usize].nbr[l] = first + e.m - 1;
    }
    // Column ends of the fan quads: matched with each other (two-group
    // columns) or closed by corner triangles round the main ray, which
    // points away from the wall at the mean height of the group rays.
    for c in 0..topo.n_cols() {
        if !plan.corner[c] {
            continue;
        }
        let g = plan.n_groups[c];
        let s = (0..g)
            .map(|i| rays.scale[group_ray(c as u32, i) as usize])
            .sum::<f64>()
            / g as f64;
        if let Some(o) = plan.col_out[c].try_normalize() {
            rays.dir[c] = o;
        }
        rays.scale[c] = s;
        rays.limited[c] = false;
    }
    let n_quads_end = elems.len();
    let mut corner_tris = Vec::new();
    for q in &elems[nf..n_quads_end] {
        for i in [1usize, 3] {
            let (r, s) = (q.rays[i], q.rays[(i + 1) % 4]);
            let c = rays.col[r as usize];
            if plan.corner[c as usize] {
                corner_tris.push([s, r, c]);
            }
        }
    }
    for t in corner_tris {
        elems.push(Elem {
            rays: [t[0], t[1], t[2], NONE],
            n: 3,
            nbr: [NONE; 4],
        });
    }
    let mut sides: FxHashMap<(u32, u32), (u32, u8)> = FxHashMap::default();
    for (e, el) in elems.iter().enumerate().skip(nf) {
        for i in 0..el.n as usize {
            if el.nbr[i] == NONE {
                let (r, s) = (el.rays[i], el.rays[(i + 1) % el.n as usize]);
                sides.insert((r, s), (e as u32, i as u8));
            }
        }
    }
    let found: Vec<(u32, u8, u32)> = sides
        .iter()
        .filter_map(|(&(r, s), &(e, i))| sides.get(&(s, r)).map(|&(g, _)| (e, i, g)))
        .collect();
    for (e, i, g) in found {
        elems[e as usize].nbr[i as usize] = g;
    }
    let open = elems
        .iter()
        .skip(nf)
        .filter(|el| {
            (0..el.n as usize).any(|i| {
                let (r, s) = (el.rays[i], el.rays[(i + 1) % el.n as usize]);
                let c = rays.col[r as usize];
                el.nbr[i] == NONE && !(c == rays.col[s as usize] && plan.plane_end[c as usize])
            })
        })
        .count();
    if open > 0 {
        tracing::warn!("layers: {open} fan elements with an unmatched side");
    }
    elems
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{LayerParams, LayerSpec};
    use crate::surface::Surface;

    /// The unit cube, two triangles per side, outward.
    fn cube() -> Surface {
        crate::surface::shapes::box_surface(DVec3::ZERO, DVec3::ONE, 1.0, "cube").unwrap()
    }

    fn normals(s: &Surface, topo: &Topology) -> Vec<DVec3> {
        topo.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.v.map(|v| s.points[v as usize]);
                (b - a).cross(c - a).normalize()
            })
            .collect()
    }

    /// The fans of every column, all columns layered and closed, `angle`
    /// the fan angle and `thick` every column's layer thickness.
    fn plan_of(s: &Surface, topo: &Topology, angle: f64, thick: f64) -> FanPlan {
        let n = normals(s, topo);
        let cols = topo.n_cols();
        detect(
            &s.points,
            topo,
            &n,
            &vec![true; cols],
            &vec![false; cols],
            angle,
            &vec![thick; cols],
        )
    }

    #[test]
    fn cube_edges_fan_and_corners_have_three_groups() {
        let s = cube();
        let topo = Topology::build(
            &s,
            &LayerParams::all_faces(&s, LayerSpec::geometric(2, 0.1, 1.2)),
        );
        let plan = plan_of(&s, &topo, 60f64.to_radians(), 0.1);
        // The 12 cube edges, not the 6 face diagonals; 90° in 30° steps.
        assert_eq!(plan.edges.len(), 12);
        assert!(plan.edges.iter().all(|e| e.m == 3));
        assert!(plan.n_groups.iter().all(|&g| g == 3));
        assert!(plan.corner.iter().all(|&c| c));
        // Off: no fans at all.
        let off = plan_of(&s, &topo, std::f64::consts::PI, 0.1);
        assert!(off.edges.is_empty());
    }

    #[test]
    fn an_open_fold_does_not_fan() {
        // Two triangles folded by 120° along one edge, the rest of the
        // surface absent: every column is open, nothing can fan.
        let s = Surface {
            points: vec![
                DVec3::ZERO,
                DVec3::X,
                DVec3::new(0.5, 1.0, 0.0),
                DVec3::new(0.5, -0.5, -0.87),
            ],
            triangles: vec![[0, 1, 2], [1, 0, 3]],
            patch: vec![0; 2],
            patch_names: vec!["fold".into()],
        };
        let topo = Topology::build(
            &s,
            &LayerParams::all_faces(&s, LayerSpec::geometric(2, 0.1, 1.2)),
        );
        let plan = plan_of(&s, &topo, 60f64.to_radians(), 0.1);
        assert!(plan.edges.is_empty());
        assert!(plan.n_groups.iter().all(|&g| g == 1));
    }

    #[test]
    fn a_baffle_folds_round_its_free_edges() {
        // A unit square of two triangles layered on both sides: its four
        // free edges fan by a half-turn, each corner (two edges at 90°)
        // closes with corner triangles.
        let (s, p) = crate::layers::two_sided_square();
        let topo = Topology::build(&s, &p);
        let fan = |thick: f64| plan_of(&s, &topo, 60f64.to_radians(), thick);
        let plan = fan(0.1);
        assert_eq!(plan.edges.len(), 4);
        assert!(plan.n_groups.iter().all(|&g| g == 2));
        assert!(plan.corner.iter().all(|&c| c));
        // Away from the square, in its plane.
        for e in &plan.edges {
            assert!(e.out.z.abs() < 1e-12 && (e.out.length() - 1.0).abs() < 1e-12);
        }
        // Thin layers: two 90° steps; thick ones: 30° steps.
        assert!(plan.edges.iter().all(|e| e.m == 2));
        assert!(fan(1.0).edges.iter().all(|e| e.m == 6));
        assert_eq!(
            fold_segments(0.3, 1.0),
            2_u32.max((0.6 * std::f64::consts::PI).ceil() as u32)
        );
        assert_eq!(fold_segments(0.0, 1.0), 2);
    }

    #[test]
    fn wide_fans_take_their_segments_from_the_thickness() {
        // A box's edge: 30° steps whatever the layers.
        assert_eq!(edge_segments(90f64.to_radians(), 0.001, 1.0), 3);
        assert_eq!(edge_segments(90f64.to_radians(), 10.0, 1.0), 3);
        // A trailing edge (wedge 10°): thin layers, 2 steps (not flat);
        // an outer arc 2.9 edges long, 6 steps of half an edge at most 30°.
        let te = 170f64.to_radians();
        assert_eq!(edge_segments(te, 0.001, 1.0), 2);
        assert_eq!(edge_segments(te, 0.5, 1.0), 3);
        assert_eq!(edge_segments(te, 10.0, 1.0), 6);
        // A fold is the half-turn case.
        assert_eq!(fold_segments(0.5, 1.0), 4);
        assert_eq!(
            edge_segments(179.9f64.to_radians(), 0.5, 1.0),
            fold_segments(0.5, 1.0)
        );
    }

    #[test]
    fn arcs_run_from_one_ray_to_the_other_and_round_the_outside() {
        let (a, b) = (DVec3::Z, -DVec3::Z);
        assert!(arc_dir(a, b, 0.0, DVec3::X, false).distance(a) < 1e-12);
        assert!(arc_dir(a, b, 1.0, DVec3::X, false).distance(b) < 1e-12);
        // Opposite rays: the fan goes round through `out`.
        assert!(arc_dir(a, b, 0.5, DVec3::X, false).distance(DVec3::X) < 1e-9);
        // A cube edge: through the bisector.
        let m = arc_dir(DVec3::X, DVec3::Y, 0.5, DVec3::ONE.normalize(), false);
        assert!(m.distance(DVec3::new(1.0, 1.0, 0.0).normalize()) < 1e-12);
    }
}
