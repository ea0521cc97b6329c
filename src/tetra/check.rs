//! Exact validity of a candidate tetrahedron against the front. A front face
//! F and a new tet T may only meet in the simplex spanned by the vertices
//! they share; that is decided with `orient3d`, `orient2d` and the exact
//! segment–triangle test, with shared vertices and edges handled
//! combinatorially (a shared vertex reduces the question to cones at that
//! vertex, a shared edge to the dihedral wedge at that edge). No epsilon
//! decides any of these signs: plane sides go through a floating-point
//! filter with a proven error bound (`geom::predicates::Plane::side`) and fall back to the
//! exact `orient3d` whenever the filter cannot certify the sign.

use crate::geom::intersect::{segment_triangle, SegTri};
use crate::geom::predicates::{orient2d_dropped, orient3d, sign, Plane};
use glam::DVec3;

/// Faces of a positive tet by local index, each oriented with its normal
/// pointing into the tet (towards the opposite vertex `TET_OPP[i]`).
pub(crate) const TET_FACES: [[usize; 3]; 4] = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]];

/// A triangle's corner ids in ascending order: the key of an unoriented
/// face, the same for both tets that share it.
#[inline]
pub(crate) fn sorted3(mut v: [u32; 3]) -> [u32; 3] {
    v.sort_unstable();
    v
}

/// A candidate tetrahedron (positively oriented) with the planes of its
/// faces in `TET_FACES` order, each with its normal into the tet.
pub(crate) struct Tet {
    pub v: [u32; 4],
    pub p: [DVec3; 4],
    pub lo: DVec3,
    pub hi: DVec3,
    planes: [Plane; 4],
}

impl Tet {
    /// Tet with corner ids `v` at `p`; `orient3d(p) > 0` is assumed.
    pub(crate) fn new(v: [u32; 4], p: [DVec3; 4]) -> Self {
        let planes = TET_FACES.map(|[i, j, k]| Plane::new(p[i], p[j], p[k]));
        Tet {
            v,
            p,
            lo: p[0].min(p[1]).min(p[2]).min(p[3]),
            hi: p[0].max(p[1]).max(p[2]).max(p[3]),
            planes,
        }
    }
}

/// Closed tet–triangle intersection, no shared vertices.
fn tri_tet_closed(f: [DVec3; 3], tet: &Tet) -> bool {
    let t = tet.p;
    let mut sf = [[0i32; 3]; 4];
    for (i, pl) in tet.planes.iter().enumerate() {
        for j in 0..3 {
            sf[i][j] = pl.side(f[j]);
        }
        if sf[i].iter().all(|&x| x < 0) {
            return false;
        }
    }
    let fpl = Plane::new(f[0], f[1], f[2]);
    let s: [i32; 4] = std::array::from_fn(|i| fpl.side(t[i]));
    if s.iter().all(|&x| x > 0) || s.iter().all(|&x| x < 0) {
        return false;
    }
    if (0..3).any(|j| (0..4).all(|i| sf[i][j] >= 0)) {
        return true;
    }
    for i in 0..3 {
        let (p, q) = (f[i], f[(i + 1) % 3]);
        for fc in TET_FACES {
            let [a, b, c] = fc.map(|i| t[i]);
            if segment_triangle(p, q, a, b, c) != SegTri::Disjoint {
                return true;
            }
        }
    }
    for i in 0..4 {
        for j in i + 1..4 {
            if segment_triangle(t[i], t[j], f[0], f[1], f[2]) != SegTri::Disjoint {
                return true;
            }
        }
    }
    false
}

/// Dominant axis of the normal of triangle `vab` whose 2D projection is
/// exactly non-degenerate, if any.
pub(crate) fn projection_axis(v: DVec3, a: DVec3, b: DVec3) -> Option<usize> {
    let n = ((a - v).cross(b - v)).abs();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| n[j].total_cmp(&n[i]));
    order
        .into_iter()
        .find(|&d| orient2d_dropped(v, a, b, d) != 0.0)
}

/// Point `q`, coplanar with triangle `vab`, lies in the closed wedge at `v`
/// spanned by `a` and `b`.
fn in_wedge(v: DVec3, a: DVec3, b: DVec3, q: DVec3) -> bool {
    let Some(d) = projection_axis(v, a, b) else {
        return true; // degenerate triangle: be conservative
    };
    let s = sign(orient2d_dropped(v, a, b, d));
    sign(orient2d_dropped(v, a, q, d)) * s >= 0 && sign(orient2d_dropped(v, q, b, d)) * s >= 0
}

/// Triangles `vxy` and `vgh` sharing only vertex `v` meet elsewhere too.
fn tri_tri_share1(v: DVec3, x: DVec3, y: DVec3, g: DVec3, h: DVec3) -> bool {
    if segment_triangle(x, y, v, g, h) != SegTri::Disjoint {
        return true;
    }
    if segment_triangle(g, h, v, x, y) != SegTri::Disjoint {
        return true;
    }
    for q in [x, y] {
        if orient3d(v, g, h, q) == 0.0 && in_wedge(v, g, h, q) {
            return true;
        }
    }
    for q in [g, h] {
        if orient3d(v, x, y, q) == 0.0 && in_wedge(v, x, y, q) {
            return true;
        }
    }
    false
}

/// True when front face `fv` (coordinates `fp`) meets the closed tet `tet`
/// in more than the simplex spanned by their shared vertices, or when it is
/// a face of the tet whose normal points away from the tet (the tet would
/// lie on the filled side).
pub(crate) fn face_conflicts_tet(fv: [u32; 3], fp: [DVec3; 3], tet: &Tet) -> bool {
    let (tv, tp) = (tet.v, tet.p);
    let mut loc = [usize::MAX; 3];
    let mut k = 0;
    for i in 0..3 {
        if let Some(j) = tv.iter().position(|&x| x == fv[i]) {
            loc[i] = j;
            k += 1;
        }
    }
    match k {
        0 => tri_tet_closed(fp, tet),
        1 => {
            let i = (0..3).find(|&i| loc[i] != usize::MAX).unwrap_or(0);
            let j = loc[i];
            let v = fp[i];
            let x = fp[(i + 1) % 3];
            let y = fp[(i + 2) % 3];
            // Sides of x and y against the three tet faces at v.
            let mut at_v = [(0usize, 0i32, 0i32); 3];
            let mut n = 0;
            for (fi, fc) in TET_FACES.iter().enumerate() {
                if fc.contains(&j) {
                    let pl = &tet.planes[fi];
                    at_v[n] = (fi, pl.side(x), pl.side(y));
                    n += 1;
                }
            }
            // A ray of F from v inside the closed cone of T at v.
            if at_v.iter().all(|s| s.1 >= 0) || at_v.iter().all(|s| s.2 >= 0) {
                return true;
            }
            // F strictly outside one face plane through v, or T strictly on
            // one side of F's plane: they meet in v alone.
            if at_v.iter().any(|s| s.1 < 0 && s.2 < 0) {
                return false;
            }
            let fpl = Plane::new(v, x, y);
            let mut side = [0i32; 3];
            let mut m = 0;
            for (q, &p) in tp.iter().enumerate() {
                if q != j {
                    side[m] = fpl.side(p);
                    m += 1;
                }
            }
            if side.iter().all(|&s| s > 0) || side.iter().all(|&s| s < 0) {
                return false;
            }
            // F against the three tet faces at v.
            for &(fi, _, _) in &at_v {
                let fc = TET_FACES[fi];
                let r = fc.iter().position(|&m| m == j).unwrap_or(0);
                let g = tp[fc[(r + 1) % 3]];
                let h = tp[fc[(r + 2) % 3]];
                if tri_tri_share1(v, x, y, g, h) {
                    return true;
                }
            }
            false
        }
        2 => {
            let i = (0..3).find(|&i| loc[i] == usize::MAX).unwrap_or(0);
            let x = fp[i];
            let (j1, j2) = (loc[(i + 1) % 3], loc[(i + 2) % 3]);
            // F's half-plane from the shared edge enters the closed dihedral
            // wedge of T at that edge.
            TET_FACES
                .iter()
                .zip(&tet.planes)
                .filter(|(fc, _)| fc.contains(&j1) && fc.contains(&j2))
                .all(|(_, pl)| pl.side(x) >= 0)
        }
        _ => {
            let w = (0..4).find(|j| !loc.contains(j)).unwrap_or(0);
            orient3d(fp[0], fp[1], fp[2], tp[w]) <= 0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tet() -> ([u32; 4], [DVec3; 4]) {
        ([0, 1, 2, 3], [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z])
    }

    #[test]
    fn disjoint_and_piercing_faces() {
        let (tv, tp) = tet();
        let far = [
            DVec3::splat(2.0),
            DVec3::new(3.0, 2.0, 2.0),
            DVec3::new(2.0, 3.0, 2.0),
        ];
        assert!(!face_conflicts_tet([10, 11, 12], far, &Tet::new(tv, tp)));
        let pierce = [
            DVec3::new(0.1, 0.1, -1.0),
            DVec3::new(0.1, 0.1, 1.0),
            DVec3::new(-1.0, -1.0, 0.0),
        ];
        assert!(face_conflicts_tet([10, 11, 12], pierce, &Tet::new(tv, tp)));
    }

    #[test]
    fn shared_vertex_cases() {
        let (tv, tp) = tet();
        // Face at the origin pointing away from the tet: fine.
        let out = [
            DVec3::ZERO,
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.0, -1.0, 0.0),
        ];
        assert!(!face_conflicts_tet([0, 10, 11], out, &Tet::new(tv, tp)));
        // Face at the origin reaching into the tet's cone: conflict.
        let inn = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.2, 0.2),
            DVec3::new(0.2, 2.0, 0.2),
        ];
        assert!(face_conflicts_tet([0, 10, 11], inn, &Tet::new(tv, tp)));
        // Coplanar with face z=0 and overlapping it: conflict.
        let cop = [
            DVec3::ZERO,
            DVec3::new(0.5, 0.1, 0.0),
            DVec3::new(0.1, 0.5, 0.0),
        ];
        assert!(face_conflicts_tet([0, 10, 11], cop, &Tet::new(tv, tp)));
    }

    #[test]
    fn shared_edge_cases() {
        let (tv, tp) = tet();
        // Edge 0-1 with a third point below the z=0 face: outside the wedge.
        let below = [DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.5, -0.5)];
        assert!(!face_conflicts_tet([0, 1, 10], below, &Tet::new(tv, tp)));
        let inside = [DVec3::ZERO, DVec3::X, DVec3::new(0.3, 0.3, 0.3)];
        assert!(face_conflicts_tet([0, 1, 10], inside, &Tet::new(tv, tp)));
    }

    #[test]
    fn matching_face_orientation() {
        let (tv, tp) = tet();
        // Base face (0,1,2) with normal into the tet is fine; reversed is not.
        let t = Tet::new(tv, tp);
        assert!(!face_conflicts_tet([0, 1, 2], [tp[0], tp[1], tp[2]], &t));
        assert!(face_conflicts_tet([0, 2, 1], [tp[0], tp[2], tp[1]], &t));
    }
}
