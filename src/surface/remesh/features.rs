//! Feature curves and corners of the surface to remesh, and projection back
//! onto the input.
//!
//! An edge is a feature when its dihedral angle exceeds the feature angle,
//! when its two faces are in different patches, or when it lies on the
//! border of the half-edge mesh: an open edge of the input (remeshed as a
//! curve like any other), or a frozen one (a non-manifold edge, or the
//! seam with a patch left untouched). Feature edges are grouped into curves
//! that end at corners: vertices with other than two feature edges,
//! vertices on a frozen edge, and vertices where the curve turns by more
//! than the feature angle. Corners never move;
//! other feature vertices slide along the original segments of their own
//! curve, free vertices along the original triangles of their own patch.

use super::halfedge::{HalfEdgeMesh, NONE};
use crate::geom::triangle::closest_point;
use crate::geom::{Aabb, Bvh};
use glam::DVec3;

/// Search radius for nearest queries: finite so that filtered-out
/// primitives (distance ∞) never count as found.
const FAR: f64 = 1e150;

/// A search radius just above the distance √`d2` of a known candidate, so
/// that rounding never makes the search miss that candidate.
fn bound(d2: f64) -> f64 {
    d2.sqrt() * (1.0 + 1e-9) + 1e-300
}

/// The item of `bvh` (over `n` items) nearest `p` by the squared
/// distance `d2` (infinite for items that do not count): the hint, when
/// it is an item that counts, bounds the search; it is set to the item
/// found.
fn hinted_nearest(
    bvh: &Bvh,
    n: usize,
    p: DVec3,
    d2: impl Fn(u32) -> f64,
    hint: &mut u32,
) -> Option<u32> {
    let h = *hint;
    let dh = if (h as usize) < n {
        d2(h)
    } else {
        f64::INFINITY
    };
    let radius = if dh.is_finite() { bound(dh) } else { FAR };
    let (i, _) = bvh
        .nearest(p, radius, &d2)
        .or_else(|| dh.is_finite().then_some((h, dh)))?;
    *hint = i;
    Some(i)
}

/// What a vertex may do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Moves tangentially on its patch.
    Free,
    /// Moves along feature curve `.0`.
    Curve(u32),
    /// Never moves, never removed.
    Corner,
}

/// Feature classification of a freshly built half-edge mesh.
pub struct Features {
    /// Curve id of each edge, `NONE` for a non-feature edge.
    pub edge_curve: Vec<u32>,
    pub kind: Vec<Kind>,
    /// Original feature segments and their curve ids.
    pub segments: Vec<([DVec3; 2], u32)>,
}

/// Unit normal of face `f` (zero when degenerate).
pub fn face_normal(m: &HalfEdgeMesh, f: u32) -> DVec3 {
    let [a, b, c] = m.face_vertices(f);
    let (pa, pb, pc) = (m.pos[a as usize], m.pos[b as usize], m.pos[c as usize]);
    (pb - pa).cross(pc - pa).normalize_or_zero()
}

/// Finds feature edges, curves and corners. `face_patch` gives each face's
/// patch; `cos_feature` is the cosine of the feature angle; `frozen` flags
/// the border edges that must stay as they are (empty: none).
pub fn detect(m: &HalfEdgeMesh, face_patch: &[u32], cos_feature: f64, frozen: &[bool]) -> Features {
    let ne = m.n_edges();
    let mut is_feature = vec![false; ne];
    for (e, feat) in is_feature.iter_mut().enumerate() {
        let h = 2 * e as u32;
        let (f0, f1) = (m.face(h), m.face(h ^ 1));
        *feat = if f0 == NONE || f1 == NONE || face_patch[f0 as usize] != face_patch[f1 as usize] {
            true
        } else {
            let (n0, n1) = (face_normal(m, f0), face_normal(m, f1));
            // A degenerate face has no normal to judge by: not a feature.
            n0 != DVec3::ZERO && n1 != DVec3::ZERO && n0.dot(n1) < cos_feature
        };
    }
    let nv = m.pos.len();
    let mut kind = vec![Kind::Free; nv];
    let mut ring = Vec::new();
    for (v, k) in kind.iter_mut().enumerate() {
        if m.v_dead[v] {
            continue;
        }
        m.outgoing(v as u32, &mut ring);
        let border = ring.iter().any(|&h| {
            m.is_border_edge(h) && frozen.get((h >> 1) as usize).copied().unwrap_or(false)
        });
        let feats: Vec<u32> = ring
            .iter()
            .copied()
            .filter(|&h| is_feature[(h >> 1) as usize])
            .collect();
        *k = if border || (!feats.is_empty() && feats.len() != 2) {
            Kind::Corner
        } else if feats.len() == 2 {
            let p = m.pos[v];
            let d1 = (m.pos[m.to(feats[0]) as usize] - p).normalize_or_zero();
            let d2 = (m.pos[m.to(feats[1]) as usize] - p).normalize_or_zero();
            // Straight on: d1·d2 = −1; the turn is the angle between d1 and −d2.
            if (-d1).dot(d2) < cos_feature {
                Kind::Corner
            } else {
                Kind::Curve(NONE)
            }
        } else {
            Kind::Free
        };
    }
    // Flood curve ids through non-corner feature vertices.
    let mut edge_curve = vec![NONE; ne];
    let mut n_curves = 0u32;
    let mut stack = Vec::new();
    for e0 in 0..ne {
        if !is_feature[e0] || edge_curve[e0] != NONE {
            continue;
        }
        let id = n_curves;
        n_curves += 1;
        edge_curve[e0] = id;
        stack.push(e0 as u32);
        while let Some(e) = stack.pop() {
            for v in [m.to(2 * e), m.from(2 * e)] {
                if kind[v as usize] == Kind::Corner {
                    continue;
                }
                kind[v as usize] = Kind::Curve(id);
                m.outgoing(v, &mut ring);
                for &h in &ring {
                    let g = (h >> 1) as usize;
                    if is_feature[g] && edge_curve[g] == NONE {
                        edge_curve[g] = id;
                        stack.push(g as u32);
                    }
                }
            }
        }
    }
    let segments = (0..ne)
        .filter(|&e| edge_curve[e] != NONE)
        .map(|e| {
            let h = 2 * e as u32;
            (
                [m.pos[m.from(h) as usize], m.pos[m.to(h) as usize]],
                edge_curve[e],
            )
        })
        .collect();
    Features {
        edge_curve,
        kind,
        segments,
    }
}

/// Closest point to `p` on segment `s`.
pub fn closest_on_segment(p: DVec3, s: [DVec3; 2]) -> DVec3 {
    let d = s[1] - s[0];
    let l2 = d.length_squared();
    if l2 == 0.0 {
        return s[0];
    }
    let t = ((p - s[0]).dot(d) / l2).clamp(0.0, 1.0);
    s[0] + t * d
}

/// Closest-point queries on the original surface and feature curves.
pub struct Projector {
    tris: Vec<[DVec3; 3]>,
    tri_patch: Vec<u32>,
    tri_bvh: Bvh,
    segs: Vec<([DVec3; 2], u32)>,
    seg_bvh: Bvh,
}

impl Projector {
    /// Indexes the original triangles (with their patches) and segments.
    pub fn new(tris: Vec<[DVec3; 3]>, tri_patch: Vec<u32>, segs: Vec<([DVec3; 2], u32)>) -> Self {
        let boxes: Vec<Aabb> = tris.iter().map(Aabb::from_points).collect();
        let tri_bvh = Bvh::build(&boxes);
        let sboxes: Vec<Aabb> = segs.iter().map(|(s, _)| Aabb::from_points(s)).collect();
        let seg_bvh = Bvh::build(&sboxes);
        Projector {
            tris,
            tri_patch,
            tri_bvh,
            segs,
            seg_bvh,
        }
    }

    /// Closest point to `p` on the original triangles of `patch`. `hint`
    /// is an input triangle near `p` (or `NONE`): its distance bounds the
    /// search, which then visits only a few nodes; it is set to the
    /// triangle found.
    pub fn onto_patch(&self, p: DVec3, patch: u32, hint: &mut u32) -> Option<DVec3> {
        let d2 = |i: u32| {
            if self.tri_patch[i as usize] != patch {
                return f64::INFINITY;
            }
            let [a, b, c] = self.tris[i as usize];
            closest_point(p, a, b, c).distance_squared(p)
        };
        let i = hinted_nearest(&self.tri_bvh, self.tris.len(), p, d2, hint)?;
        let [a, b, c] = self.tris[i as usize];
        Some(closest_point(p, a, b, c))
    }

    /// Closest point to `p` on the original segments of curve `curve`;
    /// `hint` as for [`Self::onto_patch`], over segments.
    pub fn onto_curve(&self, p: DVec3, curve: u32, hint: &mut u32) -> Option<DVec3> {
        let d2 = |i: u32| {
            let (s, c) = self.segs[i as usize];
            if c != curve {
                return f64::INFINITY;
            }
            closest_on_segment(p, s).distance_squared(p)
        };
        let i = hinted_nearest(&self.seg_bvh, self.segs.len(), p, d2, hint)?;
        Some(closest_on_segment(p, self.segs[i as usize].0))
    }

    /// Distance from `p` to the nearest original triangle of any patch.
    pub fn distance(&self, p: DVec3) -> f64 {
        self.tri_bvh
            .nearest(p, FAR, |i| {
                let [a, b, c] = self.tris[i as usize];
                closest_point(p, a, b, c).distance_squared(p)
            })
            .map_or(f64::INFINITY, |(_, d2)| d2.sqrt())
    }
}
