//! Property tests of the surface readers and repair: exact ascii round
//! trips of arbitrary f64 coordinates, the merge against its definition,
//! ear clipping of random star-shaped polygons, and no panic on any bytes.

use glam::DVec3;
use hexdom::surface::read::{read_surface_bytes, read_surface_bytes_with, ReadOptions};
use hexdom::surface::repair::merge_vertices;
use hexdom::surface::Surface;
use proptest::prelude::*;

fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e3f64..1e3,
        (-1e-3f64..1e-3),
        any::<i32>().prop_map(|i| i as f64 * 0.1),
    ]
}

fn point() -> impl Strategy<Value = DVec3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ascii_stl_round_trip_is_exact(tris in prop::collection::vec((point(), point(), point()), 1..20)) {
        let mut s = Surface { patch_names: vec!["a".into(), "b".into()], ..Default::default() };
        for (k, (a, b, c)) in tris.iter().enumerate() {
            let base = s.points.len() as u32;
            s.points.extend([*a, *b, *c]);
            s.triangles.push([base, base + 1, base + 2]);
            s.patch.push((k % 2) as u32);
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.stl");
        hexdom::surface::read::write_stl_ascii(&s, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        // Merge nothing, drop nothing: the file must give back the same corners.
        let opts = ReadOptions { merge_tolerance: 0.0 };
        match read_surface_bytes_with(&bytes, "r.stl", &opts) {
            Ok((r, rep)) => {
                let mut want: Vec<[DVec3; 3]> = Vec::new();
                // The writer groups by patch: patch 0's triangles first.
                for p in 0..2u32 {
                    for t in 0..s.triangles.len() {
                        if s.patch[t] == p { want.push(s.corners(t)); }
                    }
                }
                let dropped = rep.degenerate_dropped();
                let got: Vec<[DVec3; 3]> = (0..r.triangles.len()).map(|t| r.corners(t)).collect();
                if dropped == 0 {
                    prop_assert_eq!(got, want);
                } else {
                    prop_assert_eq!(got.len() + dropped, want.len());
                }
            }
            Err(e) => {
                // Only an all-degenerate input may fail.
                prop_assert!(matches!(e, hexdom::surface::error::SurfaceError::NoTriangles { .. }), "{}", e);
            }
        }
    }

    #[test]
    fn merge_matches_its_definition(
        base in prop::collection::vec(point(), 1..40),
        jitter in prop::collection::vec((0usize..40, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 0..40),
        rel in prop_oneof![Just(0.0), Just(1e-9), Just(1e-4)],
    ) {
        let mut pts = base.clone();
        let diag0 = hexdom::geom::Aabb::from_points(&base).diagonal();
        for &(i, dx, dy, dz) in &jitter {
            let p = base[i % base.len()];
            pts.push(p + DVec3::new(dx, dy, dz) * diag0 * 3e-10);
        }
        let n = pts.len() as u32;
        let mut s = Surface { points: pts.clone(), triangles: vec![[0, n / 2, n - 1]], ..Default::default() };
        let tol = rel * hexdom::geom::Aabb::from_points(&pts).diagonal();
        let merged = merge_vertices(&mut s, rel);
        prop_assert_eq!(merged + s.points.len(), pts.len());
        // Kept points are pairwise farther apart than the tolerance
        // (or distinct, for exact merging), and each input point is within
        // the tolerance of a kept one.
        for i in 0..s.points.len() {
            for j in i + 1..s.points.len() {
                let d = s.points[i].distance(s.points[j]);
                if tol > 0.0 { prop_assert!(d > tol); } else { prop_assert!(s.points[i] != s.points[j]); }
            }
        }
        for p in &pts {
            let best = s.points.iter().map(|q| q.distance(*p)).fold(f64::INFINITY, f64::min);
            prop_assert!(best <= tol);
        }
    }

    #[test]
    fn star_polygons_triangulate_to_their_area(radii in prop::collection::vec(0.2f64..2.0, 3..24), tilt in -1.0f64..1.0) {
        // A star-shaped polygon (possibly concave) around the origin, in
        // a tilted plane, written as one OBJ face.
        let n = radii.len();
        let (u, v) = (DVec3::new(1.0, 0.0, tilt), DVec3::new(0.0, 1.0, 0.3 * tilt));
        let mut text = String::new();
        let mut area2d = 0.0;
        let ring: Vec<(f64, f64)> = radii.iter().enumerate().map(|(k, r)| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            (r * a.cos(), r * a.sin())
        }).collect();
        for k in 0..n {
            let (x, y) = ring[k];
            let (x1, y1) = ring[(k + 1) % n];
            area2d += 0.5 * (x * y1 - x1 * y);
            let p = u * x + v * y;
            text += &format!("v {} {} {}\n", p.x, p.y, p.z);
        }
        text += "f";
        for k in 1..=n { text += &format!(" {k}"); }
        text += "\n";
        let (s, rep) = read_surface_bytes(text.as_bytes(), "star.obj").unwrap();
        prop_assert_eq!(rep.triangles_read, n - 2);
        let want = u.cross(v) * area2d;
        let mut sum = DVec3::ZERO;
        for t in 0..s.triangles.len() {
            let [a, b, c] = s.corners(t);
            let av = 0.5 * (b - a).cross(c - a);
            // No triangle is folded against the polygon's orientation.
            prop_assert!(av.dot(want) >= 0.0);
            sum += av;
        }
        prop_assert!((sum - want).length() <= 1e-9 * want.length());
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400), head in 0usize..3) {
        let mut data = match head {
            0 => b"solid x\n facet normal 0 0 1\n outer loop\n vertex ".to_vec(),
            1 => b"v 0 0 0\nv 1 0 0\nf 1 2 ".to_vec(),
            _ => Vec::new(),
        };
        data.extend_from_slice(&bytes);
        let _ = read_surface_bytes(&data, "x.stl");
        let _ = read_surface_bytes(&data, "x.obj");
        let _ = read_surface_bytes(&data, "x.stl.gz");
    }
}
