//! The warnings that matter, printed after the table and never buried:
//! layers cut back or dropped (which patch, how many faces, why), cells and
//! faces over checkMesh's limits, and fallbacks the tetrahedral mesher
//! needed.

use super::json::RunReport;
use crate::layers::LayerReport;
use crate::mesh::quality::g;

impl RunReport {
    /// The report with its warnings filled in (the constructors leave them
    /// empty: they are worked out from the finished figures).
    pub fn with_warnings(mut self) -> RunReport {
        self.warnings = warnings(&self);
        self
    }
}

/// One line per warning, most serious first (failed checks, then limits,
/// then the input's, then layers, then tetrahedral fallbacks); empty when
/// there is nothing to worry about.
pub fn warnings(r: &RunReport) -> Vec<String> {
    let q = &r.quality;
    let mut out = Vec::new();
    for c in &q.failed_checks {
        out.push(format!("warning: checkMesh fails: {c}"));
    }
    let (f, lim) = (&q.figures, &q.figures.thresholds);
    let skew_failed = q.failed_checks.iter().any(|c| c.contains("skewness"));
    // (faces over the limit, what they have, the limit, the worst value);
    // the skewness only when its hard check has not already said so.
    let over_limits = [
        (
            f.n_severe_non_ortho,
            "non-orthogonality over",
            format!("{} deg", g(lim.non_ortho_deg)),
            format!("max {} deg", f.max_non_ortho.map_or("-".into(), g)),
        ),
        (
            if skew_failed { 0 } else { f.n_high_skew },
            "skewness over",
            g(lim.skewness),
            format!("max {}", g(f.max_skewness)),
        ),
        (
            f.n_small_weights,
            "an interpolation weight under",
            g(lim.min_face_weight),
            format!("min {}", g(f.min_face_weight)),
        ),
        (
            f.n_small_vol_ratio,
            "a neighbour volume ratio under",
            g(lim.min_vol_ratio),
            format!("min {}", g(f.min_vol_ratio)),
        ),
    ];
    for (n, what, limit, worst) in over_limits {
        if n > 0 {
            out.push(format!("warning: {n} faces have {what} {limit} ({worst})"));
        }
    }
    out.extend(r.input_warnings.iter().cloned());
    for l in &r.layers {
        if let Some(w) = layer_warning(l) {
            out.push(w);
        }
    }
    for (region, n) in &r.tet_fallbacks {
        if *n > 0 {
            out.push(format!(
                "warning: region `{region}`: the tetrahedral mesher needed {n} fallbacks (restarts, star, pocket, relaxed or sealed fills) to close the cavity"
            ));
        }
    }
    out
}

/// The warning for one patch whose layers were cut back or dropped, if
/// any: how many faces, by how much, and why.
fn layer_warning(l: &LayerReport) -> Option<String> {
    let dropped = l.faces_requested - l.faces_extruded.min(l.faces_requested);
    let cut = l.cut_by_proximity
        + l.cut_by_validity
        + l.cut_by_front
        + l.cut_by_scale_limit
        + l.cut_by_narrow;
    if dropped == 0 && l.faces_short_of_layers == 0 && cut == 0 {
        return None;
    }
    let mut s = format!("warning: layers cut back on patch `{}`", l.name);
    if !l.region.is_empty() {
        s.push_str(&format!(" (region `{}`)", l.region));
    }
    s.push_str(": ");
    let mut parts = Vec::new();
    if dropped > 0 {
        parts.push(format!(
            "{dropped} of {} faces got no layer",
            l.faces_requested
        ));
    }
    if l.faces_short_of_layers > 0 {
        parts.push(format!(
            "{} of {} faces have fewer than {} layers (min {})",
            l.faces_short_of_layers, l.faces_requested, l.layers_requested, l.layers_min
        ));
    }
    let why: Vec<String> = [
        (l.cut_by_proximity, "proximity"),
        (l.cut_by_validity, "prism validity"),
        (l.cut_by_front, "front crossing"),
        (l.cut_by_scale_limit, "edge scale limit"),
        (l.cut_by_narrow, "narrow features"),
    ]
    .iter()
    .filter(|(n, _)| *n > 0)
    .map(|(n, w)| format!("{n} faces by {w}"))
    .collect();
    if !why.is_empty() {
        parts.push(format!(
            "thickness cut on {} (of {} faces)",
            why.join(", "),
            l.faces_requested
        ));
    }
    s.push_str(&parts.join("; "));
    if let Some(w) = &l.worst_cut {
        s.push_str(&format!(
            "; worst at ({}, {}, {}): {:.0}% of requested ({})",
            g(w.point[0]),
            g(w.point[1]),
            g(w.point[2]),
            100.0 * w.ratio,
            w.why
        ));
    }
    Some(s)
}
