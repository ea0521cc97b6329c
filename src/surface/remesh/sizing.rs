//! The local feature size of the input, as a cap on the target edge length.
//!
//! Where two feature curves run closer together than the target (a ledge
//! narrower than a triangle), target-sized triangles cannot keep good
//! angles: they must span the strip as slivers. The cap measures this on
//! the input as point sources `(x, s)`: samples along the feature segments
//! with the distance `s` to the nearest other feature roughly across from
//! them. The size at `p` is `min(target, min_i s_i + g·|p − x_i|)`: graded
//! with slope `g`, so the triangles grow back to the target over a few
//! rings, and never below a floor (the pipeline's: a quarter of the
//! patch's layer stack, which the layers still fit on). Features that
//! meet at a wide corner never cap each other (they are never across each
//! other); a narrow wedge (a spire's ridges toward its apex) does, so that
//! its faces get triangles about as long as they are wide, down to the
//! floor. The same samples tell `narrow` where the features narrower than
//! the target are.

use super::features::closest_on_segment;
use crate::geom::{Aabb, Bvh};
use glam::DVec3;

/// Growth of the size per unit distance from a source.
pub const GRADATION: f64 = 0.3;
/// No feature source asks for less than this fraction of the local target.
pub const FLOOR: f64 = 0.02;
/// A direction counts as across a feature when its cosine with the
/// feature's tangent (and with the other feature's) is below this (~70°):
/// along a curve, or between curves far from parallel, nothing caps.
const COS_ACROSS: f64 = 0.35;

/// A place where a feature curve runs closer than its target to another
/// one, roughly across from it: the sample `at` on a segment of curve
/// `curves[0]`, the distance `width` to curve `curves[1]`, the target
/// there and the input triangle nearest to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Across {
    pub at: DVec3,
    pub width: f64,
    pub target: f64,
    pub tri: u32,
    pub curves: [u32; 2],
    /// The two segments share an end: a narrow wedge (a spire's ridges
    /// at its apex), not a strip.
    pub wedge: bool,
}

/// Samples the feature segments `segs` (with their curve ids) every
/// quarter target and keeps the samples whose nearest other segment
/// roughly across (see `COS_ACROSS`) is closer than the target; `tris`
/// with `tri_target` give the target (that of the nearest triangle).
/// With `wedges`, segments sharing an end count too (at a wide angle
/// they are never across each other; at a narrow one they make a wedge).
pub fn across(
    tris: &[[DVec3; 3]],
    tri_target: &[f64],
    segs: &[([DVec3; 2], u32)],
    wedges: bool,
) -> Vec<Across> {
    let mut out = Vec::new();
    let tboxes: Vec<Aabb> = tris.iter().map(Aabb::from_points).collect();
    let tbvh = Bvh::build(&tboxes);
    let sboxes: Vec<Aabb> = segs.iter().map(|(s, _)| Aabb::from_points(s)).collect();
    let sbvh = Bvh::build(&sboxes);
    // The target along a segment: that of the nearest triangle.
    let target_near = |p: DVec3| {
        tbvh.nearest(p, 1e150, |i| {
            let [a, b, c] = tris[i as usize];
            crate::geom::triangle::closest_point(p, a, b, c).distance_squared(p)
        })
        .map(|(i, _)| (tri_target[i as usize], i))
    };
    for (k, &(s, curve)) in segs.iter().enumerate() {
        let d = s[1] - s[0];
        let len = d.length();
        if len == 0.0 {
            continue;
        }
        let t = d / len;
        let Some((target, tri)) = target_near(0.5 * (s[0] + s[1])) else {
            continue;
        };
        let n = (len / (0.25 * target)).ceil().max(1.0) as usize;
        for i in 0..n {
            let p = s[0] + d * ((i as f64 + 0.5) / n as f64);
            let tiny = 1e-9 * target;
            let hit = sbvh.nearest(p, target, |j| {
                let o = segs[j as usize].0;
                if j as usize == k || (!wedges && o.iter().any(|e| s.contains(e))) {
                    return f64::INFINITY;
                }
                let q = closest_on_segment(p, o);
                let dq = q - p;
                let dl = dq.length();
                let od = (o[1] - o[0]).normalize_or_zero();
                if dl < tiny
                    || dq.dot(t).abs() > COS_ACROSS * dl
                    || dq.dot(od).abs() > COS_ACROSS * dl
                {
                    return f64::INFINITY;
                }
                dl * dl
            });
            if let Some((j, d2)) = hit {
                let (o, other) = segs[j as usize];
                out.push(Across {
                    at: p,
                    width: d2.sqrt(),
                    target,
                    tri,
                    curves: [curve, other],
                    wedge: o.iter().any(|e| s.contains(e)),
                });
            }
        }
    }
    out
}

/// Point sources of the size cap, in bands of similar size.
pub struct LocalSize {
    src: Vec<(DVec3, f64)>,
    bands: Vec<Band>,
    bounds: Aabb,
}

/// The sources whose sizes lie in `[least, BAND_RATIO · least)`, with a
/// BVH over their points.
struct Band {
    least: f64,
    ids: Vec<u32>,
    bvh: Bvh,
}

/// Ratio of the largest to the least size a band holds. A search over one
/// BVH of all sources could prune only by the distance to a box, which
/// ignores the sizes, so it visited every source within
/// `target / GRADATION` (this query was the largest share of the
/// remesher's profile on the building). In a band the least size adds to
/// that bound, so the search visits little more than the sources that
/// could win; the sizes found are the same.
const BAND_RATIO: f64 = 1.25;

impl LocalSize {
    /// Measures the input: `tris` (the surface, whose nearest triangle
    /// gives the target `tri_target` and the floor `tri_floor` along a
    /// segment; a missing floor is 0) and the feature segments `segs`.
    /// Strips and wedges narrower than the local target make sources,
    /// each asking for the width across but not less than the floor nor
    /// [`FLOOR`] of the target; an input without narrow features gives an
    /// empty cap. A wedge's corner angle is small at any size, but along
    /// it (a spire's ridges toward the apex) target-long triangles across
    /// a narrower face are slivers whose layer prisms meet at up to 87°
    /// (measured on the building's spire): the size grades down there too.
    pub fn build(
        tris: &[[DVec3; 3]],
        tri_target: &[f64],
        tri_floor: &[f64],
        segs: &[([DVec3; 2], u32)],
    ) -> LocalSize {
        let src: Vec<(DVec3, f64)> = across(tris, tri_target, segs, true)
            .iter()
            .map(|a| {
                let floor = tri_floor.get(a.tri as usize).copied().unwrap_or(0.0);
                (a.at, a.width.max(floor).max(FLOOR * a.target))
            })
            .collect();
        let mut order: Vec<u32> = (0..src.len() as u32).collect();
        order.sort_by(|&i, &j| src[i as usize].1.total_cmp(&src[j as usize].1));
        let mut bands: Vec<Band> = Vec::new();
        for i in order {
            let s = src[i as usize].1;
            match bands.last_mut() {
                Some(b) if s < BAND_RATIO * b.least => b.ids.push(i),
                _ => bands.push(Band {
                    least: s,
                    ids: vec![i],
                    bvh: Bvh::build(&[]),
                }),
            }
        }
        for b in &mut bands {
            let boxes: Vec<Aabb> = b
                .ids
                .iter()
                .map(|&i| Aabb::new(src[i as usize].0, src[i as usize].0))
                .collect();
            b.bvh = Bvh::build(&boxes);
        }
        let bounds = Aabb::from_points(src.iter().map(|(p, _)| p));
        LocalSize { src, bands, bounds }
    }

    /// Number of point sources (0: the cap never applies).
    pub fn len(&self) -> usize {
        self.src.len()
    }

    /// True when the cap never applies.
    pub fn is_empty(&self) -> bool {
        self.src.is_empty()
    }

    /// The target at `p` capped by the local feature size; `target` is the
    /// uncapped target there.
    pub fn at(&self, p: DVec3, target: f64) -> f64 {
        let mut hint = u32::MAX;
        self.at_hinted(p, target, &mut hint)
    }

    /// Like [`Self::at`]; `hint` is a source that capped a nearby query
    /// (or `u32::MAX`): its value bounds the search, and it is set to the
    /// source found.
    pub fn at_hinted(&self, p: DVec3, target: f64, hint: &mut u32) -> f64 {
        if self.src.is_empty() || GRADATION * self.bounds.distance_squared(p).sqrt() >= target {
            return target;
        }
        // Minimise s_i + g·d_i as the distance (s_i/g + d_i). In a band,
        // that less the band's least s/g is never below the box distance
        // the BVH prunes with.
        let dist = |i: u32| {
            let (x, s) = self.src[i as usize];
            s / GRADATION + x.distance(p)
        };
        let mut radius = target / GRADATION;
        if (*hint as usize) < self.src.len() {
            radius = radius.min(dist(*hint) * (1.0 + 1e-9));
        }
        let mut best = None;
        for b in &self.bands {
            let off = b.least / GRADATION;
            if off > radius {
                break;
            }
            if let Some((k, d2)) = b.bvh.nearest(p, radius - off, |k| {
                let d = dist(b.ids[k as usize]) - off;
                d * d
            }) {
                let i = b.ids[k as usize];
                radius = d2.sqrt() + off;
                best = Some(i);
            }
        }
        match best {
            Some(i) => {
                *hint = i;
                (GRADATION * dist(i)).min(target)
            }
            None => target,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> [[DVec3; 3]; 2] {
        [[a, b, c], [a, c, d]]
    }

    /// Two parallel feature lines 0.01 apart cap the size near them to
    /// their distance and not far away; a lone line caps nothing.
    #[test]
    fn parallel_features_cap_the_size_between_them() {
        let t = quad(
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 0.01, 0.0),
            DVec3::new(0.0, 0.01, 0.0),
        );
        let segs = [
            ([DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0)], 0),
            ([DVec3::new(0.0, 0.01, 0.0), DVec3::new(1.0, 0.01, 0.0)], 1),
        ];
        let ls = LocalSize::build(&t, &[0.1, 0.1], &[], &segs);
        assert!(!ls.is_empty());
        let s = ls.at(DVec3::new(0.5, 0.005, 0.0), 0.1);
        assert!((0.009..0.02).contains(&s), "{s}");
        assert_eq!(ls.at(DVec3::new(0.5, 1.0, 0.0), 0.1), 0.1);
        let lone = LocalSize::build(&t, &[0.1, 0.1], &[], &segs[..1]);
        assert!(lone.is_empty());
    }
}
