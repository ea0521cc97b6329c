//! Broken meshes are caught with a clear message: open cells, inverted
//! cells (mis-oriented and geometrically inverted), faces shared by three
//! cells, unmatched internal faces, unzipped hanging nodes.

mod mesh_support;

use glam::DVec3;
use hexdom::io::openfoam::{write_case, WriteOptions};
use hexdom::mesh::{
    build_polymesh, build_polymesh_with, BuildOptions, CellSoup, FaceZoneInput, MeshError,
    PatchKind, PatchSpec, QualityReport, NO_PATCH, NO_ZONE,
};
use mesh_support::*;

fn one_patch() -> Vec<PatchSpec> {
    vec![PatchSpec::new("walls", PatchKind::Wall)]
}

fn unit_tet(soup: &mut CellSoup) -> [u32; 4] {
    [
        soup.add_point(DVec3::ZERO),
        soup.add_point(DVec3::X),
        soup.add_point(DVec3::Y),
        soup.add_point(DVec3::Z),
    ]
}

#[test]
fn open_cell_is_reported_with_its_edge() {
    // A unit hex with its top face missing.
    let mut soup = CellSoup::new();
    let mut c = [0u32; 8];
    for (i, id) in c.iter_mut().enumerate() {
        *id = soup.add_point(DVec3::new(
            (i & 1) as f64,
            ((i >> 1) & 1) as f64,
            (i >> 2) as f64,
        ));
    }
    let f = hex_faces(&c);
    soup.add_cell(f[..5].iter().map(|q| (&q[..], 0)), 0);
    let err = build_polymesh(&soup, &one_patch(), &[]).unwrap_err();
    assert!(matches!(err, MeshError::OpenCell { cell: 0, .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("cell 0 is open") && msg.contains("no reverse edge"),
        "{msg}"
    );
}

#[test]
fn unzipped_hanging_nodes_are_open_cells() {
    let err = build_polymesh(&hanging(), &box_patch_specs(), &[]).unwrap_err();
    match &err {
        MeshError::OpenCell { cell, .. } => assert_eq!(*cell, 0, "{err}"),
        other => panic!("expected an open cell, got: {other}"),
    }
    assert!(err.to_string().contains("unzipped hanging node"), "{err}");
}

#[test]
fn inside_out_cell_is_caught_by_its_neighbour() {
    // Cell 5 of the block given with every face reversed (inward).
    let block = block_2x2x2();
    let mut soup = CellSoup::new();
    soup.points = block.points.clone();
    for c in 0..block.n_cells() {
        let faces: Vec<(Vec<u32>, u32)> = block
            .cell_faces(c)
            .map(|f| {
                let mut v = block.face(f).to_vec();
                if c == 5 {
                    v.reverse();
                }
                (v, block.face_patch[f])
            })
            .collect();
        soup.add_cell(faces.iter().map(|(v, p)| (v.as_slice(), *p)), 0);
    }
    let err = build_polymesh(&soup, &box_patch_specs(), &[]).unwrap_err();
    match &err {
        MeshError::SameOrientation { a, b, .. } => assert!(*a == 5 || *b == 5, "{err}"),
        other => panic!("expected a same-orientation error, got: {other}"),
    }
    assert!(
        err.to_string().contains("inverted or mis-oriented"),
        "{err}"
    );
}

#[test]
fn geometrically_inverted_cell_fails_the_quality_checks() {
    // A tet whose faces are consistently oriented but point inwards:
    // topology is fine, the volume is negative.
    let mut soup = CellSoup::new();
    let [o, x, y, z] = unit_tet(&mut soup);
    let faces: [[u32; 3]; 4] = [[o, y, x], [o, x, z], [x, y, z], [o, z, y]];
    let inward: Vec<Vec<u32>> = faces
        .iter()
        .map(|f| f.iter().rev().copied().collect())
        .collect();
    soup.add_cell(inward.iter().map(|f| (f.as_slice(), 0)), 0);
    let mesh = build_polymesh(&soup, &one_patch(), &[]).unwrap();
    let report = QualityReport::new(&mesh);
    let failed = report.failed_hard_checks();
    assert!(
        failed.iter().any(|f| f.contains("inverted")),
        "{failed:?}\n{report}"
    );
    assert!(report.figures.n_pyramid_errors > 0 && report.figures.min_volume < 0.0);
    assert!(report.to_string().contains("Failed"));

    // Outward, the same tet passes.
    let mut soup = CellSoup::new();
    unit_tet(&mut soup);
    soup.add_cell(faces.iter().map(|f| (&f[..], 0)), 0);
    let mesh = build_polymesh(&soup, &one_patch(), &[]).unwrap();
    assert!(QualityReport::new(&mesh).failed_hard_checks().is_empty());
}

#[test]
fn face_shared_by_three_cells() {
    let mut soup = CellSoup::new();
    let [o, x, y, z] = unit_tet(&mut soup);
    let below = soup.add_point(DVec3::new(0.2, 0.2, -1.0));
    let above2 = soup.add_point(DVec3::new(0.2, 0.2, 0.5));
    // Two tets above the triangle (o, x, y) and one below.
    for apex in [z, above2] {
        let faces: [[u32; 3]; 4] = [[o, y, x], [o, x, apex], [x, y, apex], [o, apex, y]];
        let p = |f: &[u32; 3]| if f == &[o, y, x] { NO_PATCH } else { 0 };
        soup.add_cell(faces.iter().map(|f| (&f[..], p(f))), 0);
    }
    let faces: [[u32; 3]; 4] = [[o, x, y], [o, below, x], [x, below, y], [o, y, below]];
    soup.add_cell(
        faces
            .iter()
            .map(|f| (&f[..], if f == &[o, x, y] { NO_PATCH } else { 0 })),
        0,
    );
    let err = build_polymesh(&soup, &one_patch(), &[]).unwrap_err();
    match &err {
        MeshError::SharedByMany { cells, .. } => {
            let mut c = cells.clone();
            c.sort();
            assert_eq!(c, vec![0, 1, 2]);
        }
        other => panic!("expected a face shared by three cells, got: {other}"),
    }
    assert!(err.to_string().contains("used by 3 cells"), "{err}");
}

#[test]
fn unmatched_internal_face_says_where() {
    let mut soup = CellSoup::new();
    let [o, x, y, z] = unit_tet(&mut soup);
    let faces: [[u32; 3]; 4] = [[o, y, x], [o, x, z], [x, y, z], [o, z, y]];
    soup.add_cell(
        faces
            .iter()
            .map(|f| (&f[..], if f[0] == x { NO_PATCH } else { 0 })),
        0,
    );
    let err = build_polymesh(&soup, &one_patch(), &[]).unwrap_err();
    assert!(
        matches!(
            err,
            MeshError::Unmatched {
                cell: 0,
                face: 2,
                ..
            }
        ),
        "{err}"
    );
    // The message gives the coordinates of the face's vertices.
    assert!(err.to_string().contains("(1 0 0) (0 1 0) (0 0 1)"), "{err}");
}

#[test]
fn bad_labels_are_errors_not_panics() {
    let mut soup = block_2x2x2();
    soup.face_patch[0] = 7;
    let err = build_polymesh(&soup, &box_patch_specs(), &[]).unwrap_err();
    assert!(matches!(err, MeshError::BadPatch { patch: 7, .. }), "{err}");
    let mut soup = block_2x2x2();
    soup.face_verts[3] = 1000;
    let err = build_polymesh(&soup, &box_patch_specs(), &[]).unwrap_err();
    assert!(matches!(err, MeshError::DegenerateFace { .. }), "{err}");
    let soup = block_2x2x2();
    let mesh = build_polymesh(&soup, &box_patch_specs(), &["a".into()]).unwrap();
    assert_eq!(mesh.cell_zones[0].cells.len(), 8);
    let mut soup = block_2x2x2();
    soup.cell_zone[3] = 2;
    let err = build_polymesh(&soup, &box_patch_specs(), &["a".into(), "b".into()]).unwrap_err();
    assert!(
        matches!(
            err,
            MeshError::BadZone {
                cell: 3,
                zone: 2,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn face_zones_keep_orientation() {
    // Mark the internal faces on the plane x = 1 of the block, labelled on
    // the x-high cells' side (so the zone normal is -x): every zone face's
    // owner is on the low side, so each flip is true.
    let soup = block_2x2x2();
    let mut fz = vec![NO_ZONE; soup.n_faces()];
    for c in 0..soup.n_cells() {
        for f in soup.cell_faces(c) {
            let v = soup.face(f);
            let on_plane = v.iter().all(|&p| soup.points[p as usize].x == 1.0);
            // Cells 1, 3, 5, 7 are the x-high ones.
            if on_plane && c % 2 == 1 {
                fz[f] = 0;
            }
        }
    }
    let names = vec!["mid".to_string()];
    let opts = BuildOptions {
        renumber: false,
        baffle_pairs: false,
        face_zones: Some(FaceZoneInput {
            names: &names,
            face_zone: &fz,
        }),
    };
    let mesh = build_polymesh_with(&soup, &box_patch_specs(), &[], &opts).unwrap();
    let z = &mesh.face_zones[0];
    assert_eq!(z.faces.len(), 4);
    assert!(z.flip.iter().all(|&f| f));
    for &f in &z.faces {
        assert!((f as usize) < mesh.n_internal_faces());
    }
    // Written and checked by checkMesh with the zone.
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("fz");
    write_case(&case, &mesh, &WriteOptions::default()).unwrap();
    let out = check_mesh(&case, None);
    assert!(parse_check_mesh(&out).mesh_ok, "{out}");
    assert_eq!(
        hexdom::io::openfoam_read::read_polymesh(&case).unwrap(),
        mesh
    );
}

#[test]
fn reads_what_openfoam_itself_writes() {
    // OpenFOAM rewrites our ascii case in binary (foamFormatConvert), zones
    // included; hexdom's reader must read OpenFOAM's own files back to the
    // same mesh.
    let soup = block_2x2x2();
    let mut fz = vec![NO_ZONE; soup.n_faces()];
    for c in [1usize, 3] {
        for f in soup.cell_faces(c) {
            if soup
                .face(f)
                .iter()
                .all(|&p| soup.points[p as usize].x == 1.0)
            {
                fz[f] = 0;
            }
        }
    }
    let names = vec!["half".to_string()];
    let opts = BuildOptions {
        renumber: false,
        baffle_pairs: false,
        face_zones: Some(FaceZoneInput {
            names: &names,
            face_zone: &fz,
        }),
    };
    let mesh = build_polymesh_with(&soup, &box_patch_specs(), &["all".into()], &opts).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("conv");
    write_case(&case, &mesh, &WriteOptions::default()).unwrap();
    let cd = case.join("system/controlDict");
    let text = std::fs::read_to_string(&cd)
        .unwrap()
        .replace("writeFormat     ascii;", "writeFormat     binary;");
    std::fs::write(&cd, text).unwrap();
    run_foam("foamFormatConvert", &case, &["-constant"]);
    let faces = std::fs::read(case.join("constant/polyMesh/faces")).unwrap();
    assert!(
        String::from_utf8_lossy(&faces).contains("format      binary"),
        "not converted"
    );
    let back = hexdom::io::openfoam_read::read_polymesh(&case).unwrap();
    assert_eq!(back, mesh);
}
