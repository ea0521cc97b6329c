//! Features narrower than the target: where the 25° minimum angle is not
//! owed, and the report says so.
//!
//! A narrow feature is a group of feature curves that run closer to each
//! other than the target (`sizing::across`, wedges included): a ledge
//! between two parallel edges, a wall tapering between two sharp edges, a
//! spire whose ridges meet at its apex. The curves are grouped by
//! union–find over the pairs found. The local width at `p` is
//! `w(p) = min_i (s_i + |p − x_i|)` over the samples `(x_i, s_i)`: the
//! width of the narrowest place within reach, 1-Lipschitz like a local
//! feature size. A triangle is on a narrow feature when `w` at its centre
//! is below the target there: it lies within one target of a place
//! narrower than the target, so target-sized triangles cannot all keep
//! good angles there.

use super::sizing::Across;
use crate::geom::triangle::min_angle_deg;
use crate::geom::{Aabb, Bvh, UnionFind};
use crate::surface::Surface;
use glam::DVec3;

/// Angles below this are counted (the remesher's goal away from narrow
/// features).
pub const GOOD_ANGLE: f64 = 25.0;

/// One narrow feature of the input and what the remesh left on it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NarrowFeature {
    /// "strip" (curves side by side) or "wedge" (curves that meet at a
    /// narrow corner, such as a spire's ridges at its apex).
    pub kind: String,
    /// Feature curves in the group.
    pub curves: usize,
    /// The narrowest place found.
    pub at: [f64; 3],
    /// Smallest and largest distance across, over the samples.
    pub width_min: f64,
    pub width_max: f64,
    /// The target size there (uncapped).
    pub target: f64,
    /// Remeshed triangles on this feature with an angle under 25°.
    pub triangles_under_25: usize,
    /// Their smallest angle (180 when there are none).
    pub min_angle_deg: f64,
    /// Layered wall faces on this feature, and how many of them got less
    /// than the requested stack (fewer layers or a thinner stack).
    #[serde(default)]
    pub layer_faces: usize,
    #[serde(default)]
    pub layer_faces_thinned: usize,
    /// Smallest and mean achieved over requested stack thickness on those
    /// faces (1 where no face is layered).
    #[serde(default = "one")]
    pub layer_ratio_min: f64,
    #[serde(default = "one")]
    pub layer_ratio_mean: f64,
}

fn one() -> f64 {
    1.0
}

/// The narrow features of an input and a lookup of the one nearest a point.
#[derive(Clone, Debug, Default)]
pub struct Narrow {
    samples: Vec<Across>,
    group: Vec<u32>,
    bvh: Bvh,
    pub features: Vec<NarrowFeature>,
}

impl Narrow {
    /// Groups the samples `samples` (all narrower than their target).
    pub fn new(samples: Vec<Across>) -> Narrow {
        let n_curves = samples
            .iter()
            .map(|a| a.curves[0].max(a.curves[1]) as usize + 1)
            .max()
            .unwrap_or(0);
        let mut sets = UnionFind::new(n_curves);
        for a in &samples {
            sets.union(a.curves[0] as usize, a.curves[1] as usize);
        }
        let mut id_of_root = vec![u32::MAX; n_curves];
        let mut features: Vec<NarrowFeature> = Vec::new();
        let mut curves_in: Vec<Vec<u32>> = Vec::new();
        let mut group = Vec::with_capacity(samples.len());
        for a in &samples {
            let r = sets.find(a.curves[0] as usize);
            if id_of_root[r] == u32::MAX {
                id_of_root[r] = features.len() as u32;
                features.push(NarrowFeature {
                    kind: "strip".into(),
                    width_min: f64::INFINITY,
                    min_angle_deg: 180.0,
                    layer_ratio_min: 1.0,
                    layer_ratio_mean: 1.0,
                    ..Default::default()
                });
                curves_in.push(Vec::new());
            }
            let g = id_of_root[r];
            group.push(g);
            let f = &mut features[g as usize];
            if a.wedge {
                f.kind = "wedge".into();
            }
            if a.width < f.width_min {
                f.width_min = a.width;
                f.at = a.at.to_array();
                f.target = a.target;
            }
            f.width_max = f.width_max.max(a.width);
            curves_in[g as usize].extend(a.curves);
        }
        for (f, c) in features.iter_mut().zip(&mut curves_in) {
            c.sort_unstable();
            c.dedup();
            f.curves = c.len();
        }
        let boxes: Vec<Aabb> = samples.iter().map(|a| Aabb::new(a.at, a.at)).collect();
        Narrow {
            bvh: Bvh::build(&boxes),
            samples,
            group,
            features,
        }
    }

    /// The narrow feature `p` lies on when the target there is `target`
    /// (see the module doc), with the local width `w(p)`.
    pub fn on(&self, p: DVec3, target: f64) -> Option<(usize, f64)> {
        // s_i + |p − x_i| is never below the box distance the BVH prunes by.
        self.bvh
            .nearest(p, target, |i| {
                let a = &self.samples[i as usize];
                let w = a.width + a.at.distance(p);
                w * w
            })
            .map(|(i, w2)| (self.group[i as usize] as usize, w2.sqrt()))
            .filter(|&(_, w)| w < target)
    }

    /// The narrow feature `p` lies on, judged by the target of the nearest
    /// sample (for callers that no longer know the patch's target).
    pub fn feature_at(&self, p: DVec3) -> Option<usize> {
        let reach = self.samples.iter().map(|a| a.target).fold(0.0, f64::max);
        self.bvh
            .nearest(p, reach, |i| {
                let a = &self.samples[i as usize];
                let w = a.width + a.at.distance(p);
                if w < a.target {
                    w * w
                } else {
                    f64::INFINITY
                }
            })
            .map(|(i, _)| self.group[i as usize] as usize)
    }

    /// The least of `k(sample) · s_i + slope · |p − x_i|` over the samples
    /// within `reach` of `p` (in that measure), where `k` gives a factor per
    /// sample (0: the sample does not count): a cap on a thickness that is
    /// `k` times the width on the feature and grows with `slope` away from it.
    pub fn graded_cap(
        &self,
        p: DVec3,
        reach: f64,
        slope: f64,
        k: &dyn Fn(&super::sizing::Across) -> f64,
    ) -> Option<f64> {
        // Minimise (k s_i / slope + d_i), never below the box distance.
        self.bvh
            .nearest(p, reach / slope, |i| {
                let a = &self.samples[i as usize];
                let f = k(a);
                if f <= 0.0 {
                    return f64::INFINITY;
                }
                let d = f * a.width / slope + a.at.distance(p);
                d * d
            })
            .map(|(_, d2)| slope * d2.sqrt())
    }

    /// Sorts the features most small angles first (then narrowest first),
    /// keeping every sample's feature id in step.
    pub fn sort_features(&mut self) {
        let mut order: Vec<usize> = (0..self.features.len()).collect();
        let f = &self.features;
        order.sort_by(|&a, &b| {
            f[b].triangles_under_25
                .cmp(&f[a].triangles_under_25)
                .then(f[a].width_min.total_cmp(&f[b].width_min))
        });
        let mut new_id = vec![0u32; order.len()];
        for (k, &o) in order.iter().enumerate() {
            new_id[o] = k as u32;
        }
        self.features = order.iter().map(|&o| self.features[o].clone()).collect();
        for g in &mut self.group {
            *g = new_id[*g as usize];
        }
    }
}

/// Joins the layer figures of the regions (`per_region`, each by feature,
/// as [`count_layer_thinning`] left them) into `features`.
pub fn merge_layer_thinning(features: &mut [NarrowFeature], per_region: &[&[NarrowFeature]]) {
    for (g, f) in features.iter_mut().enumerate() {
        let (mut n, mut thin, mut min, mut sum) = (0, 0, 1f64, 0.0);
        for r in per_region {
            let Some(x) = r.get(g).filter(|x| x.layer_faces > 0) else {
                continue;
            };
            n += x.layer_faces;
            thin += x.layer_faces_thinned;
            min = min.min(x.layer_ratio_min);
            sum += x.layer_ratio_mean * x.layer_faces as f64;
        }
        f.layer_faces = n;
        f.layer_faces_thinned = thin;
        f.layer_ratio_min = min;
        f.layer_ratio_mean = if n > 0 { sum / n as f64 } else { 1.0 };
    }
}

/// Adds to `features` what the layers did on them: `faces` gives, for
/// each layered wall face, its centre, its layer count against the
/// requested count and its achieved over requested stack thickness.
pub fn count_layer_thinning(
    narrow: &Narrow,
    features: &mut [NarrowFeature],
    faces: impl Iterator<Item = (DVec3, bool, f64)>,
) {
    let mut sum = vec![0.0; features.len()];
    for (c, short, ratio) in faces {
        let Some(g) = narrow.feature_at(c).filter(|&g| g < features.len()) else {
            continue;
        };
        let f = &mut features[g];
        if f.layer_faces == 0 {
            f.layer_ratio_min = 1.0;
        }
        f.layer_faces += 1;
        // Round-off below the request is not thinning.
        let thinned = short || ratio < 1.0 - 1e-6;
        f.layer_faces_thinned += thinned as usize;
        f.layer_ratio_min = f.layer_ratio_min.min(ratio.min(1.0));
        sum[g] += ratio.min(1.0);
    }
    for (f, s) in features.iter_mut().zip(sum) {
        f.layer_ratio_mean = if f.layer_faces > 0 {
            s / f.layer_faces as f64
        } else {
            1.0
        };
    }
}

/// Counts the triangles `tris` of `out` under [`GOOD_ANGLE`]: on each
/// narrow feature of `narrow` (filling its counts), and off them (the
/// returned count and the smallest angle there). `target` gives the
/// uncapped target at a point of a patch.
pub fn count_small_angles(
    narrow: &mut Narrow,
    out: &Surface,
    tris: &[u32],
    target: &dyn Fn(DVec3, u32) -> f64,
) -> (usize, usize, f64) {
    let (mut under, mut off, mut off_min) = (0, 0, 180f64);
    for &t in tris {
        let [a, b, c] = out.corners(t as usize);
        let ang = min_angle_deg(a, b, c);
        let centre = (a + b + c) / 3.0;
        let on = narrow.on(centre, target(centre, out.patch[t as usize]));
        if on.is_none() {
            off_min = off_min.min(ang);
        }
        if ang >= GOOD_ANGLE {
            continue;
        }
        under += 1;
        match on {
            Some((g, _)) => {
                let f = &mut narrow.features[g];
                f.triangles_under_25 += 1;
                f.min_angle_deg = f.min_angle_deg.min(ang);
            }
            None => off += 1,
        }
    }
    (under, off, off_min)
}

#[cfg(test)]
mod tests {
    use super::super::sizing::across;
    use super::*;

    fn square() -> Vec<[DVec3; 3]> {
        let (a, b) = (DVec3::new(-1.0, -1.0, 0.0), DVec3::new(2.0, -1.0, 0.0));
        let (c, d) = (DVec3::new(2.0, 2.0, 0.0), DVec3::new(-1.0, 2.0, 0.0));
        vec![[a, b, c], [a, c, d]]
    }

    /// Two parallel curves 0.01 apart make one strip 0.01 wide; a point
    /// between them is on it, one far away is not; a third curve far off
    /// makes no feature.
    #[test]
    fn a_strip_between_parallel_curves() {
        let segs = [
            ([DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0)], 0),
            ([DVec3::new(0.0, 0.01, 0.0), DVec3::new(1.0, 0.01, 0.0)], 1),
            ([DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 0.0)], 2),
        ];
        let n = Narrow::new(across(&square(), &[0.1, 0.1], &segs, true));
        assert_eq!(n.features.len(), 1);
        let f = &n.features[0];
        assert_eq!((f.kind.as_str(), f.curves), ("strip", 2));
        assert!((f.width_min - 0.01).abs() < 1e-12 && (f.width_max - 0.01).abs() < 1e-12);
        let (g, w) = n
            .on(DVec3::new(0.5, 0.005, 0.0), 0.1)
            .expect("on the strip");
        assert_eq!(g, 0);
        // The width plus the distance to the nearest sample (every
        // quarter target along the curve): at most 0.01 + √(0.0125² + 0.005²).
        assert!((0.01..0.0235).contains(&w), "{w}");
        assert!(n.on(DVec3::new(0.5, 0.5, 0.0), 0.1).is_none());
    }

    /// Two curves meeting at 10° make a wedge only when wedges count;
    /// at 90° they never do.
    #[test]
    fn a_narrow_corner_is_a_wedge() {
        let o = DVec3::ZERO;
        let a = DVec3::new(1.0, 0.0, 0.0);
        let b = DVec3::new(10f64.to_radians().cos(), 10f64.to_radians().sin(), 0.0);
        let segs = [([o, a], 0), ([o, b], 1)];
        let tris = square();
        let n = Narrow::new(across(&tris, &[0.1, 0.1], &segs, true));
        assert_eq!(n.features.len(), 1);
        assert_eq!(n.features[0].kind, "wedge");
        assert!(n.features[0].width_min < 0.01);
        assert!(across(&tris, &[0.1, 0.1], &segs, false).is_empty());
        let right = [([o, a], 0), ([o, DVec3::new(0.0, 1.0, 0.0)], 1)];
        assert!(across(&tris, &[0.1, 0.1], &right, true).is_empty());
    }
}
