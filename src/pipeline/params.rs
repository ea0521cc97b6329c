//! The case's settings translated for each stage: one function per stage
//! builds that stage's parameters from the case (and what the run knows:
//! the patch table, the domain box, the region's faces), so the region's
//! driver only calls the stages.

use super::patches::PatchTable;
use crate::cavity::{self, CavityParams};
use crate::config::{Case, LayerSide, LoadedCase, Shortfall};
use crate::geom::{Aabb, DVec3};
use crate::layers::{self, LayerParams, LayerSpec};
use crate::mesh::NO_PATCH;
use crate::octree::{stage::OctreeStageParams, EmitParams};
use crate::sizing::{self, SizingParams};
use crate::surface::Surface;
use crate::tetra::TetParams;

/// Deepest octree level a leaf may reach.
pub const MAX_LEVEL: u8 = 20;

/// The six planes of the domain box, built once for the layers (normals
/// into the box) and the cavity (caps on them), in the order x-min, x-max,
/// y-min, y-max, z-min, z-max.
#[derive(Clone, Debug, Default)]
pub struct DomainPlanes {
    pub layers: Vec<layers::DomainPlane>,
    pub cavity: Vec<cavity::DomainPlane>,
}

impl DomainPlanes {
    /// The planes of the case's domain box with their patches; none without
    /// a box.
    pub fn of(case: &Case, table: &PatchTable) -> DomainPlanes {
        let (Some(d), Some(ids)) = (&case.domain, &table.box_side) else {
            return DomainPlanes::default();
        };
        let (min, max): (DVec3, DVec3) = (d.min.into(), d.max.into());
        let mut out = DomainPlanes::default();
        for (k, &patch) in ids.iter().enumerate() {
            let (axis, is_max) = (k / 2, k % 2 == 1);
            let e = DVec3::AXES[axis];
            out.layers.push(layers::DomainPlane {
                point: if is_max { max } else { min },
                normal: if is_max { -e } else { e },
                patch,
            });
            out.cavity.push(cavity::DomainPlane {
                axis,
                value: if is_max { d.max[axis] } else { d.min[axis] },
                patch,
            });
        }
        out
    }
}

/// Wall size of each surface patch: its `size`, else `sizing.default_size`,
/// else a fiftieth of the surface's extent.
pub fn wall_sizes(lc: &LoadedCase, surface: &Surface) -> Vec<f64> {
    let extent = Aabb::from_points(surface.points.iter())
        .size()
        .max_element();
    let fallback = lc.case.sizing.default_size.unwrap_or(extent / 50.0);
    surface
        .patch_names
        .iter()
        .map(|n| {
            lc.case
                .patches
                .get(n)
                .and_then(|p| p.size)
                .unwrap_or(fallback)
        })
        .collect()
}

/// The boundary-layer stack's requested thickness per patch (0 without
/// layers): the size field holds the wall size over it, so the octree's
/// finest leaves reach past the layer front they face.
pub fn wall_offsets(lc: &LoadedCase, surface: &Surface) -> Vec<f64> {
    surface
        .patch_names
        .iter()
        .map(|n| {
            layer_spec(lc, n).map_or(0.0, |(spec, _)| {
                super::surface_input::stack_thickness(&spec)
            })
        })
        .collect()
}

/// The layer spec of a patch, when it has layers.
pub fn layer_spec(lc: &LoadedCase, name: &str) -> Option<(LayerSpec, LayerSide)> {
    let l = lc.case.patches.get(name)?.layers.as_ref()?;
    let first = match (l.first_height, l.total_thickness) {
        (Some(h), _) => h,
        // From the total thickness: the first height of a geometric stack.
        (None, Some(t)) => {
            let r = l.growth;
            if (r - 1.0).abs() < 1e-12 {
                t / l.count as f64
            } else {
                t * (r - 1.0) / (r.powi(l.count as i32) - 1.0)
            }
        }
        (None, None) => return None,
    };
    let mut spec = LayerSpec::geometric(l.count, first, l.growth);
    spec.shortfall = match l.shortfall {
        Shortfall::ReduceCount => layers::Shortfall::KeepFirstHeight,
        Shortfall::Scale => layers::Shortfall::ScaleAll,
    };
    Some((spec, l.side))
}

/// The layer stage's parameters: the faces to extrude with their specs,
/// the case's `[layers]` settings, the domain planes; in layer-only mode
/// the front and the open sides go to `front_patch`.
pub fn layer_params(
    case: &Case,
    faces: Vec<(u32, layers::Side)>,
    specs: Vec<Option<LayerSpec>>,
    planes: &DomainPlanes,
    zone: u32,
    front_patch: Option<u32>,
) -> LayerParams {
    let mut lp = LayerParams {
        faces,
        specs,
        zone,
        domain: planes.layers.clone(),
        ..LayerParams::default()
    };
    if let Some(a) = case.layers.fan_angle {
        lp.fan_angle = a;
    }
    if let Some(r) = case.layers.blend_rings {
        lp.blend_rings = r;
    }
    if case.layers.quads.unwrap_or(true) {
        lp.quads = Some(layers::QuadParams {
            pyramids: case.layers.pyramids.unwrap_or(true),
            ..Default::default()
        });
    }
    if let Some(f) = case.layers.max_fill {
        lp.proximity_fraction = f;
    }
    if let Some(p) = front_patch {
        lp.front_patch = p;
        lp.open_side_patch = p;
    }
    lp
}

/// Octree leaves take the level nearest to the size in log scale (edges
/// up to √2 times the size): a 0.04 wall size gets leaves of 0.05 next to
/// its front triangles of 0.04, not of 0.025.
pub const LEAF_RATIO: f64 = std::f64::consts::SQRT_2;

/// `sizing.cells_between_levels` when neither it nor `sizing.gradation`
/// is given (snappyHexMesh's usual `nCellsBetweenLevels`).
pub const CELLS_BETWEEN_LEVELS: u32 = 3;

/// The size field's gradation: `sizing.gradation`, else the one that keeps
/// `sizing.cells_between_levels` leaves of each size.
pub fn gradation(case: &Case) -> f64 {
    case.sizing.gradation.unwrap_or_else(|| {
        let n = case
            .sizing
            .cells_between_levels
            .unwrap_or(CELLS_BETWEEN_LEVELS);
        sizing::gradation_for_cells_between_levels(n as f64, LEAF_RATIO)
    })
}

/// The size field's parameters: the wall sizes, the case's `[sizing]` and
/// refinement zones; the largest size is `sizing.max_size`, else a tenth of
/// `extent`.
pub fn sizing_params(case: &Case, wall_size: Vec<f64>, extent: f64) -> SizingParams {
    let smallest = wall_size.iter().cloned().fold(f64::INFINITY, f64::min);
    SizingParams {
        gradation: gradation(case),
        leaf_ratio: LEAF_RATIO,
        max_size: case.sizing.max_size.unwrap_or(extent / 10.0),
        // A flat band of wall size along the walls keeps level jumps away
        // from the cavity, but makes thin separate pockets the frontal
        // mesher can get stuck in; off until that is robust.
        wall_band: 0.0,
        wall_offset: vec![],
        zones: case.refinement.iter().map(zone_of).collect(),
        curvature: case
            .sizing
            .curvature_cells_per_radian
            .map(|c| sizing::CurvatureRefinement {
                cells_per_radian: c,
                min_size: smallest / 4.0,
            }),
        gap: case.sizing.gap_cells.map(|c| sizing::GapRefinement {
            cells_across: c,
            min_size: smallest / 4.0,
        }),
        wall_size,
    }
}

/// `octree.carve_distance` when not given: kept leaves at least this many
/// of their edges from the layer front. With the carve's tight clearance
/// test the mean gap comes to about 0.8 edges more (sphere 1.18, SUBOFF
/// 1.09). Closer (0.38 or less) the half SUBOFF's tail tip gets a 67°
/// tetrahedron face where the front closes on the symmetry plane.
pub const CARVE_DISTANCE: f64 = 0.39;

/// The octree stage's parameters: `octree.carve_distance`, the box sides'
/// patches; in castellated mode the inside leaves are kept and their
/// exposed faces go to `exposed_patch`, otherwise the exposed faces stay
/// unpatched for the cavity to replace.
pub fn octree_params(
    case: &Case,
    table: &PatchTable,
    zone: u32,
    exposed_patch: Option<u32>,
) -> OctreeStageParams {
    OctreeStageParams {
        max_level: MAX_LEVEL,
        clearance: case.octree.carve_distance.unwrap_or(CARVE_DISTANCE),
        keep_inside: exposed_patch.is_some(),
        emit: EmitParams {
            domain_patches: table.box_side.unwrap_or([NO_PATCH; 6]),
            exposed_patch: exposed_patch.unwrap_or(NO_PATCH),
            zone,
        },
    }
}

/// The cavity's parameters: the defaults, with the offending faces of a
/// failed check written to the temporary folder under the region's name.
pub fn cavity_params(region: &str) -> CavityParams {
    CavityParams {
        dump: Some(std::env::temp_dir().join(format!("hexdom_{region}_cavity.vtk"))),
        ..Default::default()
    }
}

/// The frontal mesher's parameters: the defaults, with
/// `tetra.quality_sweeps` for both the smoothing sweeps and the flips.
pub fn tet_params(case: &Case) -> TetParams {
    let mut tp = TetParams::default();
    if let Some(s) = case.tetra.quality_sweeps {
        tp.smooth_sweeps = s;
        tp.flip_passes = s;
    }
    tp
}

/// How the fill's tets are merged into polyhedra, or `None` with
/// `tetra.merge = false`.
pub fn merge_params(case: &Case) -> Option<crate::tetra::merge::MergeParams> {
    case.tetra
        .merge
        .unwrap_or(true)
        .then(crate::tetra::merge::MergeParams::default)
}

/// The bounding box of the region's walls, and the extent the octree's
/// grid and the largest size follow: the domain box's, else the walls'.
pub fn region_extent(case: &Case, surface: &Surface, tris: &[u32]) -> (Aabb, Option<Aabb>, f64) {
    let domain_box = case
        .domain
        .as_ref()
        .map(|d| Aabb::new(d.min.into(), d.max.into()));
    let region_box = Aabb::from_points(
        tris.iter()
            .flat_map(|&t| surface.triangles[t as usize])
            .map(|v| &surface.points[v as usize]),
    );
    let extent = domain_box.unwrap_or(region_box).size().max_element();
    (region_box, domain_box, extent)
}

fn zone_of(z: &crate::config::RefinementZone) -> sizing::RefinementZone {
    use crate::config::RefinementZone as Z;
    use sizing::ZoneShape;
    let (shape, size) = match z {
        Z::Box { min, max, size } => (
            ZoneShape::Box {
                min: (*min).into(),
                max: (*max).into(),
            },
            size,
        ),
        Z::Sphere {
            center,
            radius,
            size,
        } => (
            ZoneShape::Sphere {
                centre: (*center).into(),
                radius: *radius,
            },
            size,
        ),
        Z::Cylinder {
            p0,
            p1,
            radius,
            size,
        } => (
            ZoneShape::Cylinder {
                a: (*p0).into(),
                b: (*p1).into(),
                radius: *radius,
            },
            size,
        ),
    };
    sizing::RefinementZone { shape, size: *size }
}
