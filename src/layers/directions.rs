//! Extrusion directions: per column, the direction that sees every incident
//! face as squarely as possible, smoothed over the surface, and the 1/cos
//! height scale that keeps the layer thickness uniform along each face.
//!
//! The direction starts from the angle-weighted normal and is improved
//! toward the max-min direction (largest smallest dot product with the
//! incident face normals: the centre of the smallest spherical cap holding
//! them, found by Bădoiu–Clarkson iterations on the sphere). A cube corner
//! gets the diagonal, seen at 54.7° from each face, scaled by √3. Columns on
//! an open edge whose unlayered neighbour is planar (or a domain plane)
//! keep their direction inside that plane, so the layer side faces lie on it.

use super::fans::{self, Elem};
use super::topology::Topology;
use super::LayerParams;
use crate::geom::predicates::orient3d;
use crate::geom::Incidence;
use glam::DVec3;
use rayon::prelude::*;

/// A plane a column slides in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidePlane {
    pub point: DVec3,
    /// Unit normal.
    pub normal: DVec3,
    pub patch: u32,
    /// The axis when the normal is a coordinate axis exactly: layer points
    /// then keep that coordinate of the wall point bit for bit.
    pub axis: Option<usize>,
}

/// Per-ray extrusion data. Rays `0..n_cols` are the columns' main rays
/// (their one direction, or at a fanned column its max-min direction, the
/// centre of its corner triangles); fan rays follow.
#[derive(Clone, Debug, Default)]
pub struct Directions {
    /// Unit direction of each ray.
    pub dir: Vec<DVec3>,
    /// Length along `dir` per unit of wall-normal thickness (1/cos, limited).
    pub scale: Vec<f64>,
    /// True where `max_scale` cut the 1/cos scale.
    pub scale_limited: Vec<bool>,
    /// Column of each ray.
    pub ray_col: Vec<u32>,
    /// True for the rays some element grows on.
    pub ray_used: Vec<bool>,
    /// Planes each column slides in (0, 1 or 2).
    pub slide: Vec<Vec<SlidePlane>>,
    /// Unit normal of each oriented face.
    pub face_normal: Vec<DVec3>,
    /// The layered sheet: element `f < faces.len()` is face `f`, then the
    /// fan quads and corner triangles.
    pub elems: Vec<Elem>,
    /// Fanned edges.
    pub fan_edges: usize,
    /// Face groups (rays on the wall) of each column: 1 unless it fans.
    pub col_groups: Vec<u32>,
}

/// Computes the rays of all columns of `topo` (fans where edges are sharp)
/// and the layered sheet over them; columns marked in `unfan` never fan.
/// `thick[c]` is the thickness requested at column `c`.
pub fn compute(
    surface: &crate::surface::Surface,
    topo: &Topology,
    params: &LayerParams,
    unfan: &[bool],
    thick: &[f64],
) -> Directions {
    let pts = &surface.points;
    let face_normal: Vec<DVec3> = topo
        .faces
        .par_iter()
        .map(|f| {
            let [a, b, c] = f.v.map(|v| pts[v as usize]);
            (b - a).cross(c - a).normalize()
        })
        .collect();
    let slide = slide_planes(surface, topo, params);
    let fannable: Vec<bool> = slide
        .iter()
        .zip(unfan)
        .map(|(s, &u)| s.is_empty() && !u)
        .collect();
    // Open columns sliding on one domain plane alone (no unlayered wall
    // across their open edges): a fan may end there (a fold, or a sharp
    // edge running into the plane), its last arc in the plane.
    let mut walled = vec![false; topo.n_cols()];
    for (f, k, tris) in &topo.open_edges {
        if !tris.is_empty() {
            let of = &topo.faces[*f as usize];
            walled[of.col[*k as usize] as usize] = true;
            walled[of.col[(*k as usize + 1) % 3] as usize] = true;
        }
    }
    let plane_end: Vec<bool> = (0..topo.n_cols())
        .map(|c| slide[c].len() == 1 && !walled[c] && !unfan[c])
        .collect();
    let plan = fans::detect(
        pts,
        topo,
        &face_normal,
        &fannable,
        &plane_end,
        params.fan_angle.to_radians(),
        thick,
    );
    let is_fan = |c: usize| plan.n_groups[c] >= 2;

    let nc = topo.n_cols();
    let normal_of = |f: u32, k: u8| -> (DVec3, f64) {
        let of = &topo.faces[f as usize];
        let k = k as usize;
        let p = pts[of.v[k] as usize];
        let e1 = pts[of.v[(k + 1) % 3] as usize] - p;
        let e2 = pts[of.v[(k + 2) % 3] as usize] - p;
        (face_normal[f as usize], e1.angle_between(e2))
    };
    let normals_of = |c: usize| -> Vec<(DVec3, f64)> {
        topo.faces_of(c)
            .iter()
            .map(|&(f, k)| normal_of(f, k))
            .collect()
    };
    let project = |c: usize, d: DVec3| -> DVec3 { project_to(&slide[c], d) };

    let best: Vec<(DVec3, f64)> = (0..nc)
        .into_par_iter()
        .map(|c| {
            let ns = normals_of(c);
            let d0 = project(c, ns.iter().map(|&(n, w)| n * w).sum::<DVec3>());
            let d0 = d0.try_normalize().unwrap_or(ns[0].0);
            max_min(&ns, d0, |d| project(c, d))
        })
        .collect();

    let mut dir: Vec<DVec3> = best.iter().map(|b| b.0).collect();
    for _ in 0..params.smoothing_passes {
        dir = (0..nc)
            .into_par_iter()
            .map(|c| {
                if is_fan(c) {
                    return dir[c];
                }
                // A fanned neighbour's main ray is not what its faces here
                // grow on: it does not pull.
                let (sum, k) = topo
                    .nbrs_of(c)
                    .iter()
                    .filter(|&&u| !is_fan(u as usize))
                    .fold((DVec3::ZERO, 0.0f64), |(s, k), &u| {
                        (s + dir[u as usize], k + 1.0)
                    });
                let cand = project(c, dir[c] * k.max(1.0) + sum).try_normalize();
                match cand {
                    Some(d) => {
                        let ns = normals_of(c);
                        let (m, big) = dot_range(&ns, d);
                        let (bm, bbig) = dot_range(&ns, best[c].0);
                        // Smoothing may tilt a direction only while every face
                        // stays seen nearly as well as the best direction sees
                        // it, and the heights along the face normals (which go
                        // as dot / min dot) stay within 1% of the best's spread.
                        if m >= 0.9 * bm && m > 0.0 && big / m <= (bbig / bm).max(1.0) * 1.01 {
                            d
                        } else {
                            dir[c]
                        }
                    }
                    None => dir[c],
                }
            })
            .collect();
    }

    let mut scale = Vec::with_capacity(nc);
    let mut scale_limited = Vec::with_capacity(nc);
    let limit = |m: f64| {
        let s = if m > 0.0 { 1.0 / m } else { f64::INFINITY };
        (s.min(params.max_scale), s > params.max_scale)
    };
    for (c, &d) in dir.iter().enumerate() {
        let (s, l) = limit(min_dot(&normals_of(c), d));
        scale.push(s);
        scale_limited.push(l);
    }
    let mut ray_col: Vec<u32> = (0..nc as u32).collect();

    // One ray per face group at fanned columns: the group's max-min direction.
    let mut group_start = vec![u32::MAX; nc];
    for c in (0..nc).filter(|&c| is_fan(c)) {
        group_start[c] = dir.len() as u32;
        for g in 0..plan.n_groups[c] {
            let ns: Vec<(DVec3, f64)> = topo
                .faces_of(c)
                .iter()
                .filter(|&&(f, k)| plan.corner_group[f as usize * 3 + k as usize] == g)
                .map(|&(f, k)| normal_of(f, k))
                .collect();
            // At a plane end (the only fanned columns with slide planes)
            // the group's ray stays in the plane too.
            let d0 = project(c, ns.iter().map(|&(n, w)| n * w).sum::<DVec3>())
                .try_normalize()
                .unwrap_or(ns[0].0);
            let (d, m) = max_min(&ns, d0, |d| project(c, d));
            let (s, l) = limit(m);
            dir.push(d);
            scale.push(s);
            scale_limited.push(l);
            ray_col.push(c as u32);
        }
    }
    let group_ray = |c: u32, g: u32| -> u32 {
        match group_start[c as usize] {
            u32::MAX => c,
            s => s + g,
        }
    };
    let face_ray: Vec<[u32; 3]> = topo
        .faces
        .iter()
        .enumerate()
        .map(|(f, of)| std::array::from_fn(|k| group_ray(of.col[k], plan.corner_group[f * 3 + k])))
        .collect();
    equalize_heights(
        &face_ray,
        &face_normal,
        &slide,
        &ray_col,
        &scale_limited,
        &mut dir,
        &mut scale,
    );
    let elems = fans::sheet(
        topo,
        &plan,
        &face_ray,
        group_ray,
        &mut fans::Rays {
            dir: &mut dir,
            scale: &mut scale,
            limited: &mut scale_limited,
            col: &mut ray_col,
        },
    );
    // The arc rays at a plane end, kept in its plane.
    for r in nc..dir.len() {
        let c = ray_col[r] as usize;
        if !slide[c].is_empty() {
            dir[r] = project_to(&slide[c], dir[r])
                .try_normalize()
                .unwrap_or(dir[r]);
        }
    }
    let mut ray_used = vec![false; dir.len()];
    for e in &elems {
        for &r in e.rays() {
            ray_used[r as usize] = true;
        }
    }
    let fan_columns = (0..nc).filter(|&c| is_fan(c)).count();
    if fan_columns > 0 {
        tracing::info!(
            "layers: {} fanned edges, {} fanned columns, {} fan and corner elements",
            plan.edges.len(),
            fan_columns,
            elems.len() - topo.faces.len()
        );
    }
    Directions {
        dir,
        scale,
        scale_limited,
        ray_col,
        ray_used,
        slide,
        face_normal,
        elems,
        fan_edges: plan.edges.len(),
        col_groups: plan.n_groups,
    }
}

/// Sweeps of [`equalize_heights`].
const EQUALIZE_SWEEPS: usize = 100;
/// Largest relative change of a ray's offset vector by equalization.
const EQUALIZE_LIMIT: f64 = 0.25;

/// Adjusts each face ray's offset vector `v = scale · dir` so that every
/// face sees, at its centre, a wall-normal height equal to the requested
/// one: `mean(v_a, v_b, v_c) · n_f = 1`. One direction per vertex cannot
/// make `s · d · n_f` equal for all faces round a faceted vertex (a few
/// percent off on a coarse hull), but with three unknowns per vertex and
/// about two faces per vertex the face conditions can all hold. Solved by
/// damped Jacobi sweeps on the least-squares residual, the corrections
/// kept in the slide planes and within [`EQUALIZE_LIMIT`] of the starting
/// vector, and never where the 1/cos scale hit its limit.
fn equalize_heights(
    face_ray: &[[u32; 3]],
    face_normal: &[DVec3],
    slide: &[Vec<SlidePlane>],
    ray_col: &[u32],
    limited: &[bool],
    dir: &mut [DVec3],
    scale: &mut [f64],
) {
    let nr = dir.len();
    // Faces on each ray.
    let on = Incidence::from_pairs(nr, || {
        face_ray
            .iter()
            .enumerate()
            .flat_map(|(f, fr)| fr.iter().map(move |&r| (r, f as u32)))
    });
    let faces_on = |r: usize| on.row(r);
    let v0: Vec<DVec3> = dir.iter().zip(scale.iter()).map(|(d, s)| *d * *s).collect();
    let mut v = v0.clone();
    for _ in 0..EQUALIZE_SWEEPS {
        let r: Vec<f64> = face_ray
            .par_iter()
            .zip(face_normal.par_iter())
            .map(|(fr, n)| 1.0 - fr.iter().map(|&c| v[c as usize]).sum::<DVec3>().dot(*n) / 3.0)
            .collect();
        if r.iter().all(|x| x.abs() < 1e-6) {
            break;
        }
        v = (0..nr)
            .into_par_iter()
            .map(|ray| {
                let fs = faces_on(ray);
                if limited[ray] || fs.is_empty() {
                    return v[ray];
                }
                let g: DVec3 = fs
                    .iter()
                    .map(|&f| face_normal[f as usize] * r[f as usize])
                    .sum();
                let step = project_to(&slide[ray_col[ray] as usize], g * (1.5 / fs.len() as f64));
                let mut nv = v[ray] + step;
                let dv = nv - v0[ray];
                let lim = EQUALIZE_LIMIT * v0[ray].length();
                if dv.length() > lim {
                    nv = v0[ray] + dv * (lim / dv.length());
                }
                nv
            })
            .collect();
    }
    for ray in 0..nr {
        // A correction that would lose sight of a face is dropped.
        let d = v[ray].normalize();
        let seen = faces_on(ray)
            .iter()
            .all(|&f| face_normal[f as usize].dot(d) > 0.0);
        if seen && v[ray].is_finite() {
            dir[ray] = d;
            scale[ray] = v[ray].length();
        }
    }
}

/// Smallest and largest dot product of `d` with the normals.
fn dot_range(ns: &[(DVec3, f64)], d: DVec3) -> (f64, f64) {
    ns.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(n, _)| {
            let x = n.dot(d);
            (lo.min(x), hi.max(x))
        })
}

fn min_dot(ns: &[(DVec3, f64)], d: DVec3) -> f64 {
    ns.iter()
        .map(|&(n, _)| n.dot(d))
        .fold(f64::INFINITY, f64::min)
}

/// Bădoiu–Clarkson iterations toward the max-min direction from `d0`;
/// returns the best direction seen and its smallest dot product.
fn max_min(ns: &[(DVec3, f64)], d0: DVec3, project: impl Fn(DVec3) -> DVec3) -> (DVec3, f64) {
    let mut best = (d0, min_dot(ns, d0));
    if best.1 > 0.9999 {
        return best;
    }
    let mut d = d0;
    for it in 1..=80 {
        let far = ns
            .iter()
            .min_by(|a, b| a.0.dot(d).total_cmp(&b.0.dot(d)))
            .unwrap()
            .0;
        let Some(nd) = project(d + (far - d) / (it as f64 + 1.0)).try_normalize() else {
            break;
        };
        d = nd;
        let m = min_dot(ns, d);
        if m > best.1 {
            best = (d, m);
        }
    }
    best
}

/// `d` with its components along the slide planes' normals removed.
pub fn project_to(planes: &[SlidePlane], d: DVec3) -> DVec3 {
    match planes {
        [] => d,
        [p] => {
            let mut r = d - p.normal * p.normal.dot(d);
            if let Some(a) = p.axis {
                r[a] = 0.0;
            }
            r
        }
        [p, q, ..] => {
            let line = p.normal.cross(q.normal);
            match line.try_normalize() {
                Some(l) => {
                    let mut r = l * l.dot(d);
                    for s in [p, q] {
                        if let Some(a) = s.axis {
                            r[a] = 0.0;
                        }
                    }
                    r
                }
                None => project_to(&planes[..1], d),
            }
        }
    }
}

/// The planes each column must slide in: the plane of the unlayered
/// triangles across its open edges when they are exactly coplanar, or a
/// domain plane the wall vertex lies on.
fn slide_planes(
    surface: &crate::surface::Surface,
    topo: &Topology,
    params: &LayerParams,
) -> Vec<Vec<SlidePlane>> {
    let pts = &surface.points;
    // The triangles across each column's open edges, in edge order.
    let across = Incidence::from_pairs(topo.n_cols(), || {
        topo.open_edges.iter().flat_map(|(f, k, tris)| {
            let of = &topo.faces[*f as usize];
            [of.col[*k as usize], of.col[(*k as usize + 1) % 3]]
                .into_iter()
                .flat_map(move |c| tris.iter().map(move |&t| (c, t)))
        })
    });
    let mut open: Vec<bool> = vec![false; topo.n_cols()];
    for (f, k, _) in &topo.open_edges {
        let of = &topo.faces[*f as usize];
        for c in [of.col[*k as usize], of.col[(*k as usize + 1) % 3]] {
            open[c as usize] = true;
        }
    }
    let bbox = crate::geom::Aabb::from_points(pts.iter());
    let tol = 1e-12 * bbox.diagonal().max(1e-300);
    (0..topo.n_cols())
        .map(|c| {
            if !open[c] {
                return Vec::new();
            }
            let p = pts[topo.col_vertex[c] as usize];
            let mut planes: Vec<SlidePlane> = Vec::new();
            let mut tris = across.row(c).to_vec();
            tris.sort_unstable();
            tris.dedup();
            // Group the across triangles into exactly coplanar sets.
            let mut groups: Vec<(u32, Vec<u32>)> = Vec::new();
            for &t in &tris {
                let [a, b, cc] = surface.corners(t as usize);
                let joined = groups.iter_mut().find(|(g, _)| {
                    let [p0, p1, p2] = surface.corners(*g as usize);
                    [a, b, cc].iter().all(|&q| orient3d(p0, p1, p2, q) == 0.0)
                });
                match joined {
                    Some(g) => g.1.push(t),
                    None => groups.push((t, vec![t])),
                }
            }
            if groups.len() <= 2 {
                for (g, _) in &groups {
                    let [p0, p1, p2] = surface.corners(*g as usize);
                    let n = (p1 - p0).cross(p2 - p0).normalize();
                    planes.push(SlidePlane {
                        point: p0,
                        normal: n,
                        patch: surface.patch.get(*g as usize).copied().unwrap_or(0),
                        axis: exact_axis(n),
                    });
                }
            }
            if groups.is_empty() {
                for d in &params.domain {
                    let n = d.normal.normalize();
                    if (n.dot(p - d.point)).abs() <= tol && planes.len() < 2 {
                        planes.push(SlidePlane {
                            point: d.point,
                            normal: n,
                            patch: d.patch,
                            axis: exact_axis(n),
                        });
                    }
                }
            }
            planes
        })
        .collect()
}

fn exact_axis(n: DVec3) -> Option<usize> {
    let zeros = (0..3).filter(|&i| n[i] == 0.0).count();
    if zeros == 2 {
        (0..3).find(|&i| n[i] != 0.0)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_min_finds_the_cube_diagonal() {
        let ns = [(DVec3::X, 1.0), (DVec3::Y, 0.3), (DVec3::Z, 0.1)];
        let d0 = (DVec3::X + DVec3::Y * 0.3 + DVec3::Z * 0.1).normalize();
        let (d, m) = max_min(&ns, d0, |d| d);
        let diag = DVec3::ONE.normalize();
        assert!(d.angle_between(diag) < 0.02, "{d}");
        assert!(m > 0.57);
    }

    #[test]
    fn projection_keeps_an_axis_plane_exact() {
        let p = SlidePlane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            patch: 0,
            axis: exact_axis(DVec3::Z),
        };
        let d = project_to(&[p], DVec3::new(0.3, 0.4, 0.7));
        assert_eq!(d.z, 0.0);
    }
}
