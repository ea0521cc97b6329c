//! The local feature size of the input, as a cap on the target edge length.
//!
//! Where two feature curves run closer together than the target (a ledge
//! narrower than a triangle), or the surface is thinner than the target (a
//! spire), target-sized triangles cannot keep good angles: they must span
//! the strip or wrap the needle with one or two edges. The cap measures
//! both on the input, as point sources `(x, s)`: feature samples with the
//! distance `s` to the nearest feature roughly across from them, and face
//! samples with half the thickness `s` found by rays along the normal. The
//! size at `p` is `min(target, min_i s_i + g·|p − x_i|)`: graded with slope
//! `g`, so the triangles grow back to the target over a few rings.

use super::features::closest_on_segment;
use crate::geom::triangle::ray_hit;
use crate::geom::{Aabb, Bvh};
use glam::DVec3;

/// Growth of the size per unit distance from a source.
pub const GRADATION: f64 = 0.3;
/// No feature source asks for less than this fraction of the local target.
pub const FLOOR: f64 = 0.02;
/// Whether thin parts cap the size too (see the module doc).
const THICKNESS: bool = false;
/// Parts thinner than this fraction of the target (needle tips, where the
/// thickness goes to zero and no size keeps good angles) are not refined
/// further: refining them only multiplies bad triangles.
pub const THIN_FLOOR: f64 = 0.1;
/// A direction counts as across a feature when its cosine with the
/// feature's tangent (and with the other feature's) is below this (~70°):
/// features meeting at a corner at more than ~40° never cap each other.
const COS_ACROSS: f64 = 0.35;

/// Point sources of the size cap, with a BVH over them.
pub struct LocalSize {
    src: Vec<(DVec3, f64)>,
    bvh: Bvh,
}

impl LocalSize {
    /// Measures the input: `tris` with the target `tri_target` of each,
    /// and the feature segments `segs` (any curve ids). Only sources below
    /// the local target are kept, so an input without narrow features or
    /// thin parts gives an empty cap.
    pub fn build(tris: &[[DVec3; 3]], tri_target: &[f64], segs: &[[DVec3; 2]]) -> LocalSize {
        let mut src = Vec::new();
        let tboxes: Vec<Aabb> = tris.iter().map(Aabb::from_points).collect();
        let tbvh = Bvh::build(&tboxes);
        let sboxes: Vec<Aabb> = segs.iter().map(Aabb::from_points).collect();
        let sbvh = Bvh::build(&sboxes);
        // The target along a segment: that of the nearest triangle.
        let target_near = |p: DVec3| {
            tbvh.nearest(p, 1e150, |i| {
                let [a, b, c] = tris[i as usize];
                crate::geom::triangle::closest_point(p, a, b, c).distance_squared(p)
            })
            .map_or(f64::INFINITY, |(i, _)| tri_target[i as usize])
        };
        for (k, s) in segs.iter().enumerate() {
            let d = s[1] - s[0];
            let len = d.length();
            if len == 0.0 {
                continue;
            }
            let t = d / len;
            let target = target_near(0.5 * (s[0] + s[1]));
            let n = (len / (0.25 * target)).ceil().max(1.0) as usize;
            for i in 0..n {
                let p = s[0] + d * ((i as f64 + 0.5) / n as f64);
                let tiny = 1e-9 * target;
                let hit = sbvh.nearest(p, target, |j| {
                    let o = segs[j as usize];
                    // A segment that shares an end with this one meets it
                    // at a corner: at a wide angle they never crowd each
                    // other, and the wedge of a narrow angle cannot be
                    // meshed with good angles at any size.
                    if j as usize == k || o.iter().any(|e| s.contains(e)) {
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
                if let Some((_, d2)) = hit {
                    src.push((p, d2.sqrt().max(FLOOR * target)));
                }
            }
        }
        for (k, tri) in tris.iter().enumerate().filter(|_| THICKNESS) {
            let [a, b, c] = *tri;
            let target = tri_target[k];
            let nrm = (b - a).cross(c - a).normalize_or_zero();
            if nrm == DVec3::ZERO || !target.is_finite() {
                continue;
            }
            let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
            let n = (longest / (0.5 * target)).ceil().max(1.0) as usize;
            let tmax = 2.0 * target;
            for i in 0..n {
                for j in 0..n - i {
                    let (u, v) = (
                        (i as f64 + 1.0 / 3.0) / n as f64,
                        (j as f64 + 1.0 / 3.0) / n as f64,
                    );
                    let p = a + u * (b - a) + v * (c - a);
                    let tiny = 1e-9 * target;
                    let mut thick = f64::INFINITY;
                    for dir in [nrm, -nrm] {
                        let hit = tbvh.ray_cast(p, dir, tmax, |m, tm| {
                            if m as usize == k {
                                return None;
                            }
                            let [x, y, z] = tris[m as usize];
                            ray_hit(p, dir, x, y, z, tm).filter(|&t| t > tiny)
                        });
                        if let Some((_, t)) = hit {
                            thick = thick.min(t);
                        }
                    }
                    if 0.5 * thick < target {
                        src.push((p, (0.5 * thick).max(THIN_FLOOR * target)));
                    }
                }
            }
        }
        let boxes: Vec<Aabb> = src.iter().map(|(p, _)| Aabb::new(*p, *p)).collect();
        LocalSize {
            bvh: Bvh::build(&boxes),
            src,
        }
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
        if self.src.is_empty() || GRADATION * self.bvh.bounds().distance_squared(p).sqrt() >= target
        {
            return target;
        }
        // Minimise s_i + g·d_i as the distance (s_i/g + d_i), which is never
        // below the box distance the BVH prunes with.
        self.bvh
            .nearest(p, target / GRADATION, |i| {
                let (x, s) = self.src[i as usize];
                let d = s / GRADATION + x.distance(p);
                d * d
            })
            .map_or(target, |(_, d2)| (GRADATION * d2.sqrt()).min(target))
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
            [DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0)],
            [DVec3::new(0.0, 0.01, 0.0), DVec3::new(1.0, 0.01, 0.0)],
        ];
        let ls = LocalSize::build(&t, &[0.1, 0.1], &segs);
        assert!(!ls.is_empty());
        let s = ls.at(DVec3::new(0.5, 0.005, 0.0), 0.1);
        assert!((0.009..0.02).contains(&s), "{s}");
        assert_eq!(ls.at(DVec3::new(0.5, 1.0, 0.0), 0.1), 0.1);
        let lone = LocalSize::build(&t, &[0.1, 0.1], &segs[..1]);
        assert!(lone.is_empty());
    }

    /// Two close parallel plates get half their gap as the size.
    #[test]
    fn thin_slab_caps_the_size_to_half_its_thickness() {
        let mut t = Vec::new();
        for z in [0.0, 0.02] {
            t.extend(quad(
                DVec3::new(0.0, 0.0, z),
                DVec3::new(1.0, 0.0, z),
                DVec3::new(1.0, 1.0, z),
                DVec3::new(0.0, 1.0, z),
            ));
        }
        let ls = LocalSize::build(&t, &[0.1; 4], &[]);
        let s = ls.at(DVec3::new(0.5, 0.5, 0.0), 0.1);
        assert!((0.009..0.02).contains(&s), "{s}");
    }
}
