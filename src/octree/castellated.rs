//! The octree stage run alone for one region: build, classify, carve and
//! emit, with the exposed faces as a patch (castellated mode, for looking
//! at the octree in ParaView and checkMesh), or left unpatched for the
//! cavity stage to match.

use super::carve::{carve, Carved};
use super::classify::{classify, LeafClass, Region, TriangleSet};
use super::emit::{emit, EmitParams, Emitted};
use super::tree::{Octree, OctreeError, RootGrid};
use crate::sizing::SizeField;
use crate::surface::Surface;

/// Parameters of the whole octree stage for one region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OctreeStageParams {
    /// Deepest level a leaf may reach (capped by the tree's depth).
    pub max_level: u8,
    /// Kept leaves stay at least this many own edges from the front.
    pub clearance: f64,
    pub emit: EmitParams,
}

/// Everything the stage produced, for reporting and for the next stage.
#[derive(Clone, Debug)]
pub struct OctreeStage {
    pub tree: Octree,
    pub class: Vec<LeafClass>,
    pub carved: Carved,
    pub emitted: Emitted,
}

/// Runs the octree stage on `region` of `surface` over `grid`: refines to
/// `field`, balances, classifies, carves against `front` (the
/// boundary-layer front; `None` = the region's own wall triangles) and
/// emits the kept leaves.
pub fn run(
    surface: &Surface,
    region: &Region,
    field: &SizeField,
    grid: RootGrid,
    front: Option<&TriangleSet>,
    params: &OctreeStageParams,
) -> Result<OctreeStage, OctreeError> {
    let tree = super::build(grid, field, params.max_level);
    let class = classify(&tree, surface, region)?;
    let own;
    let front = match front {
        Some(f) => f,
        None => {
            own = TriangleSet::new(surface, &region.triangles)?;
            &own
        }
    };
    let carved = carve(&tree, &class, front, params.clearance)?;
    let emitted = emit(&tree, &carved.kept, &params.emit);
    Ok(OctreeStage {
        tree,
        class,
        carved,
        emitted,
    })
}
