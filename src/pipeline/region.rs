//! Meshes one region: layers on its walls, the size field, the octree
//! (refined, balanced, classified, carved), the cavity between the layer
//! front and the kept octants, and the tetrahedra that fill it. Returns the
//! region's cells as one `CellSoup` whose first points are the surface's.
//!
//! [`mesh_region`] is the list of steps; each step calls its stage's entry
//! function with the parameters `params` builds from the case.

use super::params::{self, DomainPlanes};
use super::patches::PatchTable;
use super::{tri_key, StageClock, Target};
use crate::cavity::{self, Cavity, CavityInput, OctantFace};
use crate::config::{LayerSide, LoadedCase};
use crate::geom::DVec3;
use crate::layers::{self, LayerSpec};
use crate::mesh::{CellSoup, NO_PATCH};
use crate::octree::{self, classify::TriangleSet, stage::OctreeStage, RootGrid};
use crate::sizing::SizeField;
use crate::summary::{RegionSummary, StagePart};
use crate::surface::regions::{Region, RegionSet, Side};
use crate::surface::Surface;
use crate::tetra;
use anyhow::Context;
use rustc_hash::{FxHashMap, FxHashSet};

/// Where a stage-only mode stops, and the patch it shows its faces on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopAfter {
    /// `layers.only`: the layer stacks, front and open sides on the patch.
    Layers { front_patch: u32 },
    /// `octree.only`: the castellated octree, exposed faces on the patch.
    Octree { exposed_patch: u32 },
}

/// What every region's run shares.
pub struct RegionJob<'a> {
    pub lc: &'a LoadedCase,
    pub surface: &'a Surface,
    pub set: &'a RegionSet,
    pub table: &'a PatchTable,
    pub planes: &'a DomainPlanes,
    pub stop: Option<StopAfter>,
    /// The remesher's narrow features (see `surface::remesh::narrow`).
    pub narrow: Option<&'a crate::surface::remesh::narrow::Narrow>,
    /// Whether each region of `set` is meshed in this run (by index).
    pub meshed: &'a [bool],
}

/// The cells of one region.
#[derive(Debug)]
pub struct RegionCells {
    /// Points start with all surface points at their ids.
    pub cells: CellSoup,
    pub summary: RegionSummary,
}

/// Meshes region `target` of the job's region set.
pub fn mesh_region(
    job: &RegionJob,
    target: &Target,
    zone: u32,
    progress: &super::Progress,
) -> anyhow::Result<RegionCells> {
    let region = &job.set.regions[target.region];
    let mut summary = RegionSummary {
        name: target.name.clone(),
        ..Default::default()
    };
    let mut clock = StageClock::new(progress, Some(&target.name));
    let walls = Walls::of(job, region, &target.name)?;
    let mut soup = CellSoup::new();
    soup.points = job.surface.points.clone();
    let mut front = Vec::new();
    let mut sites = layers::PyramidSites::default();
    let octree_only = matches!(job.stop, Some(StopAfter::Octree { .. }));
    if !walls.layered.is_empty() && !octree_only {
        let grown = grow_layers(job, &walls, zone, &mut clock, &mut summary)?;
        front = grown.front;
        soup = grown.cells;
        sites = grown.pyramid_sites;
    }
    if let Some(StopAfter::Layers { .. }) = job.stop {
        return finish(soup, summary, clock);
    }
    // Bare-wall front triangles are boundary faces of the tetrahedra that
    // meet them: remember their patch by vertex set.
    let mut wall_patch = walls.patch_by_key(job.surface, region);
    front.extend_from_slice(&walls.bare);

    let tris = region_triangles(region);
    let (field, grid, sizes) = size_field(job, &tris, &mut clock)?;
    let oct = octree_stage(job, target, tris, &field, grid, &sizes, &front, &soup, zone)?;
    record_octree(&oct, &mut clock, &mut summary);
    if !octree_only {
        place_pyramids(job, &mut soup, &mut front, &sites, &oct, zone, &mut summary);
    }
    let first_cell = soup.n_cells() as u32;
    let first_face = soup.n_faces() as u32;
    let off = soup.append(&oct.emitted.soup, 0);
    if octree_only {
        return finish(soup, summary, clock);
    }

    let cav = cavity_stage(
        job,
        &target.name,
        &mut soup,
        &front,
        &oct,
        [first_cell, first_face, off],
    )?;
    for cap in &cav.caps {
        for t in &cap.patch_faces {
            wall_patch.insert(tri_key(t), cap.patch);
        }
    }
    clock.done(
        "cavity",
        format!(
            "{} triangles in {} shells, volume {:.4e}",
            cav.triangles.len(),
            cav.shells.len(),
            cav.volume
        ),
    );

    let tets = TetBand {
        walls: &walls,
        wall_patch: &wall_patch,
        field: &field,
        zone,
    };
    tets.fill_and_merge(job, &mut soup, &cav, &mut clock, &mut summary)?;
    finish(soup, summary, clock)
}

/// What the tetrahedral stage of a region needs beside the soup and the
/// cavity: the walls (for the interface faces the merge keeps), each wall
/// and cap triangle's patch, the size field and the region's zone.
struct TetBand<'a> {
    walls: &'a Walls,
    wall_patch: &'a FxHashMap<[u32; 3], u32>,
    field: &'a SizeField,
    zone: u32,
}

impl TetBand<'_> {
    /// Fills the cavity with tets, merges them into polyhedra (unless
    /// `tetra.merge = false`), adds the cells to the soup and reports the
    /// stage with its timed `fill` and `merge` parts.
    fn fill_and_merge(
        &self,
        job: &RegionJob,
        soup: &mut CellSoup,
        cav: &Cavity,
        clock: &mut StageClock,
        summary: &mut RegionSummary,
    ) -> anyhow::Result<()> {
        let outer = outer_centres(soup, &cav.triangles);
        let started = std::time::Instant::now();
        let fill = fill_cavity(job, soup, cav, &outer, self.field)?;
        let filled = started.elapsed().as_secs_f64();
        let interface = &self.walls.bare_shared;
        let merged = params::merge_params(&job.lc.case)
            .map(|mp| merge_tets(soup, &fill, &cav.triangles, &outer, interface, &mp));
        let n_tets = fill.tets.len() as u64;
        let mut parts = vec![StagePart::new("fill", filled, n_tets, "tets")];
        if merged.is_some() {
            let merging = started.elapsed().as_secs_f64() - filled;
            parts.push(StagePart::new("merge", merging, n_tets, "tets"));
        }
        match &merged {
            Some(m) => add_cells(soup, &fill, &m.cells, self.wall_patch, self.zone),
            None => add_tets(soup, &fill, self.wall_patch, self.zone),
        }
        clock.done_with_parts(
            "tetra",
            format!(
                "{} tetrahedra, {} interior points, fallbacks {:?}",
                fill.tets.len(),
                fill.new_points.len(),
                fill.stats.fallbacks()
            ),
            parts,
        );
        record_fill(&fill, summary);
        if let Some(m) = &merged {
            record_merge(m, summary);
        }
        Ok(())
    }
}

/// The octree stage's progress line with its timed parts, and its line in
/// the region's summary.
fn record_octree(oct: &OctreeStage, clock: &mut StageClock, summary: &mut RegionSummary) {
    let tm = &oct.timing;
    let leaves = oct.tree.len() as u64;
    let kept = oct.n_kept() as u64;
    let parts = vec![
        StagePart::new(
            "refine",
            tm.build.refine,
            tm.build.refined_leaves as u64,
            "leaves",
        ),
        StagePart::new("balance", tm.build.balance, leaves, "leaves"),
        StagePart::new("classify", tm.classify, leaves, "leaves"),
        StagePart::new("carve", tm.carve, kept, "kept leaves"),
        StagePart::new("emit", tm.emit, kept, "hexahedra"),
    ];
    clock.done_with_parts(
        "octree",
        format!(
            "{} leaves, {} kept as hexahedra; gap to the front {:.2}..{:.2} (mean {:.3}) leaf sizes",
            oct.tree.len(),
            oct.n_kept(),
            oct.carved.gap.min,
            oct.carved.gap.max,
            oct.carved.gap.mean
        ),
        parts,
    );
    summary.lines.push(format!(
        "octree: {} hexahedra kept of {} leaves",
        oct.n_kept(),
        oct.tree.len()
    ));
}

/// The fill's figures in the region's summary: its line, the fallbacks
/// added up, and every count of [`tetra::TetStats::counts`] by name (what
/// the table and `report.json` show).
fn record_fill(fill: &tetra::TetFill, summary: &mut RegionSummary) {
    let s = &fill.stats;
    let fallbacks = s.fallback_total();
    summary.lines.push(format!(
        "tetrahedra: {} in the cavity ({} restarts, star, pocket, relaxed or sealed fills)",
        fill.tets.len(),
        fallbacks
    ));
    summary.tet_fallbacks = fallbacks;
    summary.tet_counts = s
        .counts()
        .into_iter()
        .map(|(k, n)| (k.to_string(), n))
        .collect();
}

/// The region's cells and summary, with the stage times.
fn finish(
    cells: CellSoup,
    mut summary: RegionSummary,
    clock: StageClock,
) -> anyhow::Result<RegionCells> {
    summary.stages = clock.stages;
    Ok(RegionCells { cells, summary })
}

/// The region's wall triangles split into those that get layers (with the
/// side the layers grow on) and the bare ones (oriented into the region),
/// and the layer spec of every surface patch.
struct Walls {
    layered: Vec<(u32, layers::Side)>,
    /// Per `layered` face: cells lie on its other side too (a meshed
    /// region beyond it, or this one: a baffle), so it stays a triangle.
    shared: Vec<bool>,
    bare: Vec<[u32; 3]>,
    /// The `bare` faces with cells of a meshed region on their other side
    /// (an interface between two regions), by sorted vertex ids.
    bare_shared: FxHashSet<[u32; 3]>,
    specs: Vec<Option<LayerSpec>>,
}

impl Walls {
    fn of(job: &RegionJob, region: &Region, name: &str) -> anyhow::Result<Walls> {
        let surface = job.surface;
        let mut specs: Vec<Option<LayerSpec>> = vec![None; surface.patch_names.len()];
        let mut sides: Vec<Option<LayerSide>> = vec![None; surface.patch_names.len()];
        for (p, patch) in surface.patch_names.iter().enumerate() {
            if let Some((spec, side)) = params::layer_spec(job.lc, patch) {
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
                    bare_shared.insert(tri_key(&surface.triangles[t as usize]));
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
    fn patch_by_key(&self, surface: &Surface, region: &Region) -> FxHashMap<[u32; 3], u32> {
        region
            .sides
            .iter()
            .map(|&(t, _)| {
                (
                    tri_key(&surface.triangles[t as usize]),
                    surface.patch[t as usize],
                )
            })
            .collect()
    }
}

/// Grows the layers on the region's layered walls and reports them.
fn grow_layers(
    job: &RegionJob,
    walls: &Walls,
    zone: u32,
    clock: &mut StageClock,
    summary: &mut RegionSummary,
) -> anyhow::Result<layers::Layers> {
    let front_patch = match job.stop {
        Some(StopAfter::Layers { front_patch }) => Some(front_patch),
        _ => None,
    };
    let mut lp = params::layer_params(
        &job.lc.case,
        walls.layered.clone(),
        walls.specs.clone(),
        job.planes,
        zone,
        front_patch,
    );
    lp.keep_triangles = walls.shared.clone();
    // The caps go with the remesher's size cap on narrow features
    // (`sizing.feature_size`): without it a wing's trailing edge between
    // two domain planes counts as a narrow wedge where its open section
    // curve closes on each plane, and its fanned layers would thin there.
    if let Some(n) = job.narrow.filter(|_| job.lc.case.sizing.feature_size) {
        (lp.max_thickness, lp.bare_faces) = narrow_caps(job.surface, walls, n);
    }
    let grown = layers::grow(job.surface, &lp).context("growing the boundary layers")?;
    if let Some(n) = job.narrow {
        let s = job.surface;
        let faces = walls.layered.iter().enumerate().map(|(i, &(t, _))| {
            let [a, b, c] = s.corners(t as usize);
            let spec = walls.specs[s.patch[t as usize] as usize].as_ref();
            let short = spec.is_some_and(|sp| grown.face_layers[i] < sp.layers);
            ((a + b + c) / 3.0, short, grown.face_ratio[i])
        });
        summary.narrow_layers = n.features.clone();
        crate::surface::remesh::narrow::count_layer_thinning(n, &mut summary.narrow_layers, faces);
    }
    let line: Vec<String> = grown
        .report
        .iter()
        .map(|r| {
            format!(
                "{}: {:.1}% faces extruded, layers {:.2} mean / {} min of {}",
                r.name,
                100.0 * r.faces_extruded as f64 / r.faces_requested.max(1) as f64,
                r.layers_mean,
                r.layers_min,
                r.layers_requested
            )
        })
        .collect();
    clock.done(
        "layers",
        format!(
            "{} cells ({} wall quads under hexahedra, {} left as prisms); {}",
            grown.cells.n_cells(),
            grown.hex_columns,
            grown.quads_as_prisms,
            line.join("; ")
        ),
    );
    summary
        .lines
        .extend(line.into_iter().map(|l| format!("layers {l}")));
    summary.layer_reports = grown.report.clone();
    Ok(grown)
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
fn narrow_caps(
    surface: &Surface,
    walls: &Walls,
    narrow: &crate::surface::remesh::narrow::Narrow,
) -> (Vec<f64>, Vec<bool>) {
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
        let stack = super::surface_input::stack_thickness(spec);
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

/// The size field of the region (its wall triangles `tris`), the octree's
/// root grid, and the wall sizes.
fn size_field(
    job: &RegionJob,
    tris: &[u32],
    clock: &mut StageClock,
) -> anyhow::Result<(SizeField, RootGrid, Vec<f64>)> {
    let case = &job.lc.case;
    let sizes = params::wall_sizes(job.lc, job.surface);
    let (region_box, domain_box, extent) = params::region_extent(case, job.surface, tris);
    let mut sp = params::sizing_params(case, sizes.clone(), extent);
    sp.wall_offset = params::wall_offsets(job.lc, job.surface);
    let max_size = sp.max_size;
    let field = SizeField::new(job.surface, &sp).context("building the size field")?;
    clock.done("sizing", format!("wall sizes {sizes:?}, max {max_size}"));
    let grid = match domain_box {
        Some(b) => RootGrid::fit_box(b, max_size)?,
        None => RootGrid::cube_around(region_box, 0.05)?,
    };
    Ok((field, grid, sizes))
}

/// The region's wall triangles, each once.
fn region_triangles(region: &Region) -> Vec<u32> {
    let mut v: Vec<u32> = region.sides.iter().map(|&(t, _)| t).collect();
    v.dedup();
    v
}

/// The octree stage over the region's wall triangles `tris`: checked
/// against the cell budget, then built, classified, carved against the
/// layer front and the walls under it (so that no octant survives inside
/// the layers) and emitted.
#[allow(clippy::too_many_arguments)]
fn octree_stage(
    job: &RegionJob,
    target: &Target,
    tris: Vec<u32>,
    field: &SizeField,
    grid: RootGrid,
    sizes: &[f64],
    front: &[[u32; 3]],
    soup: &CellSoup,
    zone: u32,
) -> anyhow::Result<OctreeStage> {
    let case = &job.lc.case;
    super::budget::check_octree(job.lc, &target.name, grid, field, sizes, params::MAX_LEVEL)?;
    let front_corners: Vec<[DVec3; 3]> = front
        .iter()
        .map(|t| t.map(|v| soup.points[v as usize]))
        .chain(tris.iter().map(|&t| job.surface.corners(t as usize)))
        .collect();
    let n_carve = front_corners.len() as u32;
    let front_set = TriangleSet::from_corners(front_corners, (0..n_carve).collect());
    let exposed_patch = match job.stop {
        Some(StopAfter::Octree { exposed_patch }) => Some(exposed_patch),
        _ => None,
    };
    let op = params::octree_params(case, job.table, zone, exposed_patch);
    let region = octree::Region {
        triangles: tris,
        seed: target.seed,
    };
    Ok(octree::stage::run(
        job.surface,
        &region,
        field,
        grid,
        Some(&front_set),
        &op,
    )?)
}

/// Puts the pyramids on the layers' thin hexahedral tops (see
/// `layers::pyramids`), clear of the front, the kept octants' exposed
/// faces and the domain planes; the sites without one keep their prisms.
fn place_pyramids(
    job: &RegionJob,
    soup: &mut CellSoup,
    front: &mut Vec<[u32; 3]>,
    sites: &layers::PyramidSites,
    oct: &OctreeStage,
    zone: u32,
    summary: &mut RegionSummary,
) {
    if sites.sites.is_empty() {
        return;
    }
    let pts = &oct.emitted.soup.points;
    // Octant faces are convex (a square with hanging points on its
    // edges): fanned from a corner, the zero-area fan triangles left out.
    let octant_triangles: Vec<[DVec3; 3]> = oct
        .emitted
        .exposed
        .iter()
        .flat_map(|e| {
            let v = &e.verts;
            (1..v.len().saturating_sub(1)).filter_map(move |i| {
                let t = [v[0], v[i], v[i + 1]].map(|k| pts[k as usize]);
                let area = (t[1] - t[0]).cross(t[2] - t[0]);
                (area != DVec3::ZERO).then_some(t)
            })
        })
        .collect();
    let planes = &job.planes.layers;
    let inside = |p: DVec3| planes.iter().all(|pl| pl.normal.dot(p - pl.point) > 0.0);
    let placed = layers::pyramids::place(
        soup,
        front,
        sites,
        &layers::pyramids::Obstacles {
            triangles: &octant_triangles,
            inside: &inside,
        },
        &layers::PyramidParams::default(),
        zone,
    );
    tracing::info!(
        "layers: {} pyramids on thin hexahedral tops, {} such quads kept as prisms",
        placed.pyramids,
        placed.prisms
    );
    summary.lines.push(format!(
        "layers: {} pyramids on thin hexahedral tops ({} kept as prisms)",
        placed.pyramids, placed.prisms
    ));
}

/// The cavity between the front and the kept octants: extracted and
/// checked, the octants' exposed faces replaced by the cavity triangles
/// that split them, the points the caps added put into the soup. `at` is
/// where the octree's cells, faces and points start in `soup`.
fn cavity_stage(
    job: &RegionJob,
    name: &str,
    soup: &mut CellSoup,
    front: &[[u32; 3]],
    oct: &OctreeStage,
    at: [u32; 3],
) -> anyhow::Result<Cavity> {
    let [first_cell, first_face, first_point] = at;
    let exposed = &oct.emitted.exposed;
    let octant_faces: Vec<OctantFace> = exposed
        .iter()
        .map(|e| OctantFace {
            verts: e.verts.iter().map(|&v| v + first_point).collect(),
            cell: first_cell + e.cell,
        })
        .collect();
    let cav = cavity::extract(
        &CavityInput {
            points: &soup.points,
            front,
            octant_faces: &octant_faces,
            planes: &job.planes.cavity,
        },
        &params::cavity_params(name),
    )?;
    // Points the caps added inside themselves: their ids follow the soup's.
    for &p in &cav.new_points {
        soup.add_point(p);
    }
    let replacements: Vec<(u32, Vec<[u32; 3]>)> = cav
        .splits
        .iter()
        .map(|s| {
            (
                first_face + exposed[s.face as usize].face,
                s.triangles.clone(),
            )
        })
        .collect();
    cavity::replace_faces(soup, &replacements)?;
    Ok(cav)
}

/// Fills each separate cavity (an enclosing shell and the bodies inside
/// it) on its own, in parallel, and joins the fills: interior point ids are
/// renumbered after the soup's points.
/// `outer` is [`outer_centres`] of the cavity's triangles.
fn fill_cavity(
    job: &RegionJob,
    soup: &CellSoup,
    cav: &Cavity,
    outer: &[DVec3],
    field: &SizeField,
) -> anyhow::Result<tetra::TetFill> {
    use rayon::prelude::*;
    let tp = params::tet_params(&job.lc.case);
    let size_fn = |p: DVec3| field.size_at(p);
    let fills: Vec<tetra::TetFill> = cav
        .regions
        .par_iter()
        .map(|r| {
            let ids: Vec<u32> = r
                .shells
                .iter()
                .flat_map(|&sh| cav.shells[sh as usize].triangles.iter().copied())
                .collect();
            let tris: Vec<[u32; 3]> = ids.iter().map(|&t| cav.triangles[t as usize]).collect();
            let centres: Vec<DVec3> = ids.iter().map(|&t| outer[t as usize]).collect();
            let input = tetra::TetInput::new(&soup.points, &tris).with_outer_centres(&centres);
            tetra::fill(&input, &size_fn, &tp)
        })
        .collect::<Result<_, _>>()
        .context("filling the cavity with tetrahedra")?;
    let mut fill = tetra::TetFill {
        new_points: vec![],
        tets: vec![],
        stats: Default::default(),
    };
    let base = soup.points.len() as u32;
    for f in fills {
        let off = fill.new_points.len() as u32;
        fill.tets.extend(
            f.tets
                .iter()
                .map(|t| t.map(|v| if v < base { v } else { v + off })),
        );
        fill.new_points.extend_from_slice(&f.new_points);
        fill.stats += &f.stats;
    }
    Ok(fill)
}

/// Adds the fill's points and tetrahedra to the soup; a tet face on a wall
/// or a cap gets that patch.
fn add_tets(
    soup: &mut CellSoup,
    fill: &tetra::TetFill,
    wall_patch: &FxHashMap<[u32; 3], u32>,
    zone: u32,
) {
    for &p in &fill.new_points {
        soup.add_point(p);
    }
    for t in &fill.tets {
        let [a, b, c, d] = *t;
        let faces = [[a, c, b], [a, b, d], [b, c, d], [a, d, c]];
        let labelled: Vec<([u32; 3], u32)> = faces
            .iter()
            .map(|f| (*f, wall_patch.get(&tri_key(f)).copied().unwrap_or(NO_PATCH)))
            .collect();
        soup.add_cell(labelled.iter().map(|(f, p)| (&f[..], *p)), zone);
    }
}

/// Merges the fill's tets into convex polyhedra (`tetra::merge`), each
/// cavity triangle kept with the centre of the cell beyond it (`outer`,
/// from [`outer_centres`]) to judge the merged cells' faces by; the tets on
/// a wall with another region's cells beyond (`interface`) stay single.
fn merge_tets(
    soup: &mut CellSoup,
    fill: &tetra::TetFill,
    triangles: &[[u32; 3]],
    outer: &[DVec3],
    interface: &FxHashSet<[u32; 3]>,
    mp: &tetra::merge::MergeParams,
) -> tetra::merge::Agglomeration {
    let boundary: FxHashMap<[u32; 3], DVec3> = triangles
        .iter()
        .zip(outer)
        .map(|(t, &c)| (tri_key(t), c))
        .collect();
    let n = soup.points.len();
    soup.points.extend_from_slice(&fill.new_points);
    let merged = tetra::merge::agglomerate(&soup.points, &fill.tets, &boundary, interface, mp);
    soup.points.truncate(n);
    merged
}

/// The merge's counts in the region's summary and its `tet_counts`.
fn record_merge(merged: &tetra::merge::Agglomeration, summary: &mut RegionSummary) {
    summary.lines.push(format!(
        "merged: {} tetrahedra into {} convex polyhedra",
        merged.merged_tets, merged.merged_cells
    ));
    summary
        .tet_counts
        .push(("merged_cells".to_string(), merged.merged_cells));
    summary
        .tet_counts
        .push(("merged_tets".to_string(), merged.merged_tets));
}

/// Adds the fill's points and its tets grouped into `cells` (each a list of
/// tet ids, from `tetra::merge`) to the soup; a face on a wall or a cap
/// gets that patch. One-tet cells come out as [`add_tets`] writes them.
fn add_cells(
    soup: &mut CellSoup,
    fill: &tetra::TetFill,
    cells: &[Vec<u32>],
    wall_patch: &FxHashMap<[u32; 3], u32>,
    zone: u32,
) {
    for &p in &fill.new_points {
        soup.add_point(p);
    }
    for cell in cells {
        let faces = tetra::merge::cell_faces(&fill.tets, cell);
        let labelled: Vec<([u32; 3], u32)> = faces
            .iter()
            .map(|f| (*f, wall_patch.get(&tri_key(f)).copied().unwrap_or(NO_PATCH)))
            .collect();
        soup.add_cell(labelled.iter().map(|(f, p)| (&f[..], *p)), zone);
    }
}

/// Per cavity triangle: the centre of the cell beyond it (the last prism of
/// a layer stack, a kept octant whose face it splits), computed as checkMesh
/// will (`mesh::quality::cell_centre`); NaN where no cell has it as a
/// face (a bare wall, a cap on a domain plane). The tetrahedral mesher
/// judges the non-orthogonality of the cavity's boundary faces with these.
fn outer_centres(soup: &CellSoup, triangles: &[[u32; 3]]) -> Vec<DVec3> {
    // Cavity triangle -> the one cell with it as an unmatched face.
    let mut owner: FxHashMap<[u32; 3], Option<u32>> =
        triangles.iter().map(|t| (tri_key(t), None)).collect();
    for c in 0..soup.n_cells() {
        for f in soup.cell_faces(c) {
            let v = soup.face(f);
            if v.len() == 3 && soup.face_patch[f] == NO_PATCH {
                if let Some(o) = owner.get_mut(&tri_key(v)) {
                    *o = Some(c as u32);
                }
            }
        }
    }
    let mut centres: FxHashMap<u32, DVec3> = FxHashMap::default();
    triangles
        .iter()
        .map(|t| match owner[&tri_key(t)] {
            Some(c) => *centres.entry(c).or_insert_with(|| {
                crate::mesh::quality::cell_centre(
                    &soup.points,
                    soup.cell_faces(c as usize).map(|f| soup.face(f)),
                )
            }),
            None => DVec3::NAN,
        })
        .collect()
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::RunReport;

    /// Two cavities' fills added up as `fill_cavity` joins them: the pocket
    /// fills and the non-orthogonality repair's counts of both reach the
    /// region's summary and `report.json` by name.
    #[test]
    fn fill_counts_add_up_into_the_report() {
        let stats = |pockets, flips, moves, inserted| tetra::TetStats {
            tets: 10,
            pocket_fills: pockets,
            star_fills: 1,
            ortho_flips: flips,
            ortho_moves: moves,
            ortho_inserted: inserted,
            min_quality_after: 0.2 + 0.1 * pockets as f64,
            ..Default::default()
        };
        let mut fill = tetra::TetFill {
            new_points: vec![],
            tets: vec![],
            stats: Default::default(),
        };
        fill.stats += &stats(2, 5, 7, 1);
        fill.stats += stats(3, 11, 0, 4);
        assert_eq!(fill.stats.min_quality_after, 0.4);
        let mut summary = RegionSummary {
            name: "fluid".into(),
            ..Default::default()
        };
        record_fill(&fill, &mut summary);
        assert_eq!(summary.tet_fallbacks, 5 + 2);
        let mesh = crate::mesh::PolyMesh::default();
        let q = crate::mesh::quality::QualityReport::new(&mesh);
        let report = RunReport::from_mesh(&mesh, &q).with_regions(&[summary]);
        let json = serde_json::to_value(&report).unwrap();
        let counts = &json["tet_counts"][0];
        assert_eq!(counts[0], "fluid");
        let named = |k: &str| {
            counts[1]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e[0] == k)
                .and_then(|e| e[1].as_u64())
        };
        assert_eq!(named("pocket_fills"), Some(5));
        assert_eq!(named("star_fills"), Some(2));
        assert_eq!(named("ortho_flips"), Some(16));
        assert_eq!(named("ortho_moves"), Some(7));
        assert_eq!(named("ortho_inserted"), Some(5));
        assert_eq!(json["tet_fallbacks"][0][1], 7);
    }
}
