//! `RunReport`: the figures a CFD user needs to trust a mesh — cells by
//! shape (by count and by volume, per region), layer coverage per patch,
//! checkMesh's quality figures and verdict, time per stage, peak memory and
//! an all-tetrahedral cell-count estimate — serializable as `report.json`
//! for scripts and printed by `Display` as a table read in ten seconds.

use super::ReportError;
use crate::layers::LayerReport;
use crate::mesh::quality::{CellShape, QualityFigures, QualityReport, ShapeClass};
use crate::mesh::PolyMesh;
use crate::summary::RegionSummary;
use crate::summary::{StageTime, Summary};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// One shape's share of a region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeShare {
    /// checkMesh's name of the shape (see [`CellShape::name`]).
    pub shape: String,
    pub count: usize,
    pub volume: f64,
    /// Percent of the region's cells and of its volume.
    pub pct_count: f64,
    pub pct_volume: f64,
}

/// Cells of one region (cell zone) by shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionShapes {
    pub name: String,
    pub n_cells: usize,
    pub volume: f64,
    /// One entry per shape of [`CellShape::ALL`], in that order.
    pub shapes: Vec<ShapeShare>,
}

impl RegionShapes {
    fn new(name: String, counts: [usize; 7], volumes: [f64; 7]) -> RegionShapes {
        let n: usize = counts.iter().sum();
        let v: f64 = volumes.iter().sum();
        let pct = |x: f64, of: f64| if of > 0.0 { 100.0 * x / of } else { 0.0 };
        RegionShapes {
            name,
            n_cells: n,
            volume: v,
            shapes: (0..7)
                .map(|i| ShapeShare {
                    shape: CellShape::ALL[i].name().to_string(),
                    count: counts[i],
                    volume: volumes[i],
                    pct_count: pct(counts[i] as f64, n as f64),
                    pct_volume: pct(volumes[i], v),
                })
                .collect(),
        }
    }

    /// Count of the shape named `shape` (checkMesh's name), 0 if absent.
    pub fn count(&self, shape: &str) -> usize {
        self.shapes
            .iter()
            .find(|s| s.shape == shape)
            .map_or(0, |s| s.count)
    }
}

/// checkMesh's figures and verdict: the checks as [`QualityReport`]
/// holds them, and whether any hard check failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QualityVerdict {
    #[serde(flatten)]
    pub figures: QualityFigures,
    /// True when no hard check fails (checkMesh's "Mesh OK.").
    pub mesh_ok: bool,
    pub failed_checks: Vec<String>,
}

impl From<&QualityReport> for QualityVerdict {
    fn from(q: &QualityReport) -> QualityVerdict {
        let failed = q.failed_hard_checks();
        QualityVerdict {
            figures: q.figures.clone(),
            mesh_ok: failed.is_empty(),
            failed_checks: failed,
        }
    }
}

/// How many cells an all-tetrahedral mesh at the same local sizes would
/// have — an estimate, see [`tet_estimate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TetEstimate {
    pub cells: u64,
    /// `cells` over this mesh's cell count.
    pub ratio: f64,
    pub method: String,
}

/// Everything `report.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    pub case_dir: Option<String>,
    pub n_points: usize,
    pub n_faces: usize,
    pub n_internal_faces: usize,
    pub n_cells: usize,
    pub n_patches: usize,
    /// Per cell zone (one per region); one entry named `mesh` without zones.
    pub regions: Vec<RegionShapes>,
    /// The whole mesh.
    pub all: RegionShapes,
    pub layers: Vec<LayerReport>,
    pub quality: QualityVerdict,
    pub stages: Vec<StageTime>,
    pub total_seconds: f64,
    /// The process's peak resident memory (VmHWM) when the report was made.
    pub peak_memory_bytes: Option<u64>,
    pub all_tet_estimate: TetEstimate,
    /// Restarts and star fills the tetrahedral mesher needed, per region.
    pub tet_fallbacks: Vec<(String, usize)>,
    /// Per region: the fill's fallbacks and quality-pass work by name.
    #[serde(default)]
    pub tet_counts: Vec<(String, Vec<(String, usize)>)>,
    /// The warnings of [`super::warnings`], as printed after the table.
    pub warnings: Vec<String>,
    /// The surface remesher's figures (angles, edge spread, Hausdorff
    /// distances), when patches were remeshed.
    #[serde(default)]
    pub remesh: Option<crate::surface::remesh::RemeshReport>,
    /// What the input holds that the user should fix (patches far coarser
    /// than their size), as warning lines.
    #[serde(default)]
    pub input_warnings: Vec<String>,
}

/// Bytes as whole megabytes (MiB), for the table.
fn megabytes(b: u64) -> String {
    format!("{:.0} MB", b as f64 / (1024.0 * 1024.0))
}

/// Volume of a regular tetrahedron of edge `s`.
fn regular_tet_volume(s: f64) -> f64 {
    s * s * s / (6.0 * std::f64::consts::SQRT_2)
}

/// The all-tetrahedral estimate: per cell, its volume over the volume of a
/// regular tetrahedron of the local size — the cube root of the volume for
/// a hexahedron, the mean edge length for any other cell — but never fewer
/// than the tetrahedra the cell itself splits into (hex 5, prism or wedge
/// 3, pyramid 2, other 1), as a tet mesh resolving the same layer heights
/// needs at least those; summed and rounded.
pub fn tet_estimate(mesh: &PolyMesh, shapes: &[CellShape], volumes: &[f64]) -> TetEstimate {
    let (off, faces) = mesh.cell_faces();
    let total: f64 = (0..mesh.n_cells)
        .into_par_iter()
        .map(|c| {
            let v = volumes[c].max(0.0);
            let s = if shapes[c] == CellShape::Hex {
                v.cbrt()
            } else {
                let (mut sum, mut n) = (0.0, 0usize);
                for &f in &faces[off[c] as usize..off[c + 1] as usize] {
                    let vs = mesh.face(f as usize);
                    for i in 0..vs.len() {
                        let a = mesh.points[vs[i] as usize];
                        let b = mesh.points[vs[(i + 1) % vs.len()] as usize];
                        sum += (b - a).length();
                        n += 1;
                    }
                }
                sum / n.max(1) as f64
            };
            let min_tets = match shapes[c] {
                CellShape::Hex => 5.0,
                CellShape::Prism | CellShape::Wedge => 3.0,
                CellShape::Pyramid | CellShape::TetWedge => 2.0,
                _ => 1.0,
            };
            let est = if s > 0.0 {
                v / regular_tet_volume(s)
            } else {
                0.0
            };
            est.max(min_tets)
        })
        .sum();
    let cells = total.round() as u64;
    TetEstimate {
        cells,
        ratio: if mesh.n_cells > 0 {
            cells as f64 / mesh.n_cells as f64
        } else {
            0.0
        },
        method: "estimate: cell volume / regular-tet volume at the local size (cube root of hex volume, else mean edge length), at least the cell's own tet split".into(),
    }
}

/// Narrow features whose layers thinned, listed in the table (all are in
/// report.json, under `remesh.narrow_features`).
const MAX_NARROW_LAYERS: usize = 4;

/// The lines saying how much the layers thinned on the remesher's narrow
/// features (the decision: they may, and the report says so).
fn narrow_layers(
    f: &mut fmt::Formatter<'_>,
    remesh: Option<&crate::surface::remesh::RemeshReport>,
) -> fmt::Result {
    let Some(r) = remesh else { return Ok(()) };
    let thinned: Vec<_> = r
        .narrow_features
        .iter()
        .filter(|n| n.layer_faces_thinned > 0)
        .collect();
    if thinned.is_empty() {
        return Ok(());
    }
    writeln!(
        f,
        "  layers thinned on {} of {} narrow features (achieved/requested thickness):",
        thinned.len(),
        r.narrow_features.len()
    )?;
    for n in thinned.iter().take(MAX_NARROW_LAYERS) {
        writeln!(
            f,
            "    {} at ({:.4}, {:.4}, {:.4}), {} to {} wide: {} of {} faces thinned, min {:.2} mean {:.2}",
            n.kind,
            n.at[0],
            n.at[1],
            n.at[2],
            num(n.width_min),
            num(n.width_max),
            n.layer_faces_thinned,
            n.layer_faces,
            n.layer_ratio_min,
            n.layer_ratio_mean
        )?;
    }
    more_in_json(f, "    ", "", thinned.len(), MAX_NARROW_LAYERS)
}

/// The line saying how many of `total` rows past the `shown` the table
/// lists are only in report.json (`what`: " regions", " patches" or "");
/// nothing when all were shown.
fn more_in_json(
    f: &mut fmt::Formatter<'_>,
    indent: &str,
    what: &str,
    total: usize,
    shown: usize,
) -> fmt::Result {
    if total > shown {
        writeln!(f, "{indent}... {} more{what} in report.json", total - shown)?;
    }
    Ok(())
}

impl RunReport {
    /// The figures of `mesh` and its `quality` report (computed from the
    /// same mesh): shapes per region by count and volume, the all-tet
    /// estimate, peak memory so far. Stages and layers start empty; add
    /// them with [`RunReport::with_stages`] and [`RunReport::with_regions`].
    pub fn from_mesh(mesh: &PolyMesh, quality: &QualityReport) -> RunReport {
        let shapes = &quality.cell_shapes;
        let volumes = &quality.metrics.cell_volumes;
        let tally = |cells: &mut dyn Iterator<Item = usize>| {
            let mut n = [0usize; 7];
            let mut v = [0.0f64; 7];
            for c in cells {
                let k = shapes[c].code();
                n[k] += 1;
                v[k] += volumes[c];
            }
            (n, v)
        };
        let (n, v) = tally(&mut (0..mesh.n_cells));
        let all = RegionShapes::new("all".into(), n, v);
        let regions = if mesh.cell_zones.is_empty() {
            vec![RegionShapes::new("mesh".into(), n, v)]
        } else {
            mesh.cell_zones
                .iter()
                .map(|z| {
                    let (n, v) = tally(&mut z.cells.iter().map(|&c| c as usize));
                    RegionShapes::new(z.name.clone(), n, v)
                })
                .collect()
        };
        RunReport {
            case_dir: None,
            n_points: mesh.points.len(),
            n_faces: mesh.n_faces(),
            n_internal_faces: mesh.n_internal_faces(),
            n_cells: mesh.n_cells,
            n_patches: mesh.patches.len(),
            regions,
            all,
            layers: vec![],
            quality: QualityVerdict::from(quality),
            stages: vec![],
            total_seconds: 0.0,
            peak_memory_bytes: crate::summary::memory::run_peak([]),
            all_tet_estimate: tet_estimate(mesh, shapes, volumes),
            tet_fallbacks: vec![],
            tet_counts: vec![],
            warnings: vec![],
            remesh: None,
            input_warnings: vec![],
        }
    }

    /// Adds the stage times; the total is their sum.
    pub fn with_stages(mut self, stages: &[StageTime]) -> RunReport {
        self.stages = stages.to_vec();
        self.total_seconds = self.stages.iter().map(|s| s.seconds).sum();
        self.peak_memory_bytes = crate::summary::memory::run_peak(
            self.stages
                .iter()
                .map(|s| s.peak_bytes)
                .chain([self.peak_memory_bytes]),
        );
        self
    }

    /// Adds each region's layer reports and tetrahedral fallbacks.
    pub fn with_regions(mut self, regions: &[RegionSummary]) -> RunReport {
        for r in regions {
            for l in &r.layer_reports {
                self.layers.push(LayerReport {
                    region: r.name.clone(),
                    ..l.clone()
                });
            }
            self.tet_fallbacks.push((r.name.clone(), r.tet_fallbacks));
            self.tet_counts.push((r.name.clone(), r.tet_counts.clone()));
        }
        self
    }

    /// The whole report of a pipeline run.
    pub fn from_summary(s: &Summary) -> RunReport {
        let mut r = RunReport::from_mesh(&s.mesh, &s.quality)
            .with_stages(&s.stages)
            .with_regions(&s.regions);
        r.case_dir = Some(s.case_dir.display().to_string());
        r.remesh = s.remesh.clone();
        r.input_warnings = s.input_warnings.clone();
        r
    }

    /// Writes the report as pretty-printed JSON.
    pub fn write_json(&self, path: &Path) -> Result<(), ReportError> {
        let err = |msg: String| ReportError::Write {
            path: path.to_path_buf(),
            msg,
        };
        let text = serde_json::to_string_pretty(self).map_err(|e| err(e.to_string()))?;
        std::fs::write(path, text + "\n").map_err(|e| err(e.to_string()))
    }
}

/// Most regions and patches the table lists one by one (the rest are in
/// report.json).
const MAX_REGIONS: usize = 4;
const MAX_PATCHES: usize = 8;

/// A number as checkMesh prints it (6 significant digits).
fn num(x: f64) -> String {
    crate::mesh::quality::g(x)
}

fn count_short(n: u64) -> String {
    if n >= 10_000_000 {
        format!("{:.1} M", n as f64 / 1e6)
    } else {
        n.to_string()
    }
}

/// The table's five shape columns, one per [`ShapeClass`]: count, percent
/// of the cells and of the volume.
fn columns(r: &RegionShapes) -> [(usize, f64, f64); 5] {
    let mut out = [(0usize, 0.0, 0.0); 5];
    for s in &r.shapes {
        let Some(&shape) = CellShape::ALL.iter().find(|c| c.name() == s.shape) else {
            continue;
        };
        let col = &mut out[ShapeClass::of(shape).slot()];
        col.0 += s.count;
        col.1 += s.pct_count;
        col.2 += s.pct_volume;
    }
    out
}

impl fmt::Display for RunReport {
    /// The ten-second table (under 40 lines whatever the case).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let q = &self.quality;
        writeln!(
            f,
            "mesh: {} cells, {} faces, {} points, {} patches, volume {}",
            self.n_cells,
            self.n_faces,
            self.n_points,
            self.n_patches,
            num(q.figures.total_volume)
        )?;
        if let Some(r) = &self.remesh {
            writeln!(
                f,
                "remeshed: {} -> {} triangles, min angle {:.1} deg, {:.1}% edges in [0.7, 1.4] x size, Hausdorff {}",
                r.triangles_in,
                r.triangles_out,
                r.min_angle_deg,
                100.0 * r.edges_within_target,
                num(r.hausdorff_out_to_in.max(r.hausdorff_in_to_out))
            )?;
            if r.triangles_under_25 > 0 {
                let on = r.triangles_under_25 - r.triangles_under_25_off_narrow;
                let mut line = format!(
                    "  {} triangles under 25 deg: {on} on {} features narrower than the size",
                    r.triangles_under_25,
                    r.narrow_features.len()
                );
                if let Some(n) = r.narrow_features.first() {
                    line += &format!(
                        " (most on a {} at ({:.4}, {:.4}, {:.4}), {} to {} wide)",
                        n.kind,
                        n.at[0],
                        n.at[1],
                        n.at[2],
                        num(n.width_min),
                        num(n.width_max)
                    );
                }
                if r.triangles_under_25_off_narrow > 0 {
                    line += &format!(", {} elsewhere", r.triangles_under_25_off_narrow);
                }
                writeln!(f, "{line}")?;
            }
        }
        writeln!(
            f,
            "{:<22}{:>11}{:>11}{:>11}{:>11}{:>11}",
            "cells by shape", "hex", "prism", "tet", "pyramid", "polyhedra"
        )?;
        let mut shown: Vec<&RegionShapes> = self.regions.iter().take(MAX_REGIONS).collect();
        if self.regions.len() > 1 {
            shown.push(&self.all);
        }
        for r in shown {
            let cols = columns(r);
            let name: String = r.name.chars().take(12).collect();
            write!(f, "  {:<12}{:>8}", name, "count")?;
            for c in &cols {
                write!(f, "{:>11}", c.0)?;
            }
            writeln!(f)?;
            write!(f, "  {:<12}{:>8}", "", "% count")?;
            for c in &cols {
                write!(f, "{:>10.1}%", c.1)?;
            }
            writeln!(f)?;
            write!(f, "  {:<12}{:>8}", "", "% volume")?;
            for c in &cols {
                write!(f, "{:>10.1}%", c.2)?;
            }
            writeln!(f)?;
        }
        more_in_json(f, "  ", " regions", self.regions.len(), MAX_REGIONS)?;
        if !self.layers.is_empty() {
            writeln!(
                f,
                "{:<26}{:>18}  {:>20}  {:>30}",
                "layers by patch",
                "faces extruded",
                "layers mean/min/req",
                "thickness mean/min/req"
            )?;
            // Patches whose layers were cut back first, so they are never
            // among those left to report.json.
            let mut order: Vec<&LayerReport> = self.layers.iter().collect();
            order.sort_by_key(|l| {
                !(l.faces_short_of_layers > 0 || l.faces_extruded < l.faces_requested)
            });
            let many_regions = self.tet_fallbacks.len() > 1;
            for l in order.into_iter().take(MAX_PATCHES) {
                let mut name = if many_regions && !l.region.is_empty() {
                    format!("{}/{}", l.region, l.name)
                } else {
                    l.name.clone()
                };
                if name.chars().count() > 24 {
                    name = name.chars().take(23).collect::<String>() + "~";
                }
                writeln!(
                    f,
                    "  {:<24}{:>18}  {:>20}  {:>30}",
                    name,
                    format!("{:.1}% of {}", l.pct_extruded(), l.faces_requested),
                    format!(
                        "{:.2}/{}/{}",
                        l.layers_mean, l.layers_min, l.layers_requested
                    ),
                    format!(
                        "{}/{}/{}",
                        num(l.thickness_mean),
                        num(l.thickness_min),
                        num(l.thickness_requested)
                    ),
                )?;
            }
            more_in_json(f, "  ", " patches", self.layers.len(), MAX_PATCHES)?;
            narrow_layers(f, self.remesh.as_ref())?;
        }
        let deg = |x: Option<f64>| x.map_or("-".to_string(), num);
        writeln!(
            f,
            "quality: max non-ortho {} deg (avg {}), max skewness {}, min volume {}, max aspect {}",
            deg(q.figures.max_non_ortho),
            deg(q.figures.avg_non_ortho),
            num(q.figures.max_skewness),
            num(q.figures.min_volume),
            num(q.figures.max_aspect_ratio)
        )?;
        writeln!(
            f,
            "  over checkMesh limits: {} faces non-ortho > {}, {} faces skewness > {}, {} cells aspect > {}, {} cells volume <= 0",
            q.figures.n_severe_non_ortho,
            num(q.figures.thresholds.non_ortho_deg),
            q.figures.n_high_skew,
            num(q.figures.thresholds.skewness),
            q.figures.n_high_aspect,
            num(q.figures.thresholds.aspect_ratio),
            q.figures.n_zero_volume
        )?;
        writeln!(
            f,
            "  {}",
            if q.mesh_ok {
                "Mesh OK (checkMesh's hard checks all pass)".to_string()
            } else {
                format!("FAILS {} checkMesh checks", q.failed_checks.len())
            }
        )?;
        // Stage times summed over regions and peaks maxed, in first-seen order.
        let mut by_stage: Vec<(&str, f64, Option<u64>)> = Vec::new();
        for s in &self.stages {
            match by_stage.iter_mut().find(|(n, _, _)| *n == s.stage) {
                Some(e) => {
                    e.1 += s.seconds;
                    e.2 = e.2.max(s.peak_bytes);
                }
                None => by_stage.push((&s.stage, s.seconds, s.peak_bytes)),
            }
        }
        let mut line = String::from("time:");
        for (name, secs, _) in &by_stage {
            let item = format!(" {name} {secs:.2} s,");
            if line.len() + item.len() > 100 {
                writeln!(f, "{line}")?;
                line = String::from("     ");
            }
            line.push_str(&item);
        }
        writeln!(f, "{line} total {:.2} s", self.total_seconds)?;
        if let Some(peak) = self.peak_memory_bytes {
            let mut line = format!(
                "memory: peak {} ({:.2} KB per cell); by stage:",
                megabytes(peak),
                peak as f64 / 1024.0 / self.n_cells.max(1) as f64
            );
            for (name, _, p) in &by_stage {
                if let Some(p) = p {
                    let item = format!(" {name} {},", megabytes(*p));
                    if line.len() + item.len() > 100 {
                        writeln!(f, "{line}")?;
                        line = String::from("       ");
                    }
                    line.push_str(&item);
                }
            }
            writeln!(f, "{}", line.trim_end_matches(','))?;
        } else {
            writeln!(f, "memory: unknown (no /proc on this system)")?;
        }
        let t = &self.all_tet_estimate;
        writeln!(
            f,
            "all-tet comparison (an estimate): about {} tetrahedra at the same sizes, {:.1}x this mesh's cells",
            count_short(t.cells),
            t.ratio
        )
    }
}
