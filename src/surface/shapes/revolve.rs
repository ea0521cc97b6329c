//! Surfaces of revolution from rings: the profile is a sequence of circles
//! (a ring of radius 0 is a tip point), consecutive rings are stitched into
//! a band of triangles by merging their points in angular order, and a tip
//! is closed with a fan. Ring point counts follow the local size, so rings
//! near a tip have few points and the fan has no slivers. Also the capped
//! cylinder, whose profile is two discs and a side.

use super::{check_count, check_inputs, positive, ShapeError};
use crate::surface::Surface;
use glam::DVec3;
use std::f64::consts::TAU;

/// One circle of a profile: at axial position `x`, radius `r`, with `n`
/// points (a single point when `r == 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ring {
    pub x: f64,
    pub r: f64,
    pub n: usize,
}

/// Revolves `rings` about the axis through `origin` along unit `axis`.
///
/// The profile must start and end on the axis or at discs' rims in the
/// order "from the first end, along the body, to the other end" so that the
/// triangles face outward (the rule: angle increases right-handed about
/// `axis`, and the band from ring i to i+1 is oriented by (turn × along)).
/// With `staggered`, odd rings are rotated by half a step, which makes
/// bands between equal rings near-equilateral; without, every ring starts
/// at angle 0, so a band between equal rings is a row of rectangles, each
/// split along a diagonal (pairs the layers recombine into quads).
pub fn revolve(
    rings: &[Ring],
    origin: DVec3,
    axis: DVec3,
    patch: &str,
    staggered: bool,
) -> Surface {
    let e = axis.normalize();
    let u = e.any_orthonormal_vector();
    let w = e.cross(u);
    let mut points = vec![];
    let mut first = Vec::with_capacity(rings.len());
    let mut offsets = Vec::with_capacity(rings.len());
    for (k, ring) in rings.iter().enumerate() {
        first.push(points.len() as u32);
        let n = if ring.r == 0.0 { 1 } else { ring.n.max(3) };
        let step = TAU / n as f64;
        let off = if staggered && k % 2 == 1 {
            0.5 * step
        } else {
            0.0
        };
        offsets.push(off);
        for i in 0..n {
            let th = off + step * i as f64;
            points.push(origin + e * ring.x + (u * th.cos() + w * th.sin()) * ring.r);
        }
    }
    first.push(points.len() as u32);
    let mut triangles = vec![];
    for k in 0..rings.len().saturating_sub(1) {
        let a = (first[k], (first[k + 1] - first[k]) as usize, offsets[k]);
        let b = (
            first[k + 1],
            (first[k + 2] - first[k + 1]) as usize,
            offsets[k + 1],
        );
        stitch(&points, a, b, &mut triangles);
    }
    Surface::one_patch(points, triangles, patch)
}

/// Triangles between ring `a` and the next ring `b`, each given as (first
/// point id, count, angle of its point 0).
fn stitch(points: &[DVec3], a: (u32, usize, f64), b: (u32, usize, f64), out: &mut Vec<[u32; 3]>) {
    let (fa, na, oa) = a;
    let (fb, nb, ob) = b;
    let ai = |i: usize| fa + (i % na) as u32;
    if na == 1 {
        for j in 0..nb {
            out.push([fa, fb + ((j + 1) % nb) as u32, fb + j as u32]);
        }
        return;
    }
    if nb == 1 {
        for i in 0..na {
            out.push([ai(i), ai(i + 1), fb]);
        }
        return;
    }
    // Start b at its point nearest in angle to a's point 0, and walk both
    // rings once, each step closing the triangle with the shorter new
    // diagonal (the classic rule for joining two contours).
    let sb = TAU / nb as f64;
    let shift = ((oa - ob) / sb).round().rem_euclid(nb as f64) as usize;
    let bj = |j: usize| fb + ((shift + j) % nb) as u32;
    let dist = |p: u32, q: u32| points[p as usize].distance_squared(points[q as usize]);
    let (mut i, mut j) = (0usize, 0usize);
    while i < na || j < nb {
        let advance_a = if i == na {
            false
        } else if j == nb {
            true
        } else {
            dist(ai(i + 1), bj(j)) <= dist(ai(i), bj(j + 1))
        };
        if advance_a {
            out.push([ai(i), ai(i + 1), bj(j)]);
            i += 1;
        } else {
            out.push([ai(i), bj(j + 1), bj(j)]);
            j += 1;
        }
    }
}

/// A closed cylinder from `p0` to `p1` of `radius`, edges about `size`:
/// two discs of concentric rings and a side of staggered rings, patch
/// `patch`, outward.
pub fn cylinder(
    p0: DVec3,
    p1: DVec3,
    radius: f64,
    size: f64,
    patch: &str,
) -> Result<Surface, ShapeError> {
    const SHAPE: &str = "cylinder";
    let ends = [("first end", p0), ("second end", p1)];
    check_inputs(SHAPE, &ends, &[("radius", radius), ("size", size)])?;
    let length = positive(SHAPE, "length |p1 - p0|", p0.distance(p1))?;
    check_count(SHAPE, TAU * radius * (radius + length), size)?;
    let n = ((TAU * radius / size).ceil() as usize).max(3);
    let h = TAU * radius / n as f64;
    // Discs: rings a circumferential step apart, counts shrinking with the
    // radius so that triangles stay near-equilateral to the centre.
    let m = ((radius / h).round() as usize).max(1);
    let disc: Vec<(f64, usize)> = (0..=m)
        .map(|k| {
            let r = radius * k as f64 / m as f64;
            (
                r,
                ((n as f64 * k as f64 / m as f64).round() as usize).max(if k == 0 { 1 } else { 3 }),
            )
        })
        .collect();
    // Side: staggered rings of equal count, spaced for equilateral bands.
    let axial = ((length / (h * 3f64.sqrt() / 2.0)).round() as usize).max(1);
    let mut rings = vec![];
    for &(r, c) in &disc {
        rings.push(Ring { x: 0.0, r, n: c });
    }
    for k in 1..axial {
        rings.push(Ring {
            x: length * k as f64 / axial as f64,
            r: radius,
            n,
        });
    }
    for &(r, c) in disc.iter().rev() {
        rings.push(Ring { x: length, r, n: c });
    }
    Ok(revolve(&rings, p0, p1 - p0, patch, true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::triangle::min_angle_deg;
    use crate::surface::edges::EdgeMap;
    use std::f64::consts::PI;

    fn closed_and_consistent(s: &Surface) {
        let m = EdgeMap::build(&s.triangles);
        for e in 0..m.n_edges() {
            let u = m.uses_of(e);
            assert_eq!(u.len(), 2, "edge {e}");
            assert_ne!(u[0].forward, u[1].forward);
        }
        assert_eq!(
            s.points.len() as i64 - m.n_edges() as i64 + s.triangles.len() as i64,
            2
        );
    }

    #[test]
    fn coarse_shapes_stay_closed() {
        for size in [0.3, 1.0, 10.0] {
            let s = cylinder(DVec3::ZERO, DVec3::Z * 0.2, 0.5, size, "c").unwrap();
            closed_and_consistent(&s);
            let s = crate::surface::shapes::suboff(size, "hull").unwrap();
            closed_and_consistent(&s);
        }
        assert!(cylinder(DVec3::ZERO, DVec3::ZERO, 0.5, 0.1, "c").is_err());
    }

    #[test]
    fn cylinder_volume_and_quality() {
        let (p0, p1) = (DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 2.0, 2.0));
        let s = cylinder(p0, p1, 0.5, 0.05, "pipe").unwrap();
        closed_and_consistent(&s);
        let v: f64 = (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        let exact = PI * 0.25 * 8f64.sqrt();
        assert!(
            v > 0.0 && (v - exact).abs() / exact < 0.005,
            "volume {v} vs {exact}"
        );
        let worst = (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                min_angle_deg(a, b, c)
            })
            .fold(90.0, f64::min);
        assert!(worst > 38.0, "min angle {worst}");
    }
}
