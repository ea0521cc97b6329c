//! Runs the stages for each region, timing each one, and writes the case.
//!
//! surface → regions → per region (layers, size field, octree, cavity,
//! tetrahedra) → one `CellSoup` → zip → `PolyMesh` → quality → writers.
//! The output folder is checked before any meshing; nothing is written
//! until the whole mesh is built and checked, and then everything (mesh,
//! system files, VTU, reports) is staged beside the target and swapped in
//! at the end (`io::case_dir`), so an error or a kill never leaves a
//! half-written case and only hexdom's own files are replaced.

pub mod baffles;
pub mod budget;
pub mod params;
pub mod patches;
pub mod region;
pub mod surface_input;

use crate::config::{Format, Layout, LoadedCase};
use crate::io::{case_dir, openfoam, vtu};
use crate::mesh::{builder, quality::QualityReport, zip, CellSoup, PolyMesh};
use crate::summary::{RegionSummary, StagePart, StageTime, Summary};
use crate::surface::regions::{self, RegionSet};
use crate::surface::Surface;
use anyhow::{bail, Context};
use params::StopAfter;
use std::path::PathBuf;
use std::time::Instant;

/// How `run` is called from the command line.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides the case's `output.directory`.
    pub output_dir: Option<PathBuf>,
    pub quiet: bool,
    /// Write into an existing folder that is not an OpenFOAM case.
    pub force: bool,
}

/// A region to mesh: its name, where it is in the region set, a seed point.
#[derive(Debug, Clone)]
pub struct Target {
    pub name: String,
    /// Index into the `RegionSet`.
    pub region: usize,
    pub seed: crate::geom::DVec3,
}

/// Progress on stderr: a spinner naming the running stage when stderr is a
/// terminal (lines printed above it), plain log lines otherwise.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    fn new(quiet: bool) -> Progress {
        use std::io::IsTerminal;
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new_spinner();
            b.enable_steady_tick(std::time::Duration::from_millis(120));
            b
        });
        Progress { bar }
    }

    /// Prints a finished stage's line.
    pub fn line(&self, text: &str) {
        match &self.bar {
            Some(b) => b.println(text),
            None => tracing::info!("{text}"),
        }
    }

    /// Names the stage now running on the spinner.
    pub fn running(&self, what: &str) {
        if let Some(b) = &self.bar {
            b.set_message(what.to_string());
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Times stages as they end and prints a line for each: the one stage
/// timer, of the whole run and of each region (whose lines and spinner
/// name the region).
pub struct StageClock<'a> {
    last: Instant,
    region: Option<String>,
    progress: &'a Progress,
    pub stages: Vec<StageTime>,
}

impl<'a> StageClock<'a> {
    pub fn new(progress: &'a Progress, region: Option<&str>) -> StageClock<'a> {
        StageClock {
            last: Instant::now(),
            region: region.map(str::to_string),
            progress,
            stages: vec![],
        }
    }

    /// The stage `stage` ended now, having done `what`.
    pub fn done(&mut self, stage: &str, what: String) {
        self.done_with_parts(stage, what, vec![]);
    }

    /// [`StageClock::done`] for a stage that timed its parts.
    pub fn done_with_parts(&mut self, stage: &str, what: String, parts: Vec<StagePart>) {
        let now = Instant::now();
        let seconds = (now - self.last).as_secs_f64();
        self.last = now;
        match &self.region {
            None => self
                .progress
                .line(&format!("{stage:<10} {seconds:7.2} s  {what}")),
            Some(r) => {
                self.progress
                    .line(&format!("{stage:<10} {seconds:7.2} s  [{r}] {what}"));
                self.progress.running(&format!("[{r}] after {stage}"));
            }
        }
        let mut st = StageTime::ended(stage, seconds, what);
        st.parts = parts;
        self.stages.push(st);
    }

    /// Takes in stages timed elsewhere (the regions'); the next stage
    /// starts now.
    fn absorb(&mut self, stages: &[StageTime]) {
        self.stages.extend_from_slice(stages);
        self.last = Instant::now();
    }
}

/// Meshes the case and writes it. Returns the summary; on any error nothing
/// is written.
pub fn run(lc: &LoadedCase, opts: &RunOptions) -> anyhow::Result<Summary> {
    let start = Instant::now();
    let progress = Progress::new(opts.quiet);
    let mut clock = StageClock::new(&progress, None);
    progress.running("reading the surface");
    let out_dir = opts
        .output_dir
        .clone()
        .unwrap_or_else(|| lc.case.output.directory.clone());
    // The output folder is checked before any work, so a refusal costs
    // nothing and a stray staging folder of a killed run is cleaned.
    let target = case_dir::OutputTarget::prepare(&out_dir, opts.force)?;

    let input = surface_input::assemble_surface(lc)?;
    clock.done("surface", input.describe());
    let mut remesh = input.remesh;
    let narrow = input.narrow;
    let input_warnings = input.warnings;
    let mut surface = input.surface;
    check_closed(lc, &surface)?;
    let (set, targets) = regions_to_mesh(lc, &mut surface, &mut clock)?;
    let (soup, table, summaries) =
        mesh_regions(lc, &surface, &set, &targets, narrow.as_ref(), &mut clock)?;
    if let Some(r) = remesh.as_mut() {
        let per_region: Vec<&[_]> = summaries.iter().map(|s| &s.narrow_layers[..]).collect();
        crate::surface::remesh::narrow::merge_layer_thinning(&mut r.narrow_features, &per_region);
    }
    let mesh = assemble(lc, &surface, &set, &targets, &table, soup, &mut clock)?;
    let quality = check_quality(&mesh, &mut clock);

    // Everything is staged beside the target and swapped in at the end:
    // a run that fails or is killed before then leaves the target as it was.
    let staging = target.stage()?;
    let parts = write_outputs(lc, &staging, &mesh, &quality)?;
    case_dir::debug_stall("writing");
    clock.done_with_parts("writing", format!("{}", out_dir.display()), parts);

    progress.finish();
    let mut summary = Summary {
        case_dir: out_dir,
        mesh,
        quality,
        stages: clock.stages,
        regions: summaries,
        report: String::new(),
        remesh,
        input_warnings,
    };
    let mut rr = crate::report::RunReport::from_summary(&summary).with_warnings();
    rr.total_seconds = start.elapsed().as_secs_f64();
    // The report files are staged with the mesh; a failure to draw the
    // picture is a warning, not a failed mesh.
    if let Err(e) = write_picture(&summary.mesh, &staging.root().join("report.png")) {
        rr.warnings.push(format!("report.png not written: {e}"));
    }
    rr.write_json(&staging.root().join("report.json"))?;
    staging.commit()?;
    let mut text = rr.to_string();
    for w in &rr.warnings {
        text.push_str(&format!("\n{w}"));
    }
    summary.report = text;
    Ok(summary)
}

/// The regions the surface bounds and the ones to mesh. With every
/// geometry's `orient = "auto"`, open sheets closed by the box are first
/// turned to face the region meshed beside them.
fn regions_to_mesh(
    lc: &LoadedCase,
    surface: &mut Surface,
    clock: &mut StageClock,
) -> anyhow::Result<(RegionSet, Vec<Target>)> {
    let case = &lc.case;
    let find = |surface: &Surface| {
        match &case.domain {
            // The box closes sheets whose open edges lie on its planes.
            Some(d) => regions::find_regions_in_box(surface, d.min.into(), d.max.into()),
            None => regions::find_regions(surface),
        }
        .with_context(|| "finding the regions the surface bounds")
    };
    let mut set = find(surface)?;
    let mut targets = select_regions(lc, surface, &set)?;
    if case
        .geometry
        .iter()
        .all(|g| g.orient == crate::config::Orient::Auto)
    {
        let flipped = crate::surface::orient::face_sheets_to_meshed(surface, &set, |r| {
            targets.iter().any(|t| t.region == r)
        });
        if flipped > 0 {
            tracing::warn!(
                "{}: turned {flipped} triangles of sheets closed by the domain box to face the meshed region beside them",
                lc.path.display()
            );
            set = find(surface)?;
            targets = select_regions(lc, surface, &set)?;
        }
    }
    clock.done(
        "regions",
        format!(
            "{} bounded regions; meshing {}",
            set.bounded().count(),
            targets
                .iter()
                .map(|t| t.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
    Ok((set, targets))
}

/// Meshes every target region and joins their cells into one soup over the
/// surface's points. Regions are independent: meshed in parallel, merged
/// in their order (so the output does not depend on which finishes first).
fn mesh_regions(
    lc: &LoadedCase,
    surface: &Surface,
    set: &RegionSet,
    targets: &[Target],
    narrow: Option<&crate::surface::remesh::narrow::Narrow>,
    clock: &mut StageClock,
) -> anyhow::Result<(CellSoup, patches::PatchTable, Vec<RegionSummary>)> {
    let case = &lc.case;
    let mut table = patches::PatchTable::new(lc, surface)?;
    // The stage-only modes show their faces on a patch of their own.
    let mut stop = None;
    if case.octree.only {
        stop = Some(StopAfter::Octree {
            exposed_patch: table.extra("octree_exposed"),
        });
    }
    if case.layers.only {
        stop = Some(StopAfter::Layers {
            front_patch: table.extra("layer_front"),
        });
    }
    let planes = params::DomainPlanes::of(case, &table);
    let mut meshed = vec![false; set.regions.len()];
    for t in targets {
        meshed[t.region] = true;
    }
    let job = params::RegionJob {
        lc,
        surface,
        set,
        table: &table,
        planes: &planes,
        stop,
        narrow,
        meshed: &meshed,
    };
    let meshed: Vec<anyhow::Result<region::RegionCells>> = {
        use rayon::prelude::*;
        let progress = clock.progress;
        targets
            .par_iter()
            .enumerate()
            .map(|(zone, t)| {
                region::mesh_region(&job, t, zone as u32, progress)
                    .with_context(|| format!("meshing region `{}`", t.name))
            })
            .collect()
    };
    let mut soup = CellSoup::new();
    soup.points = surface.points.clone();
    let n_surface = surface.points.len() as u32;
    let mut summaries = Vec::new();
    for rc in meshed {
        let rc = rc?;
        clock.absorb(&rc.summary.stages);
        let off = soup.points.len() as u32 - n_surface;
        soup.points
            .extend_from_slice(&rc.cells.points[n_surface as usize..]);
        soup.append_sharing_points(&rc.cells, |v| if v < n_surface { v } else { v + off }, 0);
        summaries.push(rc.summary);
    }
    Ok((soup, table, summaries))
}

/// The regions' cells joined into one `PolyMesh`: interfaces between
/// regions and baffles labelled, unused points dropped, hanging points
/// zipped, faces matched.
fn assemble(
    lc: &LoadedCase,
    surface: &Surface,
    set: &RegionSet,
    targets: &[Target],
    table: &patches::PatchTable,
    mut soup: CellSoup,
    clock: &mut StageClock,
) -> anyhow::Result<PolyMesh> {
    let mut zones = join_interfaces(surface, set, targets, &mut soup);
    for b in baffles::label_baffles(lc, surface, set, targets, table, &mut soup, &mut zones)? {
        tracing::info!(
            "baffle {}: {} triangles, {}",
            b.patch,
            b.triangles,
            if b.split {
                "master/slave patches"
            } else {
                "face zone"
            }
        );
    }
    let (fz_names, face_zone) = zones;
    drop_unused_points(&mut soup);
    let zipped = zip::zip_soup(&mut soup);
    let zone_names: Vec<String> = targets.iter().map(|t| t.name.clone()).collect();
    let build_opts = builder::BuildOptions {
        face_zones: (!fz_names.is_empty()).then_some(builder::FaceZoneInput {
            names: &fz_names,
            face_zone: &face_zone,
        }),
        renumber: true,
        // Only master/slave baffles put two patch faces in one place;
        // elsewhere such a pair is a bug the builder should report.
        baffle_pairs: table.slave.iter().any(Option::is_some),
    };
    let mesh = builder::build_polymesh_with(&soup, &table.specs, &zone_names, &build_opts)
        .with_context(|| "assembling the polyhedral mesh")?;
    clock.done(
        "assembly",
        format!(
            "{} cells, {} faces, {} points ({} hanging points zipped)",
            mesh.n_cells,
            mesh.n_faces(),
            mesh.points.len(),
            zipped
        ),
    );
    Ok(mesh)
}

/// checkMesh's checks of the mesh; a failed hard check is a warning (the
/// mesh is still written, for the user to look at).
fn check_quality(mesh: &PolyMesh, clock: &mut StageClock) -> QualityReport {
    let quality = QualityReport::new(mesh);
    let failed = quality.failed_hard_checks();
    clock.done(
        "quality",
        if failed.is_empty() {
            "all checks passed".into()
        } else {
            failed.join("; ")
        },
    );
    if !failed.is_empty() {
        tracing::warn!(
            "the mesh fails {} checkMesh checks: {}",
            failed.len(),
            failed.join("; ")
        );
    }
    quality
}

/// `report.png`: the mesh cut by the plane through the middle of the walls
/// (z = centre of the wall bounding box), framed on the bodies.
fn write_picture(mesh: &PolyMesh, path: &std::path::Path) -> anyhow::Result<()> {
    use crate::report::{slice, Axis, Plane};
    let mut lo = crate::geom::DVec3::splat(f64::MAX);
    let mut hi = crate::geom::DVec3::splat(f64::MIN);
    for p in mesh
        .patches
        .iter()
        .filter(|p| matches!(p.kind, crate::mesh::PatchKind::Wall))
    {
        for f in p.start..p.start + p.size {
            for &v in mesh.face(f) {
                lo = lo.min(mesh.points[v as usize]);
                hi = hi.max(mesh.points[v as usize]);
            }
        }
    }
    if lo.x > hi.x {
        lo = crate::geom::Aabb::from_points(mesh.points.iter()).min;
        hi = crate::geom::Aabb::from_points(mesh.points.iter()).max;
    }
    let plane = Plane {
        axis: Axis::Z,
        value: 0.5 * (lo.z + hi.z),
    };
    let window = slice::wall_window(mesh, plane, 0.6);
    slice::render_slice(mesh, plane, window, 1600, path)?;
    Ok(())
}

/// Without a domain box to close it, an open surface bounds nothing: say
/// where it is open.
fn check_closed(lc: &LoadedCase, surface: &Surface) -> anyhow::Result<()> {
    if lc.case.domain.is_some() || surface.triangles.is_empty() {
        return Ok(());
    }
    let topo = crate::surface::topology::Topology::build(surface);
    if let Some(&e) = topo.open_edges.first() {
        let [a, b] = topo.edge_points(surface, e);
        bail!(
            "{}: the surface is open ({} open edges, e.g. from ({:.4}, {:.4}, {:.4}) to ({:.4}, {:.4}, {:.4})) and there is no [domain] box to close it; close the surface (see `hexdom info`) or add a [domain]",
            lc.path.display(),
            topo.open_edges.len(),
            a.x,
            a.y,
            a.z,
            b.x,
            b.y,
            b.z
        );
    }
    Ok(())
}

/// The regions to mesh: those named in the case (by a point), or every
/// bounded one; with a domain box the outside is bounded by the box.
fn select_regions(
    lc: &LoadedCase,
    surface: &Surface,
    set: &RegionSet,
) -> anyhow::Result<Vec<Target>> {
    let case = &lc.case;
    let has_domain = case.domain.is_some();
    let mut out = Vec::new();
    if !case.regions.is_empty() {
        let locator = regions::RegionLocator::new(set, surface);
        for (i, r) in case.regions.iter().enumerate() {
            let p = crate::geom::DVec3::from_array(r.point);
            if let Some(d) = &case.domain {
                let b = crate::geom::Aabb::new(d.min.into(), d.max.into());
                if !b.contains(p) {
                    bail!(
                        "{}: regions[{i}].point {:?} is outside the domain box",
                        lc.path.display(),
                        r.point
                    );
                }
            }
            let Some(k) = locator.locate(surface, p)? else {
                bail!(
                    "{}: regions[{i}].point {:?} lies on the surface; move it inside region `{}`",
                    lc.path.display(),
                    r.point,
                    r.name
                );
            };
            if k == set.outside() && !has_domain {
                bail!(
                    "{}: regions[{i}].point {:?} is outside every closed surface, and there is no [domain] box to bound it",
                    lc.path.display(),
                    r.point
                );
            }
            if let Some(j) = out.iter().position(|t: &Target| t.region == k) {
                bail!(
                    "{}: regions[{i}] (`{}`) is the same region as `{}`",
                    lc.path.display(),
                    r.name,
                    out[j].name
                );
            }
            if r.mesh {
                out.push(Target {
                    name: r.name.clone(),
                    region: k,
                    seed: p,
                });
            }
        }
    } else {
        for k in set.bounded() {
            let seed = set.regions[k]
                .interior_point
                .context("a bounded region without an interior point")?;
            out.push(Target {
                name: format!("region{}", out.len()),
                region: k,
                seed,
            });
        }
        if has_domain {
            bail!(
                "{}: with a [domain] box, name the fluid region with [[regions]] name and point (a point in the box, outside the bodies)",
                lc.path.display()
            );
        }
    }
    if out.is_empty() {
        bail!("{}: nothing to mesh: no region selected", lc.path.display());
    }
    Ok(out)
}

/// Surface triangles with a meshed region on both sides are interfaces:
/// both regions' cells carry them as wall faces, which become internal
/// faces here, in a face zone per pair of regions (`<a>_<b>`). Returns the
/// face-zone names and the zone of every soup face.
fn join_interfaces(
    surface: &Surface,
    set: &RegionSet,
    targets: &[Target],
    soup: &mut CellSoup,
) -> (Vec<String>, Vec<u32>) {
    use rustc_hash::FxHashMap;
    let target_of = |r: usize| targets.iter().position(|t| t.region == r);
    let mut names: Vec<String> = Vec::new();
    let mut key_zone: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for (t, tri) in surface.triangles.iter().enumerate() {
        let a = target_of(set.region_of(t as u32, regions::Side::Front));
        let b = target_of(set.region_of(t as u32, regions::Side::Back));
        if let (Some(a), Some(b)) = (a, b) {
            if a == b {
                continue;
            }
            let (lo, hi) = (a.min(b), a.max(b));
            let name = format!("{}_{}", targets[lo].name, targets[hi].name);
            let z = match names.iter().position(|n| *n == name) {
                Some(z) => z,
                None => {
                    names.push(name);
                    names.len() - 1
                }
            } as u32;
            key_zone.insert(tri_key(tri), z);
        }
    }
    let mut face_zone = vec![builder::NO_ZONE; soup.n_faces()];
    if key_zone.is_empty() {
        return (names, face_zone);
    }
    let n_surface_patches = surface.patch_names.len() as u32;
    for (f, zone) in face_zone.iter_mut().enumerate() {
        if soup.face_patch[f] >= n_surface_patches
            || soup.face_start[f + 1] - soup.face_start[f] != 3
        {
            continue;
        }
        if let Some(&z) = key_zone.get(&tri_key(soup.face(f))) {
            soup.face_patch[f] = crate::mesh::NO_PATCH;
            *zone = z;
        }
    }
    (names, face_zone)
}

/// The sorted ids of a triangle's vertices (the first three of `v`): its
/// key in the maps that match triangles by vertex set.
pub(crate) fn tri_key(v: &[u32]) -> [u32; 3] {
    let mut k = [v[0], v[1], v[2]];
    k.sort_unstable();
    k
}

/// Removes points no face uses (surface points of unmeshed regions) and
/// renumbers the rest in order.
fn drop_unused_points(soup: &mut CellSoup) {
    let mut used = vec![u32::MAX; soup.points.len()];
    for &v in &soup.face_verts {
        used[v as usize] = 0;
    }
    let mut next = 0u32;
    let mut points = Vec::with_capacity(soup.points.len());
    for (i, u) in used.iter_mut().enumerate() {
        if *u == 0 {
            *u = next;
            next += 1;
            points.push(soup.points[i]);
        }
    }
    {
        use rayon::prelude::*;
        soup.face_verts
            .par_iter_mut()
            .for_each(|v| *v = used[*v as usize]);
    }
    soup.points = points;
}

/// Writes the formats the case asks for into the staging folder; returns
/// each writer's time and bytes (the VTU's with its cell arrays built).
fn write_outputs(
    lc: &LoadedCase,
    staging: &case_dir::Staging,
    mesh: &PolyMesh,
    quality: &QualityReport,
) -> anyhow::Result<Vec<StagePart>> {
    let out = &lc.case.output;
    let root = staging.root();
    let opts = openfoam::WriteOptions {
        format: if out.binary {
            openfoam::Format::Binary
        } else {
            openfoam::Format::Ascii
        },
        overwrite: true,
        solid_regions: lc
            .case
            .regions
            .iter()
            .filter(|r| r.solid)
            .map(|r| r.name.clone())
            .collect(),
    };
    // The polyMesh writer runs on its own thread beside the VTU's (which
    // uses the thread pool): it mostly waits on its files' fsyncs. Each
    // writer's files are its own, so the bytes do not depend on the overlap.
    let write_foam = || -> anyhow::Result<Option<StagePart>> {
        if !out.formats.contains(&Format::Openfoam) {
            return Ok(None);
        }
        let fig = match out.layout {
            Layout::Single => openfoam::stage_case(root, staging.target(), mesh, &opts)?,
            Layout::Regions => {
                let parts = crate::mesh::split::split_regions(mesh)?;
                openfoam::stage_case_regions(root, staging.target(), &parts, &opts)?
            }
        };
        let name = if out.binary {
            "polyMesh binary"
        } else {
            "polyMesh ascii"
        };
        Ok(Some(StagePart::new(name, fig.seconds, fig.bytes, "bytes")))
    };
    let write_vtu = || -> anyhow::Result<Option<StagePart>> {
        if !out.formats.contains(&Format::Vtu) {
            return Ok(None);
        }
        let t0 = Instant::now();
        let arrays = vtu::standard_cell_arrays(mesh, quality);
        // Raw appended data: a third smaller than base64 and not encoded.
        let fig = vtu::write_vtu(&root.join("mesh.vtu"), mesh, &arrays, vtu::Encoding::Raw)?;
        Ok(Some(StagePart::new(
            "vtu",
            t0.elapsed().as_secs_f64(),
            fig.bytes,
            "bytes",
        )))
    };
    let (foam, vtu) = std::thread::scope(|s| {
        let foam = s.spawn(write_foam);
        let vtu = write_vtu();
        let foam = foam.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
        (foam, vtu)
    });
    let parts = [foam?, vtu?].into_iter().flatten().collect();
    Ok(parts)
}
