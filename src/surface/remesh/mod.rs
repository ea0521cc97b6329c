//! Feature-preserving isotropic surface remeshing, per patch.
//!
//! The patches to remesh are cut out of the surface into a half-edge mesh
//! (cut also along non-manifold and inconsistently oriented edges, so the
//! structure stays manifold); the cut edges become its border, frozen
//! together with their vertices, so the remeshed part still meets the
//! untouched triangles vertex for vertex. Open edges of the input (a
//! baffle's rim) are border edges too, but free: remeshed as curves like
//! sharp edges and patch boundaries; corners stay fixed. The loop itself
//! is in `ops`, the measures in `report`, the features narrower than the
//! target (where the 25° minimum angle is not owed, and the report counts
//! the triangles under it) in `narrow`. Sharp apexes (a spire's tip)
//! are cut into rings and a fan before the loop runs and kept as made
//! (`apex`); the size cap and the narrow features are measured on the
//! input as it was. The run is bounded: it stops
//! with an error before it would make more than [`MAX_GROWTH`] times the
//! triangles the input's area and the target predict.

pub mod apex;
pub mod features;
pub mod halfedge;
pub mod narrow;
pub mod ops;
pub mod report;
pub mod sizing;

pub use report::RemeshReport;

use crate::geom::UnionFind;
use crate::surface::edges::EdgeMap;
use crate::surface::Surface;
use features::{Kind, Projector};
use glam::DVec3;
use halfedge::{HalfEdgeMesh, NONE};

/// The remesher refuses to make more than this many times the triangles
/// its estimate (the area over that of a target-sized equilateral
/// triangle, summed over the input) predicts.
pub const MAX_GROWTH: f64 = 5.0;

/// On a feature narrower than the target, the size grades down toward
/// the feature's width but not below this fraction of the patch's layer
/// stack thickness: smaller triangles under a stack many times taller
/// than they are wide make layer columns that cross at the feature's
/// concave edges (measured on the building's ledge: at a quarter of the
/// stack the layers still grow everywhere).
pub const LAYER_FIT: f64 = 0.25;

/// What to remesh and how.
#[derive(Clone, Debug)]
pub struct RemeshParams {
    /// Target edge length of each patch (by patch index); `None` leaves that
    /// patch's triangles as they are.
    pub target_size_per_patch: Vec<Option<f64>>,
    /// Edges whose faces' normals differ by more than this (degrees) are
    /// sharp feature edges; curves turning by more than it make corners.
    pub feature_angle_deg: f64,
    /// Rounds of split / collapse / flip / relax.
    pub iterations: usize,
    /// Cap the target by the input's local feature size (feature curves
    /// closer together than the target, see `sizing`): keeps good angles
    /// in narrow strips at the price of many more, smaller triangles there.
    pub cap_by_feature_size: bool,
    /// The least size the feature-size cap may ask for on each patch (by
    /// patch index; missing entries: no floor but [`sizing::FLOOR`] of the
    /// target). The pipeline sets it from the patch's layer stack, so
    /// that the triangles on a narrow feature stay wide enough for the
    /// layers grown on them.
    pub min_size_per_patch: Vec<f64>,
}

impl RemeshParams {
    /// Every patch of `surface` to `size`, feature angle 30°, 10 rounds,
    /// no feature-size cap.
    pub fn uniform(surface: &Surface, size: f64) -> Self {
        RemeshParams {
            target_size_per_patch: vec![Some(size); surface.patch_names.len()],
            feature_angle_deg: 30.0,
            iterations: 10,
            cap_by_feature_size: false,
            min_size_per_patch: Vec::new(),
        }
    }
}

/// Why a remeshing request was refused.
#[derive(Debug, thiserror::Error)]
pub enum RemeshError {
    #[error(
        "remesh: {given} target sizes given for {patches} patches (one entry per patch, None to keep a patch)"
    )]
    TargetCount { given: usize, patches: usize },
    #[error("remesh: target size of patch '{patch}' is {size}; it must be finite and > 0")]
    BadTarget { patch: String, size: f64 },
    #[error("remesh: feature angle {0}° must be in (0, 180)")]
    BadAngle(f64),
    #[error("remesh: triangle {triangle} {what}")]
    BadTriangle { triangle: usize, what: String },
    #[error("remesh: point {0} is not finite")]
    BadPoint(usize),
    #[error(
        "remesh: stopped at {faces} triangles, the limit of {limit:.0} ({growth}x the {estimate:.0} that the area and target size predict), refining near ({:.6}, {:.6}, {:.6}); the input has features the target size cannot follow there",
        at[0], at[1], at[2]
    )]
    Runaway {
        faces: usize,
        limit: f64,
        growth: f64,
        estimate: f64,
        at: [f64; 3],
    },
}

/// Remeshes the patches of `surface` that have a target size to that
/// size, keeping features; returns the new surface (patch names kept, the
/// untouched patches' triangles unchanged) and the measures of the run.
pub fn remesh(
    surface: &Surface,
    params: &RemeshParams,
) -> Result<(Surface, RemeshReport), RemeshError> {
    remesh_bounded(surface, params, MAX_GROWTH).map(|(s, r, _)| (s, r))
}

/// Like [`remesh`], also returning the input's narrow features (in the
/// order of `RemeshReport::narrow_features`), so that later stages can
/// say what they did on each.
pub fn remesh_with_narrow(
    surface: &Surface,
    params: &RemeshParams,
) -> Result<(Surface, RemeshReport, narrow::Narrow), RemeshError> {
    remesh_bounded(surface, params, MAX_GROWTH)
}

/// [`remesh_with_narrow`] stopping at `growth` times the estimated count.
fn remesh_bounded(
    surface: &Surface,
    params: &RemeshParams,
    growth: f64,
) -> Result<(Surface, RemeshReport, narrow::Narrow), RemeshError> {
    let start = std::time::Instant::now();
    validate(surface, params)?;
    let np = surface.patch_names.len();
    let patch_target: Vec<f64> = (0..np)
        .map(|p| params.target_size_per_patch[p].unwrap_or(f64::NAN))
        .collect();
    let selected: Vec<bool> = surface
        .patch
        .iter()
        .map(|&p| params.target_size_per_patch[p as usize].is_some())
        .collect();
    let cos_feature = params.feature_angle_deg.to_radians().cos();

    // The input's own features: the size cap and the narrow features are
    // measured on them, before any apex is structured.
    let (hm, orig_of, f_patch, sel_tris) = cut(surface, &selected);
    let e_frozen = frozen_edges(surface, &hm, &sel_tris);
    let feats = features::detect(&hm, &f_patch, cos_feature, &e_frozen);
    let input_segments = feats.segments.clone();
    let input_tris = sel_tris.clone();
    // Cap the target where features run closer than it or the surface is
    // thinner than it: target-sized triangles there cannot keep good angles.
    let base_target = |_: DVec3, patch: u32| patch_target[patch as usize];
    let input_corners: Vec<[DVec3; 3]> = sel_tris
        .iter()
        .map(|&t| surface.corners(t as usize))
        .collect();
    let input_target: Vec<f64> = sel_tris
        .iter()
        .map(|&t| patch_target[surface.patch[t as usize] as usize])
        .collect();
    let local = if params.cap_by_feature_size {
        let tri_floor: Vec<f64> = sel_tris
            .iter()
            .map(|&t| {
                let p = surface.patch[t as usize] as usize;
                params.min_size_per_patch.get(p).copied().unwrap_or(0.0)
            })
            .collect();
        sizing::LocalSize::build(&input_corners, &input_target, &tri_floor, &input_segments)
    } else {
        sizing::LocalSize::build(&[], &[], &[], &[])
    };
    let target = |p: DVec3, patch: u32| local.at(p, base_target(p, patch));

    // With the feature-size cap, sharp apexes become rings and a fan,
    // kept; the remesher works on the rest (the input itself when there
    // is none). Without it the size is the target everywhere, and so are
    // the slivers toward an apex.
    let structured = params
        .cap_by_feature_size
        .then(|| apex::structure(surface, &selected, &target))
        .flatten();
    let (work, selected, (hm, orig_of, f_patch, sel_tris), e_frozen, mut feats) = match &structured
    {
        None => (
            surface,
            selected,
            (hm, orig_of, f_patch, sel_tris),
            e_frozen,
            feats,
        ),
        Some(st) => {
            let cut = cut(&st.surface, &st.selected);
            let frozen = frozen_edges(&st.surface, &cut.0, &cut.3);
            let feats = features::detect(&cut.0, &cut.2, cos_feature, &frozen);
            (&st.surface, st.selected.clone(), cut, frozen, feats)
        }
    };
    // Vertices that must stay where they are and keep their input id: an
    // input vertex split into several mesh vertices (a pinch point), one
    // on a frozen edge, one that an untouched triangle uses too.
    let mut copies = vec![0u32; work.points.len()];
    for &o in &orig_of {
        copies[o as usize] += 1;
    }
    for (t, tri) in work.triangles.iter().enumerate() {
        if !selected[t] {
            for &v in tri {
                copies[v as usize] += 2;
            }
        }
    }
    let mut pinned: Vec<bool> = orig_of.iter().map(|&o| copies[o as usize] > 1).collect();
    for (e, _) in e_frozen.iter().enumerate().filter(|(_, f)| **f) {
        let h = 2 * e as u32;
        pinned[hm.from(h) as usize] = true;
        pinned[hm.to(h) as usize] = true;
    }
    for (k, &p) in feats.kind.iter_mut().zip(&pinned) {
        if p {
            *k = Kind::Corner;
        }
    }
    let mut rep = RemeshReport {
        triangles_in: surface.triangles.len(),
        feature_edges_in: feats.segments.len(),
        corners: feats.kind.iter().filter(|k| **k == Kind::Corner).count(),
        apexes: structured.as_ref().map_or(0, |st| st.apexes.len()),
        apex_triangles: structured.as_ref().map_or(0, |st| st.kept.len()),
        ..Default::default()
    };
    let proj = Projector::new(
        sel_tris.iter().map(|&t| work.corners(t as usize)).collect(),
        sel_tris.iter().map(|&t| work.patch[t as usize]).collect(),
        feats.segments.clone(),
    );
    let sel_corners: Vec<[DVec3; 3]> = sel_tris.iter().map(|&t| work.corners(t as usize)).collect();
    rep.size_sources = local.len();
    let mut r = ops::Remesher::new(
        hm,
        f_patch,
        feats.edge_curve,
        feats.kind,
        &proj,
        &patch_target,
        cos_feature,
        e_frozen,
    );
    r.local = (!local.is_empty()).then_some(&local);
    let estimate = estimate_triangles(&sel_corners, &sel_tris, &work.patch, &target);
    rep.estimated_triangles = estimate;
    r.estimate = estimate;
    let limit = growth * estimate + sel_tris.len() as f64;
    r.max_faces = limit.min(u32::MAX as f64 / 4.0) as usize;
    let counts = r.run(params.iterations).map_err(|e| RemeshError::Runaway {
        faces: e.faces,
        limit,
        growth,
        estimate,
        at: e.at.to_array(),
    })?;
    rep.splits = counts.splits;
    rep.collapses = counts.collapses;
    rep.flips = counts.flips;
    rep.moves = counts.moves;
    rep.rounds = counts.rounds;

    // Assemble: untouched triangles on their input vertices, border
    // (frozen) vertices of the remeshed part back onto their input ids.
    let mut out = Surface {
        patch_names: surface.patch_names.clone(),
        ..Default::default()
    };
    let mut in_map = vec![NONE; work.points.len()];
    let mut is_corner = Vec::new();
    let mut input_id = |v: u32, out: &mut Surface, is_corner: &mut Vec<bool>, corner: bool| {
        if in_map[v as usize] == NONE {
            in_map[v as usize] = out.points.len() as u32;
            out.points.push(work.points[v as usize]);
            is_corner.push(corner);
        }
        in_map[v as usize]
    };
    // The structured apexes' triangles, by their output ids.
    let mut apex_out = Vec::new();
    let kept: &[u32] = structured.as_ref().map_or(&[], |st| &st.kept);
    let mut kept_at = 0;
    for (t, tri) in work.triangles.iter().enumerate() {
        if !selected[t] {
            if kept.get(kept_at) == Some(&(t as u32)) {
                apex_out.push(out.triangles.len() as u32);
                kept_at += 1;
            }
            let nt = tri.map(|v| input_id(v, &mut out, &mut is_corner, true));
            out.triangles.push(nt);
            out.patch.push(work.patch[t]);
        }
    }
    let m = &r.m;
    let mut hv_map = vec![NONE; m.pos.len()];
    for v in 0..m.pos.len() {
        if m.v_dead[v] {
            continue;
        }
        let corner = r.kind[v] == Kind::Corner;
        hv_map[v] = if pinned.get(v).copied().unwrap_or(false) {
            input_id(orig_of[v], &mut out, &mut is_corner, true)
        } else {
            out.points.push(m.pos[v]);
            is_corner.push(corner);
            (out.points.len() - 1) as u32
        };
    }
    let mut remeshed = Vec::new();
    for f in 0..m.f_he.len() {
        if m.f_dead[f] {
            continue;
        }
        remeshed.push(out.triangles.len() as u32);
        out.triangles
            .push(m.face_vertices(f as u32).map(|v| hv_map[v as usize]));
        out.patch.push(r.f_patch[f]);
    }
    rep.triangles_out = out.triangles.len();
    rep.remeshed_triangles = remeshed.len();
    report::measure(&mut rep, &out, &remeshed, &is_corner, &target);
    let mut samples = sizing::across(&input_corners, &input_target, &input_segments, true);
    if let Some(st) = &structured {
        samples.extend(apex_samples(surface, &st.apexes, &samples, &patch_target));
    }
    let mut nar = narrow::Narrow::new(samples);
    // The apexes' rings and fans are slivers on a narrow wedge: counted too.
    let counted: Vec<u32> = remeshed.iter().chain(&apex_out).copied().collect();
    let (under, off, off_min) = narrow::count_small_angles(&mut nar, &out, &counted, &base_target);
    rep.triangles_under_25 = under;
    rep.triangles_under_25_off_narrow = off;
    rep.min_angle_off_narrow_deg = off_min;
    nar.sort_features();
    rep.narrow_features = nar.features.clone();
    rep.hausdorff_out_to_in = report::one_sided_distance(&out, &counted, surface, &input_tris);
    rep.hausdorff_in_to_out = report::one_sided_distance(surface, &input_tris, &out, &counted);
    rep.volume_in = report::signed_volume(surface);
    rep.volume_out = report::signed_volume(&out);
    rep.seconds = start.elapsed().as_secs_f64();
    Ok((out, rep, nar))
}

/// The narrow-wedge samples of the structured `apexes` of `surface`
/// (see [`apex::Apex::width_samples`]), every quarter target, each
/// apex's counted for the curve of the nearest of the input's own
/// samples `found` within its length (a new curve id where there is
/// none), so that it joins the narrow feature already found there.
fn apex_samples(
    surface: &Surface,
    apexes: &[apex::Apex],
    found: &[sizing::Across],
    patch_target: &[f64],
) -> Vec<sizing::Across> {
    let mut next_curve = found
        .iter()
        .map(|a| a.curves[0].max(a.curves[1]) + 1)
        .max()
        .unwrap_or(0);
    let mut out = Vec::new();
    for a in apexes {
        let p = surface.points[a.vertex as usize];
        let reach = a.ridges.iter().map(|r| r.1).fold(0.0, f64::max);
        let curve = found
            .iter()
            .map(|s| (s.at.distance(p), s.curves[0]))
            .filter(|&(d, _)| d <= reach)
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .map_or_else(
                || {
                    next_curve += 1;
                    next_curve - 1
                },
                |(_, c)| c,
            );
        let target = patch_target[a.patch as usize];
        out.extend(a.width_samples(p, 0.25 * target, target, curve));
    }
    out
}

fn validate(surface: &Surface, params: &RemeshParams) -> Result<(), RemeshError> {
    let np = surface.patch_names.len();
    if params.target_size_per_patch.len() != np {
        return Err(RemeshError::TargetCount {
            given: params.target_size_per_patch.len(),
            patches: np,
        });
    }
    for (p, t) in params.target_size_per_patch.iter().enumerate() {
        if let Some(s) = *t {
            if !(s.is_finite() && s > 0.0) {
                return Err(RemeshError::BadTarget {
                    patch: surface.patch_names[p].clone(),
                    size: s,
                });
            }
        }
    }
    let a = params.feature_angle_deg;
    if !(a > 0.0 && a < 180.0) {
        return Err(RemeshError::BadAngle(a));
    }
    if let Some(i) = surface.points.iter().position(|p| !p.is_finite()) {
        return Err(RemeshError::BadPoint(i));
    }
    if surface.patch.len() != surface.triangles.len() {
        return Err(RemeshError::BadTriangle {
            triangle: surface.patch.len().min(surface.triangles.len()),
            what: format!(
                "count {} differs from the patch label count {}",
                surface.triangles.len(),
                surface.patch.len()
            ),
        });
    }
    for (t, tri) in surface.triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v as usize >= surface.points.len()) {
            return Err(RemeshError::BadTriangle {
                triangle: t,
                what: format!("uses point {v}, beyond the {} points", surface.points.len()),
            });
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(RemeshError::BadTriangle {
                triangle: t,
                what: "repeats a vertex".into(),
            });
        }
        if surface.patch[t] as usize >= np {
            return Err(RemeshError::BadTriangle {
                triangle: t,
                what: format!("has patch {} of {np}", surface.patch[t]),
            });
        }
    }
    Ok(())
}

/// Flags the border edges of `hm` (the cut of the triangles `sel` of
/// `surface`) that must stay as they are: all but the open edges of the
/// input (used by one triangle of the whole surface).
fn frozen_edges(surface: &Surface, hm: &HalfEdgeMesh, sel: &[u32]) -> Vec<bool> {
    let em = EdgeMap::build(&surface.triangles);
    let mut frozen = vec![false; hm.n_edges()];
    for (f, &t) in sel.iter().enumerate() {
        // Half-edge k of face f runs along edge k of its triangle.
        let mut h = hm.f_he[f];
        for k in 0..3 {
            let open = em.uses_of(em.tri_edges[t as usize][k] as usize).len() == 1;
            if hm.is_border_edge(h) && !open {
                frozen[(h >> 1) as usize] = true;
            }
            h = hm.next(h);
        }
    }
    frozen
}

/// The triangle count a remesh to `target` should give: the area of each
/// input triangle over that of an equilateral triangle of the target there,
/// summed, with the triangles bisected on their longest edges until they
/// are no longer than twice the target at their centre (so a graded
/// target is followed).
fn estimate_triangles(
    tris: &[[DVec3; 3]],
    sel: &[u32],
    patch: &[u32],
    target: &dyn Fn(DVec3, u32) -> f64,
) -> f64 {
    let eq = 3f64.sqrt() / 4.0;
    let mut sum = 0.0;
    let mut stack = Vec::new();
    for (c, &t) in tris.iter().zip(sel) {
        let p = patch[t as usize];
        stack.push((*c, 0u32));
        while let Some((c, depth)) = stack.pop() {
            let l = target((c[0] + c[1] + c[2]) / 3.0, p);
            let e = [c[1] - c[0], c[2] - c[1], c[0] - c[2]].map(|d| d.length_squared());
            let k = (0..3).fold(0, |k, i| if e[i] > e[k] { i } else { k });
            if e[k] > 4.0 * l * l && depth < 40 {
                let (a, b, o) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
                let m = 0.5 * (a + b);
                stack.push(([a, m, o], depth + 1));
                stack.push(([m, b, o], depth + 1));
            } else {
                let area = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length();
                sum += area / (eq * l * l);
            }
        }
    }
    sum
}

/// Builds the half-edge mesh of the selected triangles, gluing corners only
/// across edges used by exactly two selected triangles in opposite
/// directions. Returns the mesh, the input vertex of each mesh vertex, the
/// patch of each face and the input ids of the selected triangles.
fn cut(surface: &Surface, selected: &[bool]) -> (HalfEdgeMesh, Vec<u32>, Vec<u32>, Vec<u32>) {
    let sel: Vec<u32> = (0..surface.triangles.len() as u32)
        .filter(|&t| selected[t as usize])
        .collect();
    let tris: Vec<[u32; 3]> = sel.iter().map(|&t| surface.triangles[t as usize]).collect();
    let em = EdgeMap::build(&tris);
    // Disjoint sets over corners 3·t + k.
    let mut corners = UnionFind::new(3 * tris.len());
    let corner_of = |t: u32, v: u32| -> u32 {
        let k = tris[t as usize].iter().position(|&w| w == v).unwrap_or(0);
        3 * t + k as u32
    };
    // Corners at an end of a non-manifold or inconsistent edge are never
    // glued: the fans there could otherwise join into an edge used thrice.
    let mut bad = vec![false; surface.points.len()];
    for e in 0..em.n_edges() {
        let u = em.uses_of(e);
        if u.len() > 2 || (u.len() == 2 && u[0].forward == u[1].forward) {
            let (lo, hi) = em.ends[e];
            bad[lo as usize] = true;
            bad[hi as usize] = true;
        }
    }
    for e in 0..em.n_edges() {
        let u = em.uses_of(e);
        if u.len() != 2 || u[0].forward == u[1].forward {
            continue;
        }
        let (lo, hi) = em.ends[e];
        for v in [lo, hi] {
            if bad[v as usize] {
                continue;
            }
            corners.union(
                corner_of(u[0].triangle, v) as usize,
                corner_of(u[1].triangle, v) as usize,
            );
        }
    }
    let mut class = vec![NONE; 3 * tris.len()];
    let mut orig = Vec::new();
    let mut pos = Vec::new();
    let mut htris = Vec::with_capacity(tris.len());
    for (t, tri) in tris.iter().enumerate() {
        let mut ht = [0u32; 3];
        for k in 0..3 {
            let r = corners.find(3 * t + k);
            if class[r] == NONE {
                class[r] = orig.len() as u32;
                orig.push(tri[k]);
                pos.push(surface.points[tri[k] as usize]);
            }
            ht[k] = class[r];
        }
        htris.push(ht);
    }
    let f_patch = sel.iter().map(|&t| surface.patch[t as usize]).collect();
    (
        HalfEdgeMesh::from_triangles(pos, &htris),
        orig,
        f_patch,
        sel,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An open 0.2 × 0.1 rectangle of two triangles.
    fn plate() -> Surface {
        Surface {
            points: vec![
                DVec3::ZERO,
                DVec3::new(0.2, 0.0, 0.0),
                DVec3::new(0.2, 0.1, 0.0),
                DVec3::new(0.0, 0.1, 0.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            patch: vec![0, 0],
            patch_names: vec!["plate".into()],
        }
    }

    /// The estimate is the area over a target-sized equilateral triangle;
    /// a run allowed fewer triangles than it must make stops with an error
    /// that says how many, the limit and where, instead of running on: at
    /// the end, or on the way before it makes `SPLIT_HEADROOM` times the
    /// limit.
    #[test]
    fn a_run_past_its_bound_stops_with_an_error() {
        let s = plate();
        let params = RemeshParams::uniform(&s, 0.004);
        let (out, rep) = remesh(&s, &params).unwrap();
        let area_estimate = 0.02 / (3f64.sqrt() / 4.0 * 0.004 * 0.004);
        assert!((rep.estimated_triangles / area_estimate - 1.0).abs() < 1e-9);
        assert!((out.triangles.len() as f64) < MAX_GROWTH * rep.estimated_triangles);
        let err = remesh_bounded(&s, &params, 0.5).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, RemeshError::Runaway { faces, limit, .. }
                if faces as f64 > limit && faces as f64 <= ops::SPLIT_HEADROOM as f64 * limit),
            "{msg}"
        );
        assert!(msg.contains("stopped at") && msg.contains("0.5x"), "{msg}");
    }

    /// Splitting the long open edges of a coarse plate as curves keeps the
    /// rim on the input's edges and the corners where they were.
    #[test]
    fn open_edges_are_remeshed_as_curves() {
        let s = plate();
        let (out, _) = remesh(&s, &RemeshParams::uniform(&s, 0.02)).unwrap();
        let em = EdgeMap::build(&out.triangles);
        let rim: Vec<usize> = (0..em.n_edges())
            .filter(|&e| em.uses_of(e).len() == 1)
            .collect();
        // 0.6 of perimeter at about 0.02 a piece.
        assert!((20..=45).contains(&rim.len()), "{} rim edges", rim.len());
        for &e in &rim {
            let (a, b) = em.ends[e];
            let (pa, pb) = (out.points[a as usize], out.points[b as usize]);
            assert!(pa.distance(pb) <= 4.0 / 3.0 * 0.02 + 1e-12);
            let on_rim = |p: DVec3| p.x == 0.0 || p.x == 0.2 || p.y == 0.0 || p.y == 0.1;
            assert!(on_rim(pa) && on_rim(pb), "{pa} {pb}");
        }
        for p in &s.points {
            assert!(out.points.contains(p), "corner {p} lost");
        }
    }
}
