//! End to end: hand-built meshes of every shape are built, checked by
//! hexdom, written ascii and binary, checked by OpenFOAM's own checkMesh
//! ("Mesh OK", same shape counts, same max non-orthogonality and
//! skewness), and read back identical.

mod mesh_support;

use hexdom::io::openfoam::{write_case, write_case_regions, Format, WriteOptions};
use hexdom::io::openfoam_read::{read_polymesh, read_polymesh_region};
use hexdom::io::vtu::{standard_cell_arrays, write_vtu, Encoding};
use hexdom::mesh::quality::{Metrics, ShapeCounts};
use hexdom::mesh::zip::zip_soup;
use hexdom::mesh::{build_polymesh, CellSoup, PatchKind, PatchSpec, PolyMesh, QualityReport};
use mesh_support::*;

fn close(ours: f64, theirs: f64, abs: f64) -> bool {
    (ours - theirs).abs() <= 1e-5 * theirs.abs() + abs
}

/// Builds, checks and round-trips one mesh; `volume` is the exact volume
/// the cells must add up to, `shapes` the expected shape counts.
fn run_case(
    name: &str,
    mut soup: CellSoup,
    patches: &[PatchSpec],
    volume: f64,
    shapes: ShapeCounts,
) -> PolyMesh {
    zip_soup(&mut soup);
    let mesh = build_polymesh(&soup, patches, &["fluid".to_string()])
        .unwrap_or_else(|e| panic!("{name}: build failed: {e}"));
    let report = QualityReport::new(&mesh);
    assert!(
        report.failed_hard_checks().is_empty(),
        "{name}: hexdom's checks failed:\n{report}"
    );
    assert_eq!(report.shapes, shapes, "{name}: shape counts\n{report}");
    assert!(
        (report.figures.total_volume - volume).abs() <= 1e-9 * volume,
        "{name}: volume {} != {volume}",
        report.figures.total_volume
    );
    let m = Metrics::compute(&mesh);
    assert!(
        m.cell_volumes.iter().all(|&v| v > 0.0),
        "{name}: non-positive cell volume"
    );

    let dir = tempfile::tempdir().unwrap();
    for format in [Format::Ascii, Format::Binary] {
        let case = dir.path().join(format!("{name}_{format:?}"));
        write_case(
            &case,
            &mesh,
            &WriteOptions {
                format,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(case.join(format!("{name}_{format:?}.foam")).exists());
        let back = read_polymesh(&case).unwrap();
        assert_eq!(back, mesh, "{name} {format:?}: read back differs");

        let out = check_mesh(&case, None);
        let cm = parse_check_mesh(&out);
        if std::env::var_os("HEXDOM_SHOW").is_some() {
            eprintln!("==== {name} {format:?}\n{out}\n---- hexdom\n{report}");
        }
        assert!(
            cm.mesh_ok,
            "{name} {format:?}: checkMesh did not say Mesh OK:\n{out}"
        );
        let s = &report.shapes;
        for (key, n) in [
            ("hexahedra", s.hex),
            ("prisms", s.prism),
            ("wedges", s.wedge),
            ("pyramids", s.pyramid),
            ("tet wedges", s.tet_wedge),
            ("tetrahedra", s.tet),
            ("polyhedra", s.polyhedron),
        ] {
            assert_eq!(
                cm.counts.get(key),
                Some(&n),
                "{name}: {key} count differs:\n{out}\n{report}"
            );
        }
        let theirs = cm
            .max_non_ortho
            .expect("checkMesh printed no non-orthogonality");
        let ours = report.figures.max_non_ortho.unwrap();
        assert!(
            close(ours, theirs, 1e-6),
            "{name}: max non-ortho {ours} vs checkMesh {theirs}:\n{out}"
        );
        let (ours, theirs) = (
            report.figures.avg_non_ortho.unwrap(),
            cm.avg_non_ortho.unwrap(),
        );
        assert!(
            close(ours, theirs, 1e-6),
            "{name}: avg non-ortho {ours} vs checkMesh {theirs}"
        );
        let theirs = cm.max_skewness.expect("checkMesh printed no skewness");
        assert!(
            close(report.figures.max_skewness, theirs, 1e-9),
            "{name}: max skewness {} vs checkMesh {theirs}:\n{out}",
            report.figures.max_skewness
        );
    }
    for enc in [Encoding::Raw, Encoding::Base64] {
        let path = dir.path().join(format!("{name}_{enc:?}.vtu"));
        write_vtu(
            &path,
            &mesh,
            &standard_cell_arrays(&mesh, &hexdom::mesh::quality::QualityReport::new(&mesh)),
            enc,
        )
        .unwrap();
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        assert!(text.contains(&format!("NumberOfCells=\"{}\"", mesh.n_cells)));
        assert_eq!(
            text.contains("faceoffsets"),
            shapes.polyhedron + shapes.tet_wedge > 0
        );
    }
    mesh
}

#[test]
fn block_of_hexes() {
    let shapes = ShapeCounts {
        hex: 8,
        ..Default::default()
    };
    let mesh = run_case("block", block_2x2x2(), &box_patch_specs(), 8.0, shapes);
    assert_eq!(mesh.n_internal_faces(), 12);
    assert_eq!(mesh.n_faces(), 36);
    assert_eq!(mesh.points.len(), 27);
    assert_eq!(
        mesh.patches.iter().map(|p| p.size).collect::<Vec<_>>(),
        vec![4, 4, 16]
    );
}

#[test]
fn hanging_nodes_on_faces_and_edges() {
    let mut soup = hanging();
    let before = soup.face_verts.len();
    let inserted = zip_soup(&mut soup);
    // B1 gets the four mid-edge points of its split face into the four
    // faces around it; B2 gets (1, 0.5, 1) into its x = 1 face and its
    // bottom; B3 gets its split bottom's four mid-edge points into its
    // four sides. The small cells' faces stay as they are.
    assert_eq!(inserted, 10);
    assert_eq!(soup.face_verts.len(), before + inserted);
    let shapes = ShapeCounts {
        hex: 8,
        polyhedron: 3,
        ..Default::default()
    };
    let mesh = run_case("hanging", soup, &box_patch_specs(), 4.0, shapes);
    // Zipping twice changes nothing.
    let mut again = hanging();
    let n1 = zip_soup(&mut again);
    assert_eq!(zip_soup(&mut again), 0);
    assert_eq!(n1, inserted);
    assert_eq!(mesh.n_cells, 11);
}

#[test]
fn prism_stack_on_triangle() {
    let shapes = ShapeCounts {
        prism: 3,
        ..Default::default()
    };
    run_case(
        "prisms",
        prism_stack(),
        &wall_top_sides_specs(),
        0.75,
        shapes,
    );
}

#[test]
fn pyramid_on_hex_with_tets() {
    let soup = pyramid_with_tets();
    // Exact volume: hex 1, pyramid 1/3 * 1 * 0.5, four tets on the pyramid.
    let mut vol = 1.0 + 0.5 / 3.0;
    for c in 2..6 {
        let f = soup.cell_faces(c).start;
        let base = soup.face(f);
        let tip = soup.face(f + 1)[1]; // (a, tip, b)
        let p = |i: u32| soup.points[i as usize];
        let v = (p(base[1]) - p(base[0]))
            .cross(p(base[2]) - p(base[0]))
            .dot(p(tip) - p(base[0]));
        vol += v.abs() / 6.0;
    }
    let shapes = ShapeCounts {
        hex: 1,
        pyramid: 1,
        tet: 4,
        ..Default::default()
    };
    run_case("pyramid", soup, &wall_top_sides_specs(), vol, shapes);
}

#[test]
fn hex_with_split_face_and_two_tets() {
    let shapes = ShapeCounts {
        tet: 2,
        polyhedron: 1,
        ..Default::default()
    };
    run_case(
        "splitface",
        hex_split_face_tets(),
        &wall_top_sides_specs(),
        1.0 + 0.5 / 3.0,
        shapes,
    );
}

#[test]
fn two_regions_with_mapped_walls() {
    // Fluid [0,1]x[0,2]x[0,2] and solid [1,2]x[0,2]x[0,2] as 2x2x2 blocks
    // meeting on x = 1, each with a mappedWall interface patch.
    let mut meshes = Vec::new();
    for (name, other, x0) in [("fluid", "solid", 0i64), ("solid", "fluid", 2)] {
        let mut soup = CellSoup::new();
        let mut lat = Lattice::new(0.5);
        let iface_high = x0 == 0;
        let pf = move |axis: usize, high: bool, w: i64| -> u32 {
            let lo = [x0, 0, 0];
            let hi = [x0 + 2, 4, 4];
            let on = if high { w == hi[axis] } else { w == lo[axis] };
            if !on {
                hexdom::mesh::NO_PATCH
            } else if axis == 0 && high == iface_high {
                1
            } else {
                0
            }
        };
        for k in 0..2 {
            for j in 0..2 {
                for i in 0..2 {
                    let lo = [x0 + i, 2 * j, 2 * k];
                    add_box(
                        &mut soup,
                        &mut lat,
                        lo,
                        [lo[0] + 1, lo[1] + 2, lo[2] + 2],
                        &[],
                        &pf,
                        0,
                    );
                }
            }
        }
        let patches = vec![
            PatchSpec::new(format!("{name}_walls"), PatchKind::Wall),
            PatchSpec::new(
                format!("{name}_to_{other}"),
                PatchKind::MappedWall {
                    sample_region: other.to_string(),
                    sample_patch: format!("{other}_to_{name}"),
                },
            ),
        ];
        let mesh = build_polymesh(&soup, &patches, &[name.to_string()]).unwrap();
        assert_eq!(mesh.patches[1].size, 4);
        meshes.push((name.to_string(), mesh));
    }
    let dir = tempfile::tempdir().unwrap();
    for format in [Format::Ascii, Format::Binary] {
        let case = dir.path().join(format!("cht_{format:?}"));
        let opts = WriteOptions {
            format,
            solid_regions: vec!["solid".into()],
            ..Default::default()
        };
        write_case_regions(&case, &meshes, &opts).unwrap();
        let props = std::fs::read_to_string(case.join("constant/regionProperties")).unwrap();
        assert!(
            props.contains("fluid    (fluid)") && props.contains("solid    (solid)"),
            "{props}"
        );
        for (name, mesh) in &meshes {
            assert!(case.join("system").join(name).join("fvSchemes").exists());
            assert_eq!(&read_polymesh_region(&case, name).unwrap(), mesh);
            let out = check_mesh(&case, Some(name));
            assert!(parse_check_mesh(&out).mesh_ok, "region {name}:\n{out}");
        }
    }
}

#[test]
fn existing_case_is_kept_unless_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("c");
    let mesh = build_polymesh(&block_2x2x2(), &box_patch_specs(), &[]).unwrap();
    write_case(&case, &mesh, &WriteOptions::default()).unwrap();
    assert!(write_case(&case, &mesh, &WriteOptions::default()).is_err());
    let opts = WriteOptions {
        overwrite: true,
        format: Format::Binary,
        ..Default::default()
    };
    write_case(&case, &mesh, &opts).unwrap();
    assert_eq!(read_polymesh(&case).unwrap(), mesh);
    // No temporary directories are left beside the case.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["c".to_string()]);
}

#[test]
fn renumbering_shrinks_bandwidth() {
    // A 6x6x6 block whose cells come in a scrambled order.
    let n = 6i64;
    let mut cells: Vec<[i64; 3]> = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                cells.push([i, j, k]);
            }
        }
    }
    let mut state = 12345u64;
    for i in (1..cells.len()).rev() {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        cells.swap(i, (state >> 33) as usize % (i + 1));
    }
    let mut soup = CellSoup::new();
    let mut lat = Lattice::new(1.0);
    let pf = box_patches([0; 3], [n; 3]);
    for c in &cells {
        add_box(
            &mut soup,
            &mut lat,
            *c,
            [c[0] + 1, c[1] + 1, c[2] + 1],
            &[],
            &pf,
            0,
        );
    }
    let bandwidth = |m: &PolyMesh| {
        (0..m.n_internal_faces())
            .map(|f| m.neighbour[f] - m.owner[f])
            .max()
            .unwrap()
    };
    let plain = build_polymesh(&soup, &box_patch_specs(), &[]).unwrap();
    let opts = hexdom::mesh::BuildOptions {
        renumber: true,
        ..Default::default()
    };
    let names = ["all".to_string()];
    let rcm = hexdom::mesh::build_polymesh_with(&soup, &box_patch_specs(), &names, &opts).unwrap();
    let (b0, b1) = (bandwidth(&plain), bandwidth(&rcm));
    // RCM on an n^3 grid keeps the bandwidth near one layer of cells.
    assert!(
        b1 <= (2 * n * n) as u32 && b1 < b0,
        "bandwidth {b0} -> {b1}"
    );
    let mut zone = rcm.cell_zones[0].cells.clone();
    zone.sort();
    assert_eq!(zone, (0..216).collect::<Vec<u32>>());
    let report = QualityReport::new(&rcm);
    assert!(report.failed_hard_checks().is_empty(), "{report}");
    assert!((report.figures.total_volume - 216.0).abs() < 1e-9);
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("rcm");
    write_case(&case, &rcm, &WriteOptions::default()).unwrap();
    assert!(parse_check_mesh(&check_mesh(&case, None)).mesh_ok);
}

#[test]
fn zipping_is_exact_on_sheared_meshes() {
    // A shear with dyadic coefficients keeps every lattice point exact, so
    // the hanging points stay exactly on the big cells' edges.
    let shear = |p: glam::DVec3| glam::DVec3::new(p.x + 0.25 * p.y, p.y, p.z + 0.125 * p.x);
    let mut soup = hanging();
    for p in &mut soup.points {
        *p = shear(*p);
    }
    let mut probe = soup.clone();
    assert_eq!(zip_soup(&mut probe), 10);
    let shapes = ShapeCounts {
        hex: 8,
        polyhedron: 3,
        ..Default::default()
    };
    run_case("sheared", soup.clone(), &box_patch_specs(), 4.0, shapes);

    // One hanging point moved off its edge by one ulp is not inserted, and
    // the builder then reports the open cell instead of a wrong mesh.
    let m = soup
        .points
        .iter()
        .position(|p| *p == shear(glam::DVec3::new(1.0, 0.5, 0.0)))
        .unwrap();
    soup.points[m].y = f64::from_bits(soup.points[m].y.to_bits() + 1);
    let n = zip_soup(&mut soup);
    assert!(n < 10, "{n}");
    let err = build_polymesh(&soup, &box_patch_specs(), &[]).unwrap_err();
    assert!(err.to_string().contains("is open"), "{err}");
}
