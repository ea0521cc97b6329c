//! Layers where walls come close: two spheres almost touching and a block
//! with a narrow notch. Valid prisms, fronts that never cross, shortfall
//! reported.

mod layers_common;

use glam::DVec3;
use hexdom::geom::intersect::triangles_intersect;
use hexdom::layers::{grow, LayerParams, LayerSpec, Layers, Shortfall};
use hexdom::mesh::cells::NO_PATCH;
use hexdom::surface::Surface;
use layers_common::*;

fn two_spheres(gap: f64) -> Surface {
    let a = icosphere(3, 1.0, DVec3::ZERO, 0);
    let b = icosphere(3, 1.0, DVec3::new(2.0 + gap, 0.0, 0.0), 1);
    let off = a.points.len() as u32;
    let mut s = a.clone();
    s.points.extend_from_slice(&b.points);
    s.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + off)));
    s.patch.extend_from_slice(&b.patch);
    s.patch_names = b.patch_names.clone();
    s
}

/// No two front triangles that share no point intersect (exact, brute force
/// over triangles near `region`).
fn front_is_embedded(layers: &Layers, near: impl Fn(DVec3) -> bool) {
    let p = &layers.cells.points;
    let tris: Vec<[u32; 3]> = layers
        .front
        .iter()
        .copied()
        .filter(|t| t.iter().any(|&v| near(p[v as usize])))
        .collect();
    for i in 0..tris.len() {
        for j in i + 1..tris.len() {
            if tris[i].iter().any(|v| tris[j].contains(v)) {
                continue;
            }
            let a = tris[i].map(|v| p[v as usize]);
            let b = tris[j].map(|v| p[v as usize]);
            assert!(
                !triangles_intersect(a, b),
                "front triangles {:?} and {:?} cross",
                tris[i],
                tris[j]
            );
        }
    }
}

#[test]
fn spheres_almost_touching_keep_first_height() {
    let gap = 0.02;
    let s = two_spheres(gap);
    let params = LayerParams::all_faces(&s, LayerSpec::geometric(8, 0.004, 1.2));
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    front_is_embedded(&layers, |q| (q.x - 1.0 - gap / 2.0).abs() < 0.2);
    for r in &layers.report {
        println!("{r}");
        assert_eq!(r.faces_extruded, r.faces_requested);
        assert!(r.cut_by_proximity > 0, "{r}");
        assert!(r.faces_short_of_layers > 0 && r.layers_min < 8, "{r}");
        assert!(r.thickness_min <= 0.45 * gap + 1e-12, "{r}");
        // Kept first height wherever a layer fits.
        assert!((r.first_height_max / 0.004 - 1.0).abs() < 0.01, "{r}");
    }
    // The fronts of the two spheres stay apart.
    let p = &layers.cells.points;
    let xa = layers
        .front
        .iter()
        .flatten()
        .map(|&v| p[v as usize])
        .filter(|q| q.x < 1.0 + gap / 2.0)
        .map(|q| q.x)
        .fold(f64::MIN, f64::max);
    let xb = layers
        .front
        .iter()
        .flatten()
        .map(|&v| p[v as usize])
        .filter(|q| q.x > 1.0 + gap / 2.0)
        .map(|q| q.x)
        .fold(f64::MAX, f64::min);
    assert!(xa < xb, "{xa} {xb}");
}

#[test]
fn spheres_almost_touching_scale_all() {
    let gap = 0.02;
    let s = two_spheres(gap);
    let mut spec = LayerSpec::geometric(8, 0.004, 1.2);
    spec.shortfall = Shortfall::ScaleAll;
    let layers = grow(&s, &LayerParams::all_faces(&s, spec)).expect("layers");
    check_layers(&layers, NO_PATCH);
    front_is_embedded(&layers, |q| (q.x - 1.0 - gap / 2.0).abs() < 0.2);
    for r in &layers.report {
        println!("{r}");
        assert_eq!(r.layers_min, 8, "{r}");
        assert!(r.first_height_min < 0.004 * 0.5, "{r}");
        assert!(r.cut_by_proximity > 0);
    }
}

#[test]
fn notched_block_has_valid_layers_and_reports_the_notch() {
    // 6 x 2 x 3 voxels of 0.1 with a one-voxel slot at x = 3 from z = 1 up.
    let s = voxels([6, 2, 3], 0.1, 2, |i, _, k| !(i == 3 && k >= 1));
    let params = LayerParams::all_faces(&s, LayerSpec::geometric(8, 0.004, 1.2));
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    front_is_embedded(&layers, |q| (q.x - 0.35).abs() < 0.15);
    let r = &layers.report[0];
    println!("{r}");
    assert_eq!(r.faces_extruded, r.faces_requested);
    assert!(r.cut_by_proximity > 0, "{r}");
    assert!(r.layers_min < 8);
    // Away from the slot the block keeps every layer: the outer faces
    // (x = 0 side) have their full thickness.
    let cells = &layers.cells;
    let want: f64 = (0..8).map(|k| 0.004 * 1.2f64.powi(k)).sum();
    let x0_front = layers
        .front
        .iter()
        .filter(|t| t.iter().all(|&v| cells.points[v as usize].x < -0.5 * want))
        .count();
    assert!(x0_front > 0);
    for t in &layers.front {
        let q = t.map(|v| cells.points[v as usize]);
        if q.iter()
            .all(|p| p.x < 0.0 && p.y > 0.02 && p.y < 0.18 && p.z > 0.02 && p.z < 0.28)
        {
            assert!(q.iter().all(|p| (p.x + want).abs() < 1e-3 * want), "{q:?}");
        }
    }
}
