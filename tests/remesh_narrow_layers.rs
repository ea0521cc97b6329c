//! The layers on features narrower than their stack (issue 18): the cap
//! the pipeline puts on the stack there, and the per-feature count of how
//! much the layers thinned, on a strip between two feature curves.

use glam::DVec3;
use hexdom::surface::remesh::narrow::{count_layer_thinning, Narrow};
use hexdom::surface::remesh::sizing::across;

/// Two parallel feature curves 0.01 apart (a ledge) on a 3 × 3 square,
/// target 0.1, and a third curve far away.
fn strip() -> Narrow {
    let (a, b) = (DVec3::new(-1.0, -1.0, 0.0), DVec3::new(2.0, -1.0, 0.0));
    let (c, d) = (DVec3::new(2.0, 2.0, 0.0), DVec3::new(-1.0, 2.0, 0.0));
    let tris = [[a, b, c], [a, c, d]];
    let segs = [
        ([DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0)], 0),
        ([DVec3::new(0.0, 0.01, 0.0), DVec3::new(1.0, 0.01, 0.0)], 1),
        ([DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 0.0)], 2),
    ];
    Narrow::new(across(&tris, &[0.1, 0.1], &segs, true))
}

/// On the strip the cap is twice its width; it grows by the slope with
/// the distance from the nearest sample, and samples weighted 0 (here:
/// wedges, of which a strip has none) cap nothing.
#[test]
fn the_cap_is_graded_from_the_feature_width() {
    let n = strip();
    let on = n
        .graded_cap(DVec3::new(0.5, 0.0, 0.0), 1.0, 0.5, &|_| 2.0)
        .expect("on the strip");
    // Samples sit every quarter target along the curve: the nearest is at
    // most 0.0125 away, so the cap is 0.02 plus at most half of that.
    assert!((0.02..=0.02 + 0.5 * 0.0125 + 1e-12).contains(&on), "{on}");
    let far = n
        .graded_cap(DVec3::new(0.5, -0.2, 0.0), 1.0, 0.5, &|_| 2.0)
        .unwrap();
    assert!((far - (0.02 + 0.5 * 0.2)).abs() < 0.01, "{far}");
    assert!(n
        .graded_cap(DVec3::new(0.5, -0.2, 0.0), 0.05, 0.5, &|_| 2.0)
        .is_none());
    assert!(n
        .graded_cap(DVec3::new(0.5, 0.0, 0.0), 1.0, 0.5, &|a| if a.wedge {
            2.0
        } else {
            0.0
        })
        .is_none());
}

/// Faces on the strip count toward it (thinned where short of layers or
/// of the stack; the mean and least ratio kept), faces far off do not.
#[test]
fn thinning_is_counted_per_feature() {
    let n = strip();
    let mut feats = n.features.clone();
    assert_eq!(feats.len(), 1);
    let faces = [
        (DVec3::new(0.2, 0.005, 0.0), false, 1.0),
        (DVec3::new(0.4, 0.005, 0.0), false, 0.5),
        (DVec3::new(0.6, 0.005, 0.0), true, 0.0),
        (DVec3::new(0.5, 0.6, 0.0), true, 0.0),
    ];
    count_layer_thinning(&n, &mut feats, faces.into_iter());
    let f = &feats[0];
    assert_eq!((f.layer_faces, f.layer_faces_thinned), (3, 2));
    assert_eq!(f.layer_ratio_min, 0.0);
    assert!((f.layer_ratio_mean - 0.5).abs() < 1e-12, "{f:?}");
}
