//! Structured apexes: the tip of a needle (a spire) meshed as rings and a
//! fan before the remesher runs.
//!
//! Toward a sharp apex the faces between its ridges narrow to nothing, so
//! the remesher's triangles there (rings about the size apart, a fan at the
//! tip) make strips of quads many times longer than wide. The tetrahedra
//! over both halves of such a quad share their apex, and the face between
//! them stands at `acos(2a / (1 + a²))` to the line joining their centres
//! (`a` the quad's length over its width): 76° at `a = 8`, 86° at 30,
//! measured on the building's spire and the needle of `tests/remesh_spire.rs`.
//! A fan is not hurt so: its tetrahedra meet across faces through the
//! axis, and their centres lie round it.
//!
//! So at a vertex whose triangles close round it within
//! [`MAX_TOTAL_ANGLE_DEG`] (a cone of half-angle under about 7°) the
//! triangles are cut, before remeshing, into rings at distances `d_k`
//! from the apex along its edges, spaced [`QUAD_ASPECT`] times the
//! narrowest face's width at the inner one, `d_{k+1} = d_k / (1 + QUAD_ASPECT · w₁)`
//! with `w₁` that width per unit distance, from the distance where that
//! spacing reaches the local size (the remesher's target there, feature
//! cap included) down to [`TIP_FRACTION`] of it, and a fan from the last
//! ring to the apex. Every new point lies on an input edge, every new
//! triangle inside an input triangle, so the surface does not move. The
//! rings and the fan are kept as they are (the remesher sees them as
//! untouched triangles, the outermost ring frozen as its border); the rest
//! of each cone triangle, a trapezoid beyond the outer ring, is remeshed
//! as two triangles of the input would be. Only with the feature-size
//! cap (`RemeshParams::cap_by_feature_size`): without it the size is the
//! target everywhere.

use crate::surface::Surface;
use glam::DVec3;

/// A vertex is a sharp apex when the angles of its triangles there sum
/// to less than this (a circular cone of half-angle φ has 360°·sin φ).
pub const MAX_TOTAL_ANGLE_DEG: f64 = 45.0;

/// Ring spacing over the narrowest face's width at that distance: the
/// quads of a ring are at most this many times longer than wide, so two
/// tetrahedra sharing an apex over one quad meet within
/// `acos(2·3 / (1 + 9))` = 53°.
pub const QUAD_ASPECT: f64 = 3.0;

/// The rings stop at this fraction of the outermost ring's distance; the
/// fan takes the rest, so the smallest ring spacing is this fraction of
/// the local size (no cells far below the size the user asked for).
pub const TIP_FRACTION: f64 = 1.0 / 16.0;

/// The outermost ring lies at most this fraction of the apex's shortest
/// edge from it, so the remesher keeps a part of every cone triangle.
const MAX_EDGE_FRACTION: f64 = 0.5;

/// One structured apex: where, its ring distances and its triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Apex {
    /// The input vertex at the tip.
    pub vertex: u32,
    /// Ring distances from the apex along its edges, outermost first.
    pub rings: Vec<f64>,
    /// Sum of the angles of the apex's triangles at it (degrees).
    pub total_angle_deg: f64,
    /// Its edges in fan order: unit direction from the apex, length, and
    /// the smaller angle at the apex of the two triangles on the edge.
    pub ridges: Vec<(DVec3, f64, f64)>,
    /// The patch of its triangles.
    pub patch: u32,
}

impl Apex {
    /// Samples of the width across the apex's faces along each of its
    /// edges, every `step` from the apex to the edge's end (`target` the
    /// uncapped target there, `curve` the feature curve id they count
    /// for): the narrow wedge as `narrow` measures it, the same at the
    /// same distance on every edge, so the layers' cap thins the same
    /// way all round the cone whichever of its edges are sharp.
    pub fn width_samples(
        &self,
        apex: DVec3,
        step: f64,
        target: f64,
        curve: u32,
    ) -> Vec<super::sizing::Across> {
        let mut out = Vec::new();
        for &(dir, len, angle) in &self.ridges {
            let w1 = 2.0 * (0.5 * angle).sin();
            let n = (len / step).ceil().clamp(1.0, 1e6) as usize;
            for j in 0..n {
                let d = len * (j as f64 + 0.5) / n as f64;
                let width = w1 * d;
                if width >= target {
                    break;
                }
                out.push(super::sizing::Across {
                    at: apex + d * dir,
                    width,
                    target,
                    tri: 0,
                    curves: [curve, curve],
                    wedge: true,
                });
            }
        }
        out
    }
}

/// The input with its sharp apexes structured.
#[derive(Clone, Debug, Default)]
pub struct Structured {
    /// The surface: the input's points first (unchanged), then the ring
    /// points; the input's triangles except the cone triangles, then per
    /// cone triangle its trapezoid (two triangles) and its ring and fan
    /// triangles.
    pub surface: Surface,
    /// Which triangles the remesher may change: those of the input it
    /// could, and the trapezoids; never the rings and fans.
    pub selected: Vec<bool>,
    /// The ring and fan triangles (ids into `surface`).
    pub kept: Vec<u32>,
    pub apexes: Vec<Apex>,
}

/// The sharp apexes of the `selected` triangles of `surface` (see the
/// module doc), with `size(p, patch)` the remesher's target at a point.
/// Returns `None` when there is none, so callers go on with the input.
pub fn structure(
    surface: &Surface,
    selected: &[bool],
    size: &dyn Fn(DVec3, u32) -> f64,
) -> Option<Structured> {
    let n = surface.points.len();
    // Triangles by vertex.
    let mut start = vec![0u32; n + 1];
    for tri in &surface.triangles {
        for &v in tri {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![0u32; start[n] as usize];
    for (t, tri) in surface.triangles.iter().enumerate() {
        for &v in tri {
            around[fill[v as usize] as usize] = t as u32;
            fill[v as usize] += 1;
        }
    }
    let mut taken = vec![false; surface.triangles.len()];
    let mut found: Vec<(Apex, Vec<Wing>)> = Vec::new();
    for v in 0..n as u32 {
        let tris = &around[start[v as usize] as usize..start[v as usize + 1] as usize];
        let Some(fan) = closed_fan(surface, v, tris, selected) else {
            continue;
        };
        if fan.iter().any(|&(t, _, _)| taken[t as usize]) {
            continue;
        }
        let p = surface.points[v as usize];
        let mut total = 0.0;
        let mut min_angle = f64::INFINITY;
        let mut shortest = f64::INFINITY;
        for &(_, x, y) in &fan {
            let (a, b) = (
                surface.points[x as usize] - p,
                surface.points[y as usize] - p,
            );
            let ang = a.angle_between(b);
            total += ang;
            min_angle = min_angle.min(ang);
            shortest = shortest.min(a.length());
        }
        let sharp = total.to_degrees() < MAX_TOTAL_ANGLE_DEG;
        if !sharp || min_angle.is_nan() || min_angle <= 0.0 {
            continue;
        }
        // The face width per unit distance from the apex, narrowest face.
        let w1 = 2.0 * (0.5 * min_angle).sin();
        // Each quad at most QUAD_ASPECT times as long as its narrow end.
        let q = (1.0 / (1.0 + QUAD_ASPECT * w1)).max(0.5);
        let axis = fan
            .iter()
            .map(|&(_, x, _)| (surface.points[x as usize] - p).normalize_or_zero())
            .sum::<DVec3>()
            .normalize_or_zero();
        let patch = surface.patch[fan[0].0 as usize];
        // The outer ring where its spacing reaches the local size there.
        let d_max = MAX_EDGE_FRACTION * shortest;
        let mut d = (size(p, patch) / (QUAD_ASPECT * w1)).min(d_max);
        for _ in 0..4 {
            d = (size(p + d * axis, patch) / (QUAD_ASPECT * w1)).min(d_max);
        }
        if !(d > 0.0 && d.is_finite()) {
            continue;
        }
        let mut rings = vec![d];
        while rings.len() < 10_000 {
            let next = rings[rings.len() - 1] * q;
            if next < TIP_FRACTION * d {
                break;
            }
            rings.push(next);
        }
        for &(t, _, _) in &fan {
            taken[t as usize] = true;
        }
        let angle = |&(_, x, y): &Wing| {
            (surface.points[x as usize] - p).angle_between(surface.points[y as usize] - p)
        };
        let ridges = (0..fan.len())
            .map(|i| {
                let prev = &fan[(i + fan.len() - 1) % fan.len()];
                let e = surface.points[fan[i].1 as usize] - p;
                (e.normalize(), e.length(), angle(&fan[i]).min(angle(prev)))
            })
            .collect();
        found.push((
            Apex {
                vertex: v,
                rings,
                total_angle_deg: total.to_degrees(),
                ridges,
                patch,
            },
            fan,
        ));
    }
    if found.is_empty() {
        return None;
    }
    let mut out = Surface {
        points: surface.points.clone(),
        patch_names: surface.patch_names.clone(),
        ..Default::default()
    };
    let mut selected_out = Vec::new();
    for (t, tri) in surface.triangles.iter().enumerate() {
        if !taken[t] {
            out.triangles.push(*tri);
            out.patch.push(surface.patch[t]);
            selected_out.push(selected[t]);
        }
    }
    let mut kept = Vec::new();
    for (apex, fan) in &found {
        let p = surface.points[apex.vertex as usize];
        // Ring points per edge of the apex, shared by the two triangles on it.
        let mut ring_of = rustc_hash::FxHashMap::default();
        for &(_, x, _) in fan {
            let dir = (surface.points[x as usize] - p).normalize();
            let first = out.points.len() as u32;
            out.points.extend(apex.rings.iter().map(|&d| p + d * dir));
            ring_of.insert(x, first);
        }
        for &(t, x, y) in fan {
            let patch = surface.patch[t as usize];
            let (rx, ry) = (ring_of[&x], ring_of[&y]);
            let mut push = |tri: [u32; 3], sel: bool, out: &mut Surface| {
                if !sel {
                    kept.push(out.triangles.len() as u32);
                }
                out.triangles.push(tri);
                out.patch.push(patch);
                selected_out.push(sel);
            };
            push([rx, x, y], true, &mut out);
            push([rx, y, ry], true, &mut out);
            for k in 0..apex.rings.len() as u32 - 1 {
                push([rx + k + 1, rx + k, ry + k], false, &mut out);
                push([rx + k + 1, ry + k, ry + k + 1], false, &mut out);
            }
            let last = apex.rings.len() as u32 - 1;
            push([apex.vertex, rx + last, ry + last], false, &mut out);
        }
    }
    Some(Structured {
        surface: out,
        selected: selected_out,
        kept,
        apexes: found.into_iter().map(|(a, _)| a).collect(),
    })
}

/// A triangle round an apex `v` as `(triangle, x, y)`: read `(v, x, y)`.
type Wing = (u32, u32, u32);

/// The triangles `tris` round `v` as `(triangle, x, y)` with each
/// triangle read `(v, x, y)` in its own order, chained so that one's `y`
/// is the next one's `x`, when they are all selected, on one patch, and
/// close once round `v` (an interior vertex of a manifold fan); else
/// `None`.
fn closed_fan(surface: &Surface, v: u32, tris: &[u32], selected: &[bool]) -> Option<Vec<Wing>> {
    if tris.len() < 3 {
        return None;
    }
    let patch = surface.patch[tris[0] as usize];
    let mut wings = Vec::with_capacity(tris.len());
    for &t in tris {
        if !selected[t as usize] || surface.patch[t as usize] != patch {
            return None;
        }
        let tri = surface.triangles[t as usize];
        let k = tri.iter().position(|&w| w == v)?;
        wings.push((t, tri[(k + 1) % 3], tri[(k + 2) % 3]));
    }
    let mut fan = Vec::with_capacity(wings.len());
    fan.push(wings[0]);
    let mut used = vec![false; wings.len()];
    used[0] = true;
    while fan.len() < wings.len() {
        let y = fan[fan.len() - 1].2;
        let mut next = wings
            .iter()
            .enumerate()
            .filter(|(i, w)| !used[*i] && w.1 == y);
        let (i, w) = next.next()?;
        if next.next().is_some() {
            return None;
        }
        used[i] = true;
        fan.push(*w);
    }
    // Closed once round, every edge from v used by exactly two of them.
    let mut xs: Vec<u32> = fan.iter().map(|w| w.1).collect();
    xs.sort_unstable();
    xs.dedup();
    (fan[fan.len() - 1].2 == fan[0].1 && xs.len() == fan.len()).then_some(fan)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A six-sided pyramid of half-angle about 2°, closed by a flat base.
    fn needle() -> Surface {
        let mut points: Vec<DVec3> = (0..6)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 6.0;
                DVec3::new(0.004 * a.cos(), 0.004 * a.sin(), 0.0)
            })
            .collect();
        points.push(DVec3::new(0.0, 0.0, 0.12));
        points.push(DVec3::ZERO);
        let mut triangles = Vec::new();
        for k in 0..6u32 {
            let j = (k + 1) % 6;
            triangles.push([k, j, 6]);
            triangles.push([7, j, k]);
        }
        Surface::one_patch(points, triangles, "needle")
    }

    /// The needle's tip is structured: every new point on an edge from
    /// the apex, the triangles covering the same area with the same
    /// orientation, ring quads no longer than `QUAD_ASPECT` times their
    /// width, the outer ring's spacing the size; the flat base's centre
    /// (its angles sum to 360°) is not an apex.
    #[test]
    fn a_needle_tip_becomes_rings_and_a_fan() {
        let s = needle();
        let sel = vec![true; s.triangles.len()];
        let st = structure(&s, &sel, &|_, _| 0.002).expect("an apex");
        assert_eq!(st.apexes.len(), 1);
        let a = &st.apexes[0];
        assert_eq!(a.vertex, 6);
        assert!(a.total_angle_deg < 12.0, "{}", a.total_angle_deg);
        let area = |s: &Surface, ts: &mut dyn Iterator<Item = usize>| -> DVec3 {
            ts.map(|t| {
                let [p, q, r] = s.corners(t);
                (q - p).cross(r - p)
            })
            .sum()
        };
        let cone_in = area(&s, &mut (0..12).step_by(2));
        let cone_out = area(
            &st.surface,
            &mut (0..st.surface.triangles.len())
                .filter(|&t| st.surface.triangles[t].iter().all(|&v| v != 7)),
        );
        assert!((cone_in - cone_out).length() < 1e-12 * cone_in.length());
        let apex = s.points[6];
        for p in &st.surface.points[8..] {
            let on_edge = (0..6).any(|k| {
                let e = (s.points[k] - apex).normalize();
                (*p - apex).cross(e).length() < 1e-15
            });
            assert!(on_edge, "{p}");
        }
        // Ring spacing: the outer one is the size, each ring's quads
        // within the aspect.
        let w1 = 2.0 * (0.5 * (s.points[1] - apex).angle_between(s.points[0] - apex)).sin();
        assert!((QUAD_ASPECT * w1 * a.rings[0] - 0.002).abs() < 1e-12);
        for r in a.rings.windows(2) {
            assert!(r[0] - r[1] <= QUAD_ASPECT * w1 * r[1] * (1.0 + 1e-9));
        }
        assert!(a.rings[a.rings.len() - 1] >= TIP_FRACTION * a.rings[0]);
        // Every triangle of the structure keeps the input's orientation.
        for &t in &st.kept {
            let [p, q, r] = st.surface.corners(t as usize);
            assert!((q - p).cross(r - p).dot(cone_in) > 0.0);
        }
        assert_eq!(st.kept.len(), 6 * (2 * (a.rings.len() - 1) + 1));
    }

    /// A cube's corners (270° round each) are no apexes.
    #[test]
    fn a_cube_has_no_apex() {
        let s = crate::surface::shapes::box_surface(DVec3::ZERO, DVec3::ONE, 0.5, "box").unwrap();
        assert!(structure(&s, &vec![true; s.triangles.len()], &|_, _| 0.1).is_none());
    }
}
