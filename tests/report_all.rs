//! The report pieces on a small hand-built mixed mesh (hexes, prisms,
//! tetrahedra): slice counts against what each plane crosses, the PNG's
//! size and colours, report.json round trip against the QualityReport, the
//! table's length, and the warnings.

mod report_support;

use hexdom::layers::{LayerReport, WorstCut};
use hexdom::mesh::quality::QualityReport;
use hexdom::report::slice::{cut_cells, ShapeClass};
use hexdom::report::{render_slice, warnings, Plane, ReportError, RunReport};
use hexdom::summary::RegionSummary;
use report_support::mixed_mesh;
use std::path::Path;
use tiny_skia::Pixmap;

/// Cells of each class crossed by `plane`, counted independently of the
/// slicer: a cell is crossed when the plane lies strictly between its
/// lowest and highest vertex (valid for planes through no mesh node).
fn expected(mesh: &hexdom::mesh::PolyMesh, plane: &str) -> [usize; 5] {
    let pl: Plane = plane.parse().unwrap();
    let k = match pl.axis {
        hexdom::report::Axis::X => 0,
        hexdom::report::Axis::Y => 1,
        hexdom::report::Axis::Z => 2,
    };
    let shapes = hexdom::mesh::quality::cell_shapes(mesh);
    let (off, faces) = mesh.cell_faces();
    let mut out = [0usize; 5];
    for c in 0..mesh.n_cells {
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for &f in &faces[off[c] as usize..off[c + 1] as usize] {
            for &v in mesh.face(f as usize) {
                lo = lo.min(mesh.points[v as usize][k]);
                hi = hi.max(mesh.points[v as usize][k]);
            }
        }
        if lo < pl.value && pl.value < hi {
            out[ShapeClass::of(shapes[c]) as usize] += 1;
        }
    }
    out
}

fn counts(s: &hexdom::report::SliceStats) -> [usize; 5] {
    [s.hex, s.prism, s.tet, s.pyramid, s.polyhedron]
}

fn png(dir: &Path, name: &str) -> std::path::PathBuf {
    dir.join(name)
}

/// Pixels of exactly this colour.
fn pixels_of(p: &Pixmap, rgb: [u8; 3]) -> usize {
    p.pixels()
        .iter()
        .filter(|c| c.alpha() == 255 && [c.red(), c.green(), c.blue()] == rgb)
        .count()
}

#[test]
fn the_mixed_mesh_is_what_the_tests_assume() {
    let m = mixed_mesh(false);
    let q = QualityReport::new(&m);
    assert_eq!((q.shapes.hex, q.shapes.prism, q.shapes.tet), (8, 16, 24));
    assert!(
        q.failed_hard_checks().is_empty(),
        "{:?}",
        q.failed_hard_checks()
    );
    assert!((q.figures.total_volume - (1.0 + 1.0 + 0.5)).abs() < 1e-12);
}

#[test]
fn slice_counts_match_the_cells_each_plane_crosses() {
    let m = mixed_mesh(false);
    let dir = tempfile::tempdir().unwrap();
    // Hand counts (see report_support): z=0.25 crosses 4 hexes and the 8
    // prisms of the bottom layer; z=1.25 all 24 tets; x=1.25 8 prisms and
    // 12 tets; y=0.3 4 hexes, 8 prisms, 12 tets.
    let cases = [
        ("z=0.25", [4, 8, 0, 0, 0]),
        ("z=1.25", [0, 0, 24, 0, 0]),
        ("x=1.25", [0, 8, 12, 0, 0]),
        ("y=0.3", [4, 8, 12, 0, 0]),
        ("z=0.8", [4, 8, 0, 0, 0]),
    ];
    for (plane, hand) in cases {
        assert_eq!(expected(&m, plane), hand, "hand count of {plane}");
        let path = png(dir.path(), "s.png");
        let s = render_slice(&m, plane.parse().unwrap(), None, 400, &path).unwrap();
        assert_eq!(counts(&s), hand, "{plane}");
        assert_eq!(s.cells_cut, s.drawn());
    }
}

#[test]
fn cut_polygons_tile_the_section() {
    // The cut polygons of a plane through no node cover the mesh's section
    // exactly once: their areas sum to the section's area.
    let m = mixed_mesh(false);
    for (plane, area) in [
        ("z=0.25", 2.0),
        ("z=1.25", 1.0),
        ("x=1.7", 1.5),
        ("y=0.6", 2.5),
    ] {
        let polys = cut_cells(&m, plane.parse().unwrap());
        let sum: f64 = polys
            .iter()
            .map(|p| {
                let q = &p.points;
                let mut a = 0.0;
                for i in 0..q.len() {
                    let (u, v) = (q[i], q[(i + 1) % q.len()]);
                    a += u[0] * v[1] - v[0] * u[1];
                }
                assert!(
                    a > 0.0,
                    "polygon of cell {} is not counter-clockwise",
                    p.cell
                );
                0.5 * a
            })
            .sum();
        assert!((sum - area).abs() < 1e-12, "{plane}: {sum} vs {area}");
    }
}

#[test]
fn a_plane_through_nodes_draws_one_side_once() {
    let m = mixed_mesh(false);
    let dir = tempfile::tempdir().unwrap();
    // x = 1 is the interface of hexes and prisms: only the hexes below it
    // (their faces on the plane) are drawn.
    let s = render_slice(
        &m,
        "x=1".parse().unwrap(),
        None,
        400,
        &dir.path().join("a.png"),
    )
    .unwrap();
    assert_eq!(counts(&s), [4, 0, 0, 0, 0]);
    // z = 1: the hexes' and prisms' top faces, not the tets above.
    let s = render_slice(
        &m,
        "z=1".parse().unwrap(),
        None,
        400,
        &dir.path().join("b.png"),
    )
    .unwrap();
    assert_eq!(counts(&s), [4, 8, 0, 0, 0]);
}

#[test]
fn png_has_the_size_and_the_colours_of_what_it_shows() {
    let m = mixed_mesh(false);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("y.png");
    let win = [-0.5, -0.25, 2.5, 1.75];
    let s = render_slice(&m, "y=0.3".parse().unwrap(), Some(win), 900, &path).unwrap();
    assert_eq!((s.width_px, s.map_height_px), (900, 600));
    assert!(
        s.height_px > 600 && s.height_px < 700,
        "legend band {}",
        s.height_px
    );
    let p = Pixmap::load_png(&path).unwrap();
    assert_eq!((p.width(), p.height()), (900, s.height_px));
    // Present shapes fill far more than their legend box; absent ones only it.
    for c in ShapeClass::ALL {
        let n = pixels_of(&p, c.rgb());
        if s.count(c) > 0 {
            assert!(n > 5000, "{c:?}: {n} pixels");
        } else {
            assert!(n < 200, "{c:?} absent but {n} pixels");
        }
    }
    // The colour under a cell centre is that cell's: a hex at (u, v) =
    // (0.25, 0.25), a prism at (1.6, 0.3), a tet band above z = 1.
    let at = |u: f64, v: f64| {
        let x = ((u - win[0]) / 3.0 * 900.0) as u32;
        let y = ((win[3] - v) / 2.0 * 600.0) as u32;
        let c = p.pixel(x, y).unwrap();
        [c.red(), c.green(), c.blue()]
    };
    assert_eq!(at(0.3, 0.3), ShapeClass::Hex.rgb());
    assert_eq!(at(1.1, 0.3), ShapeClass::Prism.rgb());
    assert_eq!(at(1.6, 1.2), ShapeClass::Tet.rgb());
    // Outside the mesh: white background.
    assert_eq!(at(2.3, 0.3), [255, 255, 255]);
}

#[test]
fn zoom_window_keeps_only_cells_in_view() {
    let m = mixed_mesh(false);
    let dir = tempfile::tempdir().unwrap();
    // z = 0.25 in the window x in [0.05, 0.45]: only the hexes of column i=0.
    let s = render_slice(
        &m,
        "z=0.25".parse().unwrap(),
        Some([0.05, 0.05, 0.45, 0.95]),
        200,
        &dir.path().join("z.png"),
    )
    .unwrap();
    assert_eq!(counts(&s), [2, 0, 0, 0, 0]);
    assert_eq!(s.cells_cut, 12);
}

#[test]
fn wall_window_frames_the_cut_walls() {
    let m = mixed_mesh(false);
    // Every boundary face is a wall here: at z = 0.25 the cut walls span
    // the section x in [0, 2], y in [0, 1].
    let w = hexdom::report::slice::wall_window(&m, "z=0.25".parse().unwrap(), 0.1).unwrap();
    let want = [-0.2, -0.2, 2.2, 1.2];
    for k in 0..4 {
        assert!((w[k] - want[k]).abs() < 1e-12, "{w:?}");
    }
    assert!(hexdom::report::slice::wall_window(&m, "z=3".parse().unwrap(), 0.1).is_none());
}

#[test]
fn bad_inputs_are_clear_errors() {
    let m = mixed_mesh(false);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("e.png");
    assert!(matches!(
        "w=1".parse::<Plane>(),
        Err(ReportError::BadPlane(_))
    ));
    assert!(matches!(
        "z=abc".parse::<Plane>(),
        Err(ReportError::BadPlane(_))
    ));
    let e = render_slice(&m, "z=5".parse().unwrap(), None, 400, &p).unwrap_err();
    assert!(matches!(e, ReportError::NothingCut { .. }));
    assert!(e.to_string().contains("z=5"), "{e}");
    let e = render_slice(
        &m,
        "z=0.5".parse().unwrap(),
        Some([1.0, 0.0, 0.0, 1.0]),
        400,
        &p,
    );
    assert!(matches!(e, Err(ReportError::BadWindow(_))));
    let e = render_slice(&m, "z=0.5".parse().unwrap(), None, 3, &p);
    assert!(matches!(e, Err(ReportError::BadSize(_))));
    let e = render_slice(
        &m,
        "z=0.5".parse().unwrap(),
        None,
        400,
        Path::new("/nonexistent/dir/x.png"),
    );
    assert!(matches!(e, Err(ReportError::Write { .. })));
}

#[test]
fn json_round_trip_carries_the_quality_report() {
    let m = mixed_mesh(true);
    let q = QualityReport::new(&m);
    let r = RunReport::from_mesh(&m, &q);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.json");
    r.write_json(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let back: RunReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back, r);
    assert_eq!(back.n_cells, q.n_cells);
    assert_eq!(back.quality.figures.max_skewness, q.figures.max_skewness);
    assert_eq!(back.quality.figures.max_non_ortho, q.figures.max_non_ortho);
    assert_eq!(back.quality.figures.avg_non_ortho, q.figures.avg_non_ortho);
    assert_eq!(back.quality.figures.min_volume, q.figures.min_volume);
    assert_eq!(back.quality.figures.n_high_skew, q.figures.n_high_skew);
    assert_eq!(back.quality.mesh_ok, q.failed_hard_checks().is_empty());
    assert_eq!(back.all.count("hex"), q.shapes.hex);
    assert_eq!(back.all.count("prism"), q.shapes.prism);
    assert_eq!(back.all.count("tet"), q.shapes.tet);
    // Regions: the hex zone and the prism+tet zone; volumes add up.
    assert_eq!(back.regions.len(), 2);
    assert_eq!(back.regions[0].count("hex"), 8);
    assert_eq!(
        back.regions[1].count("prism") + back.regions[1].count("tet"),
        40
    );
    assert!((back.regions[0].volume - 1.0).abs() < 1e-12);
    assert!((back.all.volume - q.figures.total_volume).abs() < 1e-12);
    let pct: f64 = back.all.shapes.iter().map(|s| s.pct_volume).sum();
    assert!((pct - 100.0).abs() < 1e-9);
    // By volume the hexes are 1 of 2.5.
    assert!((back.all.shapes[0].pct_volume - 40.0).abs() < 1e-9);
    if cfg!(target_os = "linux") {
        assert!(back.peak_memory_bytes.unwrap() > 1 << 20);
    }
}

#[test]
fn tet_estimate_of_cubes_is_six_root_two_each() {
    // A cube of side s holds s^3 / (s^3 / (6 sqrt 2)) regular tets.
    let m = mixed_mesh(false);
    let q = QualityReport::new(&m);
    let r = RunReport::from_mesh(&m, &q);
    let t = &r.all_tet_estimate;
    assert!(t.method.contains("estimate"));
    // Hexes: 8 * 6 sqrt 2 = 67.9; prisms and tets at least 3 and 1 each.
    let hex_part = 8.0 * 6.0 * std::f64::consts::SQRT_2;
    assert!(
        t.cells as f64 >= hex_part + 16.0 * 3.0 + 24.0 - 1.0,
        "{t:?}"
    );
    // Every cell's estimate is below a cube's count at its longest edge.
    assert!((t.cells as f64) < 48.0 * 20.0, "{t:?}");
    assert!((t.ratio - t.cells as f64 / 48.0).abs() < 1e-12);
}

fn layer_report(name: &str, cut: usize) -> LayerReport {
    LayerReport {
        region: String::new(),
        patch: 0,
        name: name.into(),
        faces_requested: 1000,
        faces_extruded: 1000 - cut / 10,
        layers_requested: 5,
        layers_mean: 4.9,
        layers_min: if cut > 0 { 2 } else { 5 },
        faces_short_of_layers: cut,
        thickness_requested: 0.01,
        thickness_mean: 0.0098,
        thickness_min: 0.004,
        first_height_requested: 1e-4,
        first_height_min: 1e-4,
        first_height_max: 1e-4,
        cut_by_proximity: cut,
        cut_by_validity: 0,
        cut_by_front: 0,
        cut_by_scale_limit: 0,
        cut_by_narrow: 0,
        worst_cut: (cut > 0).then(|| WorstCut {
            point: [0.1, 0.0, 0.0],
            ratio: 0.4,
            why: "proximity".into(),
        }),
    }
}

#[test]
fn table_fits_a_screen_and_warnings_name_the_patch() {
    let m = mixed_mesh(true);
    let q = QualityReport::new(&m);
    let regions: Vec<RegionSummary> = (0..6)
        .map(|i| RegionSummary {
            name: format!("region{i}"),
            layer_reports: (0..5)
                .map(|p| layer_report(&format!("wall{p}"), if i == 1 && p == 2 { 120 } else { 0 }))
                .collect(),
            tet_fallbacks: if i == 3 { 2 } else { 0 },
            tet_counts: if i == 3 {
                vec![
                    ("pocket_fills".into(), 2),
                    ("ortho_flips".into(), 17),
                    ("ortho_inserted".into(), 3),
                ]
            } else {
                vec![]
            },
            ..Default::default()
        })
        .collect();
    let stages: Vec<hexdom::summary::StageTime> = [
        "surface", "regions", "layers", "octree", "cavity", "tetra", "assembly", "quality",
        "writing",
    ]
    .iter()
    .map(|s| hexdom::summary::StageTime {
        stage: s.to_string(),
        seconds: 0.5,
        what: String::new(),
        peak_bytes: Some(100 << 20),
        parts: vec![],
    })
    .collect();
    let r = RunReport::from_mesh(&m, &q)
        .with_stages(&stages)
        .with_regions(&regions)
        .with_warnings();
    let table = r.to_string();
    let w = warnings(&r);
    let lines = table.lines().count() + w.len();
    assert!(lines < 40, "{lines} lines:\n{table}\n{}", w.join("\n"));
    assert!(table.contains("Mesh OK"), "{table}");
    assert!(table.contains("estimate"), "{table}");
    assert!(table.contains("total 4.50 s"), "{table}");
    // One layer warning, on region1's wall2, with its face count; one
    // tetra warning; none about quality (the mesh is clean).
    let layer: Vec<&String> = w.iter().filter(|l| l.contains("layers cut back")).collect();
    assert_eq!(layer.len(), 1, "{w:?}");
    assert!(
        layer[0].contains("`wall2`") && layer[0].contains("region1"),
        "{}",
        layer[0]
    );
    assert!(layer[0].contains("120 of 1000 faces"), "{}", layer[0]);
    assert!(
        layer[0].contains("12 of 1000 faces got no layer"),
        "{}",
        layer[0]
    );
    assert!(layer[0].contains("proximity"), "{}", layer[0]);
    assert_eq!(w.iter().filter(|l| l.contains("tetrahedral")).count(), 1);
    assert_eq!(w.len(), 2, "{w:?}");
    assert_eq!(r.warnings, w);
    // The fill's counts reach report.json by name, per region.
    let json: serde_json::Value = serde_json::to_value(&r).unwrap();
    let counts = &json["tet_counts"];
    assert_eq!(counts.as_array().unwrap().len(), 6, "{counts}");
    assert_eq!(counts[3][0], "region3");
    let named = |k: &str| {
        counts[3][1]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e[0] == k)
            .map(|e| e[1].as_u64().unwrap())
    };
    assert_eq!(named("pocket_fills"), Some(2));
    assert_eq!(named("ortho_flips"), Some(17));
    assert_eq!(named("ortho_inserted"), Some(3));
    println!("{table}\n{}", w.join("\n"));
}

#[test]
fn quality_warnings_follow_the_counts() {
    let m = mixed_mesh(false);
    let mut q = QualityReport::new(&m);
    q.figures.n_severe_non_ortho = 7;
    q.figures.max_non_ortho = Some(75.0);
    q.figures.n_small_weights = 3;
    let r = RunReport::from_mesh(&m, &q);
    let w = warnings(&r);
    assert!(
        w.iter()
            .any(|l| l.contains("7 faces") && l.contains("non-orthogonality over 70")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|l| l.contains("3 faces") && l.contains("weight")),
        "{w:?}"
    );
    q.figures.n_high_skew = 2;
    q.figures.max_skewness = 5.0;
    let w = warnings(&RunReport::from_mesh(&m, &q));
    assert!(
        w.iter()
            .any(|l| l.contains("checkMesh fails") && l.contains("skewness")),
        "{w:?}"
    );
    assert!(!RunReport::from_mesh(&m, &q).quality.mesh_ok);
}

/// Manual look at a real case (not run by default): renders
/// `$HEXDOM_SLICE_CASE` cut by `$HEXDOM_SLICE_PLANE` (default z=0) to
/// `$HEXDOM_SLICE_OUT` and prints the stats, the time and the table.
#[test]
#[ignore]
fn render_a_case_from_the_environment() {
    let Ok(case) = std::env::var("HEXDOM_SLICE_CASE") else {
        return;
    };
    let plane: Plane = std::env::var("HEXDOM_SLICE_PLANE")
        .unwrap_or_else(|_| "z=0".into())
        .parse()
        .unwrap();
    let out = std::env::var("HEXDOM_SLICE_OUT").unwrap_or_else(|_| "/tmp/slice.png".into());
    let m = hexdom::io::openfoam_read::read_polymesh(Path::new(&case)).unwrap();
    let window = std::env::var("HEXDOM_SLICE_WINDOW").ok().and_then(|w| {
        if w == "walls" {
            return hexdom::report::slice::wall_window(&m, plane, 0.15);
        }
        let v: Vec<f64> = w.split(',').map(|x| x.trim().parse().unwrap()).collect();
        Some([v[0], v[1], v[2], v[3]])
    });
    let t = std::time::Instant::now();
    let s = render_slice(&m, plane, window, 1600, Path::new(&out)).unwrap();
    println!(
        "{} cells: {s:?} in {:.3} s",
        m.n_cells,
        t.elapsed().as_secs_f64()
    );
    let t = std::time::Instant::now();
    let q = QualityReport::new(&m);
    let r = RunReport::from_mesh(&m, &q);
    println!("report in {:.3} s\n{r}", t.elapsed().as_secs_f64());
}
