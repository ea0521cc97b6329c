//! Stair steps in the front where two taller faces round one vertex are
//! separated by shorter faces on both sides: the taller runs would touch
//! only along the vertex's column, four step quads sharing each of its
//! segments. The front must stay a manifold, closed, oriented surface.

mod layers_common;

use hexdom::layers::{grow, LayerParams, LayerSpec};
use hexdom::mesh::cells::NO_PATCH;
use layers_common::*;
use rustc_hash::FxHashMap;

/// Every front edge is used by exactly two triangles, once each way.
fn assert_front_manifold(front: &[[u32; 3]]) {
    let mut uses: FxHashMap<(u32, u32), (u32, u32)> = FxHashMap::default();
    for t in front {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let u = uses.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                u.0 += 1;
            } else {
                u.1 += 1;
            }
        }
    }
    let bad: Vec<_> = uses.iter().filter(|(_, &u)| u != (1, 1)).collect();
    assert!(
        bad.is_empty(),
        "front edges not used once each way: {bad:?}"
    );
}

#[test]
fn opposite_taller_faces_round_a_vertex_keep_the_front_manifold() {
    let mut s = cube(8, 1.0);
    // The +z face's interior vertex with the most triangles round it.
    let ring_of = |v: u32| -> Vec<usize> {
        (0..s.triangles.len())
            .filter(|&t| s.triangles[t].contains(&v))
            .collect()
    };
    let v = (0..s.points.len() as u32)
        .filter(|&v| {
            let p = s.points[v as usize];
            p.z == 1.0 && p.x.abs() < 0.9 && p.y.abs() < 0.9
        })
        .max_by_key(|&v| ring_of(v).len())
        .unwrap();
    let ring = ring_of(v);
    assert_eq!(ring.len(), 8);
    // Two ring triangles opposite across `v`: three shorter triangles
    // between them on either side.
    let centre = |t: usize| {
        s.triangles[t]
            .iter()
            .map(|&q| s.points[q as usize])
            .sum::<glam::DVec3>()
    };
    let a = ring[0];
    let b = *ring
        .iter()
        .max_by(|&&x, &&y| {
            let (dx, dy) = (centre(x) - centre(a), centre(y) - centre(a));
            dx.length().total_cmp(&dy.length())
        })
        .unwrap();
    s.patch[a] = 1;
    s.patch[b] = 1;
    s.patch_names.push("tall".into());
    let mut params = LayerParams::all_faces(&s, LayerSpec::geometric(3, 0.01, 1.2));
    params.specs = vec![
        Some(LayerSpec::geometric(3, 0.01, 1.2)),
        Some(LayerSpec::geometric(5, 0.01, 1.2)),
    ];
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    assert_front_closed(&layers);
    assert_front_manifold(&layers.front);
    assert_volume_conserved(&layers, &s);
    for r in &layers.report {
        println!("{r}");
        assert_eq!(r.faces_extruded, r.faces_requested);
    }
    // The lower patch keeps all its layers; the taller one keeps them on
    // at least one of its two faces (only one run can stand on `v`).
    let low = layers.report.iter().find(|r| r.patch == 0).unwrap();
    assert_eq!(low.layers_min, 3, "{low}");
    let tall = layers.report.iter().find(|r| r.patch == 1).unwrap();
    assert!(tall.layers_mean > 3.0, "{tall}");
}
