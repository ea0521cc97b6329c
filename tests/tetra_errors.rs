//! Bad cavity boundaries are refused with errors that say what and where,
//! and a mesher that is not allowed to escalate reports its stuck front and
//! can write it for ParaView.

#[path = "tetra_util.rs"]
mod util;

use glam::DVec3;
use hexdom::tetra::{fill, DelaunayUse, TetInput, TetParams, TetraError};
use util::Shell;

fn cube(inward: bool) -> Shell {
    let mut s = Shell::default();
    s.box_faces(DVec3::ZERO, DVec3::ONE, [3, 3, 3], inward, &mut |i, j| {
        (i + j) % 2 == 0
    });
    s
}

#[test]
fn open_shell_is_refused() {
    let mut s = cube(true);
    s.tris.pop();
    let e = fill(
        &TetInput::new(&s.points, &s.tris),
        &|_| 0.3,
        &TetParams::default(),
    )
    .unwrap_err();
    assert!(matches!(e, TetraError::NotClosed { .. }), "{e}");
}

#[test]
fn outward_normals_are_refused() {
    let s = cube(false);
    let e = fill(
        &TetInput::new(&s.points, &s.tris),
        &|_| 0.3,
        &TetParams::default(),
    )
    .unwrap_err();
    assert!(matches!(e, TetraError::BadVolume { .. }), "{e}");
}

#[test]
fn bad_index_is_refused() {
    let mut s = cube(true);
    s.tris[0][1] = 10_000;
    let e = fill(
        &TetInput::new(&s.points, &s.tris),
        &|_| 0.3,
        &TetParams::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            TetraError::BadIndex {
                tri: 0,
                point: 10_000,
                ..
            }
        ),
        "{e}"
    );
}

/// The advance with no escalation and no rescue, and the Delaunay resort
/// as given.
fn no_rescue(delaunay: DelaunayUse) -> TetParams {
    TetParams {
        max_class: 0,
        max_restarts: 0,
        star_max_faces: 0,
        relaxed_rounds: 0,
        seal_rounds: 0,
        delaunay,
        ..TetParams::default()
    }
}

#[test]
fn stuck_front_is_reported_and_written() {
    let s = cube(true);
    let params = no_rescue(DelaunayUse::Off);
    // Closing a cube's corners needs tets below the strict quality bound,
    // so with no escalation and no rescue some faces must stay open.
    let e = fill(&TetInput::new(&s.points, &s.tris), &|_| 0.3, &params).unwrap_err();
    let TetraError::Stuck {
        ref faces,
        ref written,
        ..
    } = e
    else {
        panic!("expected Stuck, got {e}");
    };
    assert!(!faces.is_empty());
    // fill itself wrote the open front and says where.
    let w = written.as_ref().expect("fill writes the open front");
    assert!(e.to_string().contains(&w.display().to_string()), "{e}");
    let text = std::fs::read_to_string(w).unwrap();
    assert!(text.contains(&format!("POLYGONS {} {}", faces.len(), 4 * faces.len())));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("front.vtk");
    assert!(e.write_stuck_front(&path).unwrap());
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(&format!("POLYGONS {} {}", faces.len(), 4 * faces.len())));
}

#[test]
fn the_delaunay_resort_fills_what_the_crippled_advance_leaves_stuck() {
    // The advance of `stuck_front_is_reported_and_written`, with the
    // Delaunay resort on (the default): the cube is filled, its faces kept.
    let s = cube(true);
    let params = no_rescue(DelaunayUse::Resort);
    let f = fill(&TetInput::new(&s.points, &s.tris), &|_| 0.3, &params).unwrap();
    assert_eq!(f.stats.delaunay_fills, 1);
    hexdom::tetra::verify(&s.points, &s.tris, &f).unwrap();
    let vol: f64 = f
        .tets
        .iter()
        .map(|t| {
            let p = t.map(|i| {
                if (i as usize) < s.points.len() {
                    s.points[i as usize]
                } else {
                    f.new_points[i as usize - s.points.len()]
                }
            });
            (p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) / 6.0
        })
        .sum();
    let want = hexdom::tetra::enclosed_volume(&s.points, &s.tris);
    assert!((vol - want).abs() < 1e-9 * want, "{vol} vs {want}");
}

#[test]
fn fill_out_of_work_ends_stuck_at_once() {
    // A bound on the fill's total work: with none allowed, the fill stops
    // before its first tet and reports the whole front as open, at once.
    let s = cube(true);
    let params = TetParams {
        work_per_face: 0,
        seal_rounds: 0,
        delaunay: DelaunayUse::Off,
        ..TetParams::default()
    };
    let t0 = std::time::Instant::now();
    let e = fill(&TetInput::new(&s.points, &s.tris), &|_| 0.3, &params).unwrap_err();
    assert!(t0.elapsed().as_secs_f64() < 1.0);
    let TetraError::Stuck { ref faces, .. } = e else {
        panic!("expected Stuck, got {e}");
    };
    assert_eq!(faces.len(), s.tris.len());
    assert!(e.to_string().contains("front faces remain open"), "{e}");
}
