//! Mesh quality computed the way OpenFOAM's `checkMesh` computes it.
//!
//! Face centres and area vectors come from a triangle decomposition about
//! the face's average point; cell centres and volumes from the pyramids of
//! the cell's faces on the average of its face centres. Non-orthogonality,
//! skewness, face pyramids, closedness, aspect ratio, face weights and
//! volume ratio follow OpenFOAM's definitions (primitiveMeshTools,
//! polyMeshTools), so hexdom's report and checkMesh's agree to the digits
//! checkMesh prints. Shapes are counted with OpenFOAM's rules.

use super::polymesh::{PatchKind, PolyMesh};
use glam::DVec3;
use rayon::prelude::*;
use std::fmt;

const VSMALL: f64 = 1e-300;
const ROOTVSMALL: f64 = 1e-150;
const SMALL: f64 = 1e-15;

/// Face centres and area vectors (`|area| ` = face area, direction = normal).
pub fn face_geometry(mesh: &PolyMesh) -> (Vec<DVec3>, Vec<DVec3>) {
    (0..mesh.n_faces())
        .into_par_iter()
        .map(|f| face_centre_area(&mesh.points, mesh.face(f)))
        .unzip()
}

/// Centre and area vector of one polygon, by OpenFOAM's decomposition.
pub fn face_centre_area(points: &[DVec3], f: &[u32]) -> (DVec3, DVec3) {
    let p = |i: usize| points[f[i] as usize];
    let n = f.len();
    if n == 3 {
        return (
            (p(0) + p(1) + p(2)) / 3.0,
            0.5 * (p(1) - p(0)).cross(p(2) - p(0)),
        );
    }
    let mut avg = DVec3::ZERO;
    for i in 0..n {
        avg += p(i);
    }
    avg /= n as f64;
    let mut sum_n = DVec3::ZERO;
    let mut sum_a = 0.0;
    let mut sum_ac = DVec3::ZERO;
    for i in 0..n {
        let a = p(i);
        let b = p((i + 1) % n);
        let c = a + b + avg;
        let nv = (b - a).cross(avg - a);
        let m = nv.length();
        sum_n += nv;
        sum_a += m;
        sum_ac += m * c;
    }
    let centre = if sum_a < ROOTVSMALL {
        avg
    } else {
        sum_ac / (3.0 * sum_a)
    };
    (centre, 0.5 * sum_n)
}

/// The pyramid of one face on a cell's estimated centre `est`: three times
/// its volume and that times its centroid. `area` points out of the cell.
fn face_pyramid(centre: DVec3, area: DVec3, est: DVec3) -> (f64, DVec3) {
    let v3 = area.dot(centre - est);
    (v3, v3 * (0.75 * centre + 0.25 * est))
}

/// Cell centres and volumes from the face pyramids (OpenFOAM's method).
pub fn cell_geometry(
    mesh: &PolyMesh,
    face_centres: &[DVec3],
    face_areas: &[DVec3],
) -> (Vec<DVec3>, Vec<f64>) {
    let nc = mesh.n_cells;
    let mut est = vec![DVec3::ZERO; nc];
    let mut nf = vec![0u32; nc];
    for (f, &o) in mesh.owner.iter().enumerate() {
        est[o as usize] += face_centres[f];
        nf[o as usize] += 1;
    }
    for (f, &n) in mesh.neighbour.iter().enumerate() {
        est[n as usize] += face_centres[f];
        nf[n as usize] += 1;
    }
    for c in 0..nc {
        est[c] /= nf[c].max(1) as f64;
    }
    let mut ctr = vec![DVec3::ZERO; nc];
    let mut vol = vec![0.0; nc];
    for (f, &o) in mesh.owner.iter().enumerate() {
        let o = o as usize;
        let (v3, m) = face_pyramid(face_centres[f], face_areas[f], est[o]);
        ctr[o] += m;
        vol[o] += v3;
    }
    for (f, &n) in mesh.neighbour.iter().enumerate() {
        let n = n as usize;
        let (v3, m) = face_pyramid(face_centres[f], -face_areas[f], est[n]);
        ctr[n] += m;
        vol[n] += v3;
    }
    for c in 0..nc {
        if vol[c].abs() > VSMALL {
            ctr[c] /= vol[c];
        } else {
            ctr[c] = est[c];
        }
        vol[c] /= 3.0;
    }
    (ctr, vol)
}

/// Centre of one cell given by its faces over `points`, each ordered so
/// that its normal points out of the cell (a `CellSoup` cell): the same
/// face-pyramid decomposition as [`cell_geometry`], so it is the centre
/// checkMesh will see.
pub fn cell_centre<'a>(points: &[DVec3], faces: impl Iterator<Item = &'a [u32]>) -> DVec3 {
    let fg: Vec<(DVec3, DVec3)> = faces.map(|f| face_centre_area(points, f)).collect();
    let est = fg.iter().map(|g| g.0).sum::<DVec3>() / fg.len().max(1) as f64;
    let (mut vol, mut ctr) = (0.0, DVec3::ZERO);
    for &(c, a) in &fg {
        let (v3, m) = face_pyramid(c, a, est);
        vol += v3;
        ctr += m;
    }
    if vol.abs() > VSMALL {
        ctr / vol
    } else {
        est
    }
}

/// OpenFOAM's cell shapes, as checkMesh counts them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellShape {
    Hex,
    Tet,
    Pyramid,
    Prism,
    Wedge,
    TetWedge,
    Polyhedron,
}

/// Classifies a cell from its faces' vertex lists by OpenFOAM's matching
/// rules (face count, face sizes and vertex count of each model).
pub fn cell_shape<'a>(faces: impl Iterator<Item = &'a [u32]>) -> CellShape {
    let (mut nf, mut tri, mut quad, mut other) = (0, 0, 0, 0);
    let mut verts: Vec<u32> = Vec::with_capacity(16);
    for f in faces {
        nf += 1;
        match f.len() {
            3 => tri += 1,
            4 => quad += 1,
            _ => other += 1,
        }
        verts.extend_from_slice(f);
    }
    verts.sort_unstable();
    verts.dedup();
    let nv = verts.len();
    match (nf, tri, quad, other, nv) {
        (6, 0, 6, 0, 8) => CellShape::Hex,
        (4, 4, 0, 0, 4) => CellShape::Tet,
        (5, 4, 1, 0, 5) => CellShape::Pyramid,
        (5, 2, 3, 0, 6) => CellShape::Prism,
        (6, 2, 4, 0, 7) => CellShape::Wedge,
        (4, 2, 2, 0, 5) => CellShape::TetWedge,
        _ => CellShape::Polyhedron,
    }
}

/// Shape of every cell.
pub fn cell_shapes(mesh: &PolyMesh) -> Vec<CellShape> {
    let (off, faces) = mesh.cell_faces();
    (0..mesh.n_cells)
        .into_par_iter()
        .map(|c| {
            cell_shape(
                faces[off[c] as usize..off[c + 1] as usize]
                    .iter()
                    .map(|&f| mesh.face(f as usize)),
            )
        })
        .collect()
}

/// Counts of cells by shape.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShapeCounts {
    pub hex: usize,
    pub prism: usize,
    pub wedge: usize,
    pub pyramid: usize,
    pub tet_wedge: usize,
    pub tet: usize,
    pub polyhedron: usize,
}

/// Limits of the checks, checkMesh's defaults by [`Default`].
#[derive(Clone, Copy, Debug)]
pub struct Thresholds {
    pub non_ortho_deg: f64,
    pub skewness: f64,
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

/// Per-face and per-cell metrics, for reports and VTU output.
#[derive(Clone, Debug)]
pub struct Metrics {
    pub face_centres: Vec<DVec3>,
    pub face_areas: Vec<DVec3>,
    pub cell_centres: Vec<DVec3>,
    pub cell_volumes: Vec<f64>,
    /// Cosine of the non-orthogonality angle of each internal face.
    pub ortho: Vec<f64>,
    /// Skewness of every face.
    pub skewness: Vec<f64>,
    /// Openness and aspect ratio of every cell.
    pub openness: Vec<f64>,
    pub aspect_ratio: Vec<f64>,
}

impl Metrics {
    /// Computes all metrics of `mesh`.
    pub fn compute(mesh: &PolyMesh) -> Metrics {
        let (face_centres, face_areas) = face_geometry(mesh);
        let (cell_centres, cell_volumes) = cell_geometry(mesh, &face_centres, &face_areas);
        let ni = mesh.n_internal_faces();
        let ortho: Vec<f64> = (0..ni)
            .into_par_iter()
            .map(|f| {
                let d =
                    cell_centres[mesh.neighbour[f] as usize] - cell_centres[mesh.owner[f] as usize];
                let s = face_areas[f];
                d.dot(s) / (d.length() * s.length() + ROOTVSMALL)
            })
            .collect();
        let skewness: Vec<f64> = (0..mesh.n_faces())
            .into_par_iter()
            .map(|f| {
                let fc = face_centres[f];
                let sf = face_areas[f];
                let own = cell_centres[mesh.owner[f] as usize];
                let cpf = fc - own;
                let (d, fd0) = if f < ni {
                    let d = cell_centres[mesh.neighbour[f] as usize] - own;
                    (d, 0.2 * d.length())
                } else {
                    let nrm = sf / (sf.length() + ROOTVSMALL);
                    let d = nrm * nrm.dot(cpf);
                    (d, 0.4 * d.length())
                };
                let sv = cpf - (sf.dot(cpf) / (sf.dot(d) + ROOTVSMALL)) * d;
                let sv_hat = sv / (sv.length() + ROOTVSMALL);
                let mut fd = fd0 + ROOTVSMALL;
                for &v in mesh.face(f) {
                    fd = fd.max(sv_hat.dot(mesh.points[v as usize] - fc).abs());
                }
                sv.length() / fd
            })
            .collect();
        let nc = mesh.n_cells;
        let mut sum = vec![DVec3::ZERO; nc];
        let mut sum_mag = vec![DVec3::ZERO; nc];
        for (f, &o) in mesh.owner.iter().enumerate() {
            sum[o as usize] += face_areas[f];
            sum_mag[o as usize] += face_areas[f].abs();
        }
        for (f, &n) in mesh.neighbour.iter().enumerate() {
            sum[n as usize] -= face_areas[f];
            sum_mag[n as usize] += face_areas[f].abs();
        }
        let dims = geometric_dims(mesh, &face_areas);
        let n_dims = dims.iter().filter(|&&d| d).count();
        let mut openness = vec![0.0; nc];
        let mut aspect_ratio = vec![0.0; nc];
        for c in 0..nc {
            let mut open: f64 = 0.0;
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            for k in 0..3 {
                open = open.max(sum[c][k].abs() / (sum_mag[c][k] + ROOTVSMALL));
                if dims[k] {
                    lo = lo.min(sum_mag[c][k]);
                    hi = hi.max(sum_mag[c][k]);
                }
            }
            openness[c] = open;
            let mut ar = hi / (lo + ROOTVSMALL);
            if n_dims == 3 {
                let v = cell_volumes[c].max(ROOTVSMALL);
                let s = sum_mag[c].x + sum_mag[c].y + sum_mag[c].z;
                ar = ar.max(s / 6.0 / v.powf(2.0 / 3.0));
            }
            aspect_ratio[c] = ar;
        }
        Metrics {
            face_centres,
            face_areas,
            cell_centres,
            cell_volumes,
            ortho,
            skewness,
            openness,
            aspect_ratio,
        }
    }

    /// Largest non-orthogonality (degrees) of each cell's internal faces.
    pub fn cell_non_ortho_deg(&self, mesh: &PolyMesh) -> Vec<f64> {
        let mut out = vec![0.0f64; mesh.n_cells];
        for (f, &c) in self.ortho.iter().enumerate() {
            let a = rad_to_deg(c.clamp(-1.0, 1.0).acos());
            for cell in [mesh.owner[f], mesh.neighbour[f]] {
                out[cell as usize] = out[cell as usize].max(a);
            }
        }
        out
    }

    /// Largest skewness of each cell's faces.
    pub fn cell_skewness(&self, mesh: &PolyMesh) -> Vec<f64> {
        let mut out = vec![0.0f64; mesh.n_cells];
        for (f, &s) in self.skewness.iter().enumerate() {
            let o = mesh.owner[f] as usize;
            out[o] = out[o].max(s);
            if f < mesh.n_internal_faces() {
                let n = mesh.neighbour[f] as usize;
                out[n] = out[n].max(s);
            }
        }
        out
    }
}

/// The directions with extent: those not normal to every `empty` face
/// (OpenFOAM's geometric directions of a 2D or 1D mesh).
fn geometric_dims(mesh: &PolyMesh, face_areas: &[DVec3]) -> [bool; 3] {
    let mut empty_normal = DVec3::ZERO;
    for p in &mesh.patches {
        if p.kind == PatchKind::Empty {
            for a in &face_areas[p.start..p.start + p.size] {
                empty_normal += a.abs();
            }
        }
    }
    let m = empty_normal.length();
    if m < VSMALL {
        return [true; 3];
    }
    let n = empty_normal / m;
    [n.x < 1e-3, n.y < 1e-3, n.z < 1e-3]
}

fn rad_to_deg(r: f64) -> f64 {
    r * 180.0 / std::f64::consts::PI
}

/// The full report, figure by figure as checkMesh prints them.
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
    pub n_open_cells: usize,
    pub max_aspect_ratio: f64,
    pub n_high_aspect: usize,
    pub min_face_area: f64,
    pub max_face_area: f64,
    pub n_zero_area: usize,
    pub min_volume: f64,
    pub max_volume: f64,
    pub total_volume: f64,
    pub n_zero_volume: usize,
    /// Degrees; `None` without internal faces.
    pub max_non_ortho: Option<f64>,
    pub avg_non_ortho: Option<f64>,
    pub n_severe_non_ortho: usize,
    pub n_non_ortho_errors: usize,
    pub n_pyramid_errors: usize,
    pub max_skewness: f64,
    pub n_high_skew: usize,
    pub min_face_weight: f64,
    pub n_small_weights: usize,
    pub min_vol_ratio: f64,
    pub n_small_vol_ratio: usize,
    pub thresholds: Thresholds,
}

impl QualityReport {
    /// Checks `mesh` with checkMesh's default thresholds.
    pub fn new(mesh: &PolyMesh) -> QualityReport {
        Self::with_thresholds(mesh, Thresholds::default())
    }

    /// Checks `mesh` against `t`.
    pub fn with_thresholds(mesh: &PolyMesh, t: Thresholds) -> QualityReport {
        let m = Metrics::compute(mesh);
        let all_shapes = cell_shapes(mesh);
        let polyhedra_by_faces = {
            let mut nf = vec![0usize; mesh.n_cells];
            for &o in &mesh.owner {
                nf[o as usize] += 1;
            }
            for &n in &mesh.neighbour {
                nf[n as usize] += 1;
            }
            let mut hist = std::collections::BTreeMap::new();
            for (c, sh) in all_shapes.iter().enumerate() {
                if *sh == CellShape::Polyhedron {
                    *hist.entry(nf[c]).or_insert(0usize) += 1;
                }
            }
            hist.into_iter().collect()
        };
        let shapes = {
            let mut s = ShapeCounts::default();
            for sh in all_shapes {
                match sh {
                    CellShape::Hex => s.hex += 1,
                    CellShape::Prism => s.prism += 1,
                    CellShape::Wedge => s.wedge += 1,
                    CellShape::Pyramid => s.pyramid += 1,
                    CellShape::TetWedge => s.tet_wedge += 1,
                    CellShape::Tet => s.tet += 1,
                    CellShape::Polyhedron => s.polyhedron += 1,
                }
            }
            s
        };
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
        let n_unused_points = used.iter().filter(|&&u| !u).count();
        let ni = mesh.n_internal_faces();
        let upper_triangular = (0..ni).all(|f| {
            let (o, n) = (mesh.owner[f], mesh.neighbour[f]);
            o < n
                && (f == 0 || {
                    let (po, pn) = (mesh.owner[f - 1], mesh.neighbour[f - 1]);
                    po < o || (po == o && pn <= n)
                })
        });
        let n_regions = count_regions(mesh);

        let mut open_sum = DVec3::ZERO;
        let mut open_mag = 0.0;
        for a in &m.face_areas[ni..] {
            open_sum += *a;
            open_mag += a.length();
        }
        let boundary_openness = open_sum / (open_mag + VSMALL);

        let max_openness = m.openness.iter().cloned().fold(0.0, f64::max);
        let n_open_cells = m.openness.iter().filter(|&&o| o > t.closedness).count();
        let max_aspect_ratio = m.aspect_ratio.iter().cloned().fold(0.0, f64::max);
        let n_high_aspect = m
            .aspect_ratio
            .iter()
            .filter(|&&a| a > t.aspect_ratio)
            .count();
        let mags: Vec<f64> = m.face_areas.iter().map(|a| a.length()).collect();
        let min_face_area = mags.iter().cloned().fold(f64::MAX, f64::min);
        let max_face_area = mags.iter().cloned().fold(0.0, f64::max);
        let n_zero_area = mags.iter().filter(|&&a| a < VSMALL).count();
        let min_volume = m.cell_volumes.iter().cloned().fold(f64::MAX, f64::min);
        let max_volume = m.cell_volumes.iter().cloned().fold(f64::MIN, f64::max);
        let total_volume: f64 = m.cell_volumes.iter().sum();
        let n_zero_volume = m.cell_volumes.iter().filter(|&&v| v < VSMALL).count();

        let severe = (t.non_ortho_deg.to_radians()).cos();
        let (mut min_dot, mut sum_dot) = (1.0f64, 0.0f64);
        let (mut n_severe, mut n_err) = (0, 0);
        for &o in &m.ortho {
            if o < severe {
                if o > SMALL {
                    n_severe += 1;
                } else {
                    n_err += 1;
                }
            }
            min_dot = min_dot.min(o);
            sum_dot += o;
        }
        let ang = |c: f64| rad_to_deg(c.clamp(-1.0, 1.0).acos());
        let (max_non_ortho, avg_non_ortho) = if ni > 0 {
            (Some(ang(min_dot)), Some(ang(sum_dot / ni as f64)))
        } else {
            (None, None)
        };

        let mut n_pyramid_errors = 0;
        for f in 0..mesh.n_faces() {
            let own = m.cell_centres[mesh.owner[f] as usize];
            let v = m.face_areas[f].dot(m.face_centres[f] - own) / 3.0;
            let mut bad = v < -SMALL;
            if f < ni {
                let nei = m.cell_centres[mesh.neighbour[f] as usize];
                bad |= m.face_areas[f].dot(nei - m.face_centres[f]) / 3.0 < -SMALL;
            }
            n_pyramid_errors += bad as usize;
        }
        let max_skewness = m.skewness.iter().cloned().fold(0.0, f64::max);
        let n_high_skew = m.skewness.iter().filter(|&&s| s > t.skewness).count();

        let (mut min_face_weight, mut n_small_weights) = (1.0f64, 0);
        let (mut min_vol_ratio, mut n_small_vol_ratio) = (1.0f64, 0);
        for f in 0..ni {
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

        QualityReport {
            n_points: mesh.points.len(),
            n_faces: mesh.n_faces(),
            n_internal_faces: ni,
            n_cells: mesh.n_cells,
            n_patches: mesh.patches.len(),
            n_cell_zones: mesh.cell_zones.len(),
            n_face_zones: mesh.face_zones.len(),
            shapes,
            polyhedra_by_faces,
            bbox: (lo, hi),
            n_unused_points,
            n_bad_face_vertices,
            upper_triangular,
            n_regions,
            boundary_openness,
            max_openness,
            n_open_cells,
            max_aspect_ratio,
            n_high_aspect,
            min_face_area,
            max_face_area,
            n_zero_area,
            min_volume,
            max_volume,
            total_volume,
            n_zero_volume,
            max_non_ortho,
            avg_non_ortho,
            n_severe_non_ortho: n_severe,
            n_non_ortho_errors: n_err,
            n_pyramid_errors,
            max_skewness,
            n_high_skew,
            min_face_weight,
            n_small_weights,
            min_vol_ratio,
            n_small_vol_ratio,
            thresholds: t,
        }
    }

    /// The hard checks that failed (those that make checkMesh say "Failed
    /// n mesh checks"), each as a short sentence; empty when the mesh is OK.
    pub fn failed_hard_checks(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.n_bad_face_vertices > 0 {
            v.push(format!(
                "{} faces with out-of-range or repeated vertices",
                self.n_bad_face_vertices
            ));
        }
        if self.n_unused_points > 0 {
            v.push(format!("{} unused points", self.n_unused_points));
        }
        if !self.upper_triangular {
            v.push("faces not in upper triangular order".into());
        }
        if self.boundary_openness.abs().max_element() > self.thresholds.closedness {
            v.push(format!(
                "boundary openness {} (possible hole in the boundary)",
                vec_g(self.boundary_openness)
            ));
        }
        if self.n_open_cells > 0 {
            v.push(format!(
                "{} open cells, max openness {}",
                self.n_open_cells,
                g(self.max_openness)
            ));
        }
        if self.n_high_aspect > 0 {
            v.push(format!(
                "{} cells with aspect ratio above {}, max {}",
                self.n_high_aspect,
                g(self.thresholds.aspect_ratio),
                g(self.max_aspect_ratio)
            ));
        }
        if self.n_zero_area > 0 {
            v.push(format!(
                "{} faces with zero or negative area",
                self.n_zero_area
            ));
        }
        if self.n_zero_volume > 0 {
            v.push(format!(
                "{} cells with zero or negative volume (inverted), min volume {}",
                self.n_zero_volume,
                g(self.min_volume)
            ));
        }
        if self.n_non_ortho_errors > 0 {
            v.push(format!(
                "{} faces with non-orthogonality of 90 degrees or more",
                self.n_non_ortho_errors
            ));
        }
        if self.n_pyramid_errors > 0 {
            v.push(format!(
                "{} faces with an inverted face pyramid (incorrectly oriented)",
                self.n_pyramid_errors
            ));
        }
        if self.n_high_skew > 0 {
            v.push(format!(
                "{} faces with skewness above {}, max {}",
                self.n_high_skew,
                g(self.thresholds.skewness),
                g(self.max_skewness)
            ));
        }
        v
    }
}

fn count_regions(mesh: &PolyMesh) -> usize {
    let mut parent: Vec<u32> = (0..mesh.n_cells as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for f in 0..mesh.n_internal_faces() {
        let a = find(&mut parent, mesh.owner[f]);
        let b = find(&mut parent, mesh.neighbour[f]);
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    (0..mesh.n_cells as u32)
        .filter(|&c| find(&mut parent, c) == c)
        .count()
}

/// Formats like C++'s default stream output (`%g`, 6 significant digits),
/// which is how checkMesh prints its figures.
pub fn g(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    // Rounding may bump the exponent (9.999995 -> 10).
    let s = format!("{:.5e}", x);
    let (mant, exp) = s.split_once('e').unwrap();
    let exp: i32 = exp.parse().unwrap();
    let _ = e;
    if !(-4..6).contains(&exp) {
        let mant = strip_zeros(mant);
        format!(
            "{}e{}{:02}",
            mant,
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        )
    } else {
        let decimals = (5 - exp).max(0) as usize;
        strip_zeros(&format!("{:.*}", decimals, x)).to_string()
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

fn vec_g(v: DVec3) -> String {
    format!("({} {} {})", g(v.x), g(v.y), g(v.z))
}

impl fmt::Display for QualityReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.shapes;
        writeln!(out, "Mesh stats")?;
        writeln!(out, "    points:           {}", self.n_points)?;
        writeln!(out, "    faces:            {}", self.n_faces)?;
        writeln!(out, "    internal faces:   {}", self.n_internal_faces)?;
        writeln!(out, "    cells:            {}", self.n_cells)?;
        if self.n_cells > 0 {
            writeln!(
                out,
                "    faces per cell:   {}",
                g((self.n_faces + self.n_internal_faces) as f64 / self.n_cells as f64)
            )?;
        }
        writeln!(out, "    boundary patches: {}", self.n_patches)?;
        writeln!(out, "    face zones:       {}", self.n_face_zones)?;
        writeln!(out, "    cell zones:       {}", self.n_cell_zones)?;
        writeln!(out)?;
        writeln!(out, "Overall number of cells of each type:")?;
        writeln!(out, "    hexahedra:     {}", s.hex)?;
        writeln!(out, "    prisms:        {}", s.prism)?;
        writeln!(out, "    wedges:        {}", s.wedge)?;
        writeln!(out, "    pyramids:      {}", s.pyramid)?;
        writeln!(out, "    tet wedges:    {}", s.tet_wedge)?;
        writeln!(out, "    tetrahedra:    {}", s.tet)?;
        writeln!(out, "    polyhedra:     {}", s.polyhedron)?;
        if !self.polyhedra_by_faces.is_empty() {
            writeln!(out, "    Breakdown of polyhedra by number of faces:")?;
            writeln!(out, "        faces   number of cells")?;
            for (f, n) in &self.polyhedra_by_faces {
                writeln!(out, "{f:>13}   {n}")?;
            }
        }
        writeln!(out)?;
        writeln!(out, "Checking topology...")?;
        let ok = |b: bool| if b { "OK" } else { "FAILED" };
        writeln!(out, "    Point usage {}.", ok(self.n_unused_points == 0))?;
        writeln!(
            out,
            "    Upper triangular ordering {}.",
            ok(self.upper_triangular)
        )?;
        writeln!(
            out,
            "    Face vertices {}.",
            ok(self.n_bad_face_vertices == 0)
        )?;
        writeln!(out, "    Number of regions: {}", self.n_regions)?;
        writeln!(out)?;
        writeln!(out, "Checking geometry...")?;
        writeln!(
            out,
            "    Overall domain bounding box {} {}",
            vec_g(self.bbox.0),
            vec_g(self.bbox.1)
        )?;
        let t = &self.thresholds;
        let bo_ok = self.boundary_openness.abs().max_element() <= t.closedness;
        writeln!(
            out,
            "    {}Boundary openness {} {}",
            if bo_ok { "" } else { "***" },
            vec_g(self.boundary_openness),
            if bo_ok {
                "OK."
            } else {
                "possible hole in boundary description."
            }
        )?;
        if self.n_open_cells > 0 {
            writeln!(
                out,
                "   ***Open cells found, max cell openness: {}, number of open cells {}",
                g(self.max_openness),
                self.n_open_cells
            )?;
        } else {
            writeln!(out, "    Max cell openness = {} OK.", g(self.max_openness))?;
        }
        if self.n_high_aspect > 0 {
            writeln!(
                out,
                "   ***High aspect ratio cells found, Max aspect ratio: {}, number of cells {}",
                g(self.max_aspect_ratio),
                self.n_high_aspect
            )?;
        } else {
            writeln!(
                out,
                "    Max aspect ratio = {} OK.",
                g(self.max_aspect_ratio)
            )?;
        }
        writeln!(
            out,
            "    {}Minimum face area = {}. Maximum face area = {}.  Face area magnitudes {}",
            if self.n_zero_area > 0 { "***" } else { "" },
            g(self.min_face_area),
            g(self.max_face_area),
            if self.n_zero_area > 0 {
                "zero or negative."
            } else {
                "OK."
            }
        )?;
        writeln!(
            out,
            "    {}Min volume = {}. Max volume = {}.  Total volume = {}.  Cell volumes {}",
            if self.n_zero_volume > 0 { "***" } else { "" },
            g(self.min_volume),
            g(self.max_volume),
            g(self.total_volume),
            if self.n_zero_volume > 0 {
                "zero or negative."
            } else {
                "OK."
            }
        )?;
        if let (Some(mx), Some(av)) = (self.max_non_ortho, self.avg_non_ortho) {
            writeln!(
                out,
                "    Mesh non-orthogonality Max: {} average: {}",
                g(mx),
                g(av)
            )?;
        }
        if self.n_severe_non_ortho > 0 {
            writeln!(
                out,
                "   *Number of severely non-orthogonal (> {} degrees) faces: {}.",
                g(t.non_ortho_deg),
                self.n_severe_non_ortho
            )?;
        }
        if self.n_non_ortho_errors > 0 {
            writeln!(
                out,
                " ***Number of non-orthogonality errors: {}.",
                self.n_non_ortho_errors
            )?;
        } else {
            writeln!(out, "    Non-orthogonality check OK.")?;
        }
        if self.n_pyramid_errors > 0 {
            writeln!(
                out,
                " ***Error in face pyramids: {} faces are incorrectly oriented.",
                self.n_pyramid_errors
            )?;
        } else {
            writeln!(out, "    Face pyramids OK.")?;
        }
        if self.n_high_skew > 0 {
            writeln!(
                out,
                " ***Max skewness = {}, {} highly skew faces detected which may impair the quality of the results",
                g(self.max_skewness),
                self.n_high_skew
            )?;
        } else {
            writeln!(out, "    Max skewness = {} OK.", g(self.max_skewness))?;
        }
        writeln!(
            out,
            "    {}Minimum face weight = {}{}",
            if self.n_small_weights > 0 { "  *" } else { "" },
            g(self.min_face_weight),
            if self.n_small_weights > 0 {
                format!(", {} faces with small weights.", self.n_small_weights)
            } else {
                ". OK.".into()
            }
        )?;
        writeln!(
            out,
            "    {}Minimum volume ratio = {}{}",
            if self.n_small_vol_ratio > 0 {
                "  *"
            } else {
                ""
            },
            g(self.min_vol_ratio),
            if self.n_small_vol_ratio > 0 {
                format!(
                    ", {} faces with small volume ratio.",
                    self.n_small_vol_ratio
                )
            } else {
                ". OK.".into()
            }
        )?;
        writeln!(out)?;
        let failed = self.failed_hard_checks();
        if failed.is_empty() {
            writeln!(out, "Mesh OK.")
        } else {
            writeln!(out, "Failed {} mesh checks:", failed.len())?;
            for f in failed {
                writeln!(out, "    {f}")?;
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_formats_like_cpp() {
        assert_eq!(g(1.0), "1");
        assert_eq!(g(0.5), "0.5");
        assert_eq!(g(123456.0), "123456");
        assert_eq!(g(1234567.0), "1.23457e+06");
        assert_eq!(g(0.0001234567), "0.000123457");
        assert_eq!(g(0.00001234567), "1.23457e-05");
        assert_eq!(g(-2.5e-17), "-2.5e-17");
        assert_eq!(g(9.9999996), "10");
        assert_eq!(g(45.0000004), "45");
    }

    #[test]
    fn unit_square_face() {
        let pts = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let (c, a) = face_centre_area(&pts, &[0, 1, 2, 3]);
        assert!((c - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        assert!((a - DVec3::Z).length() < 1e-15);
    }
}
