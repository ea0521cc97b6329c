//! What a remeshing run produced, measured: angles, a quality histogram,
//! edge lengths against the target, and the sampled one-sided Hausdorff
//! distances between the remeshed patches and the input.

use crate::geom::triangle::{closest_point, min_angle_deg, quality};
use crate::geom::{Aabb, Bvh};
use crate::surface::Surface;
use glam::DVec3;
use rayon::prelude::*;
use std::fmt;

/// Measures of one remeshing run; printed with `Display`, saved as JSON.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RemeshReport {
    pub triangles_in: usize,
    pub triangles_out: usize,
    pub remeshed_triangles: usize,
    /// Triangles the area and the target predicted for the remeshed part.
    #[serde(default)]
    pub estimated_triangles: f64,
    pub feature_edges_in: usize,
    pub corners: usize,
    /// Point sources of the local-feature-size cap on the target (0: the
    /// target applied everywhere).
    pub size_sources: usize,
    pub splits: usize,
    pub collapses: usize,
    pub flips: usize,
    pub moves: usize,
    /// Rounds of split / collapse / flip / relax.
    pub rounds: usize,
    /// Smallest angle of any remeshed triangle, degrees.
    pub min_angle_deg: f64,
    /// Smallest angle of remeshed triangles not touching a corner.
    pub min_angle_away_from_corners_deg: f64,
    /// Counts of remeshed triangles by quality in ten bins of width 0.1.
    pub quality_histogram: [usize; 10],
    pub min_quality: f64,
    /// Fraction of remeshed edges with length/target in [0.7, 1.4].
    pub edges_within_target: f64,
    pub edge_ratio_min: f64,
    pub edge_ratio_max: f64,
    pub edge_ratio_mean: f64,
    /// Largest sampled distance from the remeshed surface to the input.
    pub hausdorff_out_to_in: f64,
    /// Largest sampled distance from the input to the remeshed surface.
    pub hausdorff_in_to_out: f64,
    pub volume_in: f64,
    pub volume_out: f64,
    pub seconds: f64,
    /// Remeshed triangles with an angle under 25°, and how many of them
    /// are not on a feature narrower than the target (see `narrow`).
    #[serde(default)]
    pub triangles_under_25: usize,
    #[serde(default)]
    pub triangles_under_25_off_narrow: usize,
    /// Smallest angle of the remeshed triangles off narrow features.
    #[serde(default)]
    pub min_angle_off_narrow_deg: f64,
    /// The input's features narrower than the target, most small angles
    /// first.
    #[serde(default)]
    pub narrow_features: Vec<super::narrow::NarrowFeature>,
    /// Sharp apexes meshed as rings and a fan (see `apex`), and their
    /// triangles (kept as made, not among the remeshed ones).
    #[serde(default)]
    pub apexes: usize,
    #[serde(default)]
    pub apex_triangles: usize,
}

/// Narrow features listed by `Display` (all are in the JSON).
const MAX_NARROW_SHOWN: usize = 6;

/// Signed volume Σ a·(b×c)/6 of `s`, about its box centre.
pub fn signed_volume(s: &Surface) -> f64 {
    let c = Aabb::from_points(&s.points).center();
    s.triangles
        .iter()
        .map(|t| {
            let [a, b, d] = t.map(|v| s.points[v as usize] - c);
            a.dot(b.cross(d)) / 6.0
        })
        .sum()
}

/// Largest distance from the sample points (vertices and face centres of
/// `from`'s triangles `from_tris`) to the triangles `to_tris` of `to`.
pub fn one_sided_distance(from: &Surface, from_tris: &[u32], to: &Surface, to_tris: &[u32]) -> f64 {
    let tris: Vec<[DVec3; 3]> = to_tris.iter().map(|&t| to.corners(t as usize)).collect();
    let boxes: Vec<Aabb> = tris.iter().map(Aabb::from_points).collect();
    let bvh = Bvh::build(&boxes);
    let dist = |p: DVec3| {
        bvh.nearest(p, 1e150, |i| {
            let [a, b, c] = tris[i as usize];
            closest_point(p, a, b, c).distance_squared(p)
        })
        .map_or(f64::INFINITY, |(_, d2)| d2.sqrt())
    };
    from_tris
        .par_iter()
        .map(|&t| {
            let c = from.corners(t as usize);
            let centre = (c[0] + c[1] + c[2]) / 3.0;
            dist(centre).max(dist(c[0])).max(dist(c[1])).max(dist(c[2]))
        })
        .reduce(|| 0.0, f64::max)
}

/// Fills the shape and length measures from the output. `remeshed` lists
/// the output triangles that were remeshed, `is_corner` flags output
/// vertices that are corners, `target` gives the target length of an edge
/// through a point in a patch.
pub fn measure(
    rep: &mut RemeshReport,
    out: &Surface,
    remeshed: &[u32],
    is_corner: &[bool],
    target: &dyn Fn(DVec3, u32) -> f64,
) {
    rep.min_angle_deg = 180.0;
    rep.min_angle_away_from_corners_deg = 180.0;
    rep.min_quality = 1.0;
    let mut seen = rustc_hash::FxHashSet::default();
    let (mut n_e, mut n_in, mut sum) = (0usize, 0usize, 0.0);
    rep.edge_ratio_min = f64::INFINITY;
    rep.edge_ratio_max = 0.0;
    for &t in remeshed {
        let tri = out.triangles[t as usize];
        let [a, b, c] = out.corners(t as usize);
        let ang = min_angle_deg(a, b, c);
        rep.min_angle_deg = rep.min_angle_deg.min(ang);
        if !tri.iter().any(|&v| is_corner[v as usize]) {
            rep.min_angle_away_from_corners_deg = rep.min_angle_away_from_corners_deg.min(ang);
        }
        let q = quality(a, b, c);
        rep.min_quality = rep.min_quality.min(q);
        rep.quality_histogram[((q * 10.0) as usize).min(9)] += 1;
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            if !seen.insert((u.min(v), u.max(v))) {
                continue;
            }
            let (pu, pv) = (out.points[u as usize], out.points[v as usize]);
            let r = pu.distance(pv) / target(0.5 * (pu + pv), out.patch[t as usize]);
            n_e += 1;
            sum += r;
            if (0.7..=1.4).contains(&r) {
                n_in += 1;
            }
            rep.edge_ratio_min = rep.edge_ratio_min.min(r);
            rep.edge_ratio_max = rep.edge_ratio_max.max(r);
        }
    }
    if n_e > 0 {
        rep.edges_within_target = n_in as f64 / n_e as f64;
        rep.edge_ratio_mean = sum / n_e as f64;
    } else {
        rep.edges_within_target = 1.0;
        rep.edge_ratio_min = 1.0;
        rep.edge_ratio_max = 1.0;
        rep.edge_ratio_mean = 1.0;
    }
}

impl fmt::Display for RemeshReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "remesh: {} -> {} triangles ({} remeshed, {:.0} estimated) in {:.2} s",
            self.triangles_in,
            self.triangles_out,
            self.remeshed_triangles,
            self.estimated_triangles,
            self.seconds
        )?;
        writeln!(
            f,
            "  features: {} sharp/boundary edges in, {} corners kept, {} local size sources",
            self.feature_edges_in, self.corners, self.size_sources
        )?;
        writeln!(
            f,
            "  operations: {} rounds, {} splits, {} collapses, {} flips, {} moves",
            self.rounds, self.splits, self.collapses, self.flips, self.moves
        )?;
        writeln!(
            f,
            "  min angle {:.1}° ({:.1}° away from corners), min quality {:.3}",
            self.min_angle_deg, self.min_angle_away_from_corners_deg, self.min_quality
        )?;
        write!(f, "  quality histogram (0.1 bins):")?;
        for c in &self.quality_histogram {
            write!(f, " {c}")?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "  edge length / target: {:.1}% within [0.7, 1.4], min {:.2}, mean {:.2}, max {:.2}",
            100.0 * self.edges_within_target,
            self.edge_ratio_min,
            self.edge_ratio_mean,
            self.edge_ratio_max
        )?;
        writeln!(
            f,
            "  Hausdorff (sampled): remeshed->input {:.3e}, input->remeshed {:.3e}",
            self.hausdorff_out_to_in, self.hausdorff_in_to_out
        )?;
        if self.apexes > 0 {
            writeln!(
                f,
                "  {} sharp apexes meshed as rings and a fan: {} triangles, kept as made",
                self.apexes, self.apex_triangles
            )?;
        }
        writeln!(
            f,
            "  {} triangles under 25°, {} of them off the {} features narrower than the size (min angle off them {:.1}°)",
            self.triangles_under_25,
            self.triangles_under_25_off_narrow,
            self.narrow_features.len(),
            self.min_angle_off_narrow_deg
        )?;
        for n in self.narrow_features.iter().take(MAX_NARROW_SHOWN) {
            write!(
                f,
                "    {} of {} curves at ({:.4}, {:.4}, {:.4}): {:.2e} to {:.2e} wide (size {:.2e}), {} triangles under 25°",
                n.kind,
                n.curves,
                n.at[0],
                n.at[1],
                n.at[2],
                n.width_min,
                n.width_max,
                n.target,
                n.triangles_under_25,
            )?;
            if n.triangles_under_25 > 0 {
                write!(f, " (min {:.1}°)", n.min_angle_deg)?;
            }
            writeln!(f)?;
        }
        if self.narrow_features.len() > MAX_NARROW_SHOWN {
            writeln!(
                f,
                "    ... {} more in report.json",
                self.narrow_features.len() - MAX_NARROW_SHOWN
            )?;
        }
        write!(
            f,
            "  volume {:.6e} -> {:.6e} ({:+.3e} relative)",
            self.volume_in,
            self.volume_out,
            if self.volume_in != 0.0 {
                (self.volume_out - self.volume_in) / self.volume_in
            } else {
                0.0
            }
        )
    }
}
