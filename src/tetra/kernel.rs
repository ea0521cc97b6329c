//! The kernel of a pocket, by linear programming: the point that maximises
//! its smallest distance to the planes of the pocket's faces (the Chebyshev
//! centre of the kernel). A pocket is star-shaped from some interior point
//! exactly when that distance is positive, so unlike a local search this
//! finds a kernel point whenever one exists (up to the rounding of the
//! solve; the caller checks the signs that decide with `orient3d`).
//!
//! The LP is `max t` subject to `n̂ᵢ · (x − aᵢ) ≥ t` over the faces, four
//! free variables and one row per face. It is solved through its dual,
//! `min Σ yᵢ bᵢ` with `Aᵀ y = (0, 0, 0, 1)`, `y ≥ 0`: four equality rows,
//! so a revised simplex with a 4 × 4 basis and Bland's rule (no cycling)
//! is short and exact enough; the primal point is the simplex multipliers.

use glam::DVec3;

/// Chebyshev centre of the region on the positive side of every triangle's
/// plane (normal `(b − a) × (c − a)`), and its distance to the nearest
/// plane (negative when no point is on the positive side of all). `None`
/// when the LP cannot be solved (no faces, degenerate normals).
pub(crate) fn chebyshev_centre(tris: &[[DVec3; 3]]) -> Option<(DVec3, f64)> {
    if tris.is_empty() {
        return None;
    }
    // Centre and scale the problem: distances in units of the mean edge.
    let mut o = DVec3::ZERO;
    let mut l = 0.0;
    for t in tris {
        o += t[0] + t[1] + t[2];
        l += (t[0] - t[1]).length() + (t[1] - t[2]).length() + (t[2] - t[0]).length();
    }
    o /= (3 * tris.len()) as f64;
    l /= (3 * tris.len()) as f64;
    if l <= 0.0 || !l.is_finite() {
        return None;
    }
    // Row i of the primal: [-n̂ᵢ, 1] · (x, t) ≤ -n̂ᵢ · aᵢ.
    let mut cols: Vec<[f64; 4]> = Vec::with_capacity(tris.len());
    let mut cost: Vec<f64> = Vec::with_capacity(tris.len());
    for t in tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        if n == DVec3::ZERO {
            continue;
        }
        let a = (t[0] - o) / l;
        cols.push([-n.x, -n.y, -n.z, 1.0]);
        cost.push(-n.dot(a));
    }
    let z = dual_simplex(&cols, &cost)?;
    let x = DVec3::new(z[0], z[1], z[2]);
    // The true smallest distance at the point found (not the LP's value).
    let d = tris
        .iter()
        .map(|t| {
            let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            n.dot(x - (t[0] - o) / l)
        })
        .fold(f64::INFINITY, f64::min);
    Some((o + x * l, d * l))
}

/// Solve `min cᵀy`, `Σ yᵢ colᵢ = (0, 0, 0, 1)`, `y ≥ 0` by a two-phase
/// revised simplex; returns the simplex multipliers (the primal optimum).
fn dual_simplex(cols: &[[f64; 4]], cost: &[f64]) -> Option<[f64; 4]> {
    const TOL: f64 = 1e-12;
    let m = cols.len();
    let rhs = [0.0, 0.0, 0.0, 1.0];
    // Columns m..m+4 are artificials (unit vectors).
    let col = |j: usize| -> [f64; 4] {
        if j < m {
            cols[j]
        } else {
            let mut e = [0.0; 4];
            e[j - m] = 1.0;
            e
        }
    };
    let mut basis = [m, m + 1, m + 2, m + 3];
    let mut binv = [[0.0f64; 4]; 4];
    for (r, row) in binv.iter_mut().enumerate() {
        row[r] = 1.0;
    }
    let mut xb = rhs;
    for phase in 0..2 {
        let c = |j: usize| -> f64 {
            match (phase, j < m) {
                (0, true) => 0.0,
                (0, false) => 1.0,
                (_, true) => cost[j],
                // Artificials may not re-enter in phase 2.
                (_, false) => f64::INFINITY,
            }
        };
        for _ in 0..50 * (m + 4) {
            // Multipliers π = c_Bᵀ B⁻¹ (an artificial left basic at level 0
            // in phase 2 costs 0 there).
            let cb: [f64; 4] = basis.map(|j| if phase == 1 && j >= m { 0.0 } else { c(j) });
            let mut pi = [0.0; 4];
            for (k, p) in pi.iter_mut().enumerate() {
                *p = (0..4).map(|r| cb[r] * binv[r][k]).sum();
            }
            // Bland: the first column with a negative reduced cost enters.
            let enter = (0..m + 4).find(|&j| {
                if basis.contains(&j) || (phase == 1 && j >= m) {
                    return false;
                }
                let a = col(j);
                c(j) - (0..4).map(|k| pi[k] * a[k]).sum::<f64>() < -TOL
            });
            let Some(j) = enter else {
                if phase == 1 {
                    return Some(pi);
                }
                break;
            };
            let a = col(j);
            let mut d = [0.0; 4];
            for (r, dr) in d.iter_mut().enumerate() {
                *dr = (0..4).map(|k| binv[r][k] * a[k]).sum();
            }
            // Ratio test, ties to the smallest basic index (Bland).
            let mut leave: Option<(f64, usize)> = None;
            for r in 0..4 {
                // An artificial left basic at level 0 must stay at 0: it
                // blocks any step that would move it.
                let blocks = phase == 1 && basis[r] >= m && d[r].abs() > TOL;
                if d[r] > TOL || blocks {
                    let ratio = if blocks { 0.0 } else { xb[r] / d[r] };
                    let better = match leave {
                        None => true,
                        Some((best, rb)) => {
                            ratio < best - TOL || (ratio <= best + TOL && basis[r] < basis[rb])
                        }
                    };
                    if better {
                        leave = Some((ratio, r));
                    }
                }
            }
            let (theta, r) = leave?; // unbounded: no kernel bound (open pocket)
            for k in 0..4 {
                if k != r {
                    xb[k] -= theta * d[k];
                }
            }
            xb[r] = theta;
            let piv = d[r];
            let row_r = binv[r].map(|v| v / piv);
            for k in 0..4 {
                if k != r {
                    let f = d[k];
                    for q in 0..4 {
                        binv[k][q] -= f * row_r[q];
                    }
                }
            }
            binv[r] = row_r;
            basis[r] = j;
        }
        if phase == 0 {
            // Infeasible dual (the normals do not surround the origin):
            // the kernel is unbounded or the faces are not a closed pocket.
            let art: f64 = (0..4).filter(|&r| basis[r] >= m).map(|r| xb[r]).sum();
            if art > 1e-9 {
                return None;
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The faces of the cube [0, 1]³, two triangles a side, normals inward.
    fn cube() -> Vec<[DVec3; 3]> {
        let s = crate::surface::shapes::box_surface(DVec3::ZERO, DVec3::ONE, 1.0, "cube").unwrap();
        (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                [a, c, b]
            })
            .collect()
    }

    #[test]
    fn centre_of_a_cube_is_its_middle() {
        let (x, d) = chebyshev_centre(&cube()).unwrap();
        assert!((x - DVec3::splat(0.5)).length() < 1e-9, "{x}");
        assert!((d - 0.5).abs() < 1e-9, "{d}");
    }

    #[test]
    fn a_flat_box_has_its_centre_half_its_height_in() {
        let t: Vec<[DVec3; 3]> = cube()
            .into_iter()
            .map(|t| t.map(|p| p * DVec3::new(4.0, 2.0, 0.01)))
            .collect();
        let (x, d) = chebyshev_centre(&t).unwrap();
        assert!((d - 0.005).abs() < 1e-9, "{d}");
        assert!((x.z - 0.005).abs() < 1e-9, "{x}");
    }

    #[test]
    fn reversed_faces_have_no_kernel() {
        let t: Vec<[DVec3; 3]> = cube().into_iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(chebyshev_centre(&t).is_none_or(|(_, d)| d <= 0.0));
    }
}
