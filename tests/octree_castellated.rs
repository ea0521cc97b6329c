//! Castellated meshes (kept octree leaves only, exposed faces as a patch)
//! of a sphere in a box and of the blob, built into a polyMesh, written as
//! an OpenFOAM case and checked by OpenFOAM's own `checkMesh`.

mod octree_util;

use hexdom::geom::{Aabb, DVec3};
use hexdom::io::openfoam::{write_case, WriteOptions};
use hexdom::mesh::{build_polymesh, PatchKind, PatchSpec};
use hexdom::octree::stage::{run, OctreeStageParams};
use hexdom::octree::{EmitParams, Region, RootGrid};
use hexdom::sizing::{SizeField, SizingParams};
use hexdom::surface::Surface;
use octree_util::*;
use std::io::Read;
use std::process::Command;

/// A small ascii STL reader (gzip-compressed file), enough for the shared
/// test geometry; vertices are merged by exact coordinates.
fn read_ascii_stl_gz(path: &str) -> Surface {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut text = String::new();
    flate2::read::GzDecoder::new(f)
        .read_to_string(&mut text)
        .unwrap();
    let mut s = Surface {
        patch_names: vec!["wall".into()],
        ..Default::default()
    };
    let mut index = rustc_hash::FxHashMap::default();
    let mut corner = Vec::with_capacity(3);
    for line in text.lines() {
        let mut w = line.split_whitespace();
        if w.next() != Some("vertex") {
            continue;
        }
        let c: Vec<f64> = w.map(|x| x.parse().unwrap()).collect();
        let p = DVec3::new(c[0], c[1], c[2]);
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let id = *index.entry(key).or_insert_with(|| {
            s.points.push(p);
            (s.points.len() - 1) as u32
        });
        corner.push(id);
        if corner.len() == 3 {
            s.triangles.push([corner[0], corner[1], corner[2]]);
            s.patch.push(0);
            corner.clear();
        }
    }
    s
}

fn check_mesh(case: &std::path::Path) -> String {
    let out = Command::new("checkMesh")
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .expect("run checkMesh");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        text.contains("Mesh OK"),
        "checkMesh failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

/// Castellates the region of `surface` holding `seed` inside `domain`,
/// checks the soup, writes the case and runs checkMesh.
fn castellate_and_check(
    surface: &Surface,
    domain: Aabb,
    seed: DVec3,
    wall: f64,
    root: f64,
    band: f64,
) -> usize {
    let field = SizeField::new(
        surface,
        &SizingParams {
            wall_size: vec![wall],
            max_size: root,
            wall_band: band,
            ..Default::default()
        },
    )
    .unwrap();
    let region = Region {
        triangles: (0..surface.triangles.len() as u32).collect(),
        seed,
    };
    let params = OctreeStageParams {
        max_level: 30,
        clearance: 1.0,
        keep_inside: false,
        emit: EmitParams {
            domain_patches: [0, 1, 2, 3, 4, 5],
            exposed_patch: 6,
            zone: 0,
        },
    };
    let grid = RootGrid::fit_box(domain, root).unwrap();
    let st = run(surface, &region, &field, grid, None, &params).unwrap();
    let soup = &st.emitted.soup;
    assert!(soup.n_cells() > 1000, "{} cells", soup.n_cells());
    assert_cells_closed(soup);
    assert_internal_faces_match(soup);
    let faces: Vec<Vec<u32>> = st.emitted.exposed.iter().map(|f| f.verts.clone()).collect();
    assert_manifold(&faces);
    let hv: f64 = (0..soup.n_cells()).map(|c| cell_volume(soup, c)).sum();
    let lv: f64 = st
        .emitted
        .cell_leaf
        .iter()
        .map(|&i| st.tree.leaf_volume(i as usize))
        .sum();
    assert!((hv - lv).abs() < 1e-9 * lv);
    let names = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax", "octree"];
    let patches: Vec<PatchSpec> = names
        .iter()
        .map(|n| PatchSpec::new(*n, PatchKind::Patch))
        .collect();
    let mesh = build_polymesh(soup, &patches, &["fluid".to_string()]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case");
    write_case(&case, &mesh, &WriteOptions::default()).unwrap();
    let report = check_mesh(&case);
    assert!(report.contains(&format!("cells:            {}", soup.n_cells())));
    eprintln!(
        "{} cells, gap {:?}, removed for manifold {}",
        soup.n_cells(),
        st.carved.gap,
        st.carved.removed_manifold
    );
    st.carved.removed_manifold
}

#[test]
fn sphere_in_box_passes_check_mesh() {
    let s = icosphere(DVec3::new(0.05, -0.03, 0.02), 0.5, 3);
    let domain = Aabb::new(DVec3::new(-1.5, -1.0, -1.0), DVec3::new(2.5, 1.0, 1.0));
    castellate_and_check(&s, domain, DVec3::new(-1.4, 0.9, -0.9), 0.04, 0.5, 0.0);
}

#[test]
fn blob_outside_and_inside_pass_check_mesh() {
    let s = read_ascii_stl_gz("/work/shared/geometry/blob.stl.gz");
    assert_eq!(s.triangles.len(), 3072);
    let domain = Aabb::new(DVec3::new(-2.5, -2.0, -2.5), DVec3::new(2.0, 2.0, 1.5));
    let plain = castellate_and_check(&s, domain, DVec3::new(1.9, 1.9, 1.4), 0.06, 0.5, 0.0);
    // A flat size band along the wall keeps level jumps away from the
    // cavity, so far fewer leaves go for manifold repair.
    let banded = castellate_and_check(&s, domain, DVec3::new(1.9, 1.9, 1.4), 0.06, 0.5, 4.0);
    eprintln!("manifold repair: {plain} leaves without band, {banded} with");
    assert!(
        banded < plain,
        "band should reduce manifold repair: {banded} vs {plain}"
    );
    // Inside the body: a seed found by the parity test near its centroid.
    let c = s.points.iter().sum::<DVec3>() / s.points.len() as f64;
    assert!(inside_parity(&s, c), "blob centroid {c} should be inside");
    castellate_and_check(&s, domain, c, 0.05, 0.5, 2.0);
}

#[test]
fn blob_classification_matches_parity_at_every_uncut_centre() {
    let s = read_ascii_stl_gz("/work/shared/geometry/blob.stl.gz");
    let field = SizeField::new(
        &s,
        &SizingParams {
            wall_size: vec![0.12],
            max_size: 0.5,
            gradation: 1.5,
            ..Default::default()
        },
    )
    .unwrap();
    let domain = Aabb::new(DVec3::new(-2.0, -2.0, -2.0), DVec3::new(1.5, 1.5, 1.5));
    let tree = hexdom::octree::build(RootGrid::fit_box(domain, 0.5).unwrap(), &field, 30);
    let region = Region {
        triangles: (0..s.triangles.len() as u32).collect(),
        seed: DVec3::new(1.4, 1.4, 1.4),
    };
    let class = hexdom::octree::classify(&tree, &s, &region).unwrap();
    let mut n = [0usize; 3];
    for (i, &c) in class.iter().enumerate() {
        let p = tree.leaf_box(i).center();
        match c {
            hexdom::octree::LeafClass::Inside => {
                n[0] += 1;
                assert!(
                    !inside_parity(&s, p),
                    "fluid leaf {i} at {p} is inside the blob"
                );
            }
            hexdom::octree::LeafClass::Outside => {
                n[1] += 1;
                assert!(
                    inside_parity(&s, p),
                    "leaf {i} at {p} not reached but outside the blob"
                );
            }
            hexdom::octree::LeafClass::Cut => n[2] += 1,
        }
    }
    eprintln!(
        "blob classification: {n:?} (fluid, body, cut) of {}",
        tree.len()
    );
    assert!(n.iter().all(|&k| k > 20), "{n:?}");
}
