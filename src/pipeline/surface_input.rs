//! The wall surface of a case: every `[[geometry]]` source read or built,
//! transformed, patch-named, and joined into one `Surface` with coincident
//! vertices merged (so surfaces that share edges are topologically joined).

use crate::config::{GeometrySource, LoadedCase, Orient, ShapeKind};
use crate::geom::DVec3;
use crate::surface::{clip, intersections, orient, read, remesh, repair, shapes, Surface};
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
    /// The remeshed input's features narrower than the target, in the
    /// order of the report's list (the layers say what they did on each).
    pub narrow: Option<remesh::narrow::Narrow>,
    /// What the input holds that the user should fix, for the warnings
    /// after the report's table (patches far coarser than their size).
    pub warnings: Vec<String>,
}

impl SurfaceInput {
    /// What the joined surface holds, for the stage's progress line.
    pub fn describe(&self) -> String {
        let s = &self.surface;
        let (n, merged) = (s.triangles.len(), self.vertices_merged);
        let (points, patches) = (s.points.len(), s.patch_names.len());
        format!("{n} triangles, {points} points, {patches} patches ({merged} vertices merged)")
    }
}

/// Reads or builds every geometry source of the case and joins them.
pub fn assemble_surface(lc: &LoadedCase) -> anyhow::Result<SurfaceInput> {
    let mut out = SurfaceInput::default();
    for (i, g) in lc.case.geometry.iter().enumerate() {
        let (mut s, what) = source_surface(lc, i, g)?;
        let t0 = std::time::Instant::now();
        tidy_source(lc, i, g, &mut s)?;
        tracing::debug!(
            "geometry[{i}]: duplicates and orientation {:.2} s",
            t0.elapsed().as_secs_f64()
        );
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
    let t0 = std::time::Instant::now();
    check_intersections(lc, &out.surface)?;
    let t1 = std::time::Instant::now();
    warn_open_sheets(lc, &out.surface);
    tracing::debug!(
        "intersection check {:.2} s, open sheets {:.2} s",
        (t1 - t0).as_secs_f64(),
        t1.elapsed().as_secs_f64()
    );
    out.warnings = warn_coarse_patches(lc, &out.surface);
    remesh_patches(lc, &mut out)?;
    check_patch_names(lc, &out.surface)?;
    Ok(out)
}

/// Longest edge over size beyond which a patch kept as given is too coarse
/// to mesh at its size.
const COARSE_RATIO: f64 = 3.0;

/// Patches not remeshed whose triangles have edges over `COARSE_RATIO`
/// times their size: name, longest edge, size.
fn coarse_patches(lc: &LoadedCase, surface: &Surface) -> Vec<(String, f64, f64)> {
    let mut longest = vec![0.0f64; surface.patch_names.len()];
    for (t, &p) in surface.triangles.iter().zip(&surface.patch) {
        for k in 0..3 {
            let e = surface.points[t[k] as usize].distance(surface.points[t[(k + 1) % 3] as usize]);
            longest[p as usize] = longest[p as usize].max(e);
        }
    }
    surface
        .patch_names
        .iter()
        .zip(longest)
        .filter_map(|(n, l)| {
            let p = lc.case.patches.get(n);
            if p.is_some_and(|p| p.remesh) {
                return None;
            }
            let size = p.and_then(|p| p.size).or(lc.case.sizing.default_size)?;
            (l > COARSE_RATIO * size).then(|| (n.clone(), l, size))
        })
        .collect()
}

/// A patch kept as given with triangles far longer than its size gets
/// cells of the triangles' size next to the wall, and long thin
/// triangles make the tetrahedral fill slow or fail: said, with the fix,
/// in the log now and (returned) after the report's table.
fn warn_coarse_patches(lc: &LoadedCase, surface: &Surface) -> Vec<String> {
    coarse_patches(lc, surface)
        .into_iter()
        .map(|(n, l, size)| {
            let what = format!(
                "patch `{n}` is not remeshed and its triangle edges are up to {l:.4} long, {:.1} times its size {size}: the layers and the cells at the wall follow its triangles, and long thin triangles make the tetrahedral fill slow or fail; set patches.{n}.remesh = true to mesh it at its size",
                l / size
            );
            tracing::warn!("{}: {what}", lc.path.display());
            format!("warning: {what}")
        })
        .collect()
}

/// One source as the region finder needs it: back-to-back duplicate
/// triangle pairs removed (with a warning saying how many and where), and
/// with `orient = "auto"` every closed body turned outward and made
/// consistent; an open sheet whose triangles disagree is refused.
fn tidy_source(
    lc: &LoadedCase,
    i: usize,
    g: &GeometrySource,
    s: &mut Surface,
) -> anyhow::Result<()> {
    let key = format!("{}: geometry[{i}]", lc.path.display());
    let b2b = repair::remove_back_to_back_pairs(s);
    if b2b.pairs > 0 {
        let at: Vec<String> = b2b
            .at
            .iter()
            .take(3)
            .map(|p| format!("({:.6}, {:.6}, {:.6})", p.x, p.y, p.z))
            .collect();
        tracing::warn!(
            "{key}: removed {} back-to-back duplicate triangle pairs (the same triangle twice, opposite normals) at {}{}",
            b2b.pairs,
            at.join(", "),
            if b2b.pairs > at.len() { ", ..." } else { "" }
        );
    }
    if g.orient == Orient::Auto {
        let r = orient::orient(s).with_context(|| format!("{key}: orienting the triangles"))?;
        if r.bodies_reversed + r.triangles_repaired > 0 {
            let p = r.first_at.unwrap_or_default();
            tracing::warn!(
                "{key}: re-oriented the normals out of the bodies: {} bodies had inward normals, {} triangles disagreed with their neighbours (first at ({:.6}, {:.6}, {:.6}))",
                r.bodies_reversed,
                r.triangles_repaired,
                p.x,
                p.y,
                p.z
            );
        }
    }
    Ok(())
}

/// An open sheet inside the domain box that the box does not close (some
/// open edge off its planes) is a zero-thickness baffle with the same
/// region on both sides: fine for a plate declared `baffle = true`, but an
/// open body (a sphere with a hole) is meshed as one too. Warn, naming it.
fn warn_open_sheets(lc: &LoadedCase, surface: &Surface) {
    let Some(d) = &lc.case.domain else {
        return;
    };
    let topo = crate::surface::topology::Topology::build(surface);
    let on_one_plane = |a: DVec3, b: DVec3| {
        (0..3).any(|k| {
            (a[k] == d.min[k] && b[k] == d.min[k]) || (a[k] == d.max[k] && b[k] == d.max[k])
        })
    };
    // Per shell: open edges off the box planes, and one of them.
    let mut leaks: Vec<(usize, Option<[DVec3; 2]>)> = vec![(0, None); topo.shells.len()];
    for &e in &topo.open_edges {
        let [a, b] = topo.edge_points(surface, e);
        if on_one_plane(a, b) {
            continue;
        }
        let t = topo.edges.uses_of(e as usize)[0].triangle;
        let l = &mut leaks[topo.shell_of[t as usize] as usize];
        l.0 += 1;
        l.1.get_or_insert([a, b]);
    }
    for (sh, (n, at)) in leaks.into_iter().enumerate() {
        let Some([a, _]) = at else { continue };
        let names: Vec<&str> = topo.shells[sh]
            .patches
            .iter()
            .map(|&p| surface.patch_names[p as usize].as_str())
            .collect();
        let declared = names
            .iter()
            .all(|n| lc.case.patches.get(*n).is_some_and(|p| p.baffle));
        if !declared {
            tracing::warn!(
                "{}: patch {} is an open surface ({n} open edges inside the domain box, e.g. at ({:.6}, {:.6}, {:.6})) that the box does not close: it is meshed as a zero-thickness baffle with the fluid on both sides; close it, or declare it with patches.{}.baffle = true",
                lc.path.display(),
                names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", "),
                a.x,
                a.y,
                a.z,
                names[0]
            );
        }
    }
}

/// Bodies that overlap or cut through each other (or a surface through
/// itself) bound no regions the mesher can trust: refused, naming the two
/// patches and a point where they meet. Decided exactly.
fn check_intersections(lc: &LoadedCase, surface: &Surface) -> anyhow::Result<()> {
    // Exact duplicates (the same three vertices) are the region finder's
    // to report.
    let pairs: Vec<(u32, u32)> = intersections::self_intersections(surface)
        .into_iter()
        .filter(|&(a, b)| {
            let mut x = surface.triangles[a as usize];
            let mut y = surface.triangles[b as usize];
            x.sort_unstable();
            y.sort_unstable();
            x != y
        })
        .collect();
    let Some(&(a, b)) = pairs.first() else {
        return Ok(());
    };
    let name = |t: u32| surface.patch_names[surface.patch[t as usize] as usize].clone();
    let p = intersections::meeting_point(surface, a as usize, b as usize);
    let (pa, pb) = (name(a), name(b));
    let what = if pa == pb {
        format!("patch `{pa}` intersects itself")
    } else {
        format!("patches `{pa}` and `{pb}` intersect")
    };
    bail!(
        "{}: {what} ({} pairs of triangles cross, e.g. triangles {a} and {b} near ({:.6}, {:.6}, {:.6})); overlapping or intersecting bodies bound no regions: separate them, or join them into one closed surface",
        lc.path.display(),
        pairs.len(),
        p.x,
        p.y,
        p.z
    );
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
            *n = sanitize(n);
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
    super::budget::check_shape(lc, i, g, size)?;
    let v = |a: Option<[f64; 3]>| DVec3::from_array(a.unwrap_or([0.0; 3]));
    let built = match shape {
        ShapeKind::Sphere => {
            shapes::cube_sphere(v(g.center), g.radius.unwrap_or(0.0), size, &patch)
        }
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
    super::budget::check_remesh(lc, &out.surface, &targets)?;
    let params = remesh::RemeshParams {
        target_size_per_patch: targets,
        feature_angle_deg: 30.0,
        iterations: 10,
        cap_by_feature_size: lc.case.sizing.feature_size,
        min_size_per_patch: out
            .surface
            .patch_names
            .iter()
            .map(|n| {
                super::params::layer_spec(lc, n)
                    .map_or(0.0, |(l, _)| remesh::LAYER_FIT * l.requested_thickness())
            })
            .collect(),
    };
    let (s, report, narrow) = remesh::remesh_with_narrow(&out.surface, &params)
        .with_context(|| format!("{}: remeshing the surface", lc.path.display()))?;
    out.sources.push(format!("remeshed: {report}"));
    out.remesh = Some(report);
    out.narrow = Some(narrow);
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

/// OpenFOAM patch names by the one rule of [`crate::config::valid_name`]
/// (cleaned by [`crate::config::clean_name`]), with a warning when changed.
fn sanitize(name: &str) -> String {
    let s = crate::config::clean_name(name);
    if s != name {
        tracing::warn!(
            "patch name `{name}` from a surface file is written as `{s}` ({})",
            crate::config::NAME_RULE
        );
    }
    s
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

    /// A box of edge 4 round the origin, patch `walls`, triangles of `size`.
    fn box_walls(size: f64) -> String {
        format!(
            r#"
[[geometry]]
shape = "box"
min = [-2, -2, -2]
max = [2, 2, 2]
size = {size:?}
patch = "walls"
"#
        )
    }

    #[test]
    fn shapes_join_and_unknown_patch_is_named() {
        let ball = r#"
[[geometry]]
shape = "sphere"
radius = 0.5
size = 0.2
patch = "ball""#;
        let text = format!("{ball}{}[patches.ball]\nsize = 0.2\n", box_walls(1.0));
        let lc = LoadedCase::from_str(&text, Path::new("c.toml")).unwrap();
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

    /// A box of edge 4 as two triangles a side (edges 4 and 4 sqrt 2) is
    /// too coarse for size 0.2 (over 0.6), fine for size 2 (under 6), and
    /// never flagged once remeshed.
    #[test]
    fn a_patch_far_coarser_than_its_size_is_named() {
        let text = |size: f64, remesh: bool| {
            format!(
                "{}[patches.walls]\nsize = {size}\nremesh = {remesh}\n",
                box_walls(4.0)
            )
        };
        let coarse = |size, remesh| {
            let lc = LoadedCase::from_str(&text(size, remesh), Path::new("c.toml")).unwrap();
            let s = source_surface(&lc, 0, &lc.case.geometry[0]).unwrap().0;
            coarse_patches(&lc, &s)
        };
        let c = coarse(0.2, false);
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!(c[0].0, "walls");
        assert!(
            c[0].1 >= 4.0 && c[0].1 <= 4.0 * 2f64.sqrt() + 1e-12,
            "{c:?}"
        );
        assert!(coarse(2.0, false).is_empty());
        assert!(coarse(0.2, true).is_empty());
    }
}
