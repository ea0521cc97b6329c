//! End-to-end tests of the octree core: counts on a box, 2:1 balance
//! checked pair by pair, classification against an exact parity test,
//! carving to a manifold boundary, and emission conserving volume.

mod octree_util;

use hexdom::geom::{Aabb, DVec3};
use hexdom::mesh::cells::NO_PATCH;
use hexdom::octree::{
    self, carve, classify, emit, EmitParams, LeafClass, Octree, Region, RootGrid, TriangleSet,
};
use hexdom::sizing::{RefinementZone, SizeField, SizingParams, ZoneShape};
use hexdom::surface::Surface;
use octree_util::*;
use rustc_hash::FxHashMap;

fn box_3x2x1() -> Aabb {
    Aabb::new(DVec3::new(-1.0, 0.0, 0.5), DVec3::new(2.0, 2.0, 1.5))
}

fn uniform_field(size: f64) -> SizeField {
    SizeField::new(
        &Surface::default(),
        &SizingParams {
            max_size: size,
            ..Default::default()
        },
    )
    .unwrap()
}

const PATCHES: EmitParams = EmitParams {
    domain_patches: [0, 1, 2, 3, 4, 5],
    exposed_patch: 6,
    zone: 0,
};

#[test]
fn box_domain_gives_the_uniform_count() {
    for root in [1.0, 0.25, 0.5] {
        let grid = RootGrid::fit_box(box_3x2x1(), root).unwrap();
        let t = octree::build(grid, &uniform_field(0.25), 30);
        assert_eq!(t.len(), 12 * 8 * 4, "root edge {root}");
        assert!(t.keys.windows(2).all(|w| w[0] < w[1]));
        let vol: f64 = (0..t.len()).map(|i| t.leaf_volume(i)).sum();
        assert!((vol - 6.0).abs() < 1e-12);
        let e = emit(&t, &vec![true; t.len()], &PATCHES);
        assert_eq!(e.soup.n_cells(), 384);
        assert_eq!(e.soup.points.len(), 13 * 9 * 5);
        assert!(e.exposed.is_empty());
        let hv: f64 = (0..e.soup.n_cells()).map(|c| cell_volume(&e.soup, c)).sum();
        assert!((hv - 6.0).abs() < 1e-12, "{hv}");
        // Domain sides: 2·(12·8 + 12·4 + 8·4) faces on 6 patches.
        let nb = (0..e.soup.n_faces())
            .filter(|&f| e.soup.face_patch[f] != NO_PATCH)
            .count();
        assert_eq!(nb, 2 * (96 + 48 + 32));
    }
}

#[test]
fn odd_aspect_box_is_fitted_exactly() {
    let b = Aabb::new(DVec3::ZERO, DVec3::new(1.0, 0.3, 0.07));
    let grid = RootGrid::fit_box(b, 0.1).unwrap();
    assert_eq!(grid.dims, [10, 3, 1]);
    let t = Octree::roots(grid);
    let last = t.leaf_box(t.len() - 1);
    assert_eq!(last.max, b.max);
    assert_eq!(t.leaf_box(0).min, b.min);
}

/// Independent balance check: every pair of leaves whose closed boxes
/// touch (found by a hash grid over integer boxes) differs by ≤ 1 level,
/// and `neighbours` finds exactly the touching leaves.
fn check_balance_pairwise(t: &Octree) {
    let cell = (0..t.len()).map(|i| t.size_units(i)).max().unwrap();
    let mut grid: FxHashMap<[u32; 3], Vec<usize>> = FxHashMap::default();
    for i in 0..t.len() {
        let a = t.anchor(i);
        grid.entry(a.map(|c| c / cell)).or_default().push(i);
    }
    let mut nb = Vec::new();
    let mut pairs = 0usize;
    for i in 0..t.len() {
        let a = t.anchor(i);
        let s = t.size_units(i);
        let gc = a.map(|c| (c / cell) as i64);
        let mut touching = Vec::new();
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let k = [gc[0] + dx, gc[1] + dy, gc[2] + dz];
                    if k.iter().any(|&c| c < 0) {
                        continue;
                    }
                    let Some(v) = grid.get(&k.map(|c| c as u32)) else {
                        continue;
                    };
                    for &j in v {
                        if j == i {
                            continue;
                        }
                        let b = t.anchor(j);
                        let sj = t.size_units(j);
                        let touch = (0..3).all(|k| a[k] <= b[k] + sj && b[k] <= a[k] + s);
                        if touch {
                            touching.push(j);
                        }
                    }
                }
            }
        }
        for &j in &touching {
            assert!(
                t.levels[i].abs_diff(t.levels[j]) <= 1,
                "leaves {i} (level {}) and {j} (level {}) touch",
                t.levels[i],
                t.levels[j]
            );
        }
        pairs += touching.len();
        let mut via = Vec::new();
        for d in hexdom::octree::tree::all_dirs() {
            nb.clear();
            t.neighbours(i, d, &mut nb);
            via.extend_from_slice(&nb);
        }
        via.sort_unstable();
        via.dedup();
        touching.sort_unstable();
        assert_eq!(via, touching, "neighbours of leaf {i}");
    }
    assert!(pairs > t.len());
}

#[test]
fn refinement_sphere_is_balanced_leaf_by_leaf() {
    let field = SizeField::new(
        &Surface::default(),
        &SizingParams {
            max_size: 0.5,
            gradation: 4.0,
            zones: vec![RefinementZone {
                shape: ZoneShape::Sphere {
                    centre: DVec3::new(0.3, 1.1, 1.0),
                    radius: 0.2,
                },
                size: 0.02,
            }],
            ..Default::default()
        },
    )
    .unwrap();
    let grid = RootGrid::fit_box(box_3x2x1(), 1.0).unwrap();
    let mut t = Octree::roots(grid);
    octree::refine::refine(&mut t, &field, 30);
    let before = t.len();
    let unbalanced = !t.is_balanced();
    let splits = octree::balance::balance(&mut t);
    assert!(unbalanced && splits > 0, "the test should need balancing");
    assert!(t.len() > before);
    assert!(t.is_balanced());
    check_balance_pairwise(&t);
    // Leaves in the zone are at most the zone size.
    for i in 0..t.len() {
        let b = t.leaf_box(i);
        if b.distance_squared(DVec3::new(0.3, 1.1, 1.0)) < 0.2f64.powi(2) {
            assert!(t.leaf_edge(i) <= 0.02 + 1e-12);
        }
    }
    // Emission conserves volume and zips every cell.
    let e = emit(&t, &vec![true; t.len()], &PATCHES);
    let hv: f64 = (0..e.soup.n_cells()).map(|c| cell_volume(&e.soup, c)).sum();
    let lv: f64 = (0..t.len()).map(|i| t.leaf_volume(i)).sum();
    assert!((hv - lv).abs() < 1e-9 * lv && (lv - 6.0).abs() < 1e-9);
    assert_cells_closed(&e.soup);
    assert_internal_faces_match(&e.soup);
    assert_manifold(&boundary_faces(&e.soup));
}

fn sphere_case() -> (Surface, Octree) {
    let s = icosphere(DVec3::new(0.1, 0.05, -0.02), 0.7, 3);
    let field = SizeField::new(
        &s,
        &SizingParams {
            wall_size: vec![0.05],
            max_size: 0.4,
            ..Default::default()
        },
    )
    .unwrap();
    let grid = RootGrid::fit_box(Aabb::new(DVec3::splat(-1.5), DVec3::splat(1.5)), 0.75).unwrap();
    (s, octree::build(grid, &field, 30))
}

#[test]
fn classification_matches_parity_at_every_uncut_centre() {
    let (s, t) = sphere_case();
    let region = Region {
        triangles: (0..s.triangles.len() as u32).collect(),
        seed: DVec3::new(0.1, 0.05, -0.02),
    };
    let class = classify(&t, &s, &region).unwrap();
    let mut n = [0usize; 3];
    for (i, &ci) in class.iter().enumerate() {
        let c = t.leaf_box(i).center();
        match ci {
            LeafClass::Cut => n[2] += 1,
            LeafClass::Inside => {
                n[0] += 1;
                assert!(inside_parity(&s, c), "leaf {i} at {c} inside by flood fill");
            }
            LeafClass::Outside => {
                n[1] += 1;
                assert!(
                    !inside_parity(&s, c),
                    "leaf {i} at {c} outside by flood fill"
                );
            }
        }
        // A cut leaf really touches the surface: a brute-force scan agrees.
        let b = t.leaf_box(i);
        let brute = (0..s.triangles.len())
            .any(|k| hexdom::geom::tri_box::triangle_box_overlap(&s.corners(k), &b));
        assert_eq!(brute, ci == LeafClass::Cut);
    }
    assert!(n.iter().all(|&k| k > 50), "{n:?}");
    // Seed errors are reported, not panics.
    let bad = Region {
        seed: DVec3::splat(10.0),
        ..region.clone()
    };
    assert!(classify(&t, &s, &bad).is_err());
}

#[test]
fn carved_boundary_is_manifold_and_volume_conserved() {
    let (s, t) = sphere_case();
    let ids: Vec<u32> = (0..s.triangles.len() as u32).collect();
    let region = Region {
        triangles: ids.clone(),
        seed: DVec3::new(0.1, 0.05, -0.02),
    };
    let class = classify(&t, &s, &region).unwrap();
    let front = TriangleSet::new(&s, &ids).unwrap();
    for clearance in [1.0, 1.5] {
        let c = carve(&t, &class, &front, clearance).unwrap();
        let kept = c.kept.iter().filter(|&&k| k).count();
        eprintln!(
            "clearance {clearance}: {} leaves, kept {kept}, removed {} + {} (manifold), gap {:?}",
            t.len(),
            c.removed_clearance,
            c.removed_manifold,
            c.gap
        );
        assert!(kept > 100, "{kept}");
        assert!(c.gap.faces > 0);
        assert!(c.gap.min >= clearance - 1e-9, "{:?}", c.gap);
        assert!(c.gap.max < clearance + 4.0, "{:?}", c.gap);
        let e = emit(&t, &c.kept, &PATCHES);
        assert_eq!(e.soup.n_cells(), kept);
        assert_cells_closed(&e.soup);
        assert_internal_faces_match(&e.soup);
        let faces: Vec<Vec<u32>> = e.exposed.iter().map(|f| f.verts.clone()).collect();
        assert_manifold(&faces);
        // Exposed faces point out of their cells: the closed kept surface
        // encloses the kept volume with a positive sign.
        let mut enclosed = 0.0;
        for f in &faces {
            let ctr = f.iter().map(|&v| e.soup.points[v as usize]).sum::<DVec3>() / f.len() as f64;
            for k in 0..f.len() {
                let a = e.soup.points[f[k] as usize];
                let b = e.soup.points[f[(k + 1) % f.len()] as usize];
                enclosed += ctr.dot((a - ctr).cross(b - ctr)) / 6.0;
            }
        }
        let hv: f64 = (0..e.soup.n_cells()).map(|k| cell_volume(&e.soup, k)).sum();
        let lv: f64 = e.cell_leaf.iter().map(|&i| t.leaf_volume(i as usize)).sum();
        assert!((hv - lv).abs() < 1e-9 * lv);
        assert!((enclosed - lv).abs() < 1e-9 * lv, "{enclosed} {lv}");
    }
}

#[test]
fn manifold_repair_of_random_kept_sets() {
    let field = SizeField::new(
        &Surface::default(),
        &SizingParams {
            max_size: 0.5,
            gradation: 2.0,
            zones: vec![RefinementZone {
                shape: ZoneShape::Box {
                    min: DVec3::new(0.0, 0.5, 0.9),
                    max: DVec3::new(0.2, 0.7, 1.0),
                },
                size: 0.1,
            }],
            ..Default::default()
        },
    )
    .unwrap();
    let grid = RootGrid::fit_box(box_3x2x1(), 0.5).unwrap();
    let t = octree::build(grid, &field, 30);
    assert!(t.levels.iter().any(|&l| l >= 2), "mixed levels wanted");
    let mut seed = 99u64;
    let mut total_removed = 0;
    for round in 0..6 {
        let mut kept: Vec<bool> = (0..t.len())
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 33) % 100 < 55 + 5 * round
            })
            .collect();
        let before = kept.iter().filter(|&&k| k).count();
        let removed = octree::carve::make_manifold(&t, &mut kept);
        let after = kept.iter().filter(|&&k| k).count();
        assert_eq!(before - after, removed);
        total_removed += removed;
        if after == 0 {
            continue;
        }
        let e = emit(&t, &kept, &PATCHES);
        assert_cells_closed(&e.soup);
        assert_internal_faces_match(&e.soup);
        // Domain sides and exposed faces together bound the kept set.
        assert_manifold(&boundary_faces(&e.soup));
    }
    assert!(total_removed > 0);
}

#[test]
fn edge_only_contact_is_repaired() {
    let t = octree::build(
        RootGrid::fit_box(Aabb::new(DVec3::ZERO, DVec3::splat(1.0)), 1.0).unwrap(),
        &uniform_field(0.25),
        30,
    );
    let at = |x: f64, y: f64, z: f64| t.find_point(DVec3::new(x, y, z)).unwrap();
    let mut kept = vec![false; t.len()];
    // Two blocks touching only along an edge, and one touching at a corner.
    kept[at(0.3, 0.3, 0.3)] = true;
    kept[at(0.6, 0.6, 0.3)] = true;
    kept[at(0.6, 0.6, 0.6)] = false;
    kept[at(0.1, 0.1, 0.1)] = true;
    let removed = octree::carve::make_manifold(&t, &mut kept);
    assert!(removed >= 1);
    let e = emit(&t, &kept, &PATCHES);
    assert_manifold(&boundary_faces(&e.soup));
}
