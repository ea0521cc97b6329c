//! The octree stage for one region: build, classify, carve, drop the
//! islands, emit. Normally carved against the layer front so the cavity
//! can be filled; in castellated mode (`octree.only`) every inside leaf is
//! kept (made manifold) and the exposed faces get a patch of their own, for
//! looking at the octree in ParaView and checkMesh.

use super::carve::{carve, drop_islands, make_manifold, Carved};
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
    /// Castellated mode: keep every inside leaf instead of carving.
    pub keep_inside: bool,
    pub emit: EmitParams,
}

/// Everything the stage produced, for reporting and for the next stage.
#[derive(Clone, Debug)]
pub struct OctreeStage {
    pub tree: Octree,
    pub class: Vec<LeafClass>,
    pub carved: Carved,
    /// Kept leaves dropped because they were cut off from the largest
    /// face-connected set.
    pub islands: usize,
    pub emitted: Emitted,
    pub timing: StageTiming,
}

/// Seconds of each step of [`run`] (the build's two halves from
/// [`super::BuildTiming`]), for the report's rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTiming {
    pub build: super::BuildTiming,
    pub classify: f64,
    /// Carving (or, castellated, keeping the inside) and dropping islands.
    pub carve: f64,
    pub emit: f64,
}

impl OctreeStage {
    /// How many leaves were kept as hexahedra.
    pub fn n_kept(&self) -> usize {
        self.carved.kept.iter().filter(|&&k| k).count()
    }
}

/// Runs the octree stage on `region` of `surface` over `grid`: refines to
/// `field`, balances, classifies, carves against `front` (the
/// boundary-layer front; `None` = the region's own wall triangles), keeps
/// the largest connected set of kept leaves and emits it.
pub fn run(
    surface: &Surface,
    region: &Region,
    field: &SizeField,
    grid: RootGrid,
    front: Option<&TriangleSet>,
    params: &OctreeStageParams,
) -> Result<OctreeStage, OctreeError> {
    let (tree, build) = super::build_timed(grid, field, params.max_level);
    let t0 = std::time::Instant::now();
    let class = classify(&tree, surface, region)?;
    let t1 = std::time::Instant::now();
    let mut carved = if params.keep_inside {
        let mut kept: Vec<bool> = class.iter().map(|c| *c == LeafClass::Inside).collect();
        let extra = make_manifold(&tree, &mut kept);
        Carved {
            kept,
            removed_clearance: 0,
            removed_manifold: extra,
            gap: Default::default(),
        }
    } else {
        let own;
        let front = match front {
            Some(f) => f,
            None => {
                own = TriangleSet::new(surface, &region.triangles)?;
                &own
            }
        };
        carve(&tree, &class, front, params.clearance)?
    };
    let islands = drop_islands(&tree, &mut carved.kept);
    if islands > 0 {
        tracing::debug!("removed {islands} kept octants cut off from the core");
    }
    let t2 = std::time::Instant::now();
    let emitted = emit(&tree, &carved.kept, &params.emit);
    let timing = StageTiming {
        build,
        classify: (t1 - t0).as_secs_f64(),
        carve: (t2 - t1).as_secs_f64(),
        emit: t2.elapsed().as_secs_f64(),
    };
    Ok(OctreeStage {
        tree,
        class,
        carved,
        islands,
        emitted,
        timing,
    })
}
