//! The text `hexdom info FILE` prints: what a user wants to know about a
//! surface before meshing it — size, patches, shells and their volumes,
//! holes, non-manifold and flipped edges, self-intersections, triangle
//! quality, and a one-line verdict.

use super::error::SurfaceError;
use super::intersections::self_intersections;
use super::read::{patch_name, read_surface, ReadReport};
use super::topology::Topology;
use super::Surface;
use crate::geom::triangle::{min_angle_deg, quality};
use crate::geom::Aabb;
use glam::DVec3;
use std::fmt::Write;
use std::path::Path;

/// How many example locations are listed per kind of defect.
const EXAMPLES: usize = 5;

/// Reads `path` and describes it (see the module doc). Returns the report
/// text, or the read error.
pub fn info_report(path: &Path) -> Result<String, SurfaceError> {
    let (surface, report) = read_surface(path)?;
    Ok(describe(
        &surface,
        Some(&report),
        &path.display().to_string(),
    ))
}

/// Describes an in-memory surface; `report` adds what reading did.
pub fn describe(surface: &Surface, report: Option<&ReadReport>, name: &str) -> String {
    let mut o = String::new();
    let topo = Topology::build(surface);
    let pairs = self_intersections(surface);
    let bbox = Aabb::from_points(&surface.points);

    match report {
        Some(r) => {
            let _ = writeln!(
                o,
                "file: {name} ({}{})",
                r.format,
                if r.gzipped { ", gzipped" } else { "" }
            );
            let _ = writeln!(
                o,
                "read: {} triangles, {} vertices; merged {} coincident vertices, dropped {} degenerate triangles ({} with a repeated vertex, {} collinear), removed {} unused vertices",
                r.triangles_read,
                r.vertices_read,
                r.repair.vertices_merged,
                r.repair.degenerate_dropped(),
                r.repair.repeated_vertex_dropped,
                r.repair.collinear_dropped,
                r.repair.unused_vertices_removed
            );
        }
        None => {
            let _ = writeln!(o, "surface: {name}");
        }
    }
    let _ = writeln!(
        o,
        "triangles: {}, vertices: {}, edges: {}, patches: {}, shells: {}",
        surface.triangles.len(),
        surface.points.len(),
        topo.edges.n_edges(),
        surface.patch_names.len(),
        topo.shells.len()
    );
    let _ = writeln!(
        o,
        "bounding box: {} .. {}  (size {}, diagonal {})",
        vec3(bbox.min),
        vec3(bbox.max),
        vec3(bbox.size()),
        sig(bbox.diagonal())
    );

    let _ = writeln!(o, "patches:");
    let mut count = vec![0usize; surface.patch_names.len()];
    let mut area = vec![0.0f64; surface.patch_names.len()];
    for (t, &p) in surface.patch.iter().enumerate() {
        let [a, b, c] = surface.corners(t);
        if let Some(n) = count.get_mut(p as usize) {
            *n += 1;
            area[p as usize] += 0.5 * (b - a).cross(c - a).length();
        }
    }
    // The names `hexdom mesh` and the config use, the file's own beside
    // them where cleaning changed it.
    let clean: Vec<String> = surface.patch_names.iter().map(|n| patch_name(n)).collect();
    for (p, raw) in surface.patch_names.iter().enumerate() {
        let name = &clean[p];
        let shown = if name == raw {
            name.clone()
        } else {
            format!("{name} (in the file: {raw})")
        };
        let shared = clean
            .iter()
            .enumerate()
            .filter(|&(q, n)| q != p && n == name)
            .map(|(_, n)| n.as_str())
            .next()
            .map_or(String::new(), |_| {
                ", shares its name with another patch once cleaned".into()
            });
        let _ = writeln!(
            o,
            "  {p:>3} {shown}: {} triangles, area {}{shared}",
            count[p],
            sig(area[p])
        );
    }

    let _ = writeln!(o, "shells:");
    for (k, s) in topo.shells.iter().enumerate() {
        let names: Vec<&str> = s
            .patches
            .iter()
            .filter_map(|&p| clean.get(p as usize).map(|n| n.as_str()))
            .collect();
        let state = match (s.closed, s.consistently_oriented) {
            (true, true) => format!("closed, volume {}", sig(s.volume)),
            (true, false) => "closed but inconsistently oriented (volume undefined)".into(),
            (false, _) => format!("open (signed volume {} not meaningful)", sig(s.volume)),
        };
        let _ = writeln!(
            o,
            "  {k:>3}: {} triangles, {state}, area {}, patches: {}",
            s.triangles.len(),
            sig(s.area),
            names.join(", ")
        );
        if s.closed && s.consistently_oriented && s.volume < 0.0 {
            let _ = writeln!(
                o,
                "       normals point inward (negative volume): flip the shell if it bounds a solid"
            );
        }
    }

    let edge_list = |o: &mut String, title: &str, edges: &[u32]| {
        let _ = writeln!(o, "{title}: {}", edges.len());
        for &e in edges.iter().take(EXAMPLES) {
            let [a, b] = topo.edge_points(surface, e);
            let _ = writeln!(o, "    {} -- {}", vec3(a), vec3(b));
        }
        if edges.len() > EXAMPLES {
            let _ = writeln!(o, "    ... and {} more", edges.len() - EXAMPLES);
        }
    };
    edge_list(&mut o, "open edges (holes)", &topo.open_edges);
    edge_list(
        &mut o,
        "non-manifold edges (3+ triangles)",
        &topo.non_manifold_edges,
    );
    edge_list(
        &mut o,
        "inconsistently oriented edges",
        &topo.inconsistent_edges,
    );

    let _ = writeln!(o, "self-intersecting triangle pairs: {}", pairs.len());
    for &(i, j) in pairs.iter().take(EXAMPLES) {
        let ci = centroid(surface, i as usize);
        let _ = writeln!(o, "    triangles {i} and {j}, near {}", vec3(ci));
    }
    if pairs.len() > EXAMPLES {
        let _ = writeln!(o, "    ... and {} more", pairs.len() - EXAMPLES);
    }

    if !surface.triangles.is_empty() {
        let mut worst = (f64::INFINITY, 0usize);
        let mut sum = 0.0;
        let mut min_angle = f64::INFINITY;
        for t in 0..surface.triangles.len() {
            let [a, b, c] = surface.corners(t);
            let q = quality(a, b, c);
            sum += q;
            if q < worst.0 {
                worst = (q, t);
            }
            min_angle = min_angle.min(min_angle_deg(a, b, c));
        }
        let _ = writeln!(
            o,
            "triangle quality (1 = equilateral): min {:.4} (triangle {} near {}), mean {:.4}; smallest angle {:.2} deg",
            worst.0,
            worst.1,
            vec3(centroid(surface, worst.1)),
            sum / surface.triangles.len() as f64,
            min_angle
        );
    }

    let mut problems = Vec::new();
    if !topo.open_edges.is_empty() {
        problems.push(format!("{} open edges", topo.open_edges.len()));
    }
    if !topo.non_manifold_edges.is_empty() {
        problems.push(format!(
            "{} non-manifold edges",
            topo.non_manifold_edges.len()
        ));
    }
    if !topo.inconsistent_edges.is_empty() {
        problems.push(format!(
            "{} inconsistently oriented edges",
            topo.inconsistent_edges.len()
        ));
    }
    if !pairs.is_empty() {
        problems.push(format!("{} self-intersecting pairs", pairs.len()));
    }
    if problems.is_empty() {
        let _ = writeln!(
            o,
            "verdict: watertight, manifold, consistently oriented, no self-intersections"
        );
    } else {
        let _ = writeln!(o, "verdict: {}", problems.join(", "));
    }
    o
}

fn centroid(surface: &Surface, t: usize) -> DVec3 {
    let [a, b, c] = surface.corners(t);
    (a + b + c) / 3.0
}

fn vec3(p: DVec3) -> String {
    format!("({}, {}, {})", sig(p.x), sig(p.y), sig(p.z))
}

/// `v` with six significant digits, in plain notation when it is readable.
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if (-4..=9).contains(&mag) {
        let decimals = (5 - mag).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(3.8171234), "3.81712");
        assert_eq!(sig(-0.00012345678), "-0.000123457");
        assert_eq!(sig(120.0), "120");
        assert_eq!(sig(1e-9), "1e-9");
        assert_eq!(sig(7.5e-6), "7.5e-6");
        assert_eq!(sig(-1.234567e12), "-1.23457e12");
    }
}
