//! Meshes one region: layers on its walls, the size field, the octree
//! (refined, balanced, classified, carved), the cavity between the layer
//! front and the kept octants, and the tetrahedra that fill it. Returns the
//! region's cells as one `CellSoup` whose first points are the surface's.

use super::patches::PatchTable;
use super::{StageTime, Target};
use crate::cavity::{self, CavityInput, CavityParams, OctantFace};
use crate::config::{LayerSide, LoadedCase, Shortfall};
use crate::geom::{Aabb, DVec3};
use crate::layers::{self, LayerParams, LayerSpec};
use crate::mesh::{CellSoup, NO_PATCH};
use crate::octree::{self, classify::TriangleSet, EmitParams, LeafClass, RootGrid};
use crate::sizing::{self, SizeField, SizingParams};
use crate::surface::regions::{RegionSet, Side};
use crate::surface::Surface;
use crate::tetra::{self, TetParams};
use anyhow::Context;
use rustc_hash::FxHashMap;
use std::time::Instant;

/// Temporary patch label of exposed octant faces until the cavity replaces
/// them; never reaches the builder.
const EXPOSED: u32 = u32::MAX - 1;

/// What happened in one region, for the report.
#[derive(Debug, Clone, Default)]
pub struct RegionSummary {
    pub name: String,
    /// Short lines for the end-of-run report.
    pub lines: Vec<String>,
    pub stages: Vec<StageTime>,
    pub layer_reports: Vec<layers::LayerReport>,
    pub tet_fallbacks: usize,
}

/// The cells of one region.
#[derive(Debug)]
pub struct RegionCells {
    /// Points start with all surface points at their ids.
    pub cells: CellSoup,
    pub summary: RegionSummary,
}

struct Stages<'a> {
    last: Instant,
    summary: &'a mut RegionSummary,
    progress: &'a super::Progress,
}

impl Stages<'_> {
    fn done(&mut self, stage: &str, what: String) {
        let now = Instant::now();
        let seconds = (now - self.last).as_secs_f64();
        self.last = now;
        self.progress.line(&format!(
            "{stage:<10} {seconds:7.2} s  [{}] {what}",
            self.summary.name
        ));
        self.progress
            .running(&format!("[{}] after {stage}", self.summary.name));
        self.summary
            .stages
            .push(StageTime::ended(stage, seconds, what));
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

/// The layer spec of a patch, when it has layers.
fn layer_spec(lc: &LoadedCase, name: &str) -> Option<(LayerSpec, LayerSide)> {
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

/// Meshes region `target` of `set`.
pub fn mesh_region(
    lc: &LoadedCase,
    surface: &Surface,
    set: &RegionSet,
    target: &Target,
    table: &PatchTable,
    zone: u32,
    progress: &super::Progress,
) -> anyhow::Result<RegionCells> {
    let case = &lc.case;
    let region = &set.regions[target.region];
    let mut summary = RegionSummary {
        name: target.name.clone(),
        ..Default::default()
    };
    let mut st = Stages {
        last: Instant::now(),
        summary: &mut summary,
        progress,
    };
    let n_surface = surface.points.len() as u32;

    // --- Layers -----------------------------------------------------------
    let mut specs: Vec<Option<LayerSpec>> = vec![None; surface.patch_names.len()];
    let mut sides: Vec<Option<LayerSide>> = vec![None; surface.patch_names.len()];
    for (p, name) in surface.patch_names.iter().enumerate() {
        if let Some((spec, side)) = layer_spec(lc, name) {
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
    check_bare_baffles(lc, surface, region, &target.name, &wants_layers)?;
    let mut layer_faces = Vec::new();
    let mut bare: Vec<[u32; 3]> = Vec::new();
    for &(t, side) in &region.sides {
        let p = surface.patch[t as usize] as usize;
        if wants_layers(p, side) {
            let ls = match side {
                Side::Front => layers::Side::Normal,
                Side::Back => layers::Side::Against,
            };
            layer_faces.push((t, ls));
        } else {
            // A bare wall seen from this region: oriented into the region.
            let [a, b, c] = surface.triangles[t as usize];
            bare.push(match side {
                Side::Front => [a, b, c],
                Side::Back => [a, c, b],
            });
        }
    }
    let layers_only = case.layers.only;
    let octree_only = case.octree.only;
    let mut front: Vec<[u32; 3]> = Vec::new();
    let mut soup = CellSoup::new();
    soup.points = surface.points.clone();
    if !layer_faces.is_empty() && !octree_only {
        let mut lp = LayerParams {
            faces: layer_faces,
            specs,
            zone,
            ..LayerParams::default()
        };
        if let Some(a) = case.layers.fan_angle {
            lp.fan_angle = a;
        }
        if let Some(r) = case.layers.blend_rings {
            lp.blend_rings = r;
        }
        if case.layers.quads {
            lp.quads = Some(layers::QuadParams::default());
        }
        if let Some(f) = case.layers.max_fill {
            lp.proximity_fraction = f;
        }
        if let (Some(d), Some(ids)) = (&case.domain, &table.box_side) {
            lp.domain = box_planes(d.min.into(), d.max.into(), ids);
        }
        if layers_only {
            let extra = table
                .specs
                .iter()
                .position(|s| s.name == "layer_front")
                .context("layer-only mode needs the layer_front patch")?
                as u32;
            lp.front_patch = extra;
            lp.open_side_patch = extra;
        }
        let grown = layers::grow(surface, &lp).context("growing the boundary layers")?;
        let mut line = Vec::new();
        for r in &grown.report {
            line.push(format!(
                "{}: {:.1}% faces extruded, layers {:.2} mean / {} min of {}",
                r.name,
                100.0 * r.faces_extruded as f64 / r.faces_requested.max(1) as f64,
                r.layers_mean,
                r.layers_min,
                r.layers_requested
            ));
        }
        st.done(
            "layers",
            format!(
                "{} cells ({} wall quads under hexahedra, {} left as prisms); {}",
                grown.cells.n_cells(),
                grown.hex_columns,
                grown.quads_as_prisms,
                line.join("; ")
            ),
        );
        for l in line {
            st.summary.lines.push(format!("layers {l}"));
        }
        st.summary.layer_reports = grown.report.clone();
        front = grown.front.clone();
        soup = grown.cells;
    }
    if layers_only {
        return Ok(RegionCells {
            cells: soup,
            summary,
        });
    }
    // Bare-wall front triangles are boundary faces of the tetrahedra that
    // meet them: remember their patch by vertex set.
    let mut wall_patch: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for &(t, _) in &region.sides {
        let mut k = surface.triangles[t as usize];
        k.sort_unstable();
        wall_patch.insert(k, surface.patch[t as usize]);
    }
    front.extend_from_slice(&bare);

    // --- Size field ---------------------------------------------------------
    let sizes = wall_sizes(lc, surface);
    let region_tris: Vec<u32> = {
        let mut v: Vec<u32> = region.sides.iter().map(|&(t, _)| t).collect();
        v.dedup();
        v
    };
    let domain_box = case
        .domain
        .as_ref()
        .map(|d| Aabb::new(d.min.into(), d.max.into()));
    let region_box = Aabb::from_points(
        region_tris
            .iter()
            .flat_map(|&t| surface.triangles[t as usize])
            .map(|v| &surface.points[v as usize]),
    );
    let extent = domain_box.unwrap_or(region_box).size().max_element();
    let max_size = case.sizing.max_size.unwrap_or(extent / 10.0);
    let sp = SizingParams {
        wall_size: sizes.clone(),
        gradation: case.sizing.gradation,
        max_size,
        // A flat band of wall size along the walls keeps level jumps away
        // from the cavity, but makes thin separate pockets the frontal
        // mesher can get stuck in; off until that is robust.
        wall_band: 0.0,
        zones: case.refinement.iter().map(zone_of).collect(),
        curvature: case
            .sizing
            .curvature_cells_per_radian
            .map(|c| sizing::CurvatureRefinement {
                cells_per_radian: c,
                min_size: sizes.iter().cloned().fold(f64::INFINITY, f64::min) / 4.0,
            }),
        gap: case.sizing.gap_cells.map(|c| sizing::GapRefinement {
            cells_across: c,
            min_size: sizes.iter().cloned().fold(f64::INFINITY, f64::min) / 4.0,
        }),
    };
    let field = SizeField::new(surface, &sp).context("building the size field")?;
    st.done("sizing", format!("wall sizes {sizes:?}, max {max_size}"));

    // --- Octree -------------------------------------------------------------
    let grid = match domain_box {
        Some(b) => RootGrid::fit_box(b, max_size)?,
        None => RootGrid::cube_around(region_box, 0.05)?,
    };
    super::budget::check_octree(lc, &target.name, grid, &field, &sizes, 20)?;
    let tree = octree::build(grid, &field, 20);
    let class = octree::classify(
        &tree,
        surface,
        &octree::Region {
            triangles: region_tris.clone(),
            seed: target.seed,
        },
    )?;
    // Carve against the front and the walls under it, so that no octant
    // survives inside the layers (between the wall and the front).
    let front_corners: Vec<[DVec3; 3]> = front
        .iter()
        .map(|t| t.map(|v| soup.points[v as usize]))
        .chain(region_tris.iter().map(|&t| surface.corners(t as usize)))
        .collect();
    let n_carve = front_corners.len() as u32;
    let front_set = TriangleSet::from_corners(front_corners, (0..n_carve).collect());
    let clearance = case.octree.carve_distance.unwrap_or(1.0);
    let carved = if octree_only {
        let kept: Vec<bool> = class.iter().map(|c| *c == LeafClass::Inside).collect();
        let mut kept = kept;
        let extra = octree::carve::make_manifold(&tree, &mut kept);
        octree::Carved {
            kept,
            removed_clearance: 0,
            removed_manifold: extra,
            gap: Default::default(),
        }
    } else {
        octree::carve(&tree, &class, &front_set, clearance)?
    };
    let mut carved = carved;
    let islands = drop_islands(&tree, &mut carved.kept);
    if islands > 0 {
        tracing::debug!("removed {islands} kept octants cut off from the core");
    }
    let n_kept = carved.kept.iter().filter(|&&k| k).count();
    let exposed_patch = if octree_only {
        table
            .specs
            .iter()
            .position(|s| s.name == "octree_exposed")
            .context("castellated mode needs the octree_exposed patch")? as u32
    } else {
        EXPOSED
    };
    let emitted = octree::emit(
        &tree,
        &carved.kept,
        &EmitParams {
            domain_patches: table.box_side.unwrap_or([NO_PATCH; 6]),
            exposed_patch,
            zone,
        },
    );
    st.done(
        "octree",
        format!(
            "{} leaves, {} kept as hexahedra; gap to the front {:.2}..{:.2} (mean {:.2}) leaf sizes",
            tree.len(),
            n_kept,
            carved.gap.min,
            carved.gap.max,
            carved.gap.mean
        ),
    );
    st.summary.lines.push(format!(
        "octree: {} hexahedra kept of {} leaves",
        n_kept,
        tree.len()
    ));
    let off = soup.append(&emitted.soup, 0);
    if octree_only {
        return Ok(RegionCells {
            cells: soup,
            summary,
        });
    }

    // --- Cavity ---------------------------------------------------------------
    let first_octree_face = soup.n_faces() - emitted.soup.n_faces();
    let mut exposed_faces = Vec::new();
    let mut octant_faces = Vec::new();
    for c in 0..soup.n_cells() {
        for f in soup.cell_faces(c) {
            if f >= first_octree_face && soup.face_patch[f] == EXPOSED {
                exposed_faces.push(f as u32);
                octant_faces.push(OctantFace {
                    verts: soup.face(f).to_vec(),
                    cell: c as u32,
                });
            }
        }
    }
    let _ = off;
    let planes: Vec<cavity::DomainPlane> = match (&case.domain, &table.box_side) {
        (Some(d), Some(ids)) => (0..6)
            .map(|k| cavity::DomainPlane {
                axis: k / 2,
                value: if k % 2 == 0 {
                    d.min[k / 2]
                } else {
                    d.max[k / 2]
                },
                patch: ids[k],
            })
            .collect(),
        _ => vec![],
    };
    let cav = cavity::extract(
        &CavityInput {
            points: &soup.points,
            front: &front,
            octant_faces: &octant_faces,
            planes: &planes,
        },
        &CavityParams {
            dump: Some(std::env::temp_dir().join(format!("hexdom_{}_cavity.vtk", target.name))),
            ..Default::default()
        },
    )?;
    // Points the caps added inside themselves: their ids follow the soup's.
    for &p in &cav.new_points {
        soup.add_point(p);
    }
    let replacements: Vec<(u32, Vec<[u32; 3]>)> = cav
        .splits
        .iter()
        .map(|s| (exposed_faces[s.face as usize], s.triangles.clone()))
        .collect();
    cavity::replace_faces(&mut soup, &replacements)?;
    for p in soup.face_patch.iter_mut() {
        if *p == EXPOSED {
            *p = NO_PATCH;
        }
    }
    for cap in &cav.caps {
        for t in &cap.patch_faces {
            let mut k = *t;
            k.sort_unstable();
            wall_patch.insert(k, cap.patch);
        }
    }
    st.done(
        "cavity",
        format!(
            "{} triangles in {} shells, volume {:.4e}",
            cav.triangles.len(),
            cav.shells.len(),
            cav.volume
        ),
    );

    // --- Tetrahedra -----------------------------------------------------------
    let mut tp = TetParams::default();
    if let Some(s) = case.tetra.quality_sweeps {
        tp.smooth_sweeps = s;
        tp.flip_passes = s;
    }
    let size_fn = |p: DVec3| field.size_at(p);
    let outer = outer_centres(&soup, &cav.triangles);
    // Each separate cavity (an enclosing shell and the bodies inside it) is
    // filled on its own, in parallel; interior point ids are renumbered
    // after the soup's points.
    use rayon::prelude::*;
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
    for &p in &fill.new_points {
        soup.add_point(p);
    }
    for t in &fill.tets {
        let [a, b, c, d] = *t;
        let faces = [[a, c, b], [a, b, d], [b, c, d], [a, d, c]];
        let labelled: Vec<([u32; 3], u32)> = faces
            .iter()
            .map(|f| {
                let mut k = *f;
                k.sort_unstable();
                (*f, wall_patch.get(&k).copied().unwrap_or(NO_PATCH))
            })
            .collect();
        soup.add_cell(labelled.iter().map(|(f, p)| (&f[..], *p)), zone);
    }
    let fallbacks = fill.stats.restarts
        + fill.stats.star_fills
        + fill.stats.pocket_fills
        + fill.stats.relaxed_rounds;
    st.done(
        "tetra",
        format!(
            "{} tetrahedra, {} interior points, fallbacks {:?}",
            fill.tets.len(),
            fill.new_points.len(),
            fill.stats.fallbacks()
        ),
    );
    st.summary.lines.push(format!(
        "tetrahedra: {} in the cavity ({} restarts, star, pocket or relaxed fills)",
        fill.tets.len(),
        fallbacks
    ));
    summary.tet_fallbacks = fallbacks;
    let _ = n_surface;
    Ok(RegionCells {
        cells: soup,
        summary,
    })
}

/// Per cavity triangle: the centre of the cell beyond it (the last prism of
/// a layer stack, a kept octant whose face it splits), computed as checkMesh
/// will (`mesh::quality::cell_centre`); NaN where no cell has it as a
/// face (a bare wall, a cap on a domain plane). The tetrahedral mesher
/// judges the non-orthogonality of the cavity's boundary faces with these.
fn outer_centres(soup: &CellSoup, triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let key = |f: &[u32]| {
        let mut k = [f[0], f[1], f[2]];
        k.sort_unstable();
        k
    };
    // Cavity triangle -> the one cell with it as an unmatched face.
    let mut owner: FxHashMap<[u32; 3], Option<u32>> =
        triangles.iter().map(|t| (key(t), None)).collect();
    for c in 0..soup.n_cells() {
        for f in soup.cell_faces(c) {
            let v = soup.face(f);
            if v.len() == 3 && soup.face_patch[f] == NO_PATCH {
                if let Some(o) = owner.get_mut(&key(v)) {
                    *o = Some(c as u32);
                }
            }
        }
    }
    let mut centres: FxHashMap<u32, DVec3> = FxHashMap::default();
    triangles
        .iter()
        .map(|t| match owner[&key(t)] {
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
    region: &crate::surface::regions::Region,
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

/// Keeps only the largest face-connected set of kept leaves: small islands
/// of octants cut off by the carving (in a layer band, between close
/// walls) would be bodies inside the cavity that the tetrahedra must wrap
/// in a thin shell; the cavity is better off without them. Returns the
/// number of leaves removed.
fn drop_islands(tree: &octree::Octree, kept: &mut [bool]) -> usize {
    const FACES: [[i32; 3]; 6] = [
        [-1, 0, 0],
        [1, 0, 0],
        [0, -1, 0],
        [0, 1, 0],
        [0, 0, -1],
        [0, 0, 1],
    ];
    let n = tree.len();
    let mut comp = vec![u32::MAX; n];
    let mut sizes: Vec<usize> = Vec::new();
    let mut stack = Vec::new();
    let mut nb = Vec::new();
    for start in 0..n {
        if !kept[start] || comp[start] != u32::MAX {
            continue;
        }
        let c = sizes.len() as u32;
        let mut size = 0;
        comp[start] = c;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            for d in FACES {
                nb.clear();
                tree.neighbours(i, d, &mut nb);
                for &j in &nb {
                    if kept[j] && comp[j] == u32::MAX {
                        comp[j] = c;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(size);
    }
    let Some(big) = (0..sizes.len()).max_by_key(|&c| sizes[c]) else {
        return 0;
    };
    let mut removed = 0;
    for i in 0..n {
        if kept[i] && comp[i] != big as u32 {
            kept[i] = false;
            removed += 1;
        }
    }
    removed
}

/// The six planes of the domain box, normals into the box.
fn box_planes(min: DVec3, max: DVec3, ids: &[u32; 6]) -> Vec<layers::DomainPlane> {
    let mut v = Vec::with_capacity(6);
    for k in 0..3 {
        let e = DVec3::AXES[k];
        v.push(layers::DomainPlane {
            point: min,
            normal: e,
            patch: ids[2 * k],
        });
        v.push(layers::DomainPlane {
            point: max,
            normal: -e,
            patch: ids[2 * k + 1],
        });
    }
    v
}

fn zone_of(z: &crate::config::RefinementZone) -> sizing::RefinementZone {
    use crate::config::RefinementZone as Z;
    match z {
        Z::Box { min, max, size } => sizing::RefinementZone {
            shape: sizing::ZoneShape::Box {
                min: (*min).into(),
                max: (*max).into(),
            },
            size: *size,
        },
        Z::Sphere {
            center,
            radius,
            size,
        } => sizing::RefinementZone {
            shape: sizing::ZoneShape::Sphere {
                centre: (*center).into(),
                radius: *radius,
            },
            size: *size,
        },
        Z::Cylinder {
            p0,
            p1,
            radius,
            size,
        } => sizing::RefinementZone {
            shape: sizing::ZoneShape::Cylinder {
                a: (*p0).into(),
                b: (*p1).into(),
                radius: *radius,
            },
            size: *size,
        },
    }
}
