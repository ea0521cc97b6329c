//! Random carvings of a block of cubes: the shell check accepts exactly the
//! carvings without pinched edges or vertices, and then the cavity volume is
//! the number of removed cubes. Plus one large case, timed.

mod cavity_support;

use std::time::Instant;

use cavity_support::*;
use glam::DVec3;
use hexdom::cavity::{self, CavityError, CavityInput, CavityParams, EdgeFault};
use proptest::prelude::*;

const N: i64 = 6;

/// Whether the carving pinches somewhere, decided from the cells alone: two
/// removed (or two kept) cells sharing only an edge around a grid edge, or
/// a grid vertex whose removed or kept cells are not face-connected among
/// its eight.
fn pinched(removed: &dyn Fn([i64; 3]) -> bool) -> bool {
    let r = |c: [i64; 3]| c.iter().all(|&x| (0..N).contains(&x)) && removed(c);
    for z in 0..=N {
        for y in 0..=N {
            for x in 0..=N {
                // The eight cells around vertex (x, y, z), bit k = offset.
                let oct: Vec<bool> = (0..8)
                    .map(|k: i64| {
                        r([
                            x - 1 + (k & 1),
                            y - 1 + ((k >> 1) & 1),
                            z - 1 + ((k >> 2) & 1),
                        ])
                    })
                    .collect();
                let n_rem = oct.iter().filter(|&&b| b).count();
                if n_rem == 0 || n_rem == 8 {
                    continue;
                }
                for want in [true, false] {
                    let members: Vec<usize> = (0..8).filter(|&k| oct[k] == want).collect();
                    let mut seen = vec![members[0]];
                    let mut i = 0;
                    while i < seen.len() {
                        let a = seen[i];
                        for bit in [1, 2, 4] {
                            let b = a ^ bit;
                            if oct[b] == want && !seen.contains(&b) {
                                seen.push(b);
                            }
                        }
                        i += 1;
                    }
                    if seen.len() != members.len() {
                        return true;
                    }
                }
            }
        }
    }
    false
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_cell_carvings_are_checked_correctly(bits in proptest::collection::vec(any::<bool>(), 64)) {
        // Carve inside the 4³ core only, so every hole is enclosed.
        let removed = |c: [i64; 3]| {
            c.iter().all(|&x| (1..5).contains(&x))
                && bits[((c[0] - 1) + 4 * (c[1] - 1) + 16 * (c[2] - 1)) as usize]
        };
        check_carving(&removed)?;
    }

    #[test]
    fn random_box_carvings_are_checked_correctly(
        boxes in proptest::collection::vec((1i64..5, 1i64..5, 1i64..5, 1i64..3, 1i64..3, 1i64..3), 1..4)
    ) {
        // Unions of small boxes: often clean, sometimes touching at an edge
        // or a corner.
        let removed = |c: [i64; 3]| {
            boxes.iter().any(|&(x, y, z, dx, dy, dz)| {
                let (lo, size) = ([x, y, z], [dx, dy, dz]);
                (0..3).all(|a| c[a] >= lo[a] && c[a] < (lo[a] + size[a]).min(5))
            })
        };
        check_carving(&removed)?;
    }
}

fn check_carving(removed: &dyn Fn([i64; 3]) -> bool) -> Result<(), TestCaseError> {
    let n_removed = (0..N * N * N)
        .filter(|&i| removed([i % N, (i / N) % N, i / (N * N)]))
        .count();
    let (points, faces) = carved_grid(N, removed);
    let input = CavityInput {
        points: &points,
        front: &[],
        octant_faces: &faces,
        planes: &[],
    };
    let res = cavity::extract(&input, &CavityParams::default());
    let expect_pinch = pinched(removed);
    match res {
        Ok(cav) => {
            prop_assert!(!expect_pinch, "accepted a pinched carving");
            prop_assert!((cav.volume - n_removed as f64).abs() < 1e-12);
            let sum: f64 = cav.regions.iter().map(|r| r.volume).sum();
            prop_assert!((sum - n_removed as f64).abs() < 1e-12);
            prop_assert!(cav.shells.iter().all(|s| s.volume > 0.0));
        }
        Err(CavityError::Shells { faults, .. }) => {
            prop_assert!(expect_pinch, "rejected a clean carving: {}", faults);
            // A valid carving never has open or misoriented edges.
            prop_assert!(faults
                .edges
                .iter()
                .all(|e| matches!(e.fault, EdgeFault::NonManifold(4))));
        }
        Err(e) => prop_assert!(false, "unexpected error {}", e),
    }
    if std::env::var_os("CAVITY_COUNT").is_some() {
        eprintln!("pinch={expect_pinch}");
    }
    Ok(())
}

#[test]
fn large_spherical_cavity_is_fast_and_exact() {
    let n = 48;
    let c = DVec3::splat(n as f64 / 2.0);
    let removed = |k: [i64; 3]| {
        let q = DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) + 0.5;
        q.distance(c) < 16.0
    };
    let (mut points, faces) = carved_grid(n, removed);
    let n_removed = (0..n * n * n)
        .filter(|&i| removed([i % n, (i / n) % n, i / (n * n)]))
        .count();
    let front = sphere(&mut points, c, 12.0, 600, 300);
    let body = volume_outward(&points, &front);
    let t0 = Instant::now();
    let input = CavityInput {
        points: &points,
        front: &front,
        octant_faces: &faces,
        planes: &[],
    };
    let cav = cavity::extract(&input, &CavityParams::default()).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let n_tri = cav.triangles.len();
    eprintln!(
        "cavity: {n_tri} triangles ({} front, {} octant faces) in {:.3} s = {:.2} M triangles/s",
        front.len(),
        faces.len(),
        dt,
        n_tri as f64 / dt / 1e6
    );
    assert_eq!(cav.shells.len(), 2);
    assert_eq!(cav.regions.len(), 1);
    let want = n_removed as f64 - body;
    assert!(
        (cav.volume - want).abs() < 1e-9 * want,
        "{} vs {want}",
        cav.volume
    );
}
