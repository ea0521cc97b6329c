//! What a run produced, as plain data: the stage times, each region's
//! figures, the mesh and its quality report. The pipeline fills it and the
//! report reads it, so neither depends on the other.

pub mod memory;

use crate::layers::LayerReport;
use crate::mesh::{quality::QualityReport, PolyMesh};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One stage's figures for the report, as `report.json` holds them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTime {
    pub stage: String,
    pub seconds: f64,
    pub what: String,
    /// Peak resident memory while the stage ran (bytes), where known.
    #[serde(rename = "peak_memory_bytes")]
    pub peak_bytes: Option<u64>,
    /// The stage's timed parts and the work each did, where it times
    /// them (the octree's refine, balance, classify...; each writer), so
    /// that rates (`count / seconds`) can be read from the report; empty
    /// for a stage that does not time its parts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<StagePart>,
}

/// A timed part of a stage: its time and how much it did, counted in
/// `unit` (`leaves`, `faces`, `bytes`...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StagePart {
    pub part: String,
    pub seconds: f64,
    pub count: u64,
    pub unit: String,
}

impl StagePart {
    pub fn new(part: &str, seconds: f64, count: u64, unit: &str) -> StagePart {
        StagePart {
            part: part.into(),
            seconds,
            count,
            unit: unit.into(),
        }
    }
}

impl StageTime {
    /// A stage that just ended: its figures and the memory it peaked at
    /// (which also starts the next stage's measurement).
    pub fn ended(stage: &str, seconds: f64, what: String) -> StageTime {
        StageTime {
            stage: stage.into(),
            seconds,
            what,
            peak_bytes: memory::stage_peak(),
            parts: vec![],
        }
    }
}

/// What a run produced.
#[derive(Debug)]
pub struct Summary {
    pub case_dir: PathBuf,
    pub mesh: PolyMesh,
    pub quality: QualityReport,
    pub stages: Vec<StageTime>,
    /// Per region: name, and lines about what each stage did there.
    pub regions: Vec<RegionSummary>,
    /// The report printed at the end.
    pub report: String,
    /// The surface remesher's figures, when patches were remeshed.
    pub remesh: Option<crate::surface::remesh::RemeshReport>,
    /// Warnings about the input (`pipeline::surface_input`), for the
    /// report's warnings.
    pub input_warnings: Vec<String>,
}

/// What happened in one region, for the report.
#[derive(Debug, Clone, Default)]
pub struct RegionSummary {
    pub name: String,
    /// Short lines for the end-of-run report.
    pub lines: Vec<String>,
    pub stages: Vec<StageTime>,
    pub layer_reports: Vec<LayerReport>,
    /// Restarts, star, pocket, relaxed and sealed fills, added up.
    pub tet_fallbacks: usize,
    /// The fill's fallbacks and quality-pass work by name
    /// (`tetra::TetStats::counts`).
    pub tet_counts: Vec<(String, usize)>,
    /// The layers on the remesher's narrow features, by feature (only the
    /// `layer_*` figures are set), when the surface was remeshed.
    pub narrow_layers: Vec<crate::surface::remesh::narrow::NarrowFeature>,
}
