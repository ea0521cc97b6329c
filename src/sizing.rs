//! The size field: target edge length at any point of the domain.
//!
//! Every source of size (a wall triangle, a refinement zone) prescribes a
//! size `s₀` on itself, and the size grows away from it at the gradation
//! `g`. With consecutive cells growing by `g` (`s_{n+1} = g·s_n`) and cell
//! `n + 1` starting where cell `n` ends (`d_{n+1} = d_n + s_n`), we get
//! `s_{n+1} − s_n = (g − 1)(d_{n+1} − d_n)`: the size is *linear* in the
//! distance, `s(d) = s₀ + (g − 1)·d`. The field is the minimum over all
//! sources, capped by the largest size:
//!
//! `s(p) = min(max_size, min_src s_src + (g − 1)·dist(p, src))`,
//!
//! optionally with a flat band along the walls (`wall_band`, in wall sizes,
//! plus `wall_offset`, a distance per patch: the layer stack's thickness): a
//! wall triangle then gives `s_t + (g − 1)·max(0, d − band·s_t − offset)`.
//!
//! It is `(g − 1)`-Lipschitz, which is what makes the conservative ball
//! bound [`SizeField::min_in_ball`] valid: over a ball of radius `r`
//! around `c` the field is at least `min_src s_src + (g − 1)·max(0, d − r)`.
//!
//! Wall sizes are per triangle: the patch size, optionally lowered by
//! surface curvature (cells per radian) and narrow gaps (cells across).
//! Queries stay cheap by grouping triangles into quarter-octave size bins,
//! each with its own BVH, and asking each bin's BVH for its nearest
//! triangle only within the distance that could still beat the best size
//! found so far.

use crate::geom::{triangle, Aabb, Bvh, DVec3};
use crate::surface::{edges::EdgeMap, Surface};
use rustc_hash::FxHashMap;
use thiserror::Error;

/// Bad sizing input.
#[derive(Debug, Error, PartialEq)]
pub enum SizingError {
    #[error(
        "gradation must be > 1 (got {0}); it is the growth factor per cell away from the wall"
    )]
    Gradation(f64),
    #[error("max_size must be positive and finite (got {0})")]
    MaxSize(f64),
    #[error("wall_size has {got} entries but the surface has {patches} patches (give one per patch, or one for all)")]
    WallSizeCount { got: usize, patches: usize },
    #[error("wall size of patch {patch} must be positive and finite (got {size})")]
    WallSize { patch: usize, size: f64 },
    #[error("refinement zone {zone}: {what}")]
    Zone { zone: usize, what: String },
    #[error("{what} refinement: {field} must be positive and finite (got {value})")]
    Refinement {
        what: &'static str,
        field: &'static str,
        value: f64,
    },
    #[error("triangle {0} uses a vertex that does not exist")]
    BadTriangle(usize),
}

/// Shape of a refinement zone.
#[derive(Clone, Debug, PartialEq)]
pub enum ZoneShape {
    Box {
        min: DVec3,
        max: DVec3,
    },
    Sphere {
        centre: DVec3,
        radius: f64,
    },
    /// Finite cylinder with flat caps, axis from `a` to `b`.
    Cylinder {
        a: DVec3,
        b: DVec3,
        radius: f64,
    },
}

/// The source that sets the size field at a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SizeSource {
    MaxSize,
    /// Refinement zone, by index.
    Zone(usize),
    Wall,
}

/// A region of space with its own target size (which also grades out).
#[derive(Clone, Debug, PartialEq)]
pub struct RefinementZone {
    pub shape: ZoneShape,
    pub size: f64,
}

/// Refine where the wall is curved: at least `cells_per_radian` cells per
/// radian of turning, but never below `min_size`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvatureRefinement {
    pub cells_per_radian: f64,
    pub min_size: f64,
}

/// Refine narrow gaps between facing walls: at least `cells_across`
/// cells across, but never below `min_size`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GapRefinement {
    pub cells_across: f64,
    pub min_size: f64,
}

/// Plain parameters of the size field (the config maps TOML onto this).
#[derive(Clone, Debug, PartialEq)]
pub struct SizingParams {
    /// Target size on the wall, one per surface patch, or a single value
    /// for all patches.
    pub wall_size: Vec<f64>,
    /// Growth factor per cell away from walls and zones (> 1).
    pub gradation: f64,
    /// The largest cell size anywhere.
    pub max_size: f64,
    /// Width, in wall sizes, of a band along the wall where the size stays
    /// at the wall size before it starts to grow (0 = grow at once). A band
    /// of a few sizes keeps octree level jumps away from the cavity, so the
    /// leaves facing the front all have about the front's size.
    pub wall_band: f64,
    /// Distance from the wall, one per patch or one for all (none: 0),
    /// over which the size stays at the wall size before the band and the
    /// growth: the boundary-layer stack's thickness, so the size is
    /// counted from the layer front the octree meets, not from the wall.
    pub wall_offset: Vec<f64>,
    /// The largest ratio of an octree leaf's edge to the size over it
    /// (≥ 1). Leaf edges come in powers of two; 1 keeps every leaf at or
    /// under the size (up to half of it), √2 takes the level nearest to
    /// the size in log scale, as snappyHexMesh's rounded surface level
    /// does, so a leaf meets a front triangle of about its own size.
    pub leaf_ratio: f64,
    pub zones: Vec<RefinementZone>,
    pub curvature: Option<CurvatureRefinement>,
    pub gap: Option<GapRefinement>,
}

impl Default for SizingParams {
    fn default() -> Self {
        SizingParams {
            wall_size: vec![],
            gradation: 1.2,
            max_size: 1.0,
            wall_band: 0.0,
            wall_offset: vec![],
            leaf_ratio: 1.0,
            zones: vec![],
            curvature: None,
            gap: None,
        }
    }
}

/// Triangles whose wall size falls into one quarter-octave bin.
#[derive(Clone, Debug)]
struct SizeBin {
    /// Smallest wall size in the bin.
    s_min: f64,
    /// Wall band of the bin's largest size plus the bin's wall offset (a
    /// lower bound of the field uses the widest band in the bin).
    band: f64,
    /// Wall size of each primitive, by primitive index.
    sizes: Vec<f64>,
    corners: Vec<[DVec3; 3]>,
    bvh: Bvh,
}

/// The size field: `min(max_size, min over sources of s + (g − 1)·d)`.
/// Plain data; build once, query from many threads.
#[derive(Clone, Debug)]
pub struct SizeField {
    slope: f64,
    max_size: f64,
    leaf_ratio: f64,
    zones: Vec<RefinementZone>,
    /// Bins ordered by increasing `s_min`.
    bins: Vec<SizeBin>,
    /// Wall size of every surface triangle after curvature and gap limits
    /// (kept for the tests; the bins hold what the field needs).
    #[cfg(test)]
    tri_size: Vec<f64>,
}

fn positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

fn zone_distance(shape: &ZoneShape, p: DVec3) -> f64 {
    match *shape {
        ZoneShape::Box { min, max } => Aabb::new(min, max).distance_squared(p).sqrt(),
        ZoneShape::Sphere { centre, radius } => (p.distance(centre) - radius).max(0.0),
        ZoneShape::Cylinder { a, b, radius } => {
            let axis = b - a;
            let len = axis.length();
            let u = axis / len;
            let t = (p - a).dot(u);
            let radial = ((p - a) - t * u).length();
            let dr = (radial - radius).max(0.0);
            let da = (-t).max(t - len).max(0.0);
            (dr * dr + da * da).sqrt()
        }
    }
}

fn validate_zone(i: usize, z: &RefinementZone) -> Result<(), SizingError> {
    let err = |what: &str| {
        Err(SizingError::Zone {
            zone: i,
            what: what.to_string(),
        })
    };
    if !positive(z.size) {
        return err(&format!(
            "size must be positive and finite (got {})",
            z.size
        ));
    }
    match z.shape {
        ZoneShape::Box { min, max } => {
            if !(min.is_finite() && max.is_finite() && min.cmple(max).all()) {
                return err("box needs finite min <= max on every axis");
            }
        }
        ZoneShape::Sphere { centre, radius } => {
            if !(centre.is_finite() && radius >= 0.0 && radius.is_finite()) {
                return err("sphere needs a finite centre and radius >= 0");
            }
        }
        ZoneShape::Cylinder { a, b, radius } => {
            if !a.is_finite() || !b.is_finite() || a == b {
                return err("cylinder needs two distinct finite axis end points");
            }
            if !(radius >= 0.0 && radius.is_finite()) {
                return err("cylinder radius must be >= 0 and finite");
            }
        }
    }
    Ok(())
}

impl SizeField {
    /// Builds the field from the wall `surface` and `params`. Errors name
    /// the offending parameter. An empty surface gives a field made of the
    /// zones and `max_size` only.
    pub fn new(surface: &Surface, params: &SizingParams) -> Result<SizeField, SizingError> {
        let g = params.gradation;
        if !(g > 1.0 && g.is_finite()) {
            return Err(SizingError::Gradation(g));
        }
        if !positive(params.max_size) {
            return Err(SizingError::MaxSize(params.max_size));
        }
        if !(params.wall_band >= 0.0 && params.wall_band.is_finite()) {
            return Err(SizingError::Refinement {
                what: "wall band",
                field: "wall_band",
                value: params.wall_band,
            });
        }
        if !(params.leaf_ratio >= 1.0 && params.leaf_ratio.is_finite()) {
            return Err(SizingError::Refinement {
                what: "octree leaf",
                field: "leaf_ratio (at least 1)",
                value: params.leaf_ratio,
            });
        }
        for (i, z) in params.zones.iter().enumerate() {
            validate_zone(i, z)?;
        }
        let n_tri = surface.triangles.len();
        let n_patch = surface.patch_names.len().max(
            surface
                .patch
                .iter()
                .map(|&p| p as usize + 1)
                .max()
                .unwrap_or(0),
        );
        let mut tri_size = Vec::with_capacity(n_tri);
        let mut tri_offset = Vec::with_capacity(n_tri);
        if n_tri > 0 {
            let ws = &params.wall_size;
            if !(ws.len() == 1 || ws.len() >= n_patch) {
                return Err(SizingError::WallSizeCount {
                    got: ws.len(),
                    patches: n_patch,
                });
            }
            for (p, &s) in ws.iter().enumerate() {
                if !positive(s) {
                    return Err(SizingError::WallSize { patch: p, size: s });
                }
            }
            let wo = &params.wall_offset;
            if !(wo.len() <= 1 || wo.len() >= n_patch) {
                return Err(SizingError::WallSizeCount {
                    got: wo.len(),
                    patches: n_patch,
                });
            }
            if let Some(&o) = wo.iter().find(|o| !(**o >= 0.0 && o.is_finite())) {
                return Err(SizingError::Refinement {
                    what: "wall",
                    field: "wall_offset",
                    value: o,
                });
            }
            for (t, tri) in surface.triangles.iter().enumerate() {
                if tri.iter().any(|&v| v as usize >= surface.points.len()) {
                    return Err(SizingError::BadTriangle(t));
                }
                let p = surface.patch.get(t).copied().unwrap_or(0) as usize;
                let s = if ws.len() == 1 { ws[0] } else { ws[p] };
                tri_size.push(s.min(params.max_size));
                tri_offset.push(match wo.len() {
                    0 => 0.0,
                    1 => wo[0],
                    _ => wo[p],
                });
            }
        }
        if let Some(c) = params.curvature {
            for (field, value) in [
                ("cells_per_radian", c.cells_per_radian),
                ("min_size", c.min_size),
            ] {
                if !positive(value) {
                    return Err(SizingError::Refinement {
                        what: "curvature",
                        field,
                        value,
                    });
                }
            }
            curvature_limit(surface, c, &mut tri_size);
        }
        let corners: Vec<[DVec3; 3]> = (0..n_tri).map(|t| surface.corners(t)).collect();
        if let Some(gp) = params.gap {
            for (field, value) in [("cells_across", gp.cells_across), ("min_size", gp.min_size)] {
                if !positive(value) {
                    return Err(SizingError::Refinement {
                        what: "gap",
                        field,
                        value,
                    });
                }
            }
            gap_limit(surface, &corners, gp, &mut tri_size);
        }
        // Quarter-octave bins, one set per wall offset: within a bin the
        // per-triangle offset (s_t − s_min)/(g − 1) is folded into the
        // distance (see `min_in_ball`).
        let mut by_bin: FxHashMap<(i64, u64), Vec<u32>> = FxHashMap::default();
        for (t, &s) in tri_size.iter().enumerate() {
            by_bin
                .entry(((4.0 * s.log2()).floor() as i64, tri_offset[t].to_bits()))
                .or_default()
                .push(t as u32);
        }
        let mut bins: Vec<SizeBin> = by_bin
            .into_iter()
            .map(|((_, offset), tris)| {
                let sizes: Vec<f64> = tris.iter().map(|&t| tri_size[t as usize]).collect();
                let cs: Vec<[DVec3; 3]> = tris.iter().map(|&t| corners[t as usize]).collect();
                let boxes: Vec<Aabb> = cs.iter().map(|c| Aabb::from_points(c.iter())).collect();
                SizeBin {
                    s_min: sizes.iter().copied().fold(f64::INFINITY, f64::min),
                    band: params.wall_band * sizes.iter().copied().fold(0.0, f64::max)
                        + f64::from_bits(offset),
                    sizes,
                    corners: cs,
                    bvh: Bvh::build(&boxes),
                }
            })
            .collect();
        bins.sort_by(|a, b| a.s_min.total_cmp(&b.s_min));
        Ok(SizeField {
            slope: g - 1.0,
            max_size: params.max_size,
            leaf_ratio: params.leaf_ratio,
            zones: params.zones.clone(),
            bins,
            #[cfg(test)]
            tri_size,
        })
    }

    /// Target size at `p`.
    #[inline]
    pub fn size_at(&self, p: DVec3) -> f64 {
        self.min_in_ball(p, 0.0, self.max_size)
    }

    /// What sets the field at `p`: `max_size`, a refinement zone (its
    /// index), or the walls (for reports that say which setting drives
    /// the cell count).
    pub fn source_at(&self, p: DVec3) -> SizeSource {
        let v = self.size_at(p);
        if v >= self.max_size {
            return SizeSource::MaxSize;
        }
        let k = self.slope;
        for (i, z) in self.zones.iter().enumerate() {
            if z.size + k * zone_distance(&z.shape, p) <= v {
                return SizeSource::Zone(i);
            }
        }
        SizeSource::Wall
    }

    /// The largest size anywhere.
    pub fn max_size(&self) -> f64 {
        self.max_size
    }

    /// How many times the size an octree leaf's edge may be
    /// ([`SizingParams::leaf_ratio`]).
    pub fn leaf_ratio(&self) -> f64 {
        self.leaf_ratio
    }

    /// Wall size of each surface triangle (patch size after curvature and
    /// gap limits).
    #[cfg(test)]
    pub fn triangle_sizes(&self) -> &[f64] {
        &self.tri_size
    }

    /// A lower bound of the field over the ball of radius `r` around `c`,
    /// or `cap` if the bound is at least `cap` (so callers that only ask
    /// "is the field below h here?" pass `cap = h` and the search stays
    /// local). Never above the true minimum over the ball.
    pub fn min_in_ball(&self, c: DVec3, r: f64, cap: f64) -> f64 {
        let k = self.slope;
        let mut best = cap.min(self.max_size);
        for z in &self.zones {
            if z.size < best {
                let s = z.size + k * (zone_distance(&z.shape, c) - r).max(0.0);
                best = best.min(s);
            }
        }
        for bin in &self.bins {
            if bin.s_min >= best {
                break;
            }
            // The band widens the ball: s_t + k·max(0, d − band − r).
            let r = r + bin.band;
            // Only triangles closer than this can beat `best`.
            let reach = r + (best - bin.s_min) / k;
            // Distance plus the triangle's size offset is ≥ its distance,
            // so the BVH's box pruning stays valid.
            let found = bin.bvh.nearest(c, reach, |i| {
                let [a, b, cc] = bin.corners[i as usize];
                let d = triangle::closest_point(c, a, b, cc).distance(c);
                let f = d + (bin.sizes[i as usize] - bin.s_min) / k;
                f * f
            });
            if let Some((_, f2)) = found {
                // max(0, d + off − r) + s_min ≤ s_t + max(0, d − r): a lower bound.
                best = best.min(bin.s_min + k * (f2.sqrt() - r).max(0.0));
            }
        }
        best
    }

    /// True when the field's lower bound over the ball of radius `r` around
    /// `c` is below `h`: the same answer as `min_in_ball(c, r, h) < h`, but
    /// it stops at the first source that proves it, which makes it the
    /// cheap query for refinement decisions.
    pub fn below(&self, c: DVec3, r: f64, h: f64) -> bool {
        if self.max_size < h {
            return true;
        }
        let k = self.slope;
        for z in &self.zones {
            if z.size < h && z.size + k * (zone_distance(&z.shape, c) - r).max(0.0) < h {
                return true;
            }
        }
        for bin in &self.bins {
            if bin.s_min >= h {
                break;
            }
            let r = r + bin.band;
            // s_min + k·max(0, d + off − r) < h  ⇔  d + off < r + (h − s_min)/k.
            let reach = r + (h - bin.s_min) / k;
            let reach2 = reach * reach;
            let mut hit = false;
            bin.bvh.walk(
                |b| b.distance_squared(c) < reach2,
                |i| {
                    let [a, b, cc] = bin.corners[i as usize];
                    let off = (bin.sizes[i as usize] - bin.s_min) / k;
                    if off >= reach {
                        return true;
                    }
                    let lim = reach - off;
                    if bin.bvh.primitive_box(i).distance_squared(c) >= lim * lim {
                        return true;
                    }
                    if triangle::closest_point(c, a, b, cc).distance_squared(c) < lim * lim {
                        hit = true;
                        return false;
                    }
                    true
                },
            );
            if hit {
                return true;
            }
        }
        false
    }
}

/// The gradation that keeps at least `n` octree leaves of each edge
/// along a line leaving a flat wall before the next coarser edge, for
/// leaves up to `leaf_ratio` times the size (`n` ≥ 1).
///
/// With the size linear in the distance, `s(d) = s₀ + σ·d`, leaves of edge
/// `h` are kept where the size is between `h/ρ` and `2h/ρ`: a band
/// `h/(ρσ)` wide. The refinement tests a leaf's ball (half diagonal `0.87h`)
/// and leaves sit on their own grid, so the first leaf of edge `h` can start
/// up to `1.37h` past the band's start and the first of edge `2h` as early as
/// `0.73h` past its end: at least `1/(ρσ) − 0.64` leaves of edge `h` lie
/// between, an integer, so `1/(ρσ) = n − 0.3` gives `n` (about `n + 0.6`
/// on average, where a gradation of 1.2 gave 5.9).
pub fn gradation_for_cells_between_levels(n: f64, leaf_ratio: f64) -> f64 {
    1.0 + 1.0 / (leaf_ratio * (n - 0.3))
}

/// Lowers triangle sizes where neighbouring triangles turn: across an edge
/// with normals at angle `θ` and centroids `l` apart, the radius of
/// curvature is about `l/θ`, so `n` cells per radian need size `l/(θ·n)`.
fn curvature_limit(surface: &Surface, c: CurvatureRefinement, tri_size: &mut [f64]) {
    let edges = EdgeMap::build(&surface.triangles);
    let normal = |t: usize| {
        let [a, b, cc] = surface.corners(t);
        triangle::normal(a, b, cc)
    };
    let centroid = |t: usize| {
        let [a, b, cc] = surface.corners(t);
        (a + b + cc) / 3.0
    };
    for e in 0..edges.n_edges() {
        let uses = edges.uses_of(e);
        if uses.len() != 2 {
            continue;
        }
        let (t0, t1) = (uses[0].triangle as usize, uses[1].triangle as usize);
        let (n0, n1) = (normal(t0), normal(t1));
        if n0 == DVec3::ZERO || n1 == DVec3::ZERO {
            continue;
        }
        let theta = n0.cross(n1).length().atan2(n0.dot(n1));
        if theta <= 0.0 {
            continue;
        }
        let l = centroid(t0).distance(centroid(t1));
        let s = (l / (theta * c.cells_per_radian)).max(c.min_size);
        tri_size[t0] = tri_size[t0].min(s);
        tri_size[t1] = tri_size[t1].min(s);
    }
}

/// Lowers triangle sizes across narrow gaps: a ray from each triangle's
/// centroid along ± its normal that meets a facing triangle (normals
/// opposed, no shared vertex) at distance `w` limits the size to `w / N`.
fn gap_limit(surface: &Surface, corners: &[[DVec3; 3]], gp: GapRefinement, tri_size: &mut [f64]) {
    let boxes: Vec<Aabb> = corners
        .iter()
        .map(|c| Aabb::from_points(c.iter()))
        .collect();
    let bvh = Bvh::build(&boxes);
    let limits: Vec<f64> = (0..corners.len())
        .map(|t| {
            let [a, b, c] = corners[t];
            let n = triangle::normal(a, b, c);
            if n == DVec3::ZERO {
                return f64::INFINITY;
            }
            let o = (a + b + c) / 3.0;
            let tv = surface.triangles[t];
            let tmax = tri_size[t] * gp.cells_across;
            let mut best = f64::INFINITY;
            for dir in [n, -n] {
                let hit = bvh.ray_cast(o, dir, tmax, |i, tm| {
                    let u = surface.triangles[i as usize];
                    if u.iter().any(|v| tv.contains(v)) {
                        return None;
                    }
                    let [p, q, r] = corners[i as usize];
                    if triangle::normal(p, q, r).dot(n) > -0.5 {
                        return None;
                    }
                    triangle::ray_hit(o, dir, p, q, r, tm)
                });
                if let Some((_, w)) = hit {
                    best = best.min(w);
                }
            }
            best
        })
        .collect();
    for (t, w) in limits.into_iter().enumerate() {
        if w.is_finite() {
            tri_size[t] = tri_size[t].min((w / gp.cells_across).max(gp.min_size));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two unit squares facing each other at z = 0 and z = 0.1.
    fn two_plates() -> Surface {
        let mut s = Surface::default();
        for (z, flip) in [(0.0, false), (0.1, true)] {
            let b = s.points.len() as u32;
            for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                s.points.push(DVec3::new(x, y, z));
            }
            let (t0, t1) = ([b, b + 1, b + 2], [b, b + 2, b + 3]);
            if flip {
                s.triangles.push([t0[0], t0[2], t0[1]]);
                s.triangles.push([t1[0], t1[2], t1[1]]);
            } else {
                s.triangles.push(t0);
                s.triangles.push(t1);
            }
            s.patch.extend([0, 0]);
        }
        s.patch_names = vec!["wall".into()];
        s
    }

    /// The field of `s` with `p`, which must be valid.
    fn field(s: &Surface, p: SizingParams) -> SizeField {
        SizeField::new(s, &p).unwrap()
    }

    /// The field of [`two_plates`] with `p`, which must be valid.
    fn plates_field(p: SizingParams) -> SizeField {
        field(&two_plates(), p)
    }

    /// The `i`-th of a fixed spread of points round the plates.
    fn probe(i: usize) -> DVec3 {
        let t = i as f64;
        DVec3::new(
            (t * 0.37).fract() * 2.0 - 0.5,
            (t * 0.61).fract() * 2.0 - 0.5,
            (t * 0.23).fract() * 2.0 - 1.0,
        )
    }

    fn brute(s: &Surface, sizes: &[f64], k: f64, max: f64, p: DVec3) -> f64 {
        (0..s.triangles.len())
            .map(|t| {
                let [a, b, c] = s.corners(t);
                sizes[t] + k * triangle::closest_point(p, a, b, c).distance(p)
            })
            .fold(max, f64::min)
    }

    #[test]
    fn grows_linearly_from_the_wall() {
        let f = plates_field(SizingParams {
            wall_size: vec![0.01],
            max_size: 1.0,
            ..Default::default()
        });
        let p = DVec3::new(0.5, 0.5, -0.3);
        assert!((f.size_at(p) - (0.01 + 0.2 * 0.3)).abs() < 1e-12);
        assert_eq!(f.size_at(DVec3::new(0.5, 0.5, -100.0)), 1.0);
    }

    #[test]
    fn matches_brute_force_and_ball_bound_is_conservative() {
        let s = two_plates();
        let mut ws = vec![0.02];
        ws.push(0.05);
        let mut s2 = s.clone();
        s2.patch = vec![0, 0, 1, 1];
        s2.patch_names.push("other".into());
        let f = field(
            &s2,
            SizingParams {
                wall_size: ws,
                max_size: 0.5,
                gradation: 1.3,
                ..Default::default()
            },
        );
        for i in 0..200 {
            let p = probe(i);
            let want = brute(&s2, f.triangle_sizes(), 0.3, 0.5, p);
            // Within one quarter-octave bin the bound may be below the truth.
            let got = f.size_at(p);
            assert!(
                got <= want + 1e-12 && got >= want * 0.8 - 1e-12,
                "{got} {want}"
            );
            let r = 0.05;
            let ball = f.min_in_ball(p, r, 1.0);
            for d in [DVec3::X, -DVec3::Y, DVec3::Z, DVec3::ONE.normalize()] {
                let q = p + r * d;
                assert!(ball <= brute(&s2, f.triangle_sizes(), 0.3, 0.5, q) + 1e-12);
            }
        }
    }

    #[test]
    fn below_agrees_with_min_in_ball() {
        let mut s = two_plates();
        s.patch = vec![0, 0, 1, 1];
        s.patch_names.push("other".into());
        let f = field(
            &s,
            SizingParams {
                wall_size: vec![0.02, 0.033],
                max_size: 0.5,
                gradation: 1.25,
                zones: vec![RefinementZone {
                    shape: ZoneShape::Sphere {
                        centre: DVec3::new(0.2, 0.2, 0.5),
                        radius: 0.1,
                    },
                    size: 0.01,
                }],
                ..Default::default()
            },
        );
        let mut agree = 0;
        for i in 0..2000 {
            let p = probe(i);
            for (r, h) in [(0.0, 0.05), (0.03, 0.06), (0.1, 0.2), (0.2, 0.6)] {
                assert_eq!(f.below(p, r, h), f.min_in_ball(p, r, h) < h, "{p} {r} {h}");
                agree += f.below(p, r, h) as usize;
            }
        }
        assert!(agree > 500 && agree < 7500, "{agree}");
    }

    #[test]
    fn wall_band_delays_growth() {
        let f = plates_field(SizingParams {
            wall_size: vec![0.01],
            wall_band: 3.0,
            ..Default::default()
        });
        let at = |z: f64| f.size_at(DVec3::new(0.5, 0.5, -z));
        assert!((at(0.02) - 0.01).abs() < 1e-15);
        assert!((at(0.3) - (0.01 + 0.2 * 0.27)).abs() < 1e-12);
        assert!(f.below(DVec3::new(0.5, 0.5, -0.3), 0.0, 0.0641));
        assert!(!f.below(DVec3::new(0.5, 0.5, -0.3), 0.0, 0.0639));
    }

    #[test]
    fn wall_offset_holds_the_wall_size_over_the_layers() {
        let with_offset = |o: f64| {
            let p = SizingParams {
                wall_size: vec![0.01],
                wall_offset: vec![o],
                ..Default::default()
            };
            SizeField::new(&two_plates(), &p)
        };
        let f = with_offset(0.05).unwrap();
        let at = |z: f64| f.size_at(DVec3::new(0.5, 0.5, -z));
        assert!((at(0.04) - 0.01).abs() < 1e-15);
        assert!((at(0.3) - (0.01 + 0.2 * 0.25)).abs() < 1e-12);
        assert!(with_offset(-1.0).is_err());
    }

    #[test]
    fn gradation_keeps_the_asked_cells_between_levels() {
        // n − 0.3 bands of h/(ρσ): 1/(ρσ) = n − 0.3.
        let g = gradation_for_cells_between_levels(3.0, std::f64::consts::SQRT_2);
        assert!((1.0 / (std::f64::consts::SQRT_2 * (g - 1.0)) - 2.7).abs() < 1e-12);
        assert!(gradation_for_cells_between_levels(5.0, 1.0) < g);
    }

    #[test]
    fn zones_and_gap() {
        let f = plates_field(SizingParams {
            wall_size: vec![0.1],
            max_size: 1.0,
            zones: vec![RefinementZone {
                shape: ZoneShape::Cylinder {
                    a: DVec3::new(5.0, 0.0, 0.0),
                    b: DVec3::new(6.0, 0.0, 0.0),
                    radius: 0.5,
                },
                size: 0.01,
            }],
            gap: Some(GapRefinement {
                cells_across: 4.0,
                min_size: 0.001,
            }),
            ..Default::default()
        });
        assert!((f.size_at(DVec3::new(5.5, 0.3, 0.0)) - 0.01).abs() < 1e-15);
        assert!((f.size_at(DVec3::new(5.5, 1.5, 0.0)) - (0.01 + 0.2)).abs() < 1e-12);
        // Gap of 0.1 with 4 cells across: 0.025 on both plates.
        for &t in f.triangle_sizes() {
            assert!((t - 0.025).abs() < 1e-12, "{t}");
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let s = two_plates();
        let p = SizingParams {
            wall_size: vec![0.1],
            gradation: 1.0,
            ..Default::default()
        };
        assert_eq!(
            SizeField::new(&s, &p).unwrap_err(),
            SizingError::Gradation(1.0)
        );
        let p = SizingParams {
            wall_size: vec![0.1, 0.2, 0.3],
            ..Default::default()
        };
        assert!(SizeField::new(&s, &p).is_ok());
        let p = SizingParams {
            wall_size: vec![],
            ..Default::default()
        };
        assert!(matches!(
            SizeField::new(&s, &p),
            Err(SizingError::WallSizeCount { .. })
        ));
    }
}
