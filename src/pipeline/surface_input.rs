//! The wall surface of a case: every `[[geometry]]` source read or built,
//! transformed, patch-named, and joined into one `Surface` with coincident
//! vertices merged (so surfaces that share edges are topologically joined).

use crate::config::{GeometrySource, LoadedCase, ShapeKind};
use crate::geom::DVec3;
use crate::surface::{clip, read, remesh, repair, shapes, Surface};
use anyhow::{bail, Context};

/// What assembling the surface did, for the log.
#[derive(Debug, Default, Clone)]
pub struct SurfaceInput {
    pub surface: Surface,
    /// One line per source: what it was and how many triangles it gave.
    pub sources: Vec<String>,
    pub vertices_merged: usize,
    /// The remesher's figures, when patches were remeshed.
    pub remesh: Option<remesh::RemeshReport>,
}

/// Reads or builds every geometry source of the case and joins them.
pub fn assemble_surface(lc: &LoadedCase) -> anyhow::Result<SurfaceInput> {
    let mut out = SurfaceInput::default();
    for (i, g) in lc.case.geometry.iter().enumerate() {
        let (s, what) = source_surface(lc, i, g)?;
        out.sources.push(format!(
            "{what}: {} triangles, patches {}",
            s.triangles.len(),
            s.patch_names.join(", ")
        ));
        append(&mut out.surface, &s);
    }
    if !out.surface.triangles.is_empty() {
        out.vertices_merged = repair::merge_vertices(&mut out.surface, 1e-9);
    }
    if let Some(d) = &lc.case.domain {
        let (lo, hi) = (DVec3::from_array(d.min), DVec3::from_array(d.max));
        let inside = out
            .surface
            .points
            .iter()
            .all(|p| p.cmpge(lo).all() && p.cmple(hi).all());
        if !inside {
            let r = clip::clip_to_box(&out.surface, lo, hi).with_context(|| {
                format!(
                    "{}: clipping the geometry to the [domain] box",
                    lc.path.display()
                )
            })?;
            out.sources.push(format!(
                "clipped to the domain box: {} triangles split, {} dropped",
                r.clipped, r.dropped
            ));
            out.surface = r.surface;
        }
    }
    remesh_patches(lc, &mut out)?;
    check_patch_names(lc, &out.surface)?;
    Ok(out)
}

/// One source as a surface, and a short description of it.
fn source_surface(
    lc: &LoadedCase,
    i: usize,
    g: &GeometrySource,
) -> anyhow::Result<(Surface, String)> {
    let key = format!("{}: geometry[{i}]", lc.path.display());
    if let Some(file) = &g.file {
        let path = lc.resolve(file);
        let (mut s, _report) = read::read_surface(&path)
            .with_context(|| format!("{key}: reading {}", path.display()))?;
        if s.triangles.is_empty() {
            bail!("{key}: {} holds no triangles", path.display());
        }
        let t = DVec3::from_array(g.translate);
        for p in &mut s.points {
            *p = *p * g.scale + t;
        }
        if let Some(name) = &g.patch {
            if s.patch_names.len() != 1 {
                bail!(
                    "{key}: `patch = \"{name}\"` renames a file's single patch, but {} has {} ({}); name them with [patches.NAME] instead",
                    path.display(),
                    s.patch_names.len(),
                    s.patch_names.join(", ")
                );
            }
            s.patch_names[0] = name.clone();
        }
        for n in &mut s.patch_names {
            *n = read::patch_name(n);
        }
        return Ok((s, format!("{}", path.display())));
    }
    let shape = g.shape.expect("validated: a source has a file or a shape");
    let patch = g
        .patch
        .clone()
        .unwrap_or_else(|| format!("{shape:?}").to_lowercase());
    let size = g
        .size
        .or_else(|| lc.case.patches.get(&patch).and_then(|p| p.size))
        .or(lc.case.sizing.default_size)
        .with_context(|| {
            format!("{key}: the {shape:?} needs a triangle size: give `size`, or `size` in [patches.{patch}], or sizing.default_size")
        })?;
    let v = |a: Option<[f64; 3]>| DVec3::from_array(a.unwrap_or([0.0; 3]));
    let built = match shape {
        ShapeKind::Sphere => shapes::icosphere(v(g.center), g.radius.unwrap_or(0.0), size, &patch),
        ShapeKind::Ellipsoid => shapes::ellipsoid(v(g.center), v(g.semi_axes), size, &patch),
        ShapeKind::Box => shapes::box_surface(v(g.min), v(g.max), size, &patch),
        ShapeKind::Cylinder => {
            shapes::cylinder(v(g.p0), v(g.p1), g.radius.unwrap_or(0.0), size, &patch)
        }
        ShapeKind::Suboff => shapes::suboff(size, &patch),
    };
    let mut s = built.with_context(|| format!("{key}: building the {shape:?}"))?;
    if g.scale != 1.0 || g.translate != [0.0; 3] {
        let t = DVec3::from_array(g.translate);
        for p in &mut s.points {
            *p = *p * g.scale + t;
        }
    }
    Ok((s, format!("built-in {shape:?} `{patch}` at size {size}")))
}

/// Remeshes the patches with `remesh = true` to their `size`.
fn remesh_patches(lc: &LoadedCase, out: &mut SurfaceInput) -> anyhow::Result<()> {
    let targets: Vec<Option<f64>> = out
        .surface
        .patch_names
        .iter()
        .map(|n| {
            let p = lc.case.patches.get(n)?;
            p.remesh.then(|| p.size.or(lc.case.sizing.default_size))?
        })
        .collect();
    for (n, t) in out.surface.patch_names.iter().zip(&targets) {
        let asked = lc.case.patches.get(n).is_some_and(|p| p.remesh);
        if asked && t.is_none() {
            bail!(
                "{}: `patches.{n}.remesh = true` needs a target: give `patches.{n}.size` or sizing.default_size",
                lc.path.display()
            );
        }
    }
    if targets.iter().all(Option::is_none) {
        return Ok(());
    }
    let params = remesh::RemeshParams {
        target_size_per_patch: targets,
        feature_angle_deg: 30.0,
        iterations: 10,
        cap_by_feature_size: lc.case.sizing.feature_size,
    };
    let (s, report) = remesh::remesh(&out.surface, &params)
        .with_context(|| format!("{}: remeshing the surface", lc.path.display()))?;
    out.sources.push(format!("remeshed: {report}"));
    out.remesh = Some(report);
    out.surface = s;
    Ok(())
}

/// Appends `s` to `acc`, joining patches of the same name.
fn append(acc: &mut Surface, s: &Surface) {
    let off = acc.points.len() as u32;
    acc.points.extend_from_slice(&s.points);
    let map: Vec<u32> = s
        .patch_names
        .iter()
        .map(|n| match acc.patch_names.iter().position(|m| m == n) {
            Some(k) => k as u32,
            None => {
                acc.patch_names.push(n.clone());
                (acc.patch_names.len() - 1) as u32
            }
        })
        .collect();
    acc.triangles.extend(
        s.triangles
            .iter()
            .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
    );
    acc.patch.extend(s.patch.iter().map(|&p| map[p as usize]));
}

/// Every `[patches.NAME]` must name a surface patch or a domain side.
fn check_patch_names(lc: &LoadedCase, surface: &Surface) -> anyhow::Result<()> {
    let sides: Vec<String> = lc
        .case
        .domain
        .as_ref()
        .map(|d| {
            d.sides
                .values()
                .chain(d.default.iter())
                .map(|s| s.name.clone())
                .collect()
        })
        .unwrap_or_default();
    for name in lc.case.patches.keys() {
        if !surface.patch_names.contains(name) && !sides.contains(name) {
            bail!(
                "{}: `patches.{name}`: no patch of that name; the geometry has {}{}",
                lc.path.display(),
                surface.patch_names.join(", "),
                if sides.is_empty() {
                    String::new()
                } else {
                    format!(" and the domain sides {}", sides.join(", "))
                }
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn shapes_join_and_unknown_patch_is_named() {
        let text = r#"
[[geometry]]
shape = "sphere"
radius = 0.5
size = 0.2
patch = "ball"
[[geometry]]
shape = "box"
min = [-2, -2, -2]
max = [2, 2, 2]
size = 1.0
patch = "walls"
[patches.ball]
size = 0.2
"#;
        let lc = LoadedCase::from_str(text, Path::new("c.toml")).unwrap();
        let s = assemble_surface(&lc).unwrap().surface;
        assert_eq!(s.patch_names, vec!["ball", "walls"]);
        assert_eq!(s.patch.len(), s.triangles.len());
        let bad = text.replace("[patches.ball]", "[patches.bal]");
        let lc = LoadedCase::from_str(&bad, Path::new("c.toml")).unwrap();
        let e = assemble_surface(&lc).unwrap_err().to_string();
        assert!(
            e.contains("patches.bal") && e.contains("ball, walls"),
            "{e}"
        );
    }
}
