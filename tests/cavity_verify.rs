//! The cavity verifies its own output before the fill: two layer fronts
//! that cross, and two fronts whose points nearly coincide (round a
//! baffle's free edge), are errors that name the stage and the place and
//! write the offending faces for ParaView; a clean cavity passes, and the
//! full check stays fast on a large cavity.

mod cavity_support;

use cavity_support::*;
use glam::DVec3;
use hexdom::cavity::{self, CavityError, CavityInput, CavityParams, TriOrigin};

/// 4×4×4 unit cubes without the centre 2×2×2: a hole [1,3]³.
fn block_with_hole() -> (Vec<DVec3>, Vec<cavity::OctantFace>) {
    let block = Block::new(
        cube_block(4, 1, |lo| lo.iter().all(|&c| (1..3).contains(&c))),
        1.0,
    );
    let faces = block.exposed_faces(([1.0; 3], [3.0; 3]));
    (block.points.clone(), faces)
}

/// A cavity of front triangles inside the block's hole (no domain planes).
fn inside_block<'a>(
    points: &'a [DVec3],
    front: &'a [[u32; 3]],
    faces: &'a [cavity::OctantFace],
) -> CavityInput<'a> {
    CavityInput {
        points,
        front,
        octant_faces: faces,
        planes: &[],
    }
}

fn params(dir: &std::path::Path) -> CavityParams {
    CavityParams {
        dump: Some(dir.join("offending.vtk")),
        ..Default::default()
    }
}

#[test]
fn crossing_layer_fronts_are_refused_naming_the_front() {
    let (mut points, faces) = block_with_hole();
    // Two bodies' fronts overlapping inside the hole: each shell is clean,
    // together they cross. No octant face is involved, so only the full
    // self-test (the default) sees it.
    let mut front = octahedron(&mut points, DVec3::new(1.8, 2.0, 2.0), 0.5);
    front.extend(octahedron(&mut points, DVec3::new(2.2, 2.0, 2.0), 0.5));
    let input = inside_block(&points, &front, &faces);
    let dir = tempfile::tempdir().unwrap();
    let err = cavity::extract(&input, &params(dir.path())).unwrap_err();
    let CavityError::SelfIntersection { clashes, dump, .. } = &err else {
        panic!("wrong error: {err}")
    };
    assert!(!clashes.is_empty());
    for c in clashes {
        assert!(matches!(
            c.origins,
            (TriOrigin::Front(_), TriOrigin::Front(_))
        ));
        // One triangle of each body.
        assert!((c.triangles.0 < 8) != (c.triangles.1 < 8), "{c:?}");
    }
    let msg = err.to_string();
    assert!(msg.contains("layer front triangle"), "{msg}");
    let path = dump.as_ref().unwrap().as_ref().unwrap();
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    assert!(std::fs::read_to_string(path).unwrap().contains("POLYGONS"));

    // Apart, the same two bodies make a valid cavity.
    let mut points = points[..points.len() - 12].to_vec();
    let mut front = octahedron(&mut points, DVec3::new(1.5, 2.0, 2.0), 0.4);
    front.extend(octahedron(&mut points, DVec3::new(2.5, 2.0, 2.0), 0.4));
    let input = inside_block(&points, &front, &faces);
    let cav = cavity::extract(&input, &params(dir.path())).unwrap();
    assert_eq!(cav.shells.len(), 3);
}

/// A wall triangle with no layers over it on either side (a baffle whose
/// layers were cut to none on both sides, or on its one layered side) is in
/// the front once per side: twice. The two copies pair up edge for edge,
/// so the shell check alone passes them as a flat closed shell of zero
/// volume, which no tetrahedra fill. The cavity refuses it by name, before
/// the fill, with the place and the dump.
#[test]
fn a_wall_triangle_bare_on_both_sides_is_refused() {
    let (mut points, faces) = block_with_hole();
    let mut front = octahedron(&mut points, DVec3::new(1.6, 2.0, 2.0), 0.3);
    let n = points.len() as u32;
    let plate = [
        DVec3::new(2.3, 1.5, 2.1),
        DVec3::new(2.8, 1.6, 2.1),
        DVec3::new(2.5, 2.6, 2.2),
    ];
    points.extend(plate);
    let (a, b) = ([n, n + 1, n + 2], [n, n + 2, n + 1]);
    let shells = cavity::check_shells(&points, &[a, b]).expect("a flat closed shell");
    assert_eq!(shells.len(), 1);
    assert_eq!(shells[0].volume, 0.0);
    front.extend([a, b]);
    let input = inside_block(&points, &front, &faces);
    let dir = tempfile::tempdir().unwrap();
    let err = cavity::extract(&input, &params(dir.path())).unwrap_err();
    let CavityError::TwoSidedWall { pairs, at, dump } = &err else {
        panic!("wrong error: {err}")
    };
    assert_eq!(pairs, &[(8, 9)]);
    let centre = plate.iter().sum::<DVec3>() / 3.0;
    assert!(at.distance(centre) < 1e-12, "{at}");
    let msg = err.to_string();
    assert!(msg.contains("1 wall triangles from both sides"), "{msg}");
    assert!(msg.contains("layer front triangles 8 and 9"), "{msg}");
    let path = dump.as_ref().unwrap().as_ref().unwrap();
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    // Once, on one side only (layers on the other), it is a wall.
    front.pop();
    assert!(!matches!(
        cavity::extract(&inside_block(&points, &front, &faces), &params(dir.path())),
        Err(CavityError::TwoSidedWall { .. })
    ));
}

#[test]
fn nearly_coincident_front_points_are_refused_with_the_distance() {
    let (mut points, faces) = block_with_hole();
    // Two octahedra whose tips are 1e-9 apart (local size ~0.57): no clash,
    // but no tetrahedron can join them well.
    let r = 0.4 - 0.5e-9;
    let mut front = octahedron(&mut points, DVec3::new(1.6, 2.0, 2.0), r);
    front.extend(octahedron(&mut points, DVec3::new(2.4, 2.0, 2.0), r));
    let input = inside_block(&points, &front, &faces);
    let dir = tempfile::tempdir().unwrap();
    let err = cavity::extract(&input, &params(dir.path())).unwrap_err();
    let CavityError::ClosePoints {
        pairs, points: at, ..
    } = &err
    else {
        panic!("wrong error: {err}")
    };
    assert_eq!(pairs.len(), 1, "{err}");
    let (pair, oa, ob) = pairs[0];
    assert!(matches!(
        (oa, ob),
        (TriOrigin::Front(_), TriOrigin::Front(_))
    ));
    assert!((pair.distance - 1e-9).abs() < 1e-12, "{}", pair.distance);
    assert!((at[0].0 - DVec3::new(2.0, 2.0, 2.0)).length() < 1e-6);
    let msg = err.to_string();
    assert!(
        msg.contains("nearly coincide") && msg.contains("apart"),
        "{msg}"
    );
    // With the check off the topology and embedding pass.
    let off = CavityParams {
        close_ratio: 0.0,
        ..params(dir.path())
    };
    assert!(cavity::extract(&input, &off).is_ok());
}

/// A cavity of about 200 k triangles (a fine sphere in a carved block) is
/// checked in full; prints the time (no timing assertion: a benchmark).
#[test]
fn large_cavity_check_is_complete() {
    let (mut points, faces) = block_with_hole();
    let front = geosphere(&mut points, DVec3::splat(2.0), 0.8, 158, false);
    let input = inside_block(&points, &front, &faces);
    let t = std::time::Instant::now();
    let cav = cavity::extract(&input, &CavityParams::default()).unwrap();
    println!(
        "cavity check: {} triangles in {:.3} s",
        cav.triangles.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(cav.triangles.len() > front.len());
    assert_eq!(cav.shells.len(), 2);
}
