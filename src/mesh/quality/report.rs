//! The checkMesh report: every figure checkMesh prints, the counts over its
//! limits, and which hard checks fail.

use super::metrics::{rad_to_deg, Metrics};
use super::number::{g, vec_g};
use super::shape::{cell_shapes, CellShape, ShapeCounts};
use super::{SMALL, VSMALL};
use crate::geom::UnionFind;
use crate::mesh::polymesh::PolyMesh;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Limits of the checks, checkMesh's defaults by [`Default`].
/// `report.json` lists those its counts are taken against (not the
/// closedness, a hard check).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Thresholds {
    pub non_ortho_deg: f64,
    pub skewness: f64,
    #[serde(skip)]
    pub closedness: f64,
    pub aspect_ratio: f64,
    pub min_face_weight: f64,
    pub min_vol_ratio: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            non_ortho_deg: 70.0,
            skewness: 4.0,
            closedness: 1e-6,
            aspect_ratio: 1000.0,
            min_face_weight: 0.05,
            min_vol_ratio: 0.01,
        }
    }
}

/// The full report: every figure checkMesh prints.
#[derive(Clone, Debug)]
pub struct QualityReport {
    pub n_points: usize,
    pub n_faces: usize,
    pub n_internal_faces: usize,
    pub n_cells: usize,
    pub n_patches: usize,
    pub n_cell_zones: usize,
    pub n_face_zones: usize,
    pub shapes: ShapeCounts,
    /// Polyhedra by number of faces: (faces, cells), increasing.
    pub polyhedra_by_faces: Vec<(usize, usize)>,
    pub bbox: (DVec3, DVec3),
    pub n_unused_points: usize,
    pub n_bad_face_vertices: usize,
    pub upper_triangular: bool,
    pub n_regions: usize,
    pub boundary_openness: DVec3,
    pub max_openness: f64,
    pub min_face_area: f64,
    pub max_face_area: f64,
    /// The cell and face checks against the limits, as `report.json`
    /// holds them.
    pub figures: QualityFigures,
    /// The per-face and per-cell figures the counts were taken from, kept
    /// for the report and the VTU writer.
    pub metrics: Metrics,
    /// The shape of every cell.
    pub cell_shapes: Vec<CellShape>,
}

/// The cell and face checks: their extremes, the faces and cells over
/// the limits, and the limits. `report.json` holds them as they are (its
/// names for the counts say what is counted).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QualityFigures {
    /// Degrees; `None` without internal faces.
    pub max_non_ortho: Option<f64>,
    pub avg_non_ortho: Option<f64>,
    pub max_skewness: f64,
    pub min_volume: f64,
    pub max_volume: f64,
    pub total_volume: f64,
    pub max_aspect_ratio: f64,
    pub min_face_weight: f64,
    pub min_vol_ratio: f64,
    /// Faces over the non-orthogonality limit, and at 90° or more.
    #[serde(rename = "n_severe_non_ortho_faces")]
    pub n_severe_non_ortho: usize,
    #[serde(rename = "n_non_ortho_error_faces")]
    pub n_non_ortho_errors: usize,
    /// Faces over the skewness limit.
    #[serde(rename = "n_high_skew_faces")]
    pub n_high_skew: usize,
    /// Cells over the aspect-ratio limit, open, or of zero/negative volume.
    #[serde(rename = "n_high_aspect_cells")]
    pub n_high_aspect: usize,
    pub n_open_cells: usize,
    #[serde(rename = "n_zero_volume_cells")]
    pub n_zero_volume: usize,
    /// Faces with an inverted pyramid, zero area, small weight, small
    /// volume ratio.
    #[serde(rename = "n_pyramid_error_faces")]
    pub n_pyramid_errors: usize,
    #[serde(rename = "n_zero_area_faces")]
    pub n_zero_area: usize,
    #[serde(rename = "n_small_weight_faces")]
    pub n_small_weights: usize,
    #[serde(rename = "n_small_vol_ratio_faces")]
    pub n_small_vol_ratio: usize,
    #[serde(rename = "limits")]
    pub thresholds: Thresholds,
}

impl QualityReport {
    /// Checks `mesh` with checkMesh's default thresholds.
    pub fn new(mesh: &PolyMesh) -> QualityReport {
        Self::with_thresholds(mesh, Thresholds::default())
    }

    /// Checks `mesh` against `t`.
    pub fn with_thresholds(mesh: &PolyMesh, t: Thresholds) -> QualityReport {
        let metrics = Metrics::compute(mesh);
        let cell_shapes = cell_shapes(mesh);
        let m = &metrics;
        let ni = mesh.n_internal_faces();
        let points = point_checks(mesh);

        let mut open_sum = DVec3::ZERO;
        let mut open_mag = 0.0;
        for a in &m.face_areas[ni..] {
            open_sum += *a;
            open_mag += a.length();
        }
        let mags: Vec<f64> = m.face_areas.iter().map(|a| a.length()).collect();
        QualityReport {
            n_points: mesh.points.len(),
            n_faces: mesh.n_faces(),
            n_internal_faces: ni,
            n_cells: mesh.n_cells,
            n_patches: mesh.patches.len(),
            n_cell_zones: mesh.cell_zones.len(),
            n_face_zones: mesh.face_zones.len(),
            shapes: ShapeCounts::of(&cell_shapes),
            polyhedra_by_faces: polyhedra_by_faces(mesh, &cell_shapes),
            bbox: points.bbox,
            n_unused_points: points.n_unused,
            n_bad_face_vertices: points.n_bad_face_vertices,
            upper_triangular: upper_triangular(mesh),
            n_regions: count_regions(mesh),
            boundary_openness: open_sum / (open_mag + VSMALL),
            max_openness: m.openness.iter().cloned().fold(0.0, f64::max),
            min_face_area: mags.iter().cloned().fold(f64::MAX, f64::min),
            max_face_area: mags.iter().cloned().fold(0.0, f64::max),
            figures: QualityFigures::of(mesh, m, &mags, t),
            metrics,
            cell_shapes,
        }
    }

    /// The hard checks that failed (those that make checkMesh say "Failed
    /// n mesh checks"), each as a short sentence; empty when the mesh is OK.
    pub fn failed_hard_checks(&self) -> Vec<String> {
        let f = &self.figures;
        let t = &f.thresholds;
        // (failed, what failed), in checkMesh's order.
        let checks = [
            (
                self.n_bad_face_vertices > 0,
                format!(
                    "{} faces with out-of-range or repeated vertices",
                    self.n_bad_face_vertices
                ),
            ),
            (
                self.n_unused_points > 0,
                format!("{} unused points", self.n_unused_points),
            ),
            (
                !self.upper_triangular,
                "faces not in upper triangular order".into(),
            ),
            (
                self.boundary_openness.abs().max_element() > t.closedness,
                format!(
                    "boundary openness {} (possible hole in the boundary)",
                    vec_g(self.boundary_openness)
                ),
            ),
            (
                f.n_open_cells > 0,
                format!(
                    "{} open cells, max openness {}",
                    f.n_open_cells,
                    g(self.max_openness)
                ),
            ),
            (
                f.n_high_aspect > 0,
                format!(
                    "{} cells with aspect ratio above {}, max {}",
                    f.n_high_aspect,
                    g(t.aspect_ratio),
                    g(f.max_aspect_ratio)
                ),
            ),
            (
                f.n_zero_area > 0,
                format!("{} faces with zero or negative area", f.n_zero_area),
            ),
            (
                f.n_zero_volume > 0,
                format!(
                    "{} cells with zero or negative volume (inverted), min volume {}",
                    f.n_zero_volume,
                    g(f.min_volume)
                ),
            ),
            (
                f.n_non_ortho_errors > 0,
                format!(
                    "{} faces with non-orthogonality of 90 degrees or more",
                    f.n_non_ortho_errors
                ),
            ),
            (
                f.n_pyramid_errors > 0,
                format!(
                    "{} faces with an inverted face pyramid (incorrectly oriented)",
                    f.n_pyramid_errors
                ),
            ),
            (
                f.n_high_skew > 0,
                format!(
                    "{} faces with skewness above {}, max {}",
                    f.n_high_skew,
                    g(t.skewness),
                    g(f.max_skewness)
                ),
            ),
        ];
        checks.into_iter().filter(|c| c.0).map(|c| c.1).collect()
    }
}

impl QualityFigures {
    /// The checks of `mesh` from its metrics `m` and face area magnitudes
    /// `mags`, counted against `t`.
    fn of(mesh: &PolyMesh, m: &Metrics, mags: &[f64], t: Thresholds) -> QualityFigures {
        let ortho = NonOrtho::of(&m.ortho, t.non_ortho_deg);
        let weights = Weights::of(mesh, m, &t);
        QualityFigures {
            max_non_ortho: ortho.max_deg,
            avg_non_ortho: ortho.avg_deg,
            max_skewness: m.skewness.iter().cloned().fold(0.0, f64::max),
            min_volume: m.cell_volumes.iter().cloned().fold(f64::MAX, f64::min),
            max_volume: m.cell_volumes.iter().cloned().fold(f64::MIN, f64::max),
            total_volume: m.cell_volumes.iter().sum(),
            max_aspect_ratio: m.aspect_ratio.iter().cloned().fold(0.0, f64::max),
            min_face_weight: weights.min_face_weight,
            min_vol_ratio: weights.min_vol_ratio,
            n_severe_non_ortho: ortho.n_severe,
            n_non_ortho_errors: ortho.n_errors,
            n_high_skew: m.skewness.iter().filter(|&&s| s > t.skewness).count(),
            n_high_aspect: m
                .aspect_ratio
                .iter()
                .filter(|&&a| a > t.aspect_ratio)
                .count(),
            n_open_cells: m.openness.iter().filter(|&&o| o > t.closedness).count(),
            n_zero_volume: m.cell_volumes.iter().filter(|&&v| v < VSMALL).count(),
            n_pyramid_errors: pyramid_errors(mesh, m),
            n_zero_area: mags.iter().filter(|&&a| a < VSMALL).count(),
            n_small_weights: weights.n_small_weights,
            n_small_vol_ratio: weights.n_small_vol_ratio,
            thresholds: t,
        }
    }
}

/// Polyhedra by number of faces: (faces, cells), increasing.
fn polyhedra_by_faces(mesh: &PolyMesh, shapes: &[CellShape]) -> Vec<(usize, usize)> {
    let mut nf = vec![0usize; mesh.n_cells];
    for &o in &mesh.owner {
        nf[o as usize] += 1;
    }
    for &n in &mesh.neighbour {
        nf[n as usize] += 1;
    }
    let mut hist = std::collections::BTreeMap::new();
    for (c, sh) in shapes.iter().enumerate() {
        if *sh == CellShape::Polyhedron {
            *hist.entry(nf[c]).or_insert(0usize) += 1;
        }
    }
    hist.into_iter().collect()
}

/// The points' figures: bounding box of the used points, unused points,
/// faces with out-of-range or repeated vertices.
struct PointChecks {
    bbox: (DVec3, DVec3),
    n_unused: usize,
    n_bad_face_vertices: usize,
}

fn point_checks(mesh: &PolyMesh) -> PointChecks {
    let mut lo = DVec3::splat(f64::MAX);
    let mut hi = DVec3::splat(f64::MIN);
    let mut used = vec![false; mesh.points.len()];
    let mut n_bad_face_vertices = 0;
    for f in 0..mesh.n_faces() {
        let fv = mesh.face(f);
        let mut bad = fv.len() < 3;
        for (i, &v) in fv.iter().enumerate() {
            if v as usize >= mesh.points.len() || fv[i + 1..].contains(&v) {
                bad = true;
            } else {
                used[v as usize] = true;
            }
        }
        n_bad_face_vertices += bad as usize;
    }
    for (p, &u) in mesh.points.iter().zip(&used) {
        if u {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    PointChecks {
        bbox: (lo, hi),
        n_unused: used.iter().filter(|&&u| !u).count(),
        n_bad_face_vertices,
    }
}

/// Internal faces ordered by owner, then neighbour, with owner < neighbour.
fn upper_triangular(mesh: &PolyMesh) -> bool {
    (0..mesh.n_internal_faces()).all(|f| {
        let (o, n) = (mesh.owner[f], mesh.neighbour[f]);
        o < n
            && (f == 0 || {
                let (po, pn) = (mesh.owner[f - 1], mesh.neighbour[f - 1]);
                po < o || (po == o && pn <= n)
            })
    })
}

/// Non-orthogonality figures from the internal faces' cosines.
struct NonOrtho {
    /// Degrees; `None` without internal faces.
    max_deg: Option<f64>,
    avg_deg: Option<f64>,
    n_severe: usize,
    /// Faces at 90 degrees or more.
    n_errors: usize,
}

impl NonOrtho {
    fn of(cosines: &[f64], limit_deg: f64) -> NonOrtho {
        let severe = (limit_deg.to_radians()).cos();
        let (mut min_dot, mut sum_dot) = (1.0f64, 0.0f64);
        let (mut n_severe, mut n_errors) = (0, 0);
        for &o in cosines {
            if o < severe {
                if o > SMALL {
                    n_severe += 1;
                } else {
                    n_errors += 1;
                }
            }
            min_dot = min_dot.min(o);
            sum_dot += o;
        }
        let ang = |c: f64| rad_to_deg(c.clamp(-1.0, 1.0).acos());
        let (max_deg, avg_deg) = if cosines.is_empty() {
            (None, None)
        } else {
            (
                Some(ang(min_dot)),
                Some(ang(sum_dot / cosines.len() as f64)),
            )
        };
        NonOrtho {
            max_deg,
            avg_deg,
            n_severe,
            n_errors,
        }
    }
}

/// Faces whose pyramid on the owner's (or the neighbour's) centre is
/// inverted.
fn pyramid_errors(mesh: &PolyMesh, m: &Metrics) -> usize {
    let ni = mesh.n_internal_faces();
    let mut n = 0;
    for f in 0..mesh.n_faces() {
        let own = m.cell_centres[mesh.owner[f] as usize];
        let v = m.face_areas[f].dot(m.face_centres[f] - own) / 3.0;
        let mut bad = v < -SMALL;
        if f < ni {
            let nei = m.cell_centres[mesh.neighbour[f] as usize];
            bad |= m.face_areas[f].dot(nei - m.face_centres[f]) / 3.0 < -SMALL;
        }
        n += bad as usize;
    }
    n
}

/// Interpolation weights and neighbour volume ratios of the internal faces.
struct Weights {
    min_face_weight: f64,
    n_small_weights: usize,
    min_vol_ratio: f64,
    n_small_vol_ratio: usize,
}

impl Weights {
    fn of(mesh: &PolyMesh, m: &Metrics, t: &Thresholds) -> Weights {
        let (mut min_face_weight, mut n_small_weights) = (1.0f64, 0);
        let (mut min_vol_ratio, mut n_small_vol_ratio) = (1.0f64, 0);
        for f in 0..mesh.n_internal_faces() {
            let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            let sf = m.face_areas[f];
            let d_own = sf.dot(m.face_centres[f] - m.cell_centres[o]).abs();
            let d_nei = sf.dot(m.cell_centres[n] - m.face_centres[f]).abs();
            let w = d_own.min(d_nei) / (d_own + d_nei + VSMALL);
            min_face_weight = min_face_weight.min(w);
            n_small_weights += (w < t.min_face_weight) as usize;
            let (vo, vn) = (m.cell_volumes[o], m.cell_volumes[n]);
            let r = vo.min(vn) / (vo.max(vn) + VSMALL);
            min_vol_ratio = min_vol_ratio.min(r);
            n_small_vol_ratio += (r < t.min_vol_ratio) as usize;
        }
        Weights {
            min_face_weight,
            n_small_weights,
            min_vol_ratio,
            n_small_vol_ratio,
        }
    }
}

/// Connected groups of cells across internal faces.
fn count_regions(mesh: &PolyMesh) -> usize {
    let mut sets = UnionFind::new(mesh.n_cells);
    for f in 0..mesh.n_internal_faces() {
        sets.union(mesh.owner[f] as usize, mesh.neighbour[f] as usize);
    }
    sets.count_sets()
}
