//! Face and cell geometry by OpenFOAM's decompositions: face centres and
//! area vectors from triangles about the face's average point, cell centres
//! and volumes from the pyramids of the cell's faces on the average of its
//! face centres.

use super::{ROOTVSMALL, VSMALL};
use crate::mesh::polymesh::PolyMesh;
use glam::DVec3;
use rayon::prelude::*;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_face() {
        let pts = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let (c, a) = face_centre_area(&pts, &[0, 1, 2, 3]);
        assert!((c - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        assert!((a - DVec3::Z).length() < 1e-15);
    }
}
