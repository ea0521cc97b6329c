//! Surface file input and output: STL ascii (several solids) and binary
//! round trips, OBJ groups, gzip, repair counts, bad files giving clear
//! errors, and the shipped test geometry.

use glam::DVec3;
use hexdom::surface::error::{Location, SurfaceError};
use hexdom::surface::read::{
    read_surface, read_surface_bytes, write_stl_ascii, write_stl_binary, Format,
};
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;
use std::io::Write;
use std::path::Path;

/// Unit-cube corners `i = x + 2y + 4z`, scaled and shifted.
fn cube_points(scale: f64, shift: DVec3) -> Vec<DVec3> {
    (0..8)
        .map(|i| {
            DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * scale + shift
        })
        .collect()
}

/// The cube's twelve outward counter-clockwise triangles, two per face in
/// the order bottom, top, front (y=0), back, left (x=0), right.
const CUBE: [[u32; 3]; 12] = [
    [0, 2, 3],
    [0, 3, 1],
    [4, 5, 7],
    [4, 7, 6],
    [0, 1, 5],
    [0, 5, 4],
    [2, 6, 7],
    [2, 7, 3],
    [0, 4, 6],
    [0, 6, 2],
    [1, 3, 7],
    [1, 7, 5],
];

/// Ascii STL text with one solid per (name, triangles) block.
fn stl_text(points: &[DVec3], blocks: &[(&str, Vec<[u32; 3]>)]) -> String {
    let mut s = String::new();
    for (name, tris) in blocks {
        s += &format!("solid {name}\n");
        for t in tris {
            s += "  facet normal 0 0 0\n    outer loop\n";
            for &v in t {
                let p = points[v as usize];
                s += &format!("      vertex {} {} {}\n", p.x, p.y, p.z);
            }
            s += "    endloop\n  endfacet\n";
        }
        s += &format!("endsolid {name}\n");
    }
    s
}

fn cube_blocks() -> Vec<(&'static str, Vec<[u32; 3]>)> {
    vec![
        ("floor", CUBE[0..2].to_vec()),
        ("lid", CUBE[2..4].to_vec()),
        ("sides", CUBE[4..12].to_vec()),
    ]
}

fn patch_triangle_counts(s: &Surface) -> Vec<usize> {
    let mut c = vec![0; s.patch_names.len()];
    for &p in &s.patch {
        c[p as usize] += 1;
    }
    c
}

#[test]
fn multi_solid_ascii_stl_reads_patches_and_round_trips_exactly() {
    // Coordinates that are not short decimals, to test f64 exactness.
    let pts = cube_points(1.0 / 3.0, DVec3::new(0.1, -2.7, 1e5));
    let text = stl_text(&pts, &cube_blocks());
    let (s, rep) = read_surface_bytes(text.as_bytes(), "cube.stl").unwrap();
    assert_eq!(rep.format, Format::StlAscii);
    assert_eq!(rep.triangles_read, 12);
    assert_eq!(rep.vertices_read, 36);
    assert_eq!(rep.vertices_merged(), 36 - 8);
    assert_eq!(rep.patches, 3);
    assert_eq!(s.patch_names, vec!["floor", "lid", "sides"]);
    assert_eq!(patch_triangle_counts(&s), vec![2, 2, 8]);
    assert_eq!(s.points.len(), 8);
    for p in &s.points {
        assert!(pts.contains(p), "{p} is not a cube corner");
    }
    let topo = Topology::build(&s);
    assert!(topo.is_closed_manifold());
    let v = topo.shells[0].volume;
    assert!((v - 1.0 / 27.0).abs() < 1e-12, "{v}");

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("again.stl");
    write_stl_ascii(&s, &path).unwrap();
    let (s2, rep2) = read_surface(&path).unwrap();
    assert_eq!(rep2.format, Format::StlAscii);
    assert_eq!(s2.points, s.points);
    assert_eq!(s2.triangles, s.triangles);
    assert_eq!(s2.patch, s.patch);
    assert_eq!(s2.patch_names, s.patch_names);
}

#[test]
fn repeated_solid_names_join_one_patch() {
    let pts = cube_points(1.0, DVec3::ZERO);
    let blocks = vec![
        ("walls", CUBE[0..4].to_vec()),
        ("other", CUBE[4..6].to_vec()),
        ("walls", CUBE[6..12].to_vec()),
    ];
    let (s, _) = read_surface_bytes(stl_text(&pts, &blocks).as_bytes(), "c.stl").unwrap();
    assert_eq!(s.patch_names, vec!["walls", "other"]);
    assert_eq!(patch_triangle_counts(&s), vec![10, 2]);
}

#[test]
fn binary_stl_round_trip_keeps_f32_values_exactly() {
    let pts = cube_points(0.1, DVec3::new(1.0 / 7.0, 2.0, -3.3));
    let s = Surface {
        points: pts.clone(),
        triangles: CUBE.to_vec(),
        patch: vec![0; 12],
        patch_names: vec!["box".into()],
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("box.stl");
    write_stl_binary(&s, &path).unwrap();
    let len = std::fs::metadata(&path).unwrap().len();
    assert_eq!(len, 84 + 50 * 12);
    let (b, rep) = read_surface(&path).unwrap();
    assert_eq!(rep.format, Format::StlBinary);
    assert_eq!(rep.triangles_read, 12);
    assert_eq!(b.points.len(), 8);
    assert_eq!(b.triangles.len(), 12);
    assert_eq!(b.patch_names, vec!["box"]);
    // Every corner comes back as exactly its f32 rounding.
    for t in 0..12 {
        let want = s.corners(t).map(|p| p.as_vec3().as_dvec3());
        assert_eq!(b.corners(t), want);
    }
    // Writing the f32 values again and reading gives identical data.
    let path2 = dir.path().join("box2.stl");
    write_stl_binary(&b, &path2).unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(&path2).unwrap()
    );
}

const CUBE_OBJ: &str = "\
# a unit cube with three groups, quads, a w coordinate and colours
mtllib none.mtl
o cube_object
v 0 0 0
v 1 0 0 1.0
v 0 1 0 0.2 0.3 0.4
v 1 1 0
v 0 0 1
v 1 0 1
v 0 1 1
v 1 1 1
vn 0 0 1
g bottom
usemtl steel
f 1//1 3//1 4//1 2//1
g top
f -4/1/1 -3/1/1 -1/1/1 -2/1/1
g sides
s 1
f 1 2 6 5
f 3 7 8 4
f 1 5 7 3
f 2 4 8 6
";

#[test]
fn obj_groups_become_patches_and_polygons_are_triangulated() {
    let (s, rep) = read_surface_bytes(CUBE_OBJ.as_bytes(), "cube.obj").unwrap();
    assert_eq!(rep.format, Format::Obj);
    assert_eq!(s.patch_names, vec!["bottom", "top", "sides"]);
    assert_eq!(patch_triangle_counts(&s), vec![2, 2, 8]);
    assert_eq!(s.points.len(), 8);
    let topo = Topology::build(&s);
    assert!(topo.is_closed_manifold());
    assert_eq!(topo.shells.len(), 1);
    assert!((topo.shells[0].volume - 1.0).abs() < 1e-14);
}

#[test]
fn obj_concave_face_is_ear_clipped() {
    // An L-shaped prism: top and bottom are concave hexagons. A fan from
    // the first vertex would cover the notch and break closedness.
    let mut text = String::new();
    let l = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)];
    for z in [0, 1] {
        // Start the ring at the reflex corner's neighbour so a fan fails.
        for k in 0..6 {
            let (x, y) = l[(k + 2) % 6];
            text += &format!("v {x} {y} {z}\n");
        }
    }
    text += "f 6 5 4 3 2 1\nf 7 8 9 10 11 12\n";
    for k in 0..6 {
        let (a, b) = (k + 1, (k + 1) % 6 + 1);
        text += &format!("f {a} {b} {} {}\n", b + 6, a + 6);
    }
    let (s, _) = read_surface_bytes(text.as_bytes(), "l.obj").unwrap();
    let topo = Topology::build(&s);
    assert!(topo.is_closed_manifold(), "{:?}", topo.open_edges);
    assert!((topo.shells[0].volume - 3.0).abs() < 1e-14);
    let pairs = hexdom::surface::intersections::self_intersections(&s);
    assert!(pairs.is_empty(), "{pairs:?}");
}

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

#[test]
fn gzip_is_read_by_extension_and_by_magic_bytes() {
    let pts = cube_points(2.0, DVec3::ONE);
    let text = stl_text(&pts, &cube_blocks());
    let gz = gzip(text.as_bytes());
    let (a, ra) = read_surface_bytes(&gz, "cube.stl.gz").unwrap();
    let (b, rb) = read_surface_bytes(&gz, "cube.stl").unwrap();
    let (c, _) = read_surface_bytes(text.as_bytes(), "cube.stl").unwrap();
    assert!(ra.gzipped && rb.gzipped);
    assert_eq!(a.points, c.points);
    assert_eq!(b.triangles, c.triangles);
    assert_eq!(a.patch_names, c.patch_names);
    let (o, ro) = read_surface_bytes(&gzip(CUBE_OBJ.as_bytes()), "cube.obj.gz").unwrap();
    assert!(ro.gzipped);
    assert_eq!(o.triangles.len(), 12);
    // Written gzipped by extension, read back from disk.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.stl.gz");
    write_stl_ascii(&a, &path).unwrap();
    let raw = std::fs::read(&path).unwrap();
    assert_eq!(&raw[..2], &[0x1f, 0x8b]);
    let (d, _) = read_surface(&path).unwrap();
    assert_eq!(d.points, a.points);
}

#[test]
fn near_coincident_vertices_merge_and_degenerates_drop() {
    let pts = cube_points(1.0, DVec3::ZERO);
    let text = {
        let mut t = stl_text(&pts, &cube_blocks());
        // A sliver of zero area (collinear corners) and one whose corners
        // merge into a repeated vertex.
        t += "solid junk\n facet normal 0 0 0\n outer loop\n vertex 0 0 0\n vertex 0.5 0 0\n vertex 1 0 0\n endloop\n endfacet\n";
        t += " facet normal 0 0 0\n outer loop\n vertex 0 0 0\n vertex 1e-13 0 0\n vertex 1 1 1\n endloop\n endfacet\nendsolid junk\n";
        t
    };
    let (s, rep) = read_surface_bytes(text.as_bytes(), "c.stl").unwrap();
    assert_eq!(rep.repair.collinear_dropped, 1);
    assert_eq!(rep.repair.repeated_vertex_dropped, 1);
    assert_eq!(rep.degenerate_dropped(), 2);
    // The sliver's midpoint (0.5, 0, 0) is then unused.
    assert_eq!(rep.repair.unused_vertices_removed, 1);
    assert_eq!(s.points.len(), 8);
    assert_eq!(s.triangles.len(), 12);
    assert!(Topology::build(&s).is_closed_manifold());
}

fn err_of(bytes: &[u8], name: &str) -> SurfaceError {
    match read_surface_bytes(bytes, name) {
        Ok(_) => panic!("{name} should not read"),
        Err(e) => e,
    }
}

#[test]
fn truncated_binary_stl_names_the_incomplete_triangle() {
    let s = Surface {
        points: cube_points(1.0, DVec3::ZERO),
        triangles: CUBE.to_vec(),
        patch: vec![0; 12],
        patch_names: vec!["b".into()],
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.stl");
    write_stl_binary(&s, &path).unwrap();
    let full = std::fs::read(&path).unwrap();
    let cut = &full[..full.len() - 30];
    let e = err_of(cut, "t.stl");
    match &e {
        SurfaceError::TruncatedBinary {
            declared,
            expected,
            actual,
            at,
            ..
        } => {
            assert_eq!(*declared, 12);
            assert_eq!(*expected, 684);
            assert_eq!(*actual, 654);
            assert_eq!(
                *at,
                Location::Triangle {
                    index: 11,
                    offset: 84 + 50 * 11
                }
            );
        }
        other => panic!("wrong error {other}"),
    }
    let msg = e.to_string();
    assert!(msg.starts_with("t.stl: truncated binary STL"), "{msg}");
    // Too short to hold even the header.
    assert!(matches!(
        err_of(&full[..40], "t.stl"),
        SurfaceError::NotStl { actual: 40, .. }
    ));
}

#[test]
fn nan_coordinates_are_errors_with_their_place() {
    let pts = cube_points(1.0, DVec3::ZERO);
    let text = stl_text(&pts, &cube_blocks());
    // Line 4 is the first vertex line of the first facet.
    let bad = text.replacen("vertex 0 0 0", "vertex 0 NaN 0", 1);
    let e = err_of(bad.as_bytes(), "n.stl");
    assert!(
        matches!(
            e,
            SurfaceError::NonFinite {
                at: Location::Line(4),
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("n.stl: line 4"), "{e}");
    let bad = text.replacen("vertex 0 0 0", "vertex 0 0 inf", 1);
    assert!(matches!(
        err_of(bad.as_bytes(), "n.stl"),
        SurfaceError::NonFinite { .. }
    ));
    // Binary: a NaN in triangle 3.
    let s = Surface {
        points: pts.clone(),
        triangles: CUBE.to_vec(),
        patch: vec![0; 12],
        patch_names: vec!["b".into()],
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("n.stl");
    write_stl_binary(&s, &path).unwrap();
    let mut data = std::fs::read(&path).unwrap();
    let o = 84 + 50 * 3 + 12 + 4;
    data[o..o + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = err_of(&data, "n.stl");
    assert!(
        matches!(
            e,
            SurfaceError::NonFinite {
                at: Location::Triangle {
                    index: 3,
                    offset: 234
                },
                ..
            }
        ),
        "{e}"
    );
    // OBJ.
    let bad = CUBE_OBJ.replace("v 1 1 1", "v 1 nan 1");
    let e = err_of(bad.as_bytes(), "n.obj");
    assert!(e.to_string().contains("n.obj: line 11"), "{e}");
}

#[test]
fn empty_unknown_and_malformed_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.stl");
    std::fs::write(&path, b"").unwrap();
    let e = read_surface(&path).unwrap_err();
    assert!(matches!(e, SurfaceError::Empty { .. }));
    assert!(e.to_string().contains("empty.stl"), "{e}");
    assert!(matches!(
        err_of(b" \n\n", "e.obj"),
        SurfaceError::Empty { .. }
    ));
    assert!(matches!(
        err_of(b"solid x\nendsolid x\n", "e.stl"),
        SurfaceError::NoTriangles { .. }
    ));
    let e = err_of(b"ply\n", "mesh.ply");
    assert!(matches!(e, SurfaceError::UnknownFormat { ref ext, .. } if ext == "ply"));
    let e = read_surface(&dir.path().join("missing.stl")).unwrap_err();
    assert!(matches!(e, SurfaceError::Io { .. }), "{e}");
    let e = err_of(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "i.obj");
    assert!(
        matches!(
            e,
            SurfaceError::IndexOutOfRange {
                line: 4,
                index: -4,
                count: 3,
                ..
            }
        ),
        "{e}"
    );
    let e = err_of(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "i.obj");
    assert!(
        matches!(e, SurfaceError::IndexOutOfRange { index: 0, .. }),
        "{e}"
    );
    let e = err_of(
        b"solid s\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n",
        "cut.stl",
    );
    assert!(e.to_string().contains("cut.stl"), "{e}");
    let e = err_of(b"solid s\n facet normal 0 0 1\n  outer lop\n", "typo.stl");
    assert!(e.to_string().contains("typo.stl: line 3"), "{e}");
    let e = err_of(&[0x1f, 0x8b, 1, 2, 3, 4, 5], "bad.stl.gz");
    assert!(matches!(e, SurfaceError::Gzip { .. }), "{e}");
    // Random bytes never panic.
    let mut x: u64 = 0x9e3779b97f4a7c15;
    for len in [0usize, 1, 5, 83, 84, 85, 134, 300, 1000] {
        let bytes: Vec<u8> = (0..len)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        let _ = read_surface_bytes(&bytes, "r.stl");
        let _ = read_surface_bytes(&bytes, "r.obj");
    }
}

const SHARED: &str = "/work/shared/geometry";

#[test]
fn blob_is_one_closed_shell_of_volume_3_817() {
    let path = Path::new(SHARED).join("blob.stl.gz");
    if !path.exists() {
        eprintln!("skipping: {} not present", path.display());
        return;
    }
    let (s, rep) = read_surface(&path).unwrap();
    assert!(rep.gzipped);
    assert_eq!(rep.format, Format::StlAscii);
    assert_eq!(s.triangles.len(), 3072);
    // A closed triangulated sphere-like surface: V - E + F = 2, E = 3F/2.
    assert_eq!(s.points.len(), 3072 / 2 + 2);
    let topo = Topology::build(&s);
    assert!(topo.is_closed_manifold());
    assert_eq!(topo.shells.len(), 1);
    assert!(topo.shells[0].closed);
    let v = topo.shells[0].volume;
    assert!((v - 3.817).abs() < 5e-4, "volume {v}");
    let report = hexdom::surface::info::info_report(&path).unwrap();
    assert!(report.contains("closed, volume 3.81"), "{report}");
    assert!(report.contains("open edges (holes): 0"), "{report}");
    assert!(
        report.contains("self-intersecting triangle pairs: 0"),
        "{report}"
    );
}

#[test]
fn building_obj_reads_closed() {
    let path = Path::new(SHARED).join("building_wtc2.obj.gz");
    if !path.exists() {
        eprintln!("skipping: {} not present", path.display());
        return;
    }
    let (s, rep) = read_surface(&path).unwrap();
    assert_eq!(rep.format, Format::Obj);
    assert_eq!(s.triangles.len(), 198);
    assert_eq!(s.patch_names, vec!["building"]);
    let topo = Topology::build(&s);
    assert!(topo.is_closed_manifold(), "{:?}", topo.open_edges.len());
    assert_eq!(topo.shells.len(), 1);
    assert!(topo.shells[0].closed);
    assert!(topo.shells[0].volume > 0.0);
}

#[test]
fn ascii_stl_variants_upper_case_bom_crlf_no_solid_line() {
    let pts = cube_points(1.0, DVec3::ZERO);
    let text = stl_text(&pts, &cube_blocks());
    let (want, _) = read_surface_bytes(text.as_bytes(), "c.stl").unwrap();
    let upper = text
        .lines()
        .map(|l| {
            // Keywords upper case, names kept.
            let mut w: Vec<String> = l.split_whitespace().map(str::to_string).collect();
            if w[0] != "solid" && w[0] != "endsolid" {
                w = w.iter().map(|x| x.to_uppercase()).collect();
            } else {
                w[0] = w[0].to_uppercase();
            }
            w.join(" ")
        })
        .collect::<Vec<_>>()
        .join("\r\n");
    let with_bom = format!("\u{feff}{upper}");
    let (got, rep) = read_surface_bytes(with_bom.as_bytes(), "C.STL").unwrap();
    assert_eq!(rep.format, Format::StlAscii);
    assert_eq!(got.points, want.points);
    assert_eq!(got.triangles, want.triangles);
    assert_eq!(got.patch_names, want.patch_names);
    // Facets without any solid line: one patch named from the file.
    let bare: String = text
        .lines()
        .filter(|l| !l.contains("solid"))
        .map(|l| format!("{l}\n"))
        .collect();
    let (b, rep) = read_surface_bytes(bare.as_bytes(), "dir/wing.stl").unwrap();
    assert_eq!(rep.format, Format::StlAscii);
    assert_eq!(b.patch_names, vec!["wing"]);
    assert_eq!(b.triangles.len(), 12);
}
