//! End to end: the remeshed building grows boundary layers on every face.

use hexdom::layers::{grow, LayerParams, LayerSpec, Shortfall};
use hexdom::surface::read::read_surface;
use hexdom::surface::remesh::{remesh, RemeshParams};
use std::path::Path;

#[test]
fn remeshed_building_grows_layers_on_every_face() {
    let input = read_surface(Path::new("/work/shared/geometry/building_wtc2.obj.gz"))
        .expect("read")
        .0;
    let (out, _) = remesh(&input, &RemeshParams::uniform(&input, 0.01)).expect("remesh");
    let spec = LayerSpec {
        layers: 5,
        first_height: 0.001,
        growth: 1.2,
        total_thickness: None,
        last_layer_to_surface: None,
        shortfall: Shortfall::KeepFirstHeight,
    };
    let layers = grow(&out, &LayerParams::all_faces(&out, spec)).expect("layers");
    let requested: usize = layers.report.iter().map(|r| r.faces_requested).sum();
    let extruded: usize = layers.report.iter().map(|r| r.faces_extruded).sum();
    println!("{extruded} of {requested} faces layered");
    assert_eq!(requested, out.triangles.len());
    assert_eq!(extruded, requested, "faces without layers");
}
