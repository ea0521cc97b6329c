//! Meshes one region: layers on its walls, the size field, the octree
//! (refined, balanced, classified, carved), the cavity between the layer
//! front and the kept octants, and the tetrahedra that fill it. Returns the
//! region's cells as one `CellSoup` whose first points are the surface's.
//!
//! [`mesh_region`] is the list of steps, one [`RegionRun`] method a stage;
//! each calls its stage's entry function with that stage's parameters, all
//! built by `params::RegionParams::from_case`.

use super::params::{self, RegionJob, RegionParams, StopAfter, Walls};
use super::{tri_key, StageClock, Target};
use crate::cavity::{self, Cavity, CavityInput, OctantFace};
use crate::geom::DVec3;
use crate::layers::{self, PyramidParams, PyramidSites};
use crate::mesh::{CellSoup, NO_PATCH};
use crate::octree::{self, classify::TriangleSet, stage::OctreeStage};
use crate::sizing::SizeField;
use crate::summary::{RegionSummary, StagePart};
use crate::surface::regions::Region;
use crate::tetra;
use anyhow::Context;
use rustc_hash::{FxHashMap, FxHashSet};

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
    let tris = region_triangles(region);
    let p = RegionParams::from_case(job, region, &tris, &target.name, zone)?;
    let mut run = RegionRun::new(job, &target.name, zone, progress);
    let sites = run.grow_layers(&p)?;
    if let Some(StopAfter::Layers { .. }) = job.stop {
        return Ok(run.finish());
    }
    run.add_bare_walls(region, &p.walls);
    let field = run.size_field(&p)?;
    let oct = run.octree(target, tris, &field, &p)?;
    run.place_pyramids(&sites, &oct, &p.pyramids);
    let at = run.add_octants(&oct);
    if let Some(StopAfter::Octree { .. }) = job.stop {
        return Ok(run.finish());
    }
    let cav = run.cavity(&oct, at, &p)?;
    run.fill_and_merge(&cav, &field, &p)?;
    Ok(run.finish())
}

/// One region's run as it goes: the cells so far (the first points the
/// surface's), the front the cavity will close on, the patch of each wall
/// and cap triangle the tetrahedra may meet, the summary and the clock.
struct RegionRun<'a> {
    job: &'a RegionJob<'a>,
    zone: u32,
    soup: CellSoup,
    front: Vec<[u32; 3]>,
    /// Bare-wall and cap triangles are boundary faces of the tetrahedra
    /// that meet them: their patch by sorted vertex ids.
    wall_patch: FxHashMap<[u32; 3], u32>,
    summary: RegionSummary,
    clock: StageClock<'a>,
}

impl<'a> RegionRun<'a> {
    fn new(job: &'a RegionJob<'a>, name: &str, zone: u32, progress: &'a super::Progress) -> Self {
        let mut soup = CellSoup::new();
        soup.points = job.surface.points.clone();
        RegionRun {
            job,
            zone,
            soup,
            front: Vec::new(),
            wall_patch: FxHashMap::default(),
            summary: RegionSummary {
                name: name.to_string(),
                ..Default::default()
            },
            clock: StageClock::new(progress, Some(name)),
        }
    }

    /// The region's cells and summary, with the stage times.
    fn finish(mut self) -> RegionCells {
        self.summary.stages = self.clock.stages;
        RegionCells {
            cells: self.soup,
            summary: self.summary,
        }
    }

    /// Grows the layers on the region's layered walls (when it has any)
    /// and reports them; their cells become the soup and their outer faces
    /// the front. Returns the thin hexahedral tops that may take pyramids.
    fn grow_layers(&mut self, p: &RegionParams) -> anyhow::Result<PyramidSites> {
        let Some(lp) = &p.layers else {
            return Ok(PyramidSites::default());
        };
        let job = self.job;
        let grown = layers::grow(job.surface, lp).context("growing the boundary layers")?;
        if let Some(n) = job.narrow {
            let s = job.surface;
            let faces = p.walls.layered.iter().enumerate().map(|(i, &(t, _))| {
                let [a, b, c] = s.corners(t as usize);
                let spec = p.walls.specs[s.patch[t as usize] as usize].as_ref();
                let short = spec.is_some_and(|sp| grown.face_layers[i] < sp.layers);
                ((a + b + c) / 3.0, short, grown.face_ratio[i])
            });
            self.summary.narrow_layers = n.features.clone();
            crate::surface::remesh::narrow::count_layer_thinning(
                n,
                &mut self.summary.narrow_layers,
                faces,
            );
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
        self.clock.done(
            "layers",
            format!(
                "{} cells ({} wall quads under hexahedra, {} left as prisms); {}",
                grown.cells.n_cells(),
                grown.hex_columns,
                grown.quads_as_prisms,
                line.join("; ")
            ),
        );
        self.summary
            .lines
            .extend(line.into_iter().map(|l| format!("layers {l}")));
        self.summary.layer_reports = grown.report;
        self.soup = grown.cells;
        self.front = grown.front;
        Ok(grown.pyramid_sites)
    }

    /// The bare walls join the front, and every wall triangle's patch is
    /// remembered for the tetrahedra's faces on it.
    fn add_bare_walls(&mut self, region: &Region, walls: &Walls) {
        self.wall_patch = walls.patch_by_key(self.job.surface, region);
        self.front.extend_from_slice(&walls.bare);
    }

    /// The size field of the region.
    fn size_field(&mut self, p: &RegionParams) -> anyhow::Result<SizeField> {
        let sp = &p.sizing;
        let field = SizeField::new(self.job.surface, sp).context("building the size field")?;
        let (sizes, max_size) = (&sp.wall_size, sp.max_size);
        self.clock
            .done("sizing", format!("wall sizes {sizes:?}, max {max_size}"));
        Ok(field)
    }

    /// The octree stage over the region's wall triangles `tris`: checked
    /// against the cell budget, then built, classified, carved against the
    /// layer front and the walls under it (so that no octant survives
    /// inside the layers) and emitted.
    fn octree(
        &mut self,
        target: &Target,
        tris: Vec<u32>,
        field: &SizeField,
        p: &RegionParams,
    ) -> anyhow::Result<OctreeStage> {
        let job = self.job;
        let sizes = &p.sizing.wall_size;
        super::budget::check_octree(
            job.lc,
            &target.name,
            p.grid,
            field,
            sizes,
            params::MAX_LEVEL,
        )?;
        let front_corners: Vec<[DVec3; 3]> = self
            .front
            .iter()
            .map(|t| t.map(|v| self.soup.points[v as usize]))
            .chain(tris.iter().map(|&t| job.surface.corners(t as usize)))
            .collect();
        let n_carve = front_corners.len() as u32;
        let front_set = TriangleSet::from_corners(front_corners, (0..n_carve).collect());
        let region = octree::Region {
            triangles: tris,
            seed: target.seed,
        };
        let oct = octree::stage::run(
            job.surface,
            &region,
            field,
            p.grid,
            Some(&front_set),
            &p.octree,
        )?;
        record_octree(&oct, &mut self.clock, &mut self.summary);
        Ok(oct)
    }

    /// Puts the pyramids on the layers' thin hexahedral tops (see
    /// `layers::pyramids`), clear of the front, the kept octants' exposed
    /// faces and the domain planes; the sites without one keep their prisms.
    fn place_pyramids(&mut self, sites: &PyramidSites, oct: &OctreeStage, pp: &PyramidParams) {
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
        let planes = &self.job.planes.layers;
        let inside = |p: DVec3| planes.iter().all(|pl| pl.normal.dot(p - pl.point) > 0.0);
        let placed = layers::pyramids::place(
            &mut self.soup,
            &mut self.front,
            sites,
            &layers::pyramids::Obstacles {
                triangles: &octant_triangles,
                inside: &inside,
            },
            pp,
            self.zone,
        );
        tracing::info!(
            "layers: {} pyramids on thin hexahedral tops, {} such quads kept as prisms",
            placed.pyramids,
            placed.prisms
        );
        self.summary.lines.push(format!(
            "layers: {} pyramids on thin hexahedral tops ({} kept as prisms)",
            placed.pyramids, placed.prisms
        ));
    }

    /// Appends the kept octants to the soup; returns where their cells,
    /// faces and points start in it.
    fn add_octants(&mut self, oct: &OctreeStage) -> [u32; 3] {
        let first_cell = self.soup.n_cells() as u32;
        let first_face = self.soup.n_faces() as u32;
        let first_point = self.soup.append(&oct.emitted.soup, 0);
        [first_cell, first_face, first_point]
    }

    /// The cavity between the front and the kept octants: extracted and
    /// checked, the octants' exposed faces replaced by the cavity triangles
    /// that split them, the points the caps added put into the soup, the
    /// caps' triangles given their patches. `at` is [`Self::add_octants`]'.
    fn cavity(
        &mut self,
        oct: &OctreeStage,
        at: [u32; 3],
        p: &RegionParams,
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
                points: &self.soup.points,
                front: &self.front,
                octant_faces: &octant_faces,
                planes: &self.job.planes.cavity,
            },
            &p.cavity,
        )?;
        // Points the caps added inside themselves: their ids follow the soup's.
        for &q in &cav.new_points {
            self.soup.add_point(q);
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
        cavity::replace_faces(&mut self.soup, &replacements)?;
        for cap in &cav.caps {
            for t in &cap.patch_faces {
                self.wall_patch.insert(tri_key(t), cap.patch);
            }
        }
        self.clock.done("cavity", cav.describe());
        Ok(cav)
    }

    /// Fills the cavity with tets, merges them into polyhedra (unless
    /// `tetra.merge = false`), adds the cells to the soup and reports the
    /// stage with its timed `fill` and `merge` parts.
    fn fill_and_merge(
        &mut self,
        cav: &Cavity,
        field: &SizeField,
        p: &RegionParams,
    ) -> anyhow::Result<()> {
        let soup = &mut self.soup;
        let outer = outer_centres(soup, &cav.triangles);
        let started = std::time::Instant::now();
        let fill = fill_cavity(soup, cav, &outer, field, &p.tetra)?;
        let filled = started.elapsed().as_secs_f64();
        let interface = &p.walls.bare_shared;
        let merged = p
            .merge
            .as_ref()
            .map(|mp| merge_tets(soup, &fill, &cav.triangles, &outer, interface, mp));
        let n_tets = fill.tets.len() as u64;
        let mut parts = vec![StagePart::new("fill", filled, n_tets, "tets")];
        if merged.is_some() {
            let merging = started.elapsed().as_secs_f64() - filled;
            parts.push(StagePart::new("merge", merging, n_tets, "tets"));
        }
        let singles: Vec<u32>;
        let cells: Vec<&[u32]> = match &merged {
            Some(m) => m.cells.iter().map(Vec::as_slice).collect(),
            None => {
                singles = (0..fill.tets.len() as u32).collect();
                singles.chunks(1).collect()
            }
        };
        add_cells(soup, &fill, &cells, &self.wall_patch, self.zone);
        self.clock.done_with_parts(
            "tetra",
            format!(
                "{} tetrahedra, {} interior points, fallbacks {:?}",
                fill.tets.len(),
                fill.new_points.len(),
                fill.stats.fallbacks()
            ),
            parts,
        );
        record_fill(&fill, &mut self.summary);
        if let Some(m) = &merged {
            record_merge(m, &mut self.summary);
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

/// The region's wall triangles, each once.
fn region_triangles(region: &Region) -> Vec<u32> {
    let mut v: Vec<u32> = region.sides.iter().map(|&(t, _)| t).collect();
    v.dedup();
    v
}

/// Fills each separate cavity (an enclosing shell and the bodies inside
/// it) on its own, in parallel, and joins the fills: interior point ids are
/// renumbered after the soup's points.
/// `outer` is [`outer_centres`] of the cavity's triangles.
fn fill_cavity(
    soup: &CellSoup,
    cav: &Cavity,
    outer: &[DVec3],
    field: &SizeField,
    tp: &tetra::TetParams,
) -> anyhow::Result<tetra::TetFill> {
    use rayon::prelude::*;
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
            tetra::fill(&input, &size_fn, tp)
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
/// tet ids: a merged polyhedron from `tetra::merge`, or one tet) to the
/// soup; a face on a wall or a cap gets that patch.
fn add_cells(
    soup: &mut CellSoup,
    fill: &tetra::TetFill,
    cells: &[&[u32]],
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
