//! Free space along each column: a ray cast against the whole wall surface
//! (other bodies, the far side of a notch) and the domain planes limits the
//! column's thickness to a fraction of the free distance; the limit is then
//! smoothed so neighbouring thicknesses differ gently (a Lipschitz bound,
//! spread by Dijkstra, which only ever lowers a thickness).

use super::directions::Directions;
use super::heights::Plan;
use super::topology::Topology;
use super::LayerParams;
use crate::geom::{triangle, Aabb, Bvh};
use crate::surface::Surface;
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Thickness limit of every column.
#[derive(Clone, Debug, Default)]
pub struct Free {
    /// Largest wall-normal thickness each column may take.
    pub allowed: Vec<f64>,
    /// True where the limit is below the requested thickness.
    pub cut: Vec<bool>,
}

/// A BVH over all surface triangles.
pub fn surface_bvh(surface: &Surface) -> Bvh {
    let boxes: Vec<Aabb> = (0..surface.triangles.len())
        .map(|t| Aabb::from_points(surface.corners(t).iter()))
        .collect();
    Bvh::build(&boxes)
}

/// The thickness each column may take by proximity.
pub fn free_thickness(
    surface: &Surface,
    topo: &Topology,
    dirs: &Directions,
    params: &LayerParams,
    plan: &Plan,
) -> Free {
    let bvh = surface_bvh(surface);
    let pts = &surface.points;
    let frac = params.proximity_fraction;
    // Per ray; a column takes the least of its rays (fans have several).
    let per_ray: Vec<f64> = (0..dirs.dir.len())
        .into_par_iter()
        .map(|r| {
            if !dirs.ray_used[r] {
                return f64::INFINITY;
            }
            let c = dirs.ray_col[r] as usize;
            let v = topo.col_vertex[c];
            let o = pts[v as usize];
            let d = dirs.dir[r];
            let s = dirs.scale[r];
            let want = plan.total(c);
            // Only hits closer than the column could reach matter.
            let tmax = s * want / frac;
            let slide = &dirs.slide[c];
            let hit = bvh.ray_cast(o, d, tmax, |t, tm| {
                let tri = surface.triangles[t as usize];
                if tri.contains(&v) {
                    return None;
                }
                let [a, b, cc] = surface.corners(t as usize);
                // A ray running inside a triangle's plane from a point of
                // that plane (a fold fan's middle ray along its baffle)
                // grazes it: no obstacle, and no hit the ray test could
                // give reliably.
                let n = (b - a).cross(cc - a);
                let scale = n.length() * (a - o).length().max((b - a).length());
                if (n.dot(d)).abs() <= 1e-9 * n.length() && (n.dot(o - a)).abs() <= 1e-9 * scale {
                    return None;
                }
                if !slide.is_empty() {
                    // A ray inside the plane it slides on grazes that plane's
                    // triangles; they are not obstacles to it.
                    let n = (b - a).cross(cc - a).normalize();
                    if slide.iter().any(|p| n.dot(p.normal).abs() > 1.0 - 1e-12) {
                        return None;
                    }
                }
                triangle::ray_hit(o, d, a, b, cc, tm)
            });
            let mut free = hit.map_or(f64::INFINITY, |h| h.1);
            for plane in &params.domain {
                let n = plane.normal.normalize();
                if slide.iter().any(|p| p.normal.dot(n).abs() > 1.0 - 1e-12) {
                    continue;
                }
                let den = n.dot(d);
                if den < 0.0 {
                    let t = (n.dot(plane.point - o) / den).max(0.0);
                    free = free.min(t);
                }
            }
            if free >= tmax {
                // Nothing within reach: the full request, without round-off.
                return want;
            }
            (frac * free / s).min(want)
        })
        .collect();
    let mut allowed: Vec<f64> = (0..topo.n_cols()).map(|c| plan.total(c)).collect();
    for (r, &a) in per_ray.iter().enumerate() {
        let c = dirs.ray_col[r] as usize;
        allowed[c] = allowed[c].min(a);
    }
    smooth(surface, topo, params.thickness_slope, &mut allowed);
    let cut = (0..topo.n_cols())
        .map(|c| allowed[c] < plan.total(c) * (1.0 - 1e-12))
        .collect();
    Free { allowed, cut }
}

/// Lowers `t` until `t[c] <= t[u] + slope·|p_c − p_u|` for neighbouring
/// columns: the smallest such field below the input.
pub fn smooth(surface: &Surface, topo: &Topology, slope: f64, t: &mut [f64]) {
    let pts = &surface.points;
    // Non-negative f64 order like their bit patterns.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = (0..t.len())
        .map(|c| Reverse((t[c].max(0.0).to_bits(), c as u32)))
        .collect();
    while let Some(Reverse((bits, c))) = heap.pop() {
        let tc = f64::from_bits(bits);
        if tc > t[c as usize] {
            continue;
        }
        let pc = pts[topo.col_vertex[c as usize] as usize];
        for &u in topo.nbrs_of(c as usize) {
            let pu = pts[topo.col_vertex[u as usize] as usize];
            let bound = tc + slope * (pu - pc).length();
            if bound < t[u as usize] {
                t[u as usize] = bound;
                heap.push(Reverse((bound.to_bits(), u)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{LayerParams, LayerSpec};
    use glam::DVec3;

    #[test]
    fn smoothing_bounds_the_thickness_gradient_and_only_lowers() {
        // A strip of 2 x 20 points, unit spacing along x.
        let n = 20u32;
        let mut points = Vec::new();
        for i in 0..n {
            points.push(DVec3::new(i as f64, 0.0, 0.0));
            points.push(DVec3::new(i as f64, 1.0, 0.0));
        }
        let mut triangles = Vec::new();
        for i in 0..n - 1 {
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
        let s = Surface {
            patch: vec![0; triangles.len()],
            points,
            triangles,
            patch_names: vec!["strip".into()],
        };
        let topo = Topology::build(
            &s,
            &LayerParams::all_faces(&s, LayerSpec::geometric(1, 1.0, 1.0)),
        );
        let orig: Vec<f64> = (0..topo.n_cols())
            .map(|c| if topo.col_vertex[c] == 0 { 0.0 } else { 10.0 })
            .collect();
        let mut t = orig.clone();
        smooth(&s, &topo, 1.0, &mut t);
        for c in 0..topo.n_cols() {
            assert!(t[c] <= orig[c]);
            let pc = s.points[topo.col_vertex[c] as usize];
            for &u in topo.nbrs_of(c) {
                let pu = s.points[topo.col_vertex[u as usize] as usize];
                assert!(t[c] <= t[u as usize] + pc.distance(pu) + 1e-12);
            }
        }
        // Far from the pinched point the thickness is untouched.
        let far = (0..topo.n_cols())
            .find(|&c| topo.col_vertex[c] == 38)
            .unwrap();
        assert_eq!(t[far], 10.0);
    }
}
