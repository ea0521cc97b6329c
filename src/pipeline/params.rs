//! The case's settings translated for each stage: [`RegionParams::from_case`]
//! builds every stage's parameters for one region from the case (and what
//! the run knows: the patch table, the domain planes, the region's walls),
//! each stage's own struct, as snappyHexMesh builds one parameter object per
//! phase, so the region's driver only hands them to the stages. The
//! stage-only modes are a [`StopAfter`] flag.

use super::patches::PatchTable;
use crate::cavity::{self, CavityParams};
use crate::config::{Case, LayerSide, LoadedCase, Shortfall};
use crate::geom::{Aabb, DVec3};
use crate::layers::{self, LayerParams, LayerSpec, PyramidParams};
use crate::mesh::NO_PATCH;
use crate::octree::{stage::OctreeStageParams, EmitParams, RootGrid};
use crate::sizing::{self, SizingParams};
use crate::surface::regions::{Region, RegionSet, Side};
use crate::surface::remesh::narrow::Narrow;
use crate::surface::Surface;
use crate::tetra::{merge::MergeParams, TetParams};
use rustc_hash::{FxHashMap, FxHashSet};

/// Deepest octree level a leaf may reach.
pub const MAX_LEVEL: u8 = 20;

/// Where a stage-only mode stops, and the patch it shows its faces on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopAfter {
    /// `layers.only`: the layer stacks, front and open sides on the patch.
    Layers { front_patch: u32 },
    /// `octree.only`: the castellated octree, exposed faces on the patch.
    Octree { exposed_patch: u32 },
}

/// What every region's run shares: the case, the joined surface and its
/// regions, and what the run built from the case once.
pub struct RegionJob<'a> {
    pub lc: &'a LoadedCase,
    pub surface: &'a Surface,
    pub set: &'a RegionSet,
    pub table: &'a PatchTable,
    pub planes: &'a DomainPlanes,
    pub stop: Option<StopAfter>,
    /// The remesher's narrow features (see `surface::remesh::narrow`).
    pub narrow: Option<&'a Narrow>,
    /// Whether each region of `set` is meshed in this run (by index).
    pub meshed: &'a [bool],
}

/// Every stage's parameters for one region, each in the stage's own
/// struct, built once by [`RegionParams::from_case`].
pub struct RegionParams {
    /// The region's walls: layered or bare, and each patch's layer spec.
    pub walls: Walls,
    /// `None` where no wall of the region is layered, or in `octree.only`.
    pub layers: Option<LayerParams>,
    pub sizing: SizingParams,
    /// The octree's root cubes: over the domain box, else round the walls.
    pub grid: RootGrid,
    pub octree: OctreeStageParams,
    pub pyramids: PyramidParams,
    pub cavity: CavityParams,
    pub tetra: TetParams,
    /// `None` with `tetra.merge = false`.
    pub merge: Option<MergeParams>,
}

impl RegionParams {
    /// The parameters of region `region` (named `name`, cell zone `zone`,
    /// wall triangles `tris`, each once) of the job's region set. Fails on
    /// a case the region cannot be meshed with (a bare baffle, no room for
    /// the octree's grid).
    pub fn from_case(
        job: &RegionJob,
        region: &Region,
        tris: &[u32],
        name: &str,
        zone: u32,
    ) -> anyhow::Result<RegionParams> {
        let case = &job.lc.case;
        let walls = Walls::of(job, region, name)?;
        let octree_only = matches!(job.stop, Some(StopAfter::Octree { .. }));
        let layers =
            (!walls.layered.is_empty() && !octree_only).then(|| layer_params(job, &walls, zone));
        let (region_box, domain_box, extent) = region_extent(case, job.surface, tris);
        let mut sp = sizing_params(case, wall_sizes(job.lc, job.surface), extent);
        sp.wall_offset = wall_offsets(job.lc, job.surface);
        let grid = match domain_box {
            Some(b) => RootGrid::fit_box(b, sp.max_size)?,
            None => RootGrid::cube_around(region_box, 0.05)?,
        };
        let exposed_patch = match job.stop {
            Some(StopAfter::Octree { exposed_patch }) => Some(exposed_patch),
            _ => None,
        };
        Ok(RegionParams {
            walls,
            layers,
            sizing: sp,
            grid,
            octree: octree_params(case, job.table, zone, exposed_patch),
            pyramids: PyramidParams::default(),
            cavity: cavity_params(name),
            tetra: tet_params(case),
            merge: merge_params(case),
        })
    }
}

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
fn wall_sizes(lc: &LoadedCase, surface: &Surface) -> Vec<f64> {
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
fn wall_offsets(lc: &LoadedCase, surface: &Surface) -> Vec<f64> {
    surface
        .patch_names
        .iter()
        .map(|n| layer_spec(lc, n).map_or(0.0, |(spec, _)| spec.requested_thickness()))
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

/// The layer stage's parameters: the region's layered faces with their
/// specs, the case's `[layers]` settings, the domain planes, the faces
/// with cells beyond kept triangles, and with `sizing.feature_size` the
/// caps on narrow features ([`narrow_caps`]); in layer-only mode the front
/// and the open sides go to the mode's patch.
fn layer_params(job: &RegionJob, walls: &Walls, zone: u32) -> LayerParams {
    let case = &job.lc.case;
    let mut lp = LayerParams {
        faces: walls.layered.clone(),
        specs: walls.specs.clone(),
        zone,
        domain: job.planes.layers.clone(),
        keep_triangles: walls.shared.clone(),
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
    if let Some(StopAfter::Layers { front_patch }) = job.stop {
        lp.front_patch = front_patch;
        lp.open_side_patch = front_patch;
    }
    // The caps go with the remesher's size cap on narrow features
    // (`sizing.feature_size`): without it a wing's trailing edge between
    // two domain planes counts as a narrow wedge where its open section
    // curve closes on each plane, and its fanned layers would thin there.
    if let Some(n) = job.narrow.filter(|_| case.sizing.feature_size) {
        (lp.max_thickness, lp.bare_faces) = narrow_caps(job.surface, walls, n);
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
fn sizing_params(case: &Case, wall_size: Vec<f64>, extent: f64) -> SizingParams {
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
fn octree_params(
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
fn cavity_params(region: &str) -> CavityParams {
    CavityParams {
        dump: Some(std::env::temp_dir().join(format!("hexdom_{region}_cavity.vtk"))),
        ..Default::default()
    }
}

/// The frontal mesher's parameters: the defaults, with
/// `tetra.quality_sweeps` for both the smoothing sweeps and the flips.
fn tet_params(case: &Case) -> TetParams {
    let mut tp = TetParams::default();
    if let Some(s) = case.tetra.quality_sweeps {
        tp.smooth_sweeps = s;
        tp.flip_passes = s;
    }
    tp
}

/// How the fill's tets are merged into polyhedra, or `None` with
/// `tetra.merge = false`.
fn merge_params(case: &Case) -> Option<MergeParams> {
    case.tetra.merge.unwrap_or(true).then(MergeParams::default)
}

/// The bounding box of the region's walls, and the extent the octree's
/// grid and the largest size follow: the domain box's, else the walls'.
fn region_extent(case: &Case, surface: &Surface, tris: &[u32]) -> (Aabb, Option<Aabb>, f64) {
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

/// The region's wall triangles split into those that get layers (with the
/// side the layers grow on) and the bare ones (oriented into the region),
/// and the layer spec of every surface patch.
pub struct Walls {
    pub layered: Vec<(u32, layers::Side)>,
    /// Per `layered` face: cells lie on its other side too (a meshed
    /// region beyond it, or this one: a baffle), so it stays a triangle.
    pub shared: Vec<bool>,
    pub bare: Vec<[u32; 3]>,
    /// The `bare` faces with cells of a meshed region on their other side
    /// (an interface between two regions), by sorted vertex ids.
    pub bare_shared: FxHashSet<[u32; 3]>,
    pub specs: Vec<Option<LayerSpec>>,
}

impl Walls {
    /// The walls of `region` (named `name`) as the case's layer sides
    /// split them; a baffle bare on both sides is an error.
    pub fn of(job: &RegionJob, region: &Region, name: &str) -> anyhow::Result<Walls> {
        let surface = job.surface;
        let mut specs: Vec<Option<LayerSpec>> = vec![None; surface.patch_names.len()];
        let mut sides: Vec<Option<LayerSide>> = vec![None; surface.patch_names.len()];
        for (p, patch) in surface.patch_names.iter().enumerate() {
            if let Some((spec, side)) = layer_spec(job.lc, patch) {
                specs[p] = Some(spec);
                sides[p] = Some(side);
            }
        }
        let wants_layers = |p: usize, side: Side| {
            matches!(
                (sides[p], side),
                (Some(LayerSide::Both), _)
                    | (Some(LayerSide::Front), Side::Front)
                    | (Some(LayerSide::Back), Side::Back)
            )
        };
        check_bare_baffles(job.lc, surface, region, name, &wants_layers)?;
        let mut layered = Vec::new();
        let mut shared = Vec::new();
        let mut bare = Vec::new();
        let mut bare_shared = FxHashSet::default();
        for &(t, side) in &region.sides {
            let p = surface.patch[t as usize] as usize;
            let (ls, beyond) = match side {
                Side::Front => (layers::Side::Normal, 2 * t as usize + 1),
                Side::Back => (layers::Side::Against, 2 * t as usize),
            };
            let other = job.set.side_region.get(beyond).copied();
            let meshed_beyond =
                other.is_some_and(|r| job.meshed.get(r as usize).copied().unwrap_or(false));
            if wants_layers(p, side) {
                layered.push((t, ls));
                shared.push(meshed_beyond);
            } else {
                if meshed_beyond {
                    bare_shared.insert(super::tri_key(&surface.triangles[t as usize]));
                }
                // A bare wall seen from this region: oriented into the region.
                let [a, b, c] = surface.triangles[t as usize];
                bare.push(match side {
                    Side::Front => [a, b, c],
                    Side::Back => [a, c, b],
                });
            }
        }
        Ok(Walls {
            layered,
            shared,
            bare,
            bare_shared,
            specs,
        })
    }

    /// The patch of every wall triangle of the region, by sorted vertex ids.
    pub fn patch_by_key(&self, surface: &Surface, region: &Region) -> FxHashMap<[u32; 3], u32> {
        region
            .sides
            .iter()
            .map(|&(t, _)| {
                (
                    super::tri_key(&surface.triangles[t as usize]),
                    surface.patch[t as usize],
                )
            })
            .collect()
    }
}

/// The layers on features narrower than their stack (see
/// `surface::remesh::narrow`): each surface point of the layered walls may
/// take a stack of [`NARROW_LAYER_FIT`] times the width of the nearest
/// narrow feature, growing by [`NARROW_LAYER_SLOPE`] per unit distance
/// from it, but not less than [`NARROW_LEAST_STACK`] first layers; a face
/// with a point where a narrow wedge (a spire toward its apex) allows less
/// than that gets no layer, its slivers left to the tetrahedra. Returns
/// the cap by point and the bare flag by layered face.
///
/// Measured on the building (layers alone): without the cap, prisms over
/// the ledge's and the spire's narrow triangles under a stack ten times
/// their width fold into polyhedra with inverted face pyramids; a full
/// stack kept to the spire's apex makes prism–prism faces of up to 86°.
fn narrow_caps(surface: &Surface, walls: &Walls, narrow: &Narrow) -> (Vec<f64>, Vec<bool>) {
    use crate::surface::remesh::sizing::Across;
    let (k, slope) = (NARROW_LAYER_FIT, NARROW_LAYER_SLOPE);
    let wedges = |a: &Across| if a.wedge { k } else { 0.0 };
    let strips = |a: &Across| if a.wedge { 0.0 } else { k };
    let mut cap = vec![f64::INFINITY; surface.points.len()];
    let mut bare = vec![false; walls.layered.len()];
    for (i, &(t, _)) in walls.layered.iter().enumerate() {
        let Some(spec) = walls.specs[surface.patch[t as usize] as usize].as_ref() else {
            continue;
        };
        let stack = spec.requested_thickness();
        let least = NARROW_LEAST_STACK * spec.first_height;
        for v in surface.triangles[t as usize] {
            let p = surface.points[v as usize];
            let w = narrow.graded_cap(p, stack, slope, &wedges);
            let s = narrow.graded_cap(p, stack, slope, &strips);
            bare[i] |= w.is_some_and(|w| w < least);
            if let Some(c) = w.into_iter().chain(s).reduce(f64::min) {
                cap[v as usize] = cap[v as usize].min(c.max(least));
            }
        }
    }
    (cap, bare)
}

/// On a feature narrower than the layer stack, the stack is at most this
/// many times the feature's width (see [`narrow_caps`]).
pub const NARROW_LAYER_FIT: f64 = 2.0;

/// Growth of that cap per unit distance from the feature (the layers'
/// own proximity limit grows as gently).
pub const NARROW_LAYER_SLOPE: f64 = 0.5;

/// The least stack the cap leaves, in first-layer heights; a wedge that
/// allows less gets no layers there.
pub const NARROW_LEAST_STACK: f64 = 2.0;

/// A baffle (a triangle with this region on both sides) bare on both sides
/// would put both sides' copies of its triangles into the cavity shell,
/// pinched into zero thickness, which the tetrahedra cannot fill: refuse it
/// and say how to layer it. Layers on one side are enough (the layer stack,
/// closed at the free edges by its side faces, gives the cavity a body of
/// non-zero thickness).
fn check_bare_baffles(
    lc: &LoadedCase,
    surface: &Surface,
    region: &Region,
    name: &str,
    wants_layers: &dyn Fn(usize, Side) -> bool,
) -> anyhow::Result<()> {
    // `sides` is sorted: a baffle triangle's two sides are neighbours.
    for w in region.sides.windows(2) {
        let (t, _) = w[0];
        if w[1].0 != t {
            continue;
        }
        let p = surface.patch[t as usize] as usize;
        if !wants_layers(p, Side::Front) && !wants_layers(p, Side::Back) {
            let c = surface.corners(t as usize);
            anyhow::bail!(
                "{}: patch `{}` has region `{name}` on both sides (a zero-thickness baffle, e.g. triangle {t} at ({:.4}, {:.4}, {:.4})) but no layers on either side; give patches.{}.layers (side = \"both\", \"front\" or \"back\")",
                lc.path.display(),
                surface.patch_names[p],
                c[0].x,
                c[0].y,
                c[0].z,
                surface.patch_names[p]
            );
        }
    }
    Ok(())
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
