//! checkMesh's text: the report printed as checkMesh prints it, its figures
//! formatted by `number` (as C++ streams format them).

use super::number::{g, vec_g};
use super::report::QualityReport;
use std::fmt;

impl fmt::Display for QualityReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.shapes;
        writeln!(out, "Mesh stats")?;
        writeln!(out, "    points:           {}", self.n_points)?;
        writeln!(out, "    faces:            {}", self.n_faces)?;
        writeln!(out, "    internal faces:   {}", self.n_internal_faces)?;
        writeln!(out, "    cells:            {}", self.n_cells)?;
        if self.n_cells > 0 {
            writeln!(
                out,
                "    faces per cell:   {}",
                g((self.n_faces + self.n_internal_faces) as f64 / self.n_cells as f64)
            )?;
        }
        writeln!(out, "    boundary patches: {}", self.n_patches)?;
        writeln!(out, "    face zones:       {}", self.n_face_zones)?;
        writeln!(out, "    cell zones:       {}", self.n_cell_zones)?;
        writeln!(out)?;
        writeln!(out, "Overall number of cells of each type:")?;
        writeln!(out, "    hexahedra:     {}", s.hex)?;
        writeln!(out, "    prisms:        {}", s.prism)?;
        writeln!(out, "    wedges:        {}", s.wedge)?;
        writeln!(out, "    pyramids:      {}", s.pyramid)?;
        writeln!(out, "    tet wedges:    {}", s.tet_wedge)?;
        writeln!(out, "    tetrahedra:    {}", s.tet)?;
        writeln!(out, "    polyhedra:     {}", s.polyhedron)?;
        if !self.polyhedra_by_faces.is_empty() {
            writeln!(out, "    Breakdown of polyhedra by number of faces:")?;
            writeln!(out, "        faces   number of cells")?;
            for (f, n) in &self.polyhedra_by_faces {
                writeln!(out, "{f:>13}   {n}")?;
            }
        }
        writeln!(out)?;
        writeln!(out, "Checking topology...")?;
        let ok = |b: bool| if b { "OK" } else { "FAILED" };
        writeln!(out, "    Point usage {}.", ok(self.n_unused_points == 0))?;
        writeln!(
            out,
            "    Upper triangular ordering {}.",
            ok(self.upper_triangular)
        )?;
        writeln!(
            out,
            "    Face vertices {}.",
            ok(self.n_bad_face_vertices == 0)
        )?;
        writeln!(out, "    Number of regions: {}", self.n_regions)?;
        writeln!(out)?;
        self.fmt_geometry(out)?;
        writeln!(out)?;
        let failed = self.failed_hard_checks();
        if failed.is_empty() {
            writeln!(out, "Mesh OK.")
        } else {
            writeln!(out, "Failed {} mesh checks:", failed.len())?;
            for f in failed {
                writeln!(out, "    {f}")?;
            }
            Ok(())
        }
    }
}

impl QualityReport {
    /// checkMesh's "Checking geometry..." section.
    fn fmt_geometry(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(out, "Checking geometry...")?;
        writeln!(
            out,
            "    Overall domain bounding box {} {}",
            vec_g(self.bbox.0),
            vec_g(self.bbox.1)
        )?;
        let t = &self.figures.thresholds;
        let bo_ok = self.boundary_openness.abs().max_element() <= t.closedness;
        writeln!(
            out,
            "    {}Boundary openness {} {}",
            if bo_ok { "" } else { "***" },
            vec_g(self.boundary_openness),
            if bo_ok {
                "OK."
            } else {
                "possible hole in boundary description."
            }
        )?;
        verdict(
            out,
            self.figures.n_open_cells,
            format!(
                "   ***Open cells found, max cell openness: {}, number of open cells {}",
                g(self.max_openness),
                self.figures.n_open_cells
            ),
            format!("    Max cell openness = {} OK.", g(self.max_openness)),
        )?;
        verdict(
            out,
            self.figures.n_high_aspect,
            format!(
                "   ***High aspect ratio cells found, Max aspect ratio: {}, number of cells {}",
                g(self.figures.max_aspect_ratio),
                self.figures.n_high_aspect
            ),
            format!(
                "    Max aspect ratio = {} OK.",
                g(self.figures.max_aspect_ratio)
            ),
        )?;
        magnitudes(
            out,
            self.figures.n_zero_area,
            format!(
                "Minimum face area = {}. Maximum face area = {}.  Face area magnitudes",
                g(self.min_face_area),
                g(self.max_face_area)
            ),
        )?;
        magnitudes(
            out,
            self.figures.n_zero_volume,
            format!(
                "Min volume = {}. Max volume = {}.  Total volume = {}.  Cell volumes",
                g(self.figures.min_volume),
                g(self.figures.max_volume),
                g(self.figures.total_volume)
            ),
        )?;
        if let (Some(mx), Some(av)) = (self.figures.max_non_ortho, self.figures.avg_non_ortho) {
            writeln!(
                out,
                "    Mesh non-orthogonality Max: {} average: {}",
                g(mx),
                g(av)
            )?;
        }
        if self.figures.n_severe_non_ortho > 0 {
            writeln!(
                out,
                "   *Number of severely non-orthogonal (> {} degrees) faces: {}.",
                g(t.non_ortho_deg),
                self.figures.n_severe_non_ortho
            )?;
        }
        verdict(
            out,
            self.figures.n_non_ortho_errors,
            format!(
                " ***Number of non-orthogonality errors: {}.",
                self.figures.n_non_ortho_errors
            ),
            "    Non-orthogonality check OK.".into(),
        )?;
        verdict(
            out,
            self.figures.n_pyramid_errors,
            format!(
                " ***Error in face pyramids: {} faces are incorrectly oriented.",
                self.figures.n_pyramid_errors
            ),
            "    Face pyramids OK.".into(),
        )?;
        verdict(
            out,
            self.figures.n_high_skew,
            format!(
                " ***Max skewness = {}, {} highly skew faces detected which may impair the quality of the results",
                g(self.figures.max_skewness),
                self.figures.n_high_skew
            ),
            format!("    Max skewness = {} OK.", g(self.figures.max_skewness)),
        )?;
        minimum(
            out,
            "face weight",
            self.figures.min_face_weight,
            self.figures.n_small_weights,
            "small weights",
        )?;
        minimum(
            out,
            "volume ratio",
            self.figures.min_vol_ratio,
            self.figures.n_small_vol_ratio,
            "small volume ratio",
        )
    }
}

/// A check's line: `bad` if `count` (the cells or faces failing it) is not
/// zero, else `ok`.
fn verdict(out: &mut fmt::Formatter<'_>, count: usize, bad: String, ok: String) -> fmt::Result {
    writeln!(out, "{}", if count > 0 { bad } else { ok })
}

/// An area or volume range line, marked and ending "zero or negative." if
/// `count` cells or faces have a non-positive one.
fn magnitudes(out: &mut fmt::Formatter<'_>, count: usize, range: String) -> fmt::Result {
    let (mark, end) = if count > 0 {
        ("***", "zero or negative.")
    } else {
        ("", "OK.")
    };
    writeln!(out, "    {mark}{range} {end}")
}

/// A "Minimum <what> = <value>" line, marked with the `count` faces that
/// are too small (`faces with <small>`).
fn minimum(
    out: &mut fmt::Formatter<'_>,
    what: &str,
    value: f64,
    count: usize,
    small: &str,
) -> fmt::Result {
    let (mark, end) = if count > 0 {
        ("  *", format!(", {count} faces with {small}."))
    } else {
        ("", ". OK.".into())
    };
    writeln!(out, "    {mark}Minimum {what} = {}{end}", g(value))
}
