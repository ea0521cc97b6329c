//! A hemisphere sitting on a symmetry plane: the layer side faces on the
//! equator lie exactly on the plane and carry the plane's patch.

mod layers_common;

use hexdom::layers::{grow, LayerParams, LayerSpec, Side};
use hexdom::mesh::cells::NO_PATCH;
use layers_common::*;

#[test]
fn hemisphere_side_faces_lie_on_the_plane() {
    let (rings, m) = (8, 32);
    let s = hemisphere_on_plane(rings, m, 2.5);
    let spec = LayerSpec::geometric(8, 0.004, 1.2);
    let params = LayerParams {
        faces: (0..s.triangles.len() as u32)
            .filter(|&t| s.patch[t as usize] == 0)
            .map(|t| (t, Side::Normal))
            .collect(),
        specs: vec![Some(spec), None],
        ..LayerParams::default()
    };
    let layers = grow(&s, &params).expect("layers");
    check_layers(&layers, NO_PATCH);
    let r = &layers.report[0];
    println!("{r}");
    assert_eq!(layers.report.len(), 1);
    assert_eq!(r.faces_extruded, r.faces_requested);
    assert_eq!(r.layers_min, 8);
    assert_eq!(r.faces_short_of_layers, 0);
    // One side quad per equator edge and layer, all on z = 0 exactly, with
    // the symmetry patch.
    assert_eq!(layers.plane_side_faces.len(), m * 8);
    let cells = &layers.cells;
    for &(f, patch) in &layers.plane_side_faces {
        assert_eq!(patch, 1);
        assert_eq!(cells.face_patch[f as usize], 1);
        let fv = cells.face(f as usize);
        assert_eq!(fv.len(), 4);
        for &v in fv {
            assert_eq!(cells.points[v as usize].z, 0.0);
        }
        // Outward from the layers: pointing down, out of the fluid.
        let p = fv
            .iter()
            .map(|&v| cells.points[v as usize])
            .collect::<Vec<_>>();
        let n = (p[1] - p[0]).cross(p[3] - p[0]);
        assert!(n.z < 0.0);
    }
    // Every face with the symmetry patch is one of them.
    let n1 = cells.face_patch.iter().filter(|&&p| p == 1).count();
    assert_eq!(n1, m * 8);
}
