//! Spheres and ellipsoids from a geodesic subdivision of the icosahedron.
//!
//! Each of the 20 faces is split into `n²` triangles by a barycentric grid
//! (one subdivision of frequency `n` rather than repeated halving, so that
//! the edge size can be met without overshooting by a factor of two), and
//! the grid points are projected to the sphere. Ellipsoids map that sphere
//! conformally about their longest axis, so that triangles keep their
//! shape rather than being stretched by the axis ratio.

use super::{check_count, check_inputs, ShapeError, MAX_TRIANGLES};
use crate::surface::Surface;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// Unit-sphere points and outward triangles of the frequency-`n` geodesic
/// icosphere.
fn geodesic(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut corners = Vec::with_capacity(12);
    for s1 in [-1.0, 1.0] {
        for s2 in [-1.0, 1.0] {
            corners.push(DVec3::new(0.0, s1, s2 * phi));
            corners.push(DVec3::new(s1, s2 * phi, 0.0));
            corners.push(DVec3::new(s2 * phi, 0.0, s1));
        }
    }
    // Faces are the triples of mutually adjacent corners (edge length 2),
    // turned so that they face outward.
    let mut faces = vec![];
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                let adj = |a: usize, b: usize| (corners[a].distance(corners[b]) - 2.0).abs() < 1e-9;
                if adj(i, j) && adj(j, k) && adj(i, k) {
                    let (a, b, c) = (corners[i], corners[j], corners[k]);
                    if (b - a).cross(c - a).dot(a + b + c) > 0.0 {
                        faces.push([i, j, k]);
                    } else {
                        faces.push([i, k, j]);
                    }
                }
            }
        }
    }
    debug_assert_eq!(faces.len(), 20);
    let mut index: FxHashMap<[(usize, usize); 3], u32> = FxHashMap::default();
    let mut points = vec![];
    let mut triangles = Vec::with_capacity(20 * n * n);
    for f in &faces {
        // Grid point (i, j) has weights (n - i - j, i, j) on the corners;
        // the key is the sorted list of (corner, weight) with weight > 0,
        // so points on shared icosahedron edges and corners are shared.
        let mut vid = |i: usize, j: usize| -> u32 {
            let w = [(f[0], n - i - j), (f[1], i), (f[2], j)];
            let mut key = w.map(|(c, wt)| if wt == 0 { (usize::MAX, 0) } else { (c, wt) });
            key.sort();
            *index.entry(key).or_insert_with(|| {
                let p = w
                    .iter()
                    .fold(DVec3::ZERO, |acc, &(c, wt)| acc + corners[c] * wt as f64);
                points.push(p.normalize());
                (points.len() - 1) as u32
            })
        };
        for j in 0..n {
            for i in 0..n - j {
                let (p00, p10, p01) = (vid(i, j), vid(i + 1, j), vid(i, j + 1));
                triangles.push([p00, p10, p01]);
                if i + j + 1 < n {
                    let p11 = vid(i + 1, j + 1);
                    triangles.push([p10, p11, p01]);
                }
            }
        }
    }
    (points, triangles)
}

fn max_edge(points: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .map(|(a, b)| points[a as usize].distance(points[b as usize]))
        .fold(0.0, f64::max)
}

/// The arguments of a sphere checked as every sphere constructor checks
/// them: a finite centre, a positive radius and size, and a triangle
/// count within the limit.
fn check_sphere(center: DVec3, radius: f64, size: f64) -> Result<(), ShapeError> {
    const SHAPE: &str = "sphere";
    let lengths = [("radius", radius), ("size", size)];
    check_inputs(SHAPE, &[("centre", center)], &lengths)?;
    check_count(SHAPE, 4.0 * std::f64::consts::PI * radius * radius, size)
}

/// A sphere of `radius` around `center` with every edge at most `size`.
/// Vertices lie on the sphere; triangles face outward, patch `patch`.
pub fn icosphere(
    center: DVec3,
    radius: f64,
    size: f64,
    patch: &str,
) -> Result<Surface, ShapeError> {
    sphere_on_grid(center, radius, size, patch, || {
        Ok(geodesic_fitting(radius, size))
    })
}

/// The geodesic grid of the coarsest frequency whose edges, on a sphere
/// of `radius`, are at most `size`: points on the unit sphere.
fn geodesic_fitting(radius: f64, size: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    // Icosahedron edge on the unit sphere is 1.0515; the projection
    // stretches the grid near face centres, so correct once by measurement.
    let mut n = ((1.0515 * radius / size).ceil() as usize).max(1);
    let (p, t) = geodesic(n);
    let e = max_edge(&p, &t) * radius;
    if e > size {
        n = ((n as f64 * e / size).ceil() as usize).max(n + 1);
    }
    let (points, triangles) = loop {
        let (p, t) = geodesic(n);
        if max_edge(&p, &t) * radius <= size {
            break (p, t);
        }
        n += 1;
    };
    // The correction may overshoot: take the coarsest frequency that fits.
    let (points, triangles) = {
        let mut best = (points, triangles);
        while n > 1 {
            let (p, t) = geodesic(n - 1);
            if max_edge(&p, &t) * radius > size {
                break;
            }
            best = (p, t);
            n -= 1;
        }
        best
    };
    (points, triangles)
}

/// A sphere of `radius` around `center`, patch `patch`, over the grid
/// `grid` gives (points on the unit sphere, triangles outward), once the
/// checks every sphere makes of its input pass.
pub(crate) fn sphere_on_grid(
    center: DVec3,
    radius: f64,
    size: f64,
    patch: &str,
    grid: impl FnOnce() -> Result<(Vec<DVec3>, Vec<[u32; 3]>), ShapeError>,
) -> Result<Surface, ShapeError> {
    check_sphere(center, radius, size)?;
    let (points, triangles) = grid()?;
    let points = points.into_iter().map(|p| center + p * radius).collect();
    Ok(Surface::one_patch(points, triangles, patch))
}

/// Approximate ellipsoid area (Knud Thomsen's formula, within about 1%).
fn ellipsoid_area(s: DVec3) -> f64 {
    let p = 1.6075;
    let (a, b, c) = (s.x.powf(p), s.y.powf(p), s.z.powf(p));
    4.0 * std::f64::consts::PI * ((a * b + a * c + b * c) / 3.0).powf(1.0 / p)
}

/// An ellipsoid with semi-axes `semi_axes` (along x, y, z) around `center`,
/// edges at most about `size`. Vertices lie on the ellipsoid; triangles
/// face outward, patch `patch`.
pub fn ellipsoid(
    center: DVec3,
    semi_axes: DVec3,
    size: f64,
    patch: &str,
) -> Result<Surface, ShapeError> {
    const SHAPE: &str = "ellipsoid";
    let lengths = [
        ("semi-axis x", semi_axes.x),
        ("semi-axis y", semi_axes.y),
        ("semi-axis z", semi_axes.z),
        ("size", size),
    ];
    check_inputs(SHAPE, &[("centre", center)], &lengths)?;
    let area = ellipsoid_area(semi_axes);
    check_count(SHAPE, area, size)?;
    // Frequency from the area an equilateral triangle of edge `size` covers,
    // then raised until the mapped mesh meets the size.
    let tri_area = 3f64.sqrt() / 4.0 * size * size;
    let mut n = ((area / tri_area / 20.0).sqrt().ceil() as usize).max(1);
    for _ in 0..8 {
        if 20.0 * (n as f64).powi(2) > MAX_TRIANGLES as f64 {
            return Err(ShapeError::TooFine {
                shape: SHAPE,
                size,
                estimate: 20.0 * (n as f64).powi(2),
            });
        }
        let (points, triangles) = conformal_ellipsoid(n, semi_axes);
        let e = max_edge(&points, &triangles);
        if e <= size * 1.05 {
            let points = points.into_iter().map(|p| center + p).collect();
            return Ok(Surface::one_patch(points, triangles, patch));
        }
        n = ((n as f64 * e / size).ceil() as usize).max(n + 1);
    }
    Err(ShapeError::Invalid {
        shape: SHAPE,
        why: format!("could not meet size {size} for semi-axes {semi_axes}"),
    })
}

/// How far the latitude map goes from plain scaling (0) to conformal (1).
/// Fully conformal keeps every angle but makes triangles near the ends of a
/// 2:1 ellipsoid about twice as large as at its waist (five times the
/// triangles for a given largest edge); 0.6 measured on semi-axes 4, 2, 2
/// at size 0.4: min angle 40° instead of 29° for plain scaling, with 3380
/// triangles against 6480 for the fully conformal map.
const CONFORMAL_SHARE: f64 = 0.6;

/// The frequency-`n` icosphere mapped onto the ellipsoid with `semi_axes`
/// by a latitude map about the longest axis, part way (`CONFORMAL_SHARE`)
/// to the map that is conformal when the two other semi-axes are equal:
/// the sphere's near-equilateral triangles nearly keep their angles instead
/// of being stretched by the axis ratio as plain scaling would. For three
/// unequal axes the conformal part uses the mean of the two short ones.
fn conformal_ellipsoid(n: usize, semi_axes: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let (unit, triangles) = geodesic(n);
    let k = semi_axes.max_position();
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let a = semi_axes[k];
    let b = (semi_axes[i] * semi_axes[j]).sqrt();
    let table = LatitudeMap::new(a / b);
    let points = unit
        .iter()
        .map(|&u| {
            let theta = u[k].clamp(-1.0, 1.0).acos();
            let psi = theta + CONFORMAL_SHARE * (table.parameter(theta) - theta);
            let mut v = u;
            v[k] = 0.0;
            let len = v.length();
            let v = if len > 0.0 { v / len } else { v };
            let mut p = DVec3::ZERO;
            p[k] = a * psi.cos();
            p[i] = semi_axes[i] * psi.sin() * v[i];
            p[j] = semi_axes[j] * psi.sin() * v[j];
            p
        })
        .collect();
    (points, triangles)
}

/// The conformal latitude map from the unit sphere to the spheroid
/// `(a cos ψ, b sin ψ)` with `ratio = a / b ≥ 1`. Isothermal coordinates
/// match when `ln tan(θ/2) = ln tan(ψ/2) − G(ψ)`, with
/// `G(ψ) = ∫_ψ^{π/2} (√(ratio² sin²t + cos²t) − 1) / sin t dt`, a regular
/// integrand, tabulated once.
struct LatitudeMap {
    ratio: f64,
    /// G at `k · π/2 / (len - 1)`.
    g: Vec<f64>,
}

impl LatitudeMap {
    const SAMPLES: usize = 4097;

    fn new(ratio: f64) -> LatitudeMap {
        let half = std::f64::consts::FRAC_PI_2;
        let step = half / (Self::SAMPLES - 1) as f64;
        let integrand = |t: f64| {
            let s = t.sin();
            if s == 0.0 {
                0.0
            } else {
                ((ratio * ratio * s * s + t.cos().powi(2)).sqrt() - 1.0) / s
            }
        };
        let mut g = vec![0.0; Self::SAMPLES];
        for m in (0..Self::SAMPLES - 1).rev() {
            let (t0, t1) = (m as f64 * step, (m + 1) as f64 * step);
            g[m] = g[m + 1] + 0.5 * step * (integrand(t0) + integrand(t1));
        }
        LatitudeMap { ratio, g }
    }

    fn big_g(&self, psi: f64) -> f64 {
        let f = psi / std::f64::consts::FRAC_PI_2 * (Self::SAMPLES - 1) as f64;
        let m = (f.floor() as usize).min(Self::SAMPLES - 2);
        let w = f - m as f64;
        self.g[m] * (1.0 - w) + self.g[m + 1] * w
    }

    /// Spheroid parameter ψ of sphere colatitude θ ∈ [0, π].
    fn parameter(&self, theta: f64) -> f64 {
        let half = std::f64::consts::FRAC_PI_2;
        if self.ratio <= 1.0 + 1e-12 {
            return theta;
        }
        // Symmetric about the equator.
        let (t, mirrored) = if theta > half {
            (std::f64::consts::PI - theta, true)
        } else {
            (theta, false)
        };
        if t <= 0.0 {
            return if mirrored { std::f64::consts::PI } else { 0.0 };
        }
        let q = (t / 2.0).tan().ln();
        // Q(ψ) = ln tan(ψ/2) − G(ψ) increases with ψ: bisect.
        let (mut lo, mut hi) = (0.0f64, half);
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            if (mid / 2.0).tan().ln() - self.big_g(mid) < q {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let psi = 0.5 * (lo + hi);
        if mirrored {
            std::f64::consts::PI - psi
        } else {
            psi
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geom::triangle::min_angle_deg;

    fn volume(s: &Surface) -> f64 {
        (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// The smallest corner angle of `s` (degrees).
    fn worst_angle(s: &Surface) -> f64 {
        (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                min_angle_deg(a, b, c)
            })
            .fold(90.0, f64::min)
    }

    #[test]
    fn icosphere_meets_size_and_is_closed() {
        let s = icosphere(DVec3::new(1.0, 2.0, 3.0), 0.5, 0.1, "ball").unwrap();
        assert!(max_edge(&s.points, &s.triangles) <= 0.1);
        let m = crate::surface::edges::EdgeMap::build(&s.triangles);
        for e in 0..m.n_edges() {
            let u = m.uses_of(e);
            assert_eq!(u.len(), 2);
            assert_ne!(u[0].forward, u[1].forward);
        }
        // Euler characteristic of a sphere.
        assert_eq!(
            s.points.len() as i64 - m.n_edges() as i64 + s.triangles.len() as i64,
            2
        );
        for p in &s.points {
            assert!((p.distance(DVec3::new(1.0, 2.0, 3.0)) - 0.5).abs() < 1e-12);
        }
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.125;
        let v = volume(&s);
        // Translation does not change the enclosed volume of a closed shell.
        assert!(v > 0.0 && (v - exact).abs() / exact < 0.02, "volume {v}");
        let worst = worst_angle(&s);
        assert!(worst > 45.0, "min angle {worst}");
    }

    #[test]
    fn ellipsoid_has_good_triangles() {
        let axes = DVec3::new(4.0, 2.0, 2.0);
        let s = ellipsoid(DVec3::ZERO, axes, 0.4, "outer").unwrap();
        for p in &s.points {
            assert!(((*p / axes).length() - 1.0).abs() < 1e-12);
        }
        assert!(max_edge(&s.points, &s.triangles) <= 0.4 * 1.05);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 16.0;
        let v = volume(&s);
        assert!((v - exact).abs() / exact < 0.02, "volume {v}");
        let worst = worst_angle(&s);
        assert!(worst > 38.0, "min angle {worst}");
    }

    /// A sphere constructor refuses a negative radius, a zero size, a
    /// centre that is not finite and a size too fine to mesh.
    pub(crate) fn bad_sphere_arguments_are_errors(
        make: fn(DVec3, f64, f64, &str) -> Result<Surface, ShapeError>,
    ) {
        assert!(make(DVec3::ZERO, -1.0, 0.1, "x").is_err());
        assert!(make(DVec3::ZERO, 1.0, 0.0, "x").is_err());
        assert!(make(DVec3::NAN, 1.0, 0.1, "x").is_err());
        assert!(matches!(
            make(DVec3::ZERO, 1.0, 1e-6, "x"),
            Err(ShapeError::TooFine { .. })
        ));
    }

    #[test]
    fn bad_arguments_are_errors() {
        bad_sphere_arguments_are_errors(icosphere);
        assert!(ellipsoid(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0), 0.1, "x").is_err());
    }
}

/// The icosahedron subdivided `level` times by edge midpoints projected to
/// the sphere of `radius` about `centre` (20·4^level triangles, outward,
/// patch `patch`). For tests and benchmarks that need a triangle count fixed
/// by a level rather than a size; cases use [`icosphere`].
pub fn icosphere_levels(centre: DVec3, radius: f64, level: u32, patch: &str) -> Surface {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pts: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: FxHashMap<(u32, u32), u32> = FxHashMap::default();
        let mut m = |a: u32, b: u32, pts: &mut Vec<DVec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                pts.push((pts[a as usize] + pts[b as usize]).normalize());
                (pts.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let ab = m(a, b, &mut pts);
            let bc = m(b, c, &mut pts);
            let ca = m(c, a, &mut pts);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    Surface::one_patch(
        pts.iter().map(|&p| centre + radius * p).collect(),
        tris,
        patch,
    )
}

#[cfg(test)]
mod levels_tests {
    use super::*;

    #[test]
    fn icosphere_levels_counts_and_volume() {
        for l in 0..4 {
            let s = icosphere_levels(DVec3::new(1.0, 2.0, 3.0), 2.0, l, "w");
            assert_eq!(s.triangles.len(), 20 * 4usize.pow(l));
            assert_eq!(s.points.len(), 10 * 4usize.pow(l) + 2);
            let c = DVec3::new(1.0, 2.0, 3.0);
            let v: f64 = s
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, cc] = t.map(|i| s.points[i as usize] - c);
                    a.dot(b.cross(cc)) / 6.0
                })
                .sum();
            let exact = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
            assert!(v > 0.0 && v < exact, "level {l}: volume {v}");
        }
    }
}
