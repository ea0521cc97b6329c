//! The cavities built by `cavity::extract` filled by the frontal mesher:
//! every tetrahedron positive, every cavity triangle exactly one tet face,
//! and the tet volumes summing to the cavity volume.

mod cavity_support;

use cavity_support::*;
use glam::DVec3;
use hexdom::cavity::{self, Cavity, CavityInput, CavityParams, DomainPlane};
use hexdom::geom::predicates::orient3d;
use hexdom::tetra::{self, TetParams};

/// Fills each region of `cav` and checks positivity, boundary matching and
/// volume per region (1e-9 relative).
fn fill_and_check(points: &[DVec3], cav: &Cavity, size: f64) {
    let mut total = 0.0;
    for (r, region) in cav.regions.iter().enumerate() {
        let tris: Vec<[u32; 3]> = region
            .shells
            .iter()
            .flat_map(|&s| {
                cav.shells[s as usize]
                    .triangles
                    .iter()
                    .map(|&t| cav.triangles[t as usize])
            })
            .collect();
        let fill = tetra::fill(
            &tetra::TetInput::new(points, &tris),
            &move |_| size,
            &TetParams::default(),
        )
        .unwrap_or_else(|e| panic!("region {r}: {e}"));
        tetra::verify(points, &tris, &fill).unwrap();
        let p = |i: u32| {
            if (i as usize) < points.len() {
                points[i as usize]
            } else {
                fill.new_points[i as usize - points.len()]
            }
        };
        let mut vol = 0.0;
        for t in &fill.tets {
            let v = orient3d(p(t[0]), p(t[1]), p(t[2]), p(t[3]));
            assert!(v > 0.0, "region {r}: tet {t:?} not positive");
            vol += v / 6.0;
        }
        assert!(
            (vol - region.volume).abs() <= 1e-9 * region.volume,
            "region {r}: tets {vol} vs cavity {}",
            region.volume
        );
        // Every boundary triangle is a face of exactly one tet (verify
        // checks it too; counted here from the cavity's side).
        let mut faces = std::collections::HashMap::<[u32; 3], u32>::new();
        for t in &fill.tets {
            for f in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
                let mut k = f.map(|i| t[i]);
                k.sort_unstable();
                *faces.entry(k).or_default() += 1;
            }
        }
        for t in &tris {
            let mut k = *t;
            k.sort_unstable();
            assert_eq!(faces.get(&k), Some(&1), "boundary triangle {t:?}");
        }
        eprintln!(
            "region {r}: {} boundary triangles, {} tets, {} new points, fallbacks {:?}",
            tris.len(),
            fill.tets.len(),
            fill.new_points.len(),
            fill.stats.fallbacks()
        );
        total += vol;
    }
    assert!((total - cav.volume).abs() <= 1e-9 * cav.volume);
}

#[test]
fn geosphere_in_a_carved_block_fills() {
    let n = 10;
    let c = DVec3::splat(5.0);
    let (mut points, faces) = carved_grid(n, |k| {
        (DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) + 0.5).distance(c) < 3.2
    });
    let front = geosphere(&mut points, c, 1.8, 4, false);
    assert!(
        (volume_outward(&points, &front) - 4.0 / 3.0 * std::f64::consts::PI * 1.8f64.powi(3)).abs()
            < 3.0
    );
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &[],
        },
        &CavityParams::default(),
    )
    .unwrap();
    fill_and_check(&points, &cav, 0.8);
}

#[test]
fn cube_hole_around_octahedron_fills() {
    let block = Block::new(cube_block(3, 1, |lo| lo == [1, 1, 1]), 1.0);
    let faces = block.exposed_faces(([1.0; 3], [2.0; 3]));
    let mut points = block.points.clone();
    let front = octahedron(&mut points, DVec3::splat(1.5), 0.3);
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &[],
        },
        &CavityParams::default(),
    )
    .unwrap();
    fill_and_check(&points, &cav, 0.4);
}

#[test]
fn hanging_point_cavity_fills() {
    let mut cells = Vec::new();
    for c in cube_block(3, 2, |lo| lo == [2, 2, 2]) {
        if c.lo == [0, 2, 2] || c.lo == [4, 2, 2] {
            cells.extend(children(c));
        } else {
            cells.push(c);
        }
    }
    let block = Block::new(cells, 0.5);
    let faces = block.exposed_faces(([2.0; 3], [4.0; 3]));
    let mut points = block.points.clone();
    let front = octahedron(&mut points, DVec3::splat(1.5), 0.35);
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &[],
        },
        &CavityParams::default(),
    )
    .unwrap();
    fill_and_check(&points, &cav, 0.3);
}

/// The half cavity on z = 0 around a pyramid standing on the plane (the
/// upper half of an octahedron): the cap closes it, and the fill matches
/// the cap triangles too.
#[test]
fn capped_half_cavity_around_a_pyramid_fills() {
    let block = Block::new(
        cube_block(4, 1, |lo| {
            lo[2] >= 2 || (lo[2] == 0 && (1..3).contains(&lo[0]) && (1..3).contains(&lo[1]))
        }),
        1.0,
    );
    let faces = block.exposed_faces(([1.0, 1.0, -1.0], [3.0, 3.0, 1.0]));
    let mut points = block.points.clone();
    let mut front = octahedron(&mut points, DVec3::new(2.0, 2.0, 0.0), 0.4);
    front.truncate(4);
    let planes = [DomainPlane {
        axis: 2,
        value: 0.0,
        patch: 0,
    }];
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &planes,
        },
        &CavityParams::default(),
    )
    .unwrap();
    assert_eq!(cav.caps.len(), 1);
    fill_and_check(&points, &cav, 0.4);
}

/// The half cavity on z = 0 around a half geosphere standing on the plane.
#[test]
fn capped_half_cavity_around_a_half_geosphere_fills() {
    let block = Block::new(
        cube_block(4, 1, |lo| {
            lo[2] >= 2 || (lo[2] == 0 && (1..3).contains(&lo[0]) && (1..3).contains(&lo[1]))
        }),
        1.0,
    );
    let faces = block.exposed_faces(([1.0, 1.0, -1.0], [3.0, 3.0, 1.0]));
    let mut points = block.points.clone();
    let front = geosphere(&mut points, DVec3::new(2.0, 2.0, 0.0), 0.6, 3, true);
    let planes = [DomainPlane {
        axis: 2,
        value: 0.0,
        patch: 0,
    }];
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &planes,
        },
        &CavityParams::default(),
    )
    .unwrap();
    assert_eq!(cav.caps.len(), 1);
    fill_and_check(&points, &cav, 0.35);
}

/// A latitude–longitude hemisphere (pole fans): the fill still closes.
#[test]
fn capped_half_cavity_around_a_hemisphere_fills() {
    let block = Block::new(
        cube_block(4, 1, |lo| {
            lo[2] >= 2 || (lo[2] == 0 && (1..3).contains(&lo[0]) && (1..3).contains(&lo[1]))
        }),
        1.0,
    );
    let faces = block.exposed_faces(([1.0, 1.0, -1.0], [3.0, 3.0, 1.0]));
    let mut points = block.points.clone();
    let (front, _) = hemisphere(&mut points, DVec3::new(2.0, 2.0, 0.0), 0.6, 16, 4);
    let planes = [DomainPlane {
        axis: 2,
        value: 0.0,
        patch: 0,
    }];
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &planes,
        },
        &CavityParams::default(),
    )
    .unwrap();
    fill_and_check(&points, &cav, 0.3);
}

#[test]
fn sphere_in_a_carved_block_fills() {
    // Cells whose centre lies within 3.2 of the block centre are removed;
    // a sphere of radius 1.8 sits in the hole.
    let n = 10;
    let c = DVec3::splat(5.0);
    let (mut points, faces) = carved_grid(n, |k| {
        (DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) + 0.5).distance(c) < 3.2
    });
    let front = sphere(&mut points, c, 1.8, 24, 12);
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &[],
        },
        &CavityParams::default(),
    )
    .unwrap();
    fill_and_check(&points, &cav, 0.7);
}

/// A slim cavity, as the pipeline makes them: a geosphere whose triangles
/// match the unit octants, at 0.3 to 1.2 cells from the carved faces.
#[test]
fn slim_cavity_around_a_geosphere_fills() {
    let n = 12;
    let c = DVec3::splat(6.0);
    let (mut points, faces) = carved_grid(n, |k| {
        (DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) + 0.5).distance(c) < 3.6
    });
    let front = geosphere(&mut points, c, 2.8, 8, false);
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &[],
        },
        &CavityParams::default(),
    )
    .unwrap();
    fill_and_check(&points, &cav, 0.9);
}
