//! Regions of non-manifold and open surfaces: an internal wall splitting a
//! box (T-junction edges shared by three triangles), baffles floating in a
//! box or attached to its walls, an open box, two cells sharing an edge.

use glam::DVec3;
use hexdom::surface::regions::{find_regions, locate, Side};
use hexdom::surface::shapes::box_surface;
use hexdom::surface::Surface;
use rustc_hash::FxHashMap;

/// Adds a structured grid of `n × n` quads on the plane `axis = level`
/// over `[lo, hi]` in the two other axes, reusing surface vertices with
/// exactly the same coordinates (so that it shares edges with the box).
fn add_plate(
    s: &mut Surface,
    axis: usize,
    level: f64,
    lo: [f64; 2],
    hi: [f64; 2],
    n: usize,
) -> std::ops::Range<usize> {
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let mut index: FxHashMap<[u64; 3], u32> = s
        .points
        .iter()
        .enumerate()
        .map(|(i, &p)| (key(p), i as u32))
        .collect();
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut vid = |i: usize, j: usize| -> u32 {
        let mut p = DVec3::ZERO;
        p[axis] = level;
        p[u] = lo[0] + (hi[0] - lo[0]) * (i as f64 / n as f64);
        p[v] = lo[1] + (hi[1] - lo[1]) * (j as f64 / n as f64);
        *index.entry(key(p)).or_insert_with(|| {
            s.points.push(p);
            (s.points.len() - 1) as u32
        })
    };
    let first = s.triangles.len();
    let mut tris = vec![];
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    s.patch.extend(std::iter::repeat_n(0, tris.len()));
    s.triangles.extend(tris);
    first..s.triangles.len()
}

#[test]
fn internal_wall_splits_a_box_in_two() {
    let mut s = box_surface(DVec3::ZERO, DVec3::new(2.0, 1.0, 1.0), 0.25, "box").unwrap();
    let n_box = s.triangles.len();
    let n_points = s.points.len();
    let wall = add_plate(&mut s, 0, 1.0, [0.0, 0.0], [1.0, 1.0], 4);
    // The wall's border vertices are the box's: only its 3 × 3 inner ones are new.
    assert_eq!(s.points.len(), n_points + 9);
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 3);
    let bounded: Vec<usize> = set.bounded().collect();
    assert_eq!(bounded.len(), 2);
    for &r in &bounded {
        assert!(
            (set.regions[r].volume - 1.0).abs() < 1e-12,
            "{}",
            set.regions[r].volume
        );
        assert!(set.regions[r].baffle_triangles.is_empty());
    }
    // The wall's normal is +x: its front is the right half.
    let left = locate(&set, &s, DVec3::new(0.3, 0.4, 0.6))
        .unwrap()
        .unwrap();
    let right = locate(&set, &s, DVec3::new(1.7, 0.4, 0.6))
        .unwrap()
        .unwrap();
    assert_ne!(left, right);
    for t in wall {
        assert_eq!(set.region_of(t as u32, Side::Front), right);
        assert_eq!(set.region_of(t as u32, Side::Back), left);
    }
    for t in 0..n_box as u32 {
        assert_eq!(set.region_of(t, Side::Front), set.outside());
    }
    assert_eq!(locate(&set, &s, DVec3::new(1.0, 0.5, 0.5)).unwrap(), None);
    assert_eq!(
        locate(&set, &s, DVec3::new(3.0, 0.5, 0.5)).unwrap(),
        Some(set.outside())
    );
}

#[test]
fn floating_plate_is_a_baffle() {
    let mut s = box_surface(DVec3::ZERO, DVec3::ONE, 0.25, "box").unwrap();
    let plate = add_plate(&mut s, 2, 0.5, [0.3, 0.3], [0.7, 0.7], 3);
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 2);
    let inside = set.bounded().next().unwrap();
    let r = &set.regions[inside];
    assert_eq!(
        r.baffle_triangles,
        plate.map(|t| t as u32).collect::<Vec<_>>()
    );
    assert!((r.volume - 1.0).abs() < 1e-12);
    // The plate is its own boundary shell, a hole in the box's region.
    assert_eq!(r.shells.len(), 2);
    assert_eq!(r.shells.iter().filter(|&&i| set.shells[i].outer).count(), 1);
    assert_eq!(
        locate(&set, &s, DVec3::new(0.5, 0.5, 0.6)).unwrap(),
        Some(inside)
    );
    assert_eq!(
        locate(&set, &s, DVec3::new(0.5, 0.5, 0.4)).unwrap(),
        Some(inside)
    );
    assert_eq!(locate(&set, &s, DVec3::new(0.5, 0.5, 0.5)).unwrap(), None);
}

#[test]
fn plate_attached_on_two_sides_is_a_baffle() {
    // Spans [0, 0.5]² at z = 0.5, meeting the walls x = 0 and y = 0 along
    // box grid lines: non-manifold junction edges and free edges.
    let mut s = box_surface(DVec3::ZERO, DVec3::ONE, 0.25, "box").unwrap();
    let n_points = s.points.len();
    let plate = add_plate(&mut s, 2, 0.5, [0.0, 0.0], [0.5, 0.5], 2);
    assert_eq!(s.points.len(), n_points + 4);
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 2);
    let inside = set.bounded().next().unwrap();
    let r = &set.regions[inside];
    assert_eq!(
        r.baffle_triangles,
        plate.map(|t| t as u32).collect::<Vec<_>>()
    );
    assert_eq!(r.shells.len(), 1);
    assert!((r.volume - 1.0).abs() < 1e-12);
}

#[test]
fn plate_across_the_whole_box_splits_it() {
    let mut s = box_surface(DVec3::ZERO, DVec3::ONE, 0.25, "box").unwrap();
    add_plate(&mut s, 1, 0.25, [0.0, 0.0], [1.0, 1.0], 4);
    let set = find_regions(&s).unwrap();
    let vols: Vec<f64> = set.bounded().map(|r| set.regions[r].volume).collect();
    assert_eq!(vols.len(), 2);
    assert!(vols.iter().any(|v| (v - 0.25).abs() < 1e-12));
    assert!(vols.iter().any(|v| (v - 0.75).abs() < 1e-12));
}

#[test]
fn open_box_has_no_bounded_region() {
    let full = box_surface(DVec3::ZERO, DVec3::ONE, 0.5, "box").unwrap();
    let mut s = full.clone();
    // Drop the x = 1 face.
    s.triangles = full
        .triangles
        .iter()
        .enumerate()
        .filter(|&(t, _)| full.corners(t).iter().any(|p| p.x < 1.0))
        .map(|(_, t)| *t)
        .collect();
    s.patch = vec![0; s.triangles.len()];
    assert_eq!(s.triangles.len(), full.triangles.len() - 8);
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 1);
    assert_eq!(set.regions[0].baffle_triangles.len(), s.triangles.len());
    assert_eq!(locate(&set, &s, DVec3::splat(0.5)).unwrap(), Some(0));
}

#[test]
fn cubes_sharing_an_edge_are_two_regions() {
    let a = box_surface(DVec3::ZERO, DVec3::ONE, 0.5, "a").unwrap();
    let b = box_surface(DVec3::ONE, DVec3::splat(2.0), 0.5, "b").unwrap();
    // Shift b so that it shares the edge x = 1, y = 1 (z ∈ [0, 1]) with a.
    let mut b = b;
    for p in &mut b.points {
        p.z -= 1.0;
    }
    let mut s = a.clone();
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let mut index: FxHashMap<[u64; 3], u32> = s
        .points
        .iter()
        .enumerate()
        .map(|(i, &p)| (key(p), i as u32))
        .collect();
    let map: Vec<u32> = b
        .points
        .iter()
        .map(|&p| {
            *index.entry(key(p)).or_insert_with(|| {
                s.points.push(p);
                (s.points.len() - 1) as u32
            })
        })
        .collect();
    assert_eq!(s.points.len(), a.points.len() + b.points.len() - 3);
    s.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| map[v as usize])));
    s.patch = vec![0; s.triangles.len()];
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 3);
    for r in set.bounded() {
        assert!((set.regions[r].volume - 1.0).abs() < 1e-12);
    }
    // The outside is one connected shell around both cubes.
    assert_eq!(set.regions[set.outside()].shells.len(), 1);
    let ra = locate(&set, &s, DVec3::splat(0.5)).unwrap().unwrap();
    let rb = locate(&set, &s, DVec3::new(1.5, 1.5, 0.5))
        .unwrap()
        .unwrap();
    assert!(ra != rb && ra != set.outside() && rb != set.outside());
}

#[test]
fn three_walls_split_a_box_into_octants() {
    // Walls x = ½, y = ½, z = ½ across the unit box: edges where two walls
    // cross carry four triangles, edges where a wall meets the box three.
    let mut s = box_surface(DVec3::ZERO, DVec3::ONE, 0.25, "box").unwrap();
    for axis in 0..3 {
        add_plate(&mut s, axis, 0.5, [0.0, 0.0], [1.0, 1.0], 4);
    }
    let set = find_regions(&s).unwrap();
    assert_eq!(set.regions.len(), 9);
    let mut seen = vec![];
    for r in set.bounded() {
        assert!((set.regions[r].volume - 0.125).abs() < 1e-12);
        assert!(set.regions[r].baffle_triangles.is_empty());
    }
    for corner in 0..8 {
        let p = DVec3::new(
            if corner & 1 == 0 { 0.3 } else { 0.7 },
            if corner & 2 == 0 { 0.2 } else { 0.6 },
            if corner & 4 == 0 { 0.45 } else { 0.9 },
        );
        let r = locate(&set, &s, p).unwrap().unwrap();
        assert!(set.regions[r].bounded);
        assert!(!seen.contains(&r));
        seen.push(r);
    }
    assert_eq!(locate(&set, &s, DVec3::splat(0.5)).unwrap(), None);
}

mod soups {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// Arbitrary triangle soups over a few lattice points (open,
        /// non-manifold, self-intersecting, degenerate, duplicated): the
        /// region finder answers or errors, never panics, and when it
        /// answers every side has exactly one region.
        #[test]
        fn soups_never_panic(
            tris in prop::collection::vec(prop::array::uniform3(0u32..10), 1..24),
            probes in prop::collection::vec(prop::array::uniform3(-2i32..4), 8),
        ) {
            // Cube corners (coplanar fours, shared faces) and points on the
            // moment curve (no three collinear with each other).
            let points: Vec<DVec3> = (0..10)
                .map(|i| {
                    if i < 8 {
                        DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * 2.0
                    } else {
                        let t = (i - 7) as f64 * 0.35 + 0.05;
                        DVec3::new(t, t * t, t * t * t)
                    }
                })
                .collect();
            // Drop triangles with a repeated corner and repeats of a corner
            // set: those are refused up front (tested elsewhere), and the
            // point here is to reach the angular sort and the nesting.
            let mut seen = std::collections::HashSet::new();
            let tris: Vec<[u32; 3]> = tris
                .into_iter()
                .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
                .filter(|t| {
                    let mut k = *t;
                    k.sort();
                    seen.insert(k)
                })
                .collect();
            let s = Surface {
                points,
                patch: vec![0; tris.len()],
                triangles: tris,
                patch_names: vec!["soup".into()],
            };
            if let Ok(set) = find_regions(&s) {
                prop_assert_eq!(set.side_region.len(), 2 * s.triangles.len());
                let total: usize = set.regions.iter().map(|r| r.sides.len()).sum();
                prop_assert_eq!(total, 2 * s.triangles.len());
                for q in probes {
                    let p = DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) * 0.5;
                    let _ = locate(&set, &s, p);
                }
            }
        }
    }
}
