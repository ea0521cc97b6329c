//! Layers at hard places: a sharp thin wedge (edges too sharp for one
//! direction), a baffle layered on both sides, a domain plane close by, an
//! open edge sliding on a domain plane, and the last layer sized toward the
//! surface.

mod layers_common;

use glam::DVec3;
use hexdom::layers::{grow, DomainPlane, LayerParams, LayerSpec, Side};
use hexdom::mesh::cells::NO_PATCH;
use hexdom::surface::Surface;
use layers_common::*;

#[test]
fn sharp_wedge_grows_fans_round_its_edges() {
    // The base edges (normals 169° apart) fan; all faces keep all layers,
    // at the requested first height.
    let s = flat_tet();
    let params = LayerParams::all_faces(&s, LayerSpec::geometric(6, 0.002, 1.2));
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    assert_front_closed(&layers);
    assert_volume_conserved(&layers, &s);
    let r = &layers.report[0];
    println!(
        "{r}\n{} fanned edges, {} fan cells",
        layers.fan_edges, layers.fan_cells
    );
    // Three base edges of 8 segments each.
    assert_eq!(layers.fan_edges, 24);
    assert!(layers.fan_cells > 0);
    assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
    assert_eq!(r.layers_min, 6, "{r}");
    assert!((r.first_height_min / 0.002 - 1.0).abs() < 0.01, "{r}");
    assert!((r.first_height_max / 0.002 - 1.0).abs() < 0.01, "{r}");
}

#[test]
fn sharp_wedge_without_fans_never_inverts() {
    let s = flat_tet();
    let mut params = LayerParams::all_faces(&s, LayerSpec::geometric(6, 0.002, 1.2));
    params.fan_angle = 180.0;
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    assert_eq!(layers.fan_edges, 0);
    let r = &layers.report[0];
    println!("{r}");
    // The sharp edges are cut back and reported; the flat middle keeps all.
    assert!(
        r.cut_by_scale_limit + r.cut_by_validity + r.cut_by_front > 0,
        "{r}"
    );
    assert!(r.faces_extruded * 2 > r.faces_requested, "{r}");
    assert_eq!(r.faces_requested - r.faces_extruded, layers.bare_wall.len());
}

#[test]
fn baffle_layered_on_both_sides() {
    // A 1 x 1 plate in z = 0, layered on both sides: the layers wrap round
    // its free edges (a half-turn fan at each), nothing is left open.
    let plate = Surface {
        points: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        patch: vec![0, 0],
        patch_names: vec!["baffle".into()],
    };
    let s = subdivide(&plate, 3);
    let nt = s.triangles.len();
    let mut params = LayerParams::all_faces(&s, LayerSpec::geometric(4, 0.01, 1.2));
    params
        .faces
        .extend((0..nt as u32).map(|t| (t, Side::Against)));
    params.open_side_patch = 1;
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    let boundary_edges = 4 * 8;
    assert_eq!(layers.fan_edges, boundary_edges);
    assert_eq!(layers.cells.n_cells(), 2 * nt * 4 + layers.fan_cells);
    let r = &layers.report[0];
    assert_eq!(r.faces_requested, 2 * nt);
    assert_eq!(r.layers_min, 4);
    // Both sides alike: as many layer points above the plate as below;
    // those in its plane are the fans' middle rays, outside the plate.
    let p = &layers.cells.points[s.points.len()..];
    assert_eq!(
        p.iter().filter(|q| q.z > 0.0).count(),
        p.iter().filter(|q| q.z < 0.0).count()
    );
    let inside = |x: f64| (0.0..=1.0).contains(&x);
    assert!(p
        .iter()
        .filter(|q| q.z == 0.0)
        .all(|q| !inside(q.x) || !inside(q.y)));
    assert!(p.iter().any(|q| q.z == 0.0));
    // No open side: no face gets the open-side patch.
    let side = layers.cells.face_patch.iter().filter(|&&x| x == 1).count();
    assert_eq!(side, 0);
}

/// The same plate with its edge x = 0 on a domain plane: the edge on the
/// plane is not folded (each side's stack ends in side faces on it, with
/// its patch), while the three free edges fold, the two that run into the
/// plane with their fans' last arcs slid on it. No layer point leaves the
/// domain, and every point grown from a wall point on the plane stays on
/// it bit for bit.
#[test]
fn baffle_touching_a_domain_plane_folds_up_to_it() {
    let plate = Surface {
        points: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        patch: vec![0, 0],
        patch_names: vec!["baffle".into()],
    };
    let s = subdivide(&plate, 3);
    let nt = s.triangles.len();
    let mut params = LayerParams::all_faces(&s, LayerSpec::geometric(4, 0.01, 1.2));
    params
        .faces
        .extend((0..nt as u32).map(|t| (t, Side::Against)));
    params.open_side_patch = 1;
    params.domain.push(DomainPlane {
        point: DVec3::ZERO,
        normal: DVec3::X,
        patch: 2,
    });
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    // The 24 free edges fold; the 8 on the plane do not.
    assert_eq!(layers.fan_edges, 24);
    assert!(layers.cells.points.iter().all(|p| p.x >= 0.0));
    // Side quads on the plane: per plane edge, layer and side, plus each
    // plane end's fan of m segments per layer. No side is left open.
    let on = |x: u32| layers.cells.face_patch.iter().filter(|&&p| p == x).count();
    assert_eq!(on(1), 0);
    let ends = on(2) - 2 * 8 * 4;
    assert!(on(2) > 2 * 8 * 4 && ends % (2 * 4) == 0, "{}", on(2));
    let m = ends / (2 * 4);
    // On the plane: its 9 wall points, 4 levels of the two columns at each
    // of its 7 inner points and of the m + 1 rays at each end.
    let on_plane = layers.cells.points.iter().filter(|p| p.x == 0.0).count();
    assert_eq!(on_plane, 9 + 7 * 2 * 4 + 2 * (m + 1) * 4);
}

#[test]
fn domain_plane_limits_the_layers() {
    let s = icosphere(3, 1.0, DVec3::ZERO, 0);
    let mut params = LayerParams::all_faces(&s, LayerSpec::geometric(8, 0.004, 1.2));
    params.domain.push(DomainPlane {
        point: DVec3::new(1.03, 0.0, 0.0),
        normal: -DVec3::X,
        patch: 1,
    });
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    let r = &layers.report[0];
    println!("{r}");
    assert!(r.cut_by_proximity > 0);
    assert!(layers.cells.points.iter().all(|p| p.x < 1.03));
}

#[test]
fn open_hemisphere_slides_on_a_domain_plane() {
    // The hemisphere alone (no plane triangles), its equator on the domain
    // plane z = 0.
    let full = hemisphere_on_plane(6, 24, 2.0);
    let keep: Vec<usize> = (0..full.triangles.len())
        .filter(|&t| full.patch[t] == 0)
        .collect();
    let s = Surface {
        points: full.points.clone(),
        triangles: keep.iter().map(|&t| full.triangles[t]).collect(),
        patch: vec![0; keep.len()],
        patch_names: vec!["hemisphere".into()],
    };
    let mut params = LayerParams::all_faces(&s, LayerSpec::geometric(5, 0.004, 1.2));
    params.domain.push(DomainPlane {
        point: DVec3::ZERO,
        normal: DVec3::Z,
        patch: 7,
    });
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    println!("{}", layers.report[0]);
    assert_eq!(layers.plane_side_faces.len(), 24 * 5);
    for &(f, patch) in &layers.plane_side_faces {
        assert_eq!(patch, 7);
        for &v in layers.cells.face(f as usize) {
            assert_eq!(layers.cells.points[v as usize].z, 0.0);
        }
    }
    assert_eq!(layers.report[0].layers_min, 5);
}

#[test]
fn last_layer_grows_toward_the_surface_size() {
    let s = icosphere(2, 1.0, DVec3::ZERO, 0);
    let mut spec = LayerSpec::geometric(5, 0.002, 1.2);
    spec.last_layer_to_surface = Some(0.5);
    let layers = grow(&s, &LayerParams::all_faces(&s, spec)).expect("layers");
    check_layers(&layers, NO_PATCH);
    let geo = 0.002 * 1.2f64.powi(4);
    // Edges are about 0.3 long: the target 0.15 is past the 2.5x jump cap.
    for &h in &layers.front_last_height {
        assert!((h / (2.5 * geo) - 1.0).abs() < 0.02, "{h} vs {}", 2.5 * geo);
    }
}
