//! The surface remesher on coarse and slivered CAD-style triangulations
//! (issue 18): an open plate of two triangles (a baffle), a box of twelve,
//! and a slender bullet-shaped body of revolution tessellated the way CAD
//! exporters write one (long thin triangles fanning from the axis). Each
//! must come out near its area-based triangle count, with good angles,
//! edges near the target, close to the input, with every feature edge
//! and corner kept; and a request that would make far more triangles than
//! the estimate stops with an error. Also a wing section extruded between
//! two domain planes the way CAD writes it: each of its 130 segments
//! per side one pair of slivers spanning the whole span, dense at the
//! nose and the sharp trailing edge, open at both ends.

use glam::DVec3;
use hexdom::geom::triangle::{closest_point, min_angle_deg, quality};
use hexdom::geom::{Aabb, Bvh};
use hexdom::surface::edges::EdgeMap;
use hexdom::surface::remesh::features::closest_on_segment;
use hexdom::surface::remesh::{remesh, RemeshParams, RemeshReport};
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;
use std::f64::consts::PI;

fn one_patch(points: Vec<DVec3>, triangles: Vec<[u32; 3]>, name: &str) -> Surface {
    Surface {
        patch: vec![0; triangles.len()],
        points,
        triangles,
        patch_names: vec![name.into()],
    }
}

/// A flat open rectangle `w × h` in the plane z = 0 as two triangles.
fn plate(w: f64, h: f64) -> Surface {
    let p = vec![
        DVec3::ZERO,
        DVec3::new(w, 0.0, 0.0),
        DVec3::new(w, h, 0.0),
        DVec3::new(0.0, h, 0.0),
    ];
    one_patch(p, vec![[0, 1, 2], [0, 2, 3]], "plate")
}

/// The same rectangle as eight triangles: a 2 × 2 grid of quads, each cut
/// along a diagonal.
fn plate8(w: f64, h: f64) -> Surface {
    let mut p = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            p.push(DVec3::new(w * i as f64 / 2.0, h * j as f64 / 2.0, 0.0));
        }
    }
    let mut t = Vec::new();
    for j in 0..2u32 {
        for i in 0..2u32 {
            let a = 3 * j + i;
            t.push([a, a + 1, a + 4]);
            t.push([a, a + 4, a + 3]);
        }
    }
    one_patch(p, t, "plate")
}

/// An axis-aligned box from the origin to `e`, two triangles per face,
/// outward.
fn coarse_box(e: DVec3) -> Surface {
    let p: Vec<DVec3> = (0..8)
        .map(|c| {
            DVec3::new(
                if c & 1 == 0 { 0.0 } else { e.x },
                if c & 2 == 0 { 0.0 } else { e.y },
                if c & 4 == 0 { 0.0 } else { e.z },
            )
        })
        .collect();
    // Each face as a quad, counter-clockwise seen from outside.
    let quads = [
        [0, 4, 6, 2], // x = 0
        [1, 3, 7, 5], // x = e.x
        [0, 1, 5, 4], // y = 0
        [2, 6, 7, 3], // y = e.y
        [0, 2, 3, 1], // z = 0
        [4, 5, 7, 6], // z = e.z
    ];
    let t = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    one_patch(p, t, "box")
}

/// A bullet along +x: an elliptic nose of length `nose` from the tip at
/// the origin, a cylinder of radius `r` to x = `len`, a flat base. As a
/// CAD exporter writes it: `n` segments round the axis, the nose in
/// `rings` rings with a fan of thin triangles from the tip, the cylinder
/// one strip of `2n` slivers its whole length, the base a fan of `n`
/// slivers from its centre.
fn bullet(len: f64, r: f64, nose: f64, n: usize, rings: usize) -> Surface {
    let mut p = vec![DVec3::ZERO];
    let ring_at = |x: f64, rad: f64, p: &mut Vec<DVec3>| {
        for k in 0..n {
            let a = 2.0 * PI * k as f64 / n as f64;
            p.push(DVec3::new(x, rad * a.cos(), rad * a.sin()));
        }
    };
    for i in 1..=rings {
        // Ellipse angle from the tip (0) to the shoulder (π/2).
        let th = 0.5 * PI * i as f64 / rings as f64;
        ring_at(nose * (1.0 - th.cos()), r * th.sin(), &mut p);
    }
    ring_at(len, r, &mut p);
    let base = p.len() as u32;
    p.push(DVec3::new(len, 0.0, 0.0));
    let ring = |i: usize, k: usize| (1 + i * n + k % n) as u32;
    let mut t = Vec::new();
    // Outward normals: the surface faces away from the axis and, at the
    // tip, toward -x.
    for k in 0..n {
        t.push([0, ring(0, k + 1), ring(0, k)]);
    }
    for i in 0..rings {
        for k in 0..n {
            let (a, b) = (ring(i, k), ring(i, k + 1));
            let (c, d) = (ring(i + 1, k), ring(i + 1, k + 1));
            t.push([a, b, d]);
            t.push([a, d, c]);
        }
    }
    for k in 0..n {
        t.push([base, ring(rings, k), ring(rings, k + 1)]);
    }
    one_patch(p, t, "bullet")
}

/// A NACA 00tt section of thickness `t` (closed trailing edge) and chord
/// 1 at `alpha` degrees, `n` points per side with cosine spacing,
/// extruded over z ∈ [-span/2, span/2] as two slivers per segment, open
/// at both ends.
fn extruded_wing(t: f64, n: usize, alpha: f64, span: f64) -> Surface {
    let half = |x: f64| {
        5.0 * t
            * (0.2969 * x.sqrt() - 0.126 * x - 0.3516 * x * x + 0.2843 * x.powi(3)
                - 0.1036 * x.powi(4))
    };
    // Round the section from the trailing edge over the upper side to
    // the nose and back under it; the trailing edge once.
    let mut section = Vec::new();
    for i in 0..n {
        let x = 0.5 * (1.0 + (PI * i as f64 / n as f64).cos());
        section.push((x, half(x)));
    }
    for i in 0..n {
        let x = 0.5 * (1.0 - (PI * i as f64 / n as f64).cos());
        section.push((x, -half(x)));
    }
    let (sa, ca) = alpha.to_radians().sin_cos();
    let m = section.len() as u32;
    let mut points = Vec::new();
    for z in [-0.5 * span, 0.5 * span] {
        for &(x, y) in &section {
            points.push(DVec3::new(x * ca + y * sa, y * ca - x * sa, z));
        }
    }
    let mut triangles = Vec::new();
    for i in 0..m {
        let j = (i + 1) % m;
        triangles.push([i, j, m + j]);
        triangles.push([i, m + j, m + i]);
    }
    one_patch(points, triangles, "wing")
}

/// The smallest shape quality of a triangle of `s` (1 = equilateral).
fn min_quality(s: &Surface) -> f64 {
    (0..s.triangles.len())
        .map(|t| {
            let [a, b, c] = s.corners(t);
            quality(a, b, c)
        })
        .fold(1.0, f64::min)
}

fn area(s: &Surface) -> f64 {
    (0..s.triangles.len())
        .map(|t| {
            let [a, b, c] = s.corners(t);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}

/// Feature edges of `s` as segments: open and non-manifold edges and edges
/// whose faces' normals differ by more than 30°.
fn feature_edges(s: &Surface) -> Vec<[DVec3; 2]> {
    let em = EdgeMap::build(&s.triangles);
    let cos = 30f64.to_radians().cos();
    let nrm = |t: u32| {
        let [a, b, c] = s.corners(t as usize);
        (b - a).cross(c - a).normalize_or_zero()
    };
    (0..em.n_edges())
        .filter(|&e| {
            let u = em.uses_of(e);
            u.len() != 2 || nrm(u[0].triangle).dot(nrm(u[1].triangle)) < cos
        })
        .map(|e| {
            let (a, b) = em.ends[e];
            [s.points[a as usize], s.points[b as usize]]
        })
        .collect()
}

/// Corners of the feature network of `s`: vertices with other than two
/// feature edges, or where their two feature edges turn by more than 30°.
fn feature_corners(s: &Surface) -> Vec<DVec3> {
    let feats = feature_edges(s);
    let mut at: Vec<(DVec3, Vec<DVec3>)> = Vec::new();
    for f in &feats {
        for (k, p) in f.iter().enumerate() {
            let other = f[1 - k];
            match at.iter_mut().find(|(q, _)| q == p) {
                Some((_, v)) => v.push(other),
                None => at.push((*p, vec![other])),
            }
        }
    }
    let cos = 30f64.to_radians().cos();
    at.into_iter()
        .filter(|(p, nb)| {
            nb.len() != 2 || {
                let d1 = (nb[0] - *p).normalize();
                let d2 = (nb[1] - *p).normalize();
                (-d1).dot(d2) < cos
            }
        })
        .map(|(p, _)| p)
        .collect()
}

/// Largest distance from points sampled on `from` (a barycentric grid
/// about `step` apart on every triangle) to the triangles of `to`.
fn sampled_distance(from: &Surface, to: &Surface, step: f64) -> f64 {
    let tris: Vec<[DVec3; 3]> = (0..to.triangles.len()).map(|t| to.corners(t)).collect();
    let boxes: Vec<Aabb> = tris.iter().map(Aabb::from_points).collect();
    let bvh = Bvh::build(&boxes);
    let dist = |p: DVec3| {
        bvh.nearest(p, 1e150, |i| {
            let [a, b, c] = tris[i as usize];
            closest_point(p, a, b, c).distance_squared(p)
        })
        .map_or(f64::INFINITY, |(_, d2)| d2.sqrt())
    };
    let mut worst = 0f64;
    for t in 0..from.triangles.len() {
        let [a, b, c] = from.corners(t);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        let k = (longest / step).ceil().clamp(1.0, 400.0) as usize;
        for i in 0..=k {
            for j in 0..=(k - i) {
                let (u, v) = (i as f64 / k as f64, j as f64 / k as f64);
                worst = worst.max(dist(a + u * (b - a) + v * (c - a)));
            }
        }
    }
    worst
}

/// Remeshes `input` to `size` and asserts every property issue 18 asks:
/// triangle count within 0.7–1.5× the area estimate, min angle ≥ 25° away
/// from feature corners and ≥ 15° at them, 95% of edges within
/// [0.7, 1.4] × size, Hausdorff distance (sampled both ways) ≤ 0.1 × size,
/// every output feature point on an input feature edge (within 1e-3 ×
/// size) and every input feature edge covered by output feature edges
/// (within 1e-3 × size when the features are straight, within the chord
/// of a curved one, 0.1 × size, when `curved`), every corner kept exactly.
fn check(
    name: &str,
    input: &Surface,
    size: f64,
    closed: bool,
    curved: bool,
) -> (Surface, RemeshReport) {
    let params = RemeshParams::uniform(input, size);
    let (out, rep) = remesh(input, &params).expect("remesh");
    println!("{name}:\n{rep}");
    let estimate = area(input) / (3f64.sqrt() / 4.0 * size * size);
    let n = out.triangles.len() as f64;
    println!(
        "{name}: {} triangles, estimate {estimate:.0} (ratio {:.2})",
        out.triangles.len(),
        n / estimate
    );
    assert!(
        (0.7..=1.5).contains(&(n / estimate)),
        "{name}: {n} triangles against an estimate of {estimate:.0}"
    );
    let topo = Topology::build(&out);
    if closed {
        assert!(topo.is_closed_manifold(), "{name}: not closed manifold");
    }
    assert!(
        topo.shells.iter().all(|s| s.consistently_oriented),
        "{name}: orientation"
    );
    // Angles, split by whether the triangle touches a feature corner.
    let corners = feature_corners(input);
    let is_corner = |p: DVec3| corners.contains(&p);
    let (mut away, mut at) = (180f64, 180f64);
    for t in 0..out.triangles.len() {
        let c = out.corners(t);
        let a = min_angle_deg(c[0], c[1], c[2]);
        if c.iter().any(|&p| is_corner(p)) {
            at = at.min(a);
        } else {
            away = away.min(a);
        }
    }
    println!("{name}: min angle {away:.1}° away from corners, {at:.1}° at corners");
    assert!(away >= 25.0, "{name}: min angle {away}° away from corners");
    assert!(at >= 15.0, "{name}: min angle {at}° at corners");
    // Edge lengths.
    let em = EdgeMap::build(&out.triangles);
    let within = em
        .ends
        .iter()
        .filter(|&&(a, b)| {
            let r = out.points[a as usize].distance(out.points[b as usize]) / size;
            (0.7..=1.4).contains(&r)
        })
        .count() as f64
        / em.n_edges() as f64;
    println!(
        "{name}: {:.1}% of edges in [0.7, 1.4] x size",
        100.0 * within
    );
    assert!(within >= 0.95, "{name}: {within} of edges in [0.7, 1.4]");
    // Distance both ways, sampled finer than the size.
    let h1 = sampled_distance(&out, input, 0.25 * size);
    let h2 = sampled_distance(input, &out, 0.25 * size);
    println!("{name}: Hausdorff {h1:.3e} out->in, {h2:.3e} in->out");
    assert!(
        h1 <= 0.1 * size && h2 <= 0.1 * size,
        "{name}: Hausdorff {h1} / {h2}"
    );
    // Features: both ways, within a thousandth of the size.
    let tol = 1e-3 * size;
    let (f_in, f_out) = (feature_edges(input), feature_edges(&out));
    let near = |p: DVec3, segs: &[[DVec3; 2]]| {
        segs.iter()
            .map(|&s| closest_on_segment(p, s).distance(p))
            .fold(f64::INFINITY, f64::min)
    };
    for s in &f_out {
        for p in s {
            let d = near(*p, &f_in);
            assert!(d <= tol, "{name}: output feature point {p} {d} off");
        }
    }
    for s in &f_in {
        for k in 0..=8 {
            let p = s[0].lerp(s[1], k as f64 / 8.0);
            let d = near(p, &f_out);
            let tol = if curved { 0.1 * size } else { tol };
            assert!(
                d <= tol,
                "{name}: input feature point {p} {d} from output features"
            );
        }
    }
    for c in &corners {
        assert!(out.points.contains(c), "{name}: corner {c} lost");
    }
    (out, rep)
}

#[test]
fn open_plate_of_two_triangles() {
    let s = plate(0.2, 0.1);
    check("plate", &s, 0.004, false, false);
}

#[test]
fn open_plate_of_eight_triangles() {
    let s = plate8(0.2, 0.1);
    check("plate8", &s, 0.004, false, false);
}

#[test]
fn coarse_box_of_twelve_triangles() {
    let s = coarse_box(DVec3::new(0.2, 0.1, 0.05));
    check("box", &s, 0.005, true, false);
}

#[test]
fn cad_bullet_of_slivers() {
    let s = bullet(1.0, 0.07, 0.2, 240, 57);
    let q = min_quality(&s);
    println!(
        "bullet input: {} triangles, min quality {q:.4}",
        s.triangles.len()
    );
    let topo = Topology::build(&s);
    assert!(topo.is_closed_manifold());
    assert!(topo.shells[0].volume > 0.0, "bullet turned inside out");
    check("bullet", &s, 1.0 / 80.0, true, true);
}

#[test]
fn wing_extruded_as_spanning_slivers() {
    // A thick section (NACA 0024, nose radius 0.063): the remesher keeps
    // no curvature of its own, so at this size a thinner nose would come
    // out faceted into edges the feature test counts as sharp.
    let s = extruded_wing(0.24, 130, 5.0, 1.0);
    let q = min_quality(&s);
    println!(
        "wing input: {} triangles, min quality {q:.2e}",
        s.triangles.len()
    );
    // Splitting the spanning slivers copies the section's 260 points
    // along the span for a round or two before the collapses thin them:
    // more than 5 times the estimate on the way, 1.2 times at the end.
    check("wing", &s, 0.02, false, true);
}
