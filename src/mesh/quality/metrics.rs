//! Per-face and per-cell metrics: non-orthogonality, skewness, openness and
//! aspect ratio by OpenFOAM's definitions (primitiveMeshTools).

use super::geometry::{cell_geometry, face_geometry};
use super::{ROOTVSMALL, VSMALL};
use crate::mesh::polymesh::{PatchKind, PolyMesh};
use glam::DVec3;
use rayon::prelude::*;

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
        let (openness, aspect_ratio): (Vec<f64>, Vec<f64>) = (0..nc)
            .into_par_iter()
            .map(|c| {
                let mut open: f64 = 0.0;
                let (mut lo, mut hi) = (f64::MAX, f64::MIN);
                for k in 0..3 {
                    open = open.max(sum[c][k].abs() / (sum_mag[c][k] + ROOTVSMALL));
                    if dims[k] {
                        lo = lo.min(sum_mag[c][k]);
                        hi = hi.max(sum_mag[c][k]);
                    }
                }
                let mut ar = hi / (lo + ROOTVSMALL);
                if n_dims == 3 {
                    let v = cell_volumes[c].max(ROOTVSMALL);
                    let s = sum_mag[c].x + sum_mag[c].y + sum_mag[c].z;
                    ar = ar.max(s / 6.0 / v.powf(2.0 / 3.0));
                }
                (open, ar)
            })
            .unzip();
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
        let deg: Vec<f64> = self
            .ortho
            .par_iter()
            .map(|&c| rad_to_deg(c.clamp(-1.0, 1.0).acos()))
            .collect();
        let mut out = vec![0.0f64; mesh.n_cells];
        for (f, &a) in deg.iter().enumerate() {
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

pub(super) fn rad_to_deg(r: f64) -> f64 {
    r * 180.0 / std::f64::consts::PI
}
