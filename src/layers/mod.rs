//! Boundary layers: hexahedra over the wall's quads and prisms over the
//! triangles left, grown from the wall along smoothed normals, honouring
//! first-layer height, growth ratio and layer count.
//!
//! [`grow`] is the stage's one entry: a [`Surface`], the wall triangles to
//! extrude (each with its side) and a [`LayerSpec`] per patch go in; prisms
//! as a [`CellSoup`], the outer front for the cavity, and a per-patch
//! [`LayerReport`] come out. The steps live one per file:
//! `topology` (which faces share a column), `quads` (which pairs of faces
//! make a quad, whose layers are hexahedra), `directions` (extrusion
//! directions, their 1/cos scale, and the per-face height equalization),
//! `heights` (layer spacing and shortfall), `proximity` (free distance
//! along each direction), `prism` (exact validity of each prism) and
//! `assemble` (the validity loop, the cells, the front and the report).
//!
//! What is covered, and what is not:
//! - Open edges of the layered set whose unlayered neighbour triangles are
//!   exactly coplanar (one plane, or two: the column then runs along their
//!   line), or that lie on a [`DomainPlane`]: the columns slide in the
//!   plane, their side faces lie on it (bit-exact for axis planes) and get
//!   the plane's patch; they are listed in [`Layers::plane_side_faces`] so
//!   the caller can make that plane's surface conformal with them (the
//!   plane's triangles under the layer footprint are not re-triangulated
//!   here). A curved unlayered neighbour is not slid on: its side faces
//!   get `open_side_patch`.
//! - Convex edges sharper than `fan_angle` (a box's edges and corners, a
//!   thin trailing edge) grow fans (`fans`): several rays per vertex, with
//!   edge prisms, hexahedra, tetrahedra and corner prisms between them, so
//!   the layers wrap round the edge at full thickness. A chain running
//!   into a domain plane (a wing's trailing edge between the span planes)
//!   fans up to it, its fan's last arc slid on the plane. A sharp edge
//!   chain that fades into smooth faces (one fanned edge at a vertex), or
//!   runs along an open edge or a slide plane, is not fanned: there the
//!   1/cos scale stops at `max_scale`, the layers are thinner and the
//!   report says so (`cut_by_scale_limit`).
//! - A baffle's free edge layered on both sides is a fold (`topology`):
//!   the two sides' faces are joined across it and a half-turn fan wraps
//!   the layers round it, so the two fronts never meet in a flat strip.
//!   Its edges on a domain plane are never folded (the stacks end in side
//!   faces on the plane); a free edge running into the plane folds, its
//!   fan's last arc slid on the plane (`fans`, plane ends). A fold chain
//!   that runs into an open edge, or whose fan comes out too thin, is
//!   split again (its stacks end in side faces).
//! - Where the layer count changes (shortfall, or patches with different
//!   counts) the front has stair steps: the exposed side quads are split
//!   into front triangles, so the front is one closed triangle surface.

mod assemble;
mod directions;
mod fans;
mod heights;
mod prism;
mod proximity;
pub mod pyramids;
pub mod quads;
mod topology;

use crate::mesh::cells::{CellSoup, NO_PATCH};
use crate::surface::Surface;
use glam::DVec3;
use thiserror::Error;

pub use pyramids::{PyramidParams, PyramidSite, PyramidSites};
pub use quads::{recombine, Quad, QuadParams};

/// Which side of a wall triangle the layers grow on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Along the triangle's normal (the fluid side of a body in external flow).
    Normal,
    /// Against the triangle's normal.
    Against,
}

/// What to do where the free space is shorter than the requested thickness.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shortfall {
    /// Keep the first-layer height and the growth; drop the outer layers
    /// that do not fit (the layer count drops locally, with stair steps in
    /// the front). A column too short even for one layer keeps one
    /// compressed layer.
    #[default]
    KeepFirstHeight,
    /// Keep the layer count and scale every layer height down.
    ScaleAll,
}

/// Layer settings of one patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerSpec {
    /// Number of layers (at least 1).
    pub layers: u32,
    /// Height of the layer on the wall.
    pub first_height: f64,
    /// Ratio of each layer's height to the one below it.
    pub growth: f64,
    /// When set, the growth is solved so the layers sum to this thickness
    /// (first height kept) and `growth` is ignored.
    pub total_thickness: Option<f64>,
    /// When set, the last layer grows toward this fraction of the local
    /// surface edge length (never shrinks, at most `last_layer_max_jump`
    /// times its geometric height), so the front meets tetrahedra of a
    /// sensible aspect ratio.
    pub last_layer_to_surface: Option<f64>,
    pub shortfall: Shortfall,
}

impl LayerSpec {
    /// A geometric spec: `layers` layers from `first_height`, ratio `growth`.
    pub fn geometric(layers: u32, first_height: f64, growth: f64) -> LayerSpec {
        LayerSpec {
            layers,
            first_height,
            growth,
            total_thickness: None,
            last_layer_to_surface: None,
            shortfall: Shortfall::KeepFirstHeight,
        }
    }

    /// Total thickness of the stack as requested, before any thinning:
    /// `total_thickness`, else the geometric sum of the layers.
    pub fn requested_thickness(&self) -> f64 {
        if let Some(t) = self.total_thickness {
            return t;
        }
        let r = self.growth;
        let n = self.layers as i32;
        if (r - 1.0).abs() < 1e-12 {
            self.first_height * n as f64
        } else {
            self.first_height * (r.powi(n) - 1.0) / (r - 1.0)
        }
    }
}

/// A plane of the domain (e.g. a side of the domain box): `normal` points
/// into the domain. Layers never cross it; a layered patch edge lying on
/// it slides along it, and the layer side faces there get `patch`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DomainPlane {
    pub point: DVec3,
    pub normal: DVec3,
    pub patch: u32,
}

/// Everything [`grow`] needs besides the surface.
#[derive(Clone, Debug)]
pub struct LayerParams {
    /// The wall triangles to extrude and the side of each. A triangle may
    /// appear twice, once per side (a baffle layered on both sides).
    pub faces: Vec<(u32, Side)>,
    /// Spec per surface patch index; every extruded face's patch needs one.
    pub specs: Vec<Option<LayerSpec>>,
    /// Domain planes the layers must stay inside of (6 for a box).
    pub domain: Vec<DomainPlane>,
    /// Patch for layer side faces on an open edge of the layered set that do
    /// not lie on a planar neighbour ([`NO_PATCH`] when the cavity closes them).
    pub open_side_patch: u32,
    /// Patch for the outer faces of the outermost layers ([`NO_PATCH`] when
    /// the cavity meets them; set a patch for a layer-only mesh).
    pub front_patch: u32,
    /// Total thickness is at most this fraction of the free distance along
    /// the direction (below 0.5 so facing fronts never meet).
    pub proximity_fraction: f64,
    /// Largest thickness gradient along the wall (thickness change per unit
    /// length) after smoothing.
    pub thickness_slope: f64,
    /// Upper bound of the 1/cos height scale at sharp edges and corners.
    pub max_scale: f64,
    /// A convex edge whose face normals are more than this many degrees
    /// apart grows a fan (one ray per side, interpolated rays between, and
    /// corner triangles where three or more such edges meet) instead of
    /// one shared direction; 180 turns fans off.
    pub fan_angle: f64,
    /// Laplacian smoothing passes over the directions.
    pub smoothing_passes: u32,
    /// Rings of columns over which the first height and growth blend where
    /// patches with different specs meet (0: a one-column average at the
    /// seam, a step).
    pub blend_rings: u32,
    /// Largest factor `last_layer_to_surface` may raise the last layer by.
    pub last_layer_max_jump: f64,
    /// Zone of the prism cells.
    pub zone: u32,
    /// Recombine the layered wall triangles into quads where they make good
    /// ones (see `quads`) and grow hexahedra over them; `None` keeps every
    /// triangle (prisms only, besides the fans).
    pub quads: Option<QuadParams>,
    /// Largest stack thickness a column may take, by surface point (empty:
    /// no such cap). The pipeline sets it on features narrower than the
    /// stack (a spire near its apex), where a full stack over the narrow
    /// wall triangles makes skewed prisms; the report counts the faces it
    /// cut (`cut_by_narrow`).
    pub max_thickness: Vec<f64>,
    /// Faces of `faces` (by index) to leave without layers, though their
    /// patch asks for them (empty: none): where a narrow feature is too
    /// thin for even a first layer (a spire's apex), its slivers are left
    /// to the tetrahedra. Reported as `cut_by_narrow`.
    pub bare_faces: Vec<bool>,
    /// Faces of `faces` (by index) never recombined into quads (empty:
    /// none): walls with cells on their other side too (an interface with
    /// another meshed region, a baffle layered on both sides), whose cells
    /// there meet the wall's triangles, not a quad.
    pub keep_triangles: Vec<bool>,
}

impl LayerParams {
    /// Every triangle of `surface` extruded on its normal side with `spec`.
    pub fn all_faces(surface: &Surface, spec: LayerSpec) -> LayerParams {
        let n_patch = surface.n_patches();
        LayerParams {
            faces: (0..surface.triangles.len() as u32)
                .map(|t| (t, Side::Normal))
                .collect(),
            specs: vec![Some(spec); n_patch],
            ..LayerParams::default()
        }
    }
}

impl Default for LayerParams {
    fn default() -> Self {
        LayerParams {
            faces: Vec::new(),
            specs: Vec::new(),
            domain: Vec::new(),
            open_side_patch: NO_PATCH,
            front_patch: NO_PATCH,
            proximity_fraction: 0.45,
            thickness_slope: 0.5,
            max_scale: 3.0,
            fan_angle: 60.0,
            smoothing_passes: 5,
            last_layer_max_jump: 2.5,
            blend_rings: 4,
            zone: 0,
            quads: None,
            max_thickness: Vec::new(),
            bare_faces: Vec::new(),
            keep_triangles: Vec::new(),
        }
    }
}

/// What the layers achieved on one patch, as a user wants to read it (and
/// as `report.json` holds it).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LayerReport {
    /// The region the layers were grown in (set by the pipeline; empty
    /// until then).
    pub region: String,
    pub patch: u32,
    pub name: String,
    /// Faces of the patch asked to be extruded, and those that got at least
    /// one layer.
    pub faces_requested: usize,
    pub faces_extruded: usize,
    pub layers_requested: u32,
    pub layers_mean: f64,
    pub layers_min: u32,
    /// Faces with fewer layers than requested.
    pub faces_short_of_layers: usize,
    /// Requested total thickness, and achieved thickness (measured along
    /// each face normal at its centre) mean and min over extruded faces.
    pub thickness_requested: f64,
    pub thickness_mean: f64,
    pub thickness_min: f64,
    /// Requested first-layer height and the achieved one, measured from
    /// each face centre along its normal to the prism's opposite face.
    pub first_height_requested: f64,
    pub first_height_min: f64,
    pub first_height_max: f64,
    /// Faces whose thickness was cut (a face may count under several):
    /// by proximity (free distance to a wall or the domain), by prism
    /// validity, by the front crossing itself or a wall, or by the 1/cos
    /// scale limit.
    pub cut_by_proximity: usize,
    pub cut_by_validity: usize,
    pub cut_by_front: usize,
    pub cut_by_scale_limit: usize,
    /// Faces thinned by the cap on features narrower than the stack
    /// (`LayerParams::max_thickness`).
    #[serde(default)]
    pub cut_by_narrow: usize,
    /// A face centre where the thickness was cut the most, and why.
    pub worst_cut: Option<WorstCut>,
}

/// Where a patch's layers were cut back the most.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorstCut {
    pub point: [f64; 3],
    /// Achieved thickness over requested there.
    pub ratio: f64,
    pub why: String,
}

impl LayerReport {
    /// Percent of the requested faces that got at least one layer (100
    /// when none were requested).
    pub fn pct_extruded(&self) -> f64 {
        if self.faces_requested == 0 {
            100.0
        } else {
            100.0 * self.faces_extruded as f64 / self.faces_requested as f64
        }
    }
}

impl std::fmt::Display for LayerReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pct = if self.faces_requested == 0 {
            0.0
        } else {
            self.pct_extruded()
        };
        writeln!(
            f,
            "patch {} ({}): {:.1}% of {} faces extruded; layers {:.2} mean, {} min of {} ({} faces short)",
            self.patch,
            self.name,
            pct,
            self.faces_requested,
            self.layers_mean,
            self.layers_min,
            self.layers_requested,
            self.faces_short_of_layers
        )?;
        writeln!(
            f,
            "  thickness {:.4e} mean, {:.4e} min of {:.4e} requested; first layer {:.4e}..{:.4e} of {:.4e}",
            self.thickness_mean,
            self.thickness_min,
            self.thickness_requested,
            self.first_height_min,
            self.first_height_max,
            self.first_height_requested
        )?;
        write!(
            f,
            "  cut back: {} faces by proximity, {} by prism validity, {} by front crossing, {} by the edge scale limit, {} on narrow features",
            self.cut_by_proximity,
            self.cut_by_validity,
            self.cut_by_front,
            self.cut_by_scale_limit,
            self.cut_by_narrow
        )?;
        if let Some(w) = &self.worst_cut {
            write!(
                f,
                "; worst at ({:.4}, {:.4}, {:.4}): {:.0}% of requested ({})",
                w.point[0],
                w.point[1],
                w.point[2],
                100.0 * w.ratio,
                w.why
            )?;
        }
        Ok(())
    }
}

/// The layer stage's output.
#[derive(Clone, Debug, Default)]
pub struct Layers {
    /// Hexahedra over the wall quads (the outermost with its top split
    /// into the front's two triangles), prisms (wedges) over the other wall
    /// faces, and the fan cells round sharp edges (see `fan_cells`). `cells.points` starts with all surface
    /// points at their surface ids, then the new layer points.
    pub cells: CellSoup,
    /// Outer faces of the layers (and bare wall faces where a face got no
    /// layer), ids into `cells.points`, normals pointing away from the wall
    /// into the cavity. A prism's outer face has exactly these vertices in
    /// this order (its outward normal also points into the cavity); the
    /// cavity's tetrahedra use each front triangle reversed.
    pub front: Vec<[u32; 3]>,
    /// The distinct points of `front`, with the local tangential size (mean
    /// length of their front edges) and the height of the last layer under
    /// them (0 on a bare wall point).
    pub front_points: Vec<u32>,
    pub front_size: Vec<f64>,
    pub front_last_height: Vec<f64>,
    /// Layer side faces that lie on a planar unlayered neighbour or on a
    /// domain plane, as (cell face id, patch): the caller must make that
    /// patch's surface conformal with them.
    pub plane_side_faces: Vec<(u32, u32)>,
    /// Indices into `front` of bare wall faces (faces that got no layer):
    /// the cavity's cells must give them the face's wall patch.
    pub bare_wall: Vec<u32>,
    /// Columns left on front triangles that cross another front triangle or
    /// the wall (exact test): 0 unless the input surface intersects itself.
    pub front_crossings: usize,
    /// Convex edges that grew fans, and the fan cells (edge prisms,
    /// hexahedra, corner tetrahedra and prisms) among `cells`.
    pub fan_edges: usize,
    pub fan_cells: usize,
    /// Columns whose fans were dropped because the layers over them came
    /// out too thin for the fan (its outer faces would be slivers).
    pub thin_fan_columns: Vec<u32>,
    /// Wall quads (pairs of triangles, see `quads`) whose layers are
    /// hexahedra, and quads left as two columns of prisms because a
    /// hexahedron over them would not be valid.
    pub hex_columns: usize,
    pub quads_as_prisms: usize,
    /// Quads under a last layer too thin for a split top (see
    /// `QuadParams::min_top_ratio`) that may carry a pyramid instead: still
    /// prisms in `cells` and `front`, until `pyramids::place` puts the
    /// pyramids on (with `QuadParams::pyramids`; else none).
    pub pyramid_sites: PyramidSites,
    pub report: Vec<LayerReport>,
    /// Per face of `LayerParams::faces`: its layer count, and its achieved
    /// over requested stack thickness (0 where it got no layer).
    pub face_layers: Vec<u32>,
    pub face_ratio: Vec<f64>,
}

/// Why the layers could not be grown.
#[derive(Debug, Error)]
pub enum LayerError {
    #[error("extruded face {index} names triangle {triangle}, but the surface has {n} triangles")]
    TriangleOutOfRange {
        index: usize,
        triangle: u32,
        n: usize,
    },
    #[error("triangle {triangle} uses vertex {vertex}, but the surface has {n} points")]
    VertexOutOfRange {
        triangle: u32,
        vertex: u32,
        n: usize,
    },
    #[error("triangle {triangle} (patch {patch}) is extruded but its patch has no layer spec")]
    NoSpec { triangle: u32, patch: u32 },
    #[error("layer spec of patch {patch}: {what}")]
    BadSpec { patch: u32, what: String },
    #[error("layer parameters: {0}")]
    BadParams(String),
    #[error(
        "triangle {triangle} is degenerate (zero area); repair the surface before growing layers"
    )]
    Degenerate { triangle: u32 },
}

/// Grows the boundary layers of `params.faces` over `surface`.
///
/// Precondition: the surface is consistently oriented where it is layered
/// (each triangle's normal on the same side as its neighbours').
/// Returns the prisms, the front and the per-patch report; never an
/// inverted prism (a column that cannot be made valid gets fewer layers,
/// down to none).
pub fn grow(surface: &Surface, params: &LayerParams) -> Result<Layers, LayerError> {
    validate(surface, params)?;
    // Folds whose columns cannot fan (a free edge running into an open
    // edge or a slide plane, or a fan dropped as too thin) are split, each
    // whole chain at once: one direction at a fold column would see both
    // sides of the plate. Columns to keep unfanned are named by a face
    // corner (`3 f + k`), which survives a rebuild of the columns.
    let mut split = plane_edges(surface, params);
    let mut unfan_corners: Vec<u32> = Vec::new();
    let mut thin: Vec<u32> = Vec::new();
    let mut times = [0.0f64; 4];
    let layers = loop {
        let ta = std::time::Instant::now();
        let topo = topology::Topology::build_split(surface, params, &split);
        let mut unfan = vec![false; topo.n_cols()];
        for &fk in &unfan_corners {
            unfan[topo.faces[fk as usize / 3].col[fk as usize % 3] as usize] = true;
        }
        let plan = heights::plan(surface, &topo, params);
        let thick: Vec<f64> = (0..topo.n_cols()).map(|c| plan.total(c)).collect();
        let tb = std::time::Instant::now();
        let dirs = directions::compute(surface, &topo, params, &unfan, &thick);
        let tc = std::time::Instant::now();
        times[0] += (tb - ta).as_secs_f64();
        times[1] += (tc - tb).as_secs_f64();
        let chains = topo.fold_chains();
        let mut bad: Vec<u32> = Vec::new();
        for (&(f, k), &(_, chain)) in topo.folds.iter().zip(&chains) {
            let of = &topo.faces[f as usize];
            let ends = [of.col[k as usize], of.col[(k as usize + 1) % 3]];
            if ends.iter().any(|&c| dirs.col_groups[c as usize] < 2) {
                bad.push(chain);
            }
        }
        if !bad.is_empty() {
            bad.sort_unstable();
            bad.dedup();
            let n0 = split.len();
            split.extend(
                chains
                    .iter()
                    .filter(|c| bad.binary_search(&c.1).is_ok())
                    .map(|c| c.0),
            );
            split.sort_unstable();
            split.dedup();
            tracing::info!(
                "layers: {} baffle free edges cannot fan (they run into an open edge or a plane, or their fan is too thin): their layer stacks end in side faces",
                split.len() - n0
            );
            continue;
        }
        // The quads come after the directions: faces at a column that fans
        // stay triangles (see `quads::kept_faces`).
        let tq = std::time::Instant::now();
        let mate = match &params.quads {
            Some(qp) => {
                let keep = quads::kept_faces(&topo, &params.keep_triangles, &dirs.col_groups);
                quads::recombine_topology(surface, &topo, qp, &keep)
            }
            None => Vec::new(),
        };
        let tc = std::time::Instant::now();
        times[0] += (tc - tq).as_secs_f64();
        let mut free = proximity::free_thickness(surface, &topo, &dirs, params, &plan);
        narrow_cap(&topo, params, &mut free);
        let td = std::time::Instant::now();
        let mut layers = assemble::assemble(surface, &topo, &dirs, &plan, &free, params, &mate);
        times[2] += (td - tc).as_secs_f64();
        times[3] += td.elapsed().as_secs_f64();
        // Fans over layers cut too thin make sliver fronts: regrow once with
        // those columns unfanned (their fans' edge chains drop with them).
        if thin.is_empty() && !layers.thin_fan_columns.is_empty() {
            thin = std::mem::take(&mut layers.thin_fan_columns);
            unfan_corners = thin
                .iter()
                .map(|&c| {
                    let (f, k) = topo.faces_of(c as usize)[0];
                    3 * f + k as u32
                })
                .collect();
            tracing::info!(
                "layers: fans dropped at {} columns where the layers came out too thin for them",
                thin.len()
            );
            continue;
        }
        layers.thin_fan_columns = thin;
        break layers;
    };
    tracing::info!(
        "layers: topology and quads {:.2} s, directions {:.2} s, heights and proximity {:.2} s, validity and cells {:.2} s; {} cells, {} wall quads under hexahedra ({} left as prisms)",
        times[0],
        times[1],
        times[2],
        times[3],
        layers.cells.n_cells(),
        layers.hex_columns,
        layers.quads_as_prisms
    );
    Ok(layers)
}

/// The surface's lone edges (one triangle) that lie on a domain plane,
/// as sorted `(low, high)` vertex pairs: a baffle's edge on the plane is
/// never folded (its stacks end in side faces on the plane), while a free
/// edge running into the plane folds, its fan ending slid on the plane.
fn plane_edges(surface: &Surface, params: &LayerParams) -> Vec<(u32, u32)> {
    if params.domain.is_empty() {
        return Vec::new();
    }
    let tol = 1e-12
        * crate::geom::Aabb::from_points(surface.points.iter())
            .diagonal()
            .max(1e-300);
    let em = crate::surface::edges::EdgeMap::build(&surface.triangles);
    let on = |d: &DomainPlane, v: u32| {
        let n = d.normal.normalize();
        n.dot(surface.points[v as usize] - d.point).abs() <= tol
    };
    let mut out: Vec<(u32, u32)> = (0..em.ends.len())
        .filter(|&e| em.uses_of(e).len() == 1)
        .map(|e| em.ends[e])
        .filter(|&(a, b)| params.domain.iter().any(|d| on(d, a) && on(d, b)))
        .collect();
    out.sort_unstable();
    out
}

/// Lowers each column's allowed thickness to the cap of its surface point
/// (`LayerParams::max_thickness`). Applied after the proximity limit's
/// smoothing: the cap is itself graded (it grows with the width of the
/// feature, which is 1-Lipschitz).
fn narrow_cap(topo: &topology::Topology, params: &LayerParams, free: &mut proximity::Free) {
    if params.max_thickness.is_empty() {
        return;
    }
    for (c, &v) in topo.col_vertex.iter().enumerate() {
        if let Some(&cap) = params.max_thickness.get(v as usize) {
            free.allowed[c] = free.allowed[c].min(cap);
        }
    }
}

fn validate(surface: &Surface, params: &LayerParams) -> Result<(), LayerError> {
    let n = surface.triangles.len();
    let np = surface.points.len();
    if let Some(i) = surface.points.iter().position(|p| !p.is_finite()) {
        return Err(LayerError::BadParams(format!(
            "surface point {i} is not finite: {}",
            surface.points[i]
        )));
    }
    for (t, tri) in surface.triangles.iter().enumerate() {
        for &v in tri {
            if v as usize >= np {
                return Err(LayerError::VertexOutOfRange {
                    triangle: t as u32,
                    vertex: v,
                    n: np,
                });
            }
        }
    }
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !(params.proximity_fraction > 0.0 && params.proximity_fraction < 1.0) {
        return Err(LayerError::BadParams(format!(
            "proximity_fraction {} must lie in (0, 1)",
            params.proximity_fraction
        )));
    }
    if !positive(params.thickness_slope) || params.max_scale.is_nan() || params.max_scale < 1.0 {
        return Err(LayerError::BadParams(format!(
            "thickness_slope {} must be > 0 and max_scale {} >= 1",
            params.thickness_slope, params.max_scale
        )));
    }
    if !(params.fan_angle >= 0.0 && params.fan_angle <= 180.0) {
        return Err(LayerError::BadParams(format!(
            "fan_angle {} must lie in [0, 180] degrees",
            params.fan_angle
        )));
    }
    if params.last_layer_max_jump.is_nan() || params.last_layer_max_jump < 1.0 {
        return Err(LayerError::BadParams(format!(
            "last_layer_max_jump {} must be >= 1",
            params.last_layer_max_jump
        )));
    }
    if let Some(i) = params
        .max_thickness
        .iter()
        .position(|t| t.is_nan() || *t < 0.0)
    {
        return Err(LayerError::BadParams(format!(
            "max_thickness of point {i} is {}; it must be >= 0",
            params.max_thickness[i]
        )));
    }
    for (p, plane) in params.domain.iter().enumerate() {
        if !positive(plane.normal.length()) || !plane.point.is_finite() {
            return Err(LayerError::BadParams(format!(
                "domain plane {p} has a zero or non-finite normal or point"
            )));
        }
    }
    for (i, spec) in params.specs.iter().enumerate() {
        let Some(s) = spec else { continue };
        let bad = |what: String| LayerError::BadSpec {
            patch: i as u32,
            what,
        };
        if s.layers == 0 {
            return Err(bad("layers must be at least 1".into()));
        }
        if !positive(s.first_height) {
            return Err(bad(format!("first_height {} must be > 0", s.first_height)));
        }
        if s.total_thickness.is_none() && !positive(s.growth) {
            return Err(bad(format!("growth {} must be > 0", s.growth)));
        }
        if let Some(t) = s.total_thickness {
            if !positive(t) {
                return Err(bad(format!("total_thickness {t} must be > 0")));
            }
        }
        if let Some(f) = s.last_layer_to_surface {
            if !positive(f) {
                return Err(bad(format!("last_layer_to_surface {f} must be > 0")));
            }
        }
    }
    for (index, &(t, _)) in params.faces.iter().enumerate() {
        if t as usize >= n {
            return Err(LayerError::TriangleOutOfRange {
                index,
                triangle: t,
                n,
            });
        }
        let patch = surface.patch.get(t as usize).copied().unwrap_or(0);
        if params
            .specs
            .get(patch as usize)
            .and_then(|s| s.as_ref())
            .is_none()
        {
            return Err(LayerError::NoSpec { triangle: t, patch });
        }
        let [a, b, c] = surface.corners(t as usize);
        if (b - a).cross(c - a).length_squared() == 0.0 {
            return Err(LayerError::Degenerate { triangle: t });
        }
    }
    Ok(())
}

/// A unit square of two triangles, layered on both sides (two layers, first
/// height 0.01): the smallest baffle, for the layer stage's unit tests.
#[cfg(test)]
pub(crate) fn two_sided_square() -> (Surface, LayerParams) {
    let s = Surface {
        points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)],
        triangles: vec![[0, 1, 2], [1, 3, 2]],
        patch: vec![0; 2],
        patch_names: vec!["baffle".into()],
    };
    let mut p = LayerParams::all_faces(&s, LayerSpec::geometric(2, 0.01, 1.2));
    p.faces.push((0, Side::Against));
    p.faces.push((1, Side::Against));
    (s, p)
}
