//! Quad recombination of the layered wall: pairs of wall triangles that
//! share an edge are merged into one quad where the quad is well shaped, so
//! that the layers over it are hexahedra instead of two columns of prisms.
//!
//! The pairing is a matching on the dual graph of the layered faces: an edge
//! is a candidate when the two triangles are layered on the same side, lie
//! on one patch, meet at a manifold edge of the layered set, and make a quad
//! whose corner angles, warp (fold across either diagonal), edge aspect and
//! area ratio are within [`QuadParams`], across an edge that is a ridge (or
//! flat) seen from the layered side. A feature edge folds more than the
//! warp limit allows, so no quad spans one; a size change shows as an area
//! ratio or aspect over the limit, so triangles stay there. The matching is
//! greedy by quality, then grown by short augmenting paths (each turns an
//! alternating chain of k pairs and two unmatched ends into k + 1 pairs), so
//! that isolated triangles are few. Pure topology plus metrics: no cell is
//! made here.

use super::topology::{Topology, NONE};
use super::LayerParams;
use crate::geom::predicates::orient3d;
use crate::surface::Surface;
use glam::DVec3;

/// When two wall triangles make an acceptable quad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadParams {
    /// Every corner angle of the quad lies in `[min_angle, 180 - min_angle]`
    /// degrees.
    pub min_angle: f64,
    /// Largest angle (degrees) between the normals of the two triangles of
    /// either diagonal split: how far the quad is from planar.
    pub max_warp: f64,
    /// Longest over shortest quad edge.
    pub max_aspect: f64,
    /// Larger over smaller area of the two triangles.
    pub max_area_ratio: f64,
    /// Least share of a patch's layered area the quads must cover for the
    /// patch to keep them (faces that may not pair, at fans or kept as
    /// triangles by the caller, not counted); below it the patch stays all
    /// triangles.
    pub min_patch_share: f64,
    /// Least height of a hexahedral column's outermost layer over the mean
    /// edge of its top (see `assemble`): below it the pair stays two
    /// columns of prisms. The tets on each half of a split top see the
    /// column's centre a sixth of the quad aside, and under a thin last
    /// layer nothing below the face makes up for it.
    pub min_top_ratio: f64,
    /// Under a top thinner than `min_top_ratio`, make the pair's hexahedra
    /// all the same and leave their top whole, for a pyramid the pipeline
    /// puts on it once the octree is known (`pyramids`); where none fits
    /// the pair stays prisms.
    pub pyramids: bool,
}

/// The default [`QuadParams::min_top_ratio`]. Measured on SUBOFF (wall
/// size 0.04, ten layers, growth 1.3) against the same hull with prisms,
/// the last layer over the size: 0.027 gave 67.7° max non-orthogonality
/// against 59.9°, 0.053 62.4° against 60.2°, 0.11 62.8° against 56.9°, 0.16
/// 61.4° (half the squares hexahedra); 0.21 gave 59.0° against 58.4°, and
/// the built-in sphere's 0.29 is as good as its prisms.
pub const MIN_TOP_RATIO: f64 = 0.2;

impl Default for QuadParams {
    fn default() -> Self {
        QuadParams {
            min_angle: 65.0,
            max_warp: 15.0,
            max_aspect: 3.0,
            max_area_ratio: 2.0,
            min_patch_share: 0.5,
            min_top_ratio: MIN_TOP_RATIO,
            pyramids: true,
        }
    }
}

/// A recombined quad of the wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad {
    /// The two surface triangles it replaces.
    pub triangles: [u32; 2],
    /// Surface vertex ids, counter-clockwise seen from the layered side;
    /// corners 0 and 2 are the ends of the shared (dropped) edge.
    pub v: [u32; 4],
    /// Quality in (0, 1]: 1 for a square, falling with the largest corner
    /// angle's distance from 90°.
    pub quality: f64,
}

/// Shape of the quad `p` (counter-clockwise corners): its quality in
/// (0, 1], or `None` when it fails one of `qp`'s limits (or is not convex).
pub fn quad_quality(p: [DVec3; 4], qp: &QuadParams) -> Option<f64> {
    let tri_n = |a: DVec3, b: DVec3, c: DVec3| (b - a).cross(c - a);
    // Both diagonal splits: (0,1,2)+(0,2,3) and (1,2,3)+(1,3,0).
    let n = [
        tri_n(p[0], p[1], p[2]),
        tri_n(p[0], p[2], p[3]),
        tri_n(p[1], p[2], p[3]),
        tri_n(p[1], p[3], p[0]),
    ];
    if n.iter().any(|m| m.length().is_nan() || m.length() <= 0.0) {
        return None;
    }
    // The dropped edge 0-2 must be a ridge or flat seen from the layered
    // side (corner 3 not above the plane of 0, 1, 2; exact): the front
    // over the quad is split along it, and across a valley the frontal
    // mesher may lay one flat tetrahedron on both halves.
    if orient3d(p[0], p[1], p[2], p[3]) > 0.0 {
        return None;
    }
    let warp = n[0].angle_between(n[1]).max(n[2].angle_between(n[3]));
    if warp.to_degrees() > qp.max_warp {
        return None;
    }
    // Convex: every corner triangle turns the same way as the quad.
    let mean = n[0] + n[1];
    if n.iter().any(|m| m.dot(mean) <= 0.0) {
        return None;
    }
    let (a0, a1) = (n[0].length(), n[1].length());
    if a0.max(a1) > qp.max_area_ratio * a0.min(a1) {
        return None;
    }
    let len: [f64; 4] = std::array::from_fn(|i| p[i].distance(p[(i + 1) % 4]));
    let (lo, hi) = len
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
    if hi > qp.max_aspect * lo {
        return None;
    }
    let mut worst = 0.0f64;
    for i in 0..4 {
        let (prev, next) = (p[(i + 3) % 4] - p[i], p[(i + 1) % 4] - p[i]);
        let ang = prev.angle_between(next).to_degrees();
        if ang < qp.min_angle || ang > 180.0 - qp.min_angle {
            return None;
        }
        worst = worst.max((ang - 90.0).abs());
    }
    Some(1.0 - worst / 90.0)
}

/// The quad of faces `f` and `g` of `topo` across side `k` of `f`, as
/// surface vertices counter-clockwise with the shared edge's ends at 0 and
/// 2, or `None` when `g` is not `f`'s same-side neighbour there or the four
/// corners are not four distinct columns.
pub(super) fn quad_of(topo: &Topology, f: usize, k: usize) -> Option<[u32; 4]> {
    let of = &topo.faces[f];
    let g = of.nbr[k];
    if g == NONE {
        return None;
    }
    let og = &topo.faces[g as usize];
    let (a, b, c) = (k, (k + 1) % 3, (k + 2) % 3);
    let l = (0..3).find(|&l| og.col[l] == of.col[b] && og.col[(l + 1) % 3] == of.col[a])?;
    let d = (l + 2) % 3;
    if of.col.contains(&og.col[d]) {
        return None;
    }
    Some([of.v[a], og.v[d], of.v[b], of.v[c]])
}

/// The faces of `topo` the matching must leave as triangles: those the
/// caller keeps (`keep`, by index, missing ones false) and every face with
/// a corner on a column that fans (`col_groups[c] > 1`: the column has one
/// ray per face group round a sharp convex edge or corner, so its
/// extrusion direction is not shared by the faces round it).
///
/// A hexahedral column there meets the fan's edge prisms and its thin arc
/// strips, where the cavity's tetrahedra are already the mesh's worst, and
/// its centre lies a third of a half-quad sideways of each front
/// triangle's, which leaves the fill's boundary faces there less
/// orthogonal still. Measured on the flanged ring of `tests/tetra_cad.rs`:
/// with hexahedra beside the rim's fans one face of skewness 5.0 and
/// 77.4° non-orthogonality (checkMesh fails); with prisms beside the fans
/// (quads elsewhere) 3.55 and 76.1°, the figures of no quads at all.
pub(super) fn kept_faces(topo: &Topology, keep: &[bool], col_groups: &[u32]) -> Vec<bool> {
    topo.faces
        .iter()
        .enumerate()
        .map(|(f, of)| {
            keep.get(f).copied().unwrap_or(false)
                || of.col.iter().any(|&c| col_groups[c as usize] > 1)
        })
        .collect()
}

/// The matching: for each face of `topo`, the face it is paired with, or
/// [`NONE`]; faces flagged in `keep` (by index, missing ones false) stay
/// unpaired.
pub(super) fn recombine_topology(
    surface: &Surface,
    topo: &Topology,
    qp: &QuadParams,
    keep: &[bool],
) -> Vec<u32> {
    let kept = |f: usize| keep.get(f).copied().unwrap_or(false);
    let nf = topo.faces.len();
    let pts = &surface.points;
    // Candidate edges of the dual graph: (quality, f, g), f < g.
    let mut cand: Vec<(f64, u32, u32)> = Vec::new();
    // Per face, its acceptable partners.
    let mut adj: Vec<[u32; 3]> = vec![[NONE; 3]; nf];
    for (f, (of, partners)) in topo.faces.iter().zip(adj.iter_mut()).enumerate() {
        if kept(f) {
            continue;
        }
        for (k, partner) in partners.iter_mut().enumerate() {
            let g = of.nbr[k];
            if g == NONE || kept(g as usize) || topo.faces[g as usize].patch != of.patch {
                continue;
            }
            let Some(v) = quad_of(topo, f, k) else {
                continue;
            };
            let Some(q) = quad_quality(v.map(|i| pts[i as usize]), qp) else {
                continue;
            };
            *partner = g;
            if (f as u32) < g {
                cand.push((q, f as u32, g));
            }
        }
    }
    // Greedy by quality; ties by face index, so the result is reproducible.
    cand.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut mate = vec![NONE; nf];
    for &(_, f, g) in &cand {
        if mate[f as usize] == NONE && mate[g as usize] == NONE {
            mate[f as usize] = g;
            mate[g as usize] = f;
        }
    }
    augment(&adj, &mut mate);
    drop_scattered(surface, topo, qp.min_patch_share, keep, &mut mate);
    mate
}

/// Unpairs every face of a patch whose quads cover less than `share` of its
/// layered area, not counting the faces flagged in `keep` (by index,
/// missing ones false), which never pair: the ring of faces round a box's
/// fanned edges must not take the quads off its sides. A patch of near-equilateral triangles (remeshed, or rings
/// staggered by half a step) pairs only here and there, where a pair's
/// angles happen to fall within the window: those few quads save few cells,
/// and each is a hexahedral column among prisms whose mixed front measured
/// worse (the SUBOFF half-hull example at a 65° window: 19% of the area in
/// quads, max non-orthogonality 66.2° against 57.3° over triangles alone).
fn drop_scattered(surface: &Surface, topo: &Topology, share: f64, keep: &[bool], mate: &mut [u32]) {
    let n_patch = topo
        .faces
        .iter()
        .map(|f| f.patch as usize + 1)
        .max()
        .unwrap_or(0);
    let mut total = vec![0.0f64; n_patch];
    let mut paired = vec![0.0f64; n_patch];
    for (f, of) in topo.faces.iter().enumerate() {
        if keep.get(f).copied().unwrap_or(false) {
            continue;
        }
        let [a, b, c] = of.v.map(|i| surface.points[i as usize]);
        let area = 0.5 * (b - a).cross(c - a).length();
        total[of.patch as usize] += area;
        if mate[f] != NONE {
            paired[of.patch as usize] += area;
        }
    }
    for p in (0..n_patch).filter(|&p| total[p] > 0.0) {
        tracing::debug!(
            "quads: patch {p}: {:.1}% of the layered area in quads{}",
            100.0 * paired[p] / total[p],
            if paired[p] < share * total[p] {
                ", under the share: kept as triangles"
            } else {
                ""
            }
        );
    }
    for (f, of) in topo.faces.iter().enumerate() {
        let p = of.patch as usize;
        if paired[p] < share * total[p] {
            mate[f] = NONE;
        }
    }
}

/// Longest alternating path (in faces) [`augment`] searches.
const AUGMENT_DEPTH: usize = 12;

/// Grows the matching `mate` over the graph `adj` by augmenting paths of
/// bounded length: from an unmatched face, free edge, matched edge, free
/// edge ... to another unmatched face; flipping the path adds one pair.
fn augment(adj: &[[u32; 3]], mate: &mut [u32]) {
    let nf = adj.len();
    let mut on_path = vec![false; nf];
    let mut path: Vec<u32> = Vec::new();
    for _pass in 0..3 {
        let mut grown = false;
        for s in 0..nf {
            if mate[s] != NONE || adj[s].iter().all(|&g| g == NONE) {
                continue;
            }
            path.clear();
            path.push(s as u32);
            on_path[s] = true;
            let found = search(adj, mate, &mut on_path, &mut path);
            for &p in &path {
                on_path[p as usize] = false;
            }
            if found {
                // path = s, x1, m1, x2, m2, ..., t: pair (s,x1), (m1,x2), ...
                for pair in path.chunks(2) {
                    mate[pair[0] as usize] = pair[1];
                    mate[pair[1] as usize] = pair[0];
                }
                grown = true;
            }
        }
        if !grown {
            return;
        }
    }
}

/// Depth-first search for an augmenting path continuing `path` (whose last
/// face is unmatched or reached by a matched edge); true with the full path
/// in `path`.
fn search(adj: &[[u32; 3]], mate: &[u32], on_path: &mut [bool], path: &mut Vec<u32>) -> bool {
    if path.len() >= AUGMENT_DEPTH {
        return false;
    }
    let u = *path.last().unwrap();
    for &x in &adj[u as usize] {
        if x == NONE || on_path[x as usize] {
            continue;
        }
        let m = mate[x as usize];
        if m == NONE {
            path.push(x);
            return true;
        }
        if on_path[m as usize] {
            continue;
        }
        path.push(x);
        path.push(m);
        on_path[x as usize] = true;
        on_path[m as usize] = true;
        if search(adj, mate, on_path, path) {
            return true;
        }
        path.truncate(path.len() - 2);
        on_path[x as usize] = false;
        on_path[m as usize] = false;
    }
    false
}

/// The quads the wall of `params.faces` of `surface` recombines into with
/// `qp`: each pair of triangles, its corners and quality. The layer stage
/// matches the same way but first leaves the faces at fanned columns out
/// ([`kept_faces`]), and keeps a pair as triangles (prisms) where its
/// hexahedra would not be valid.
pub fn recombine(surface: &Surface, params: &LayerParams, qp: &QuadParams) -> Vec<Quad> {
    let topo = Topology::build(surface, params);
    let mate = recombine_topology(surface, &topo, qp, &params.keep_triangles);
    let mut out = Vec::new();
    for (f, &g) in mate.iter().enumerate() {
        if g == NONE || (g as usize) < f {
            continue;
        }
        let k = (0..3).find(|&k| topo.faces[f].nbr[k] == g).unwrap();
        let v = quad_of(&topo, f, k).unwrap();
        let quality = quad_quality(v.map(|i| surface.points[i as usize]), qp).unwrap();
        out.push(Quad {
            triangles: [topo.faces[f].tri, topo.faces[g as usize].tri],
            v,
            quality,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::LayerSpec;

    /// An n × n grid of unit squares, each split into two triangles.
    fn grid(n: usize, skew: f64) -> Surface {
        let mut points = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                points.push(DVec3::new(i as f64 + skew * j as f64, j as f64, 0.0));
            }
        }
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        Surface::one_patch(points, triangles, "wall")
    }

    fn params(s: &Surface) -> LayerParams {
        LayerParams::all_faces(s, LayerSpec::geometric(2, 0.01, 1.2))
    }

    #[test]
    fn split_squares_recombine_into_the_squares() {
        let s = grid(6, 0.0);
        let q = recombine(&s, &params(&s), &QuadParams::default());
        assert_eq!(q.len(), 36);
        for quad in &q {
            assert!((quad.quality - 1.0).abs() < 1e-12, "{quad:?}");
            // The dropped edge is the squares' diagonal.
            let (a, c) = (s.points[quad.v[0] as usize], s.points[quad.v[2] as usize]);
            assert!((a.distance(c) - 2f64.sqrt()).abs() < 1e-12);
        }
    }

    #[test]
    fn sheared_grid_pairs_only_across_the_good_diagonal_or_not_at_all() {
        // Sheared by 1.5: the squares become parallelograms with 34° corners,
        // under the 45° limit; the other pairing makes worse quads still.
        let s = grid(4, 1.5);
        assert!(recombine(&s, &params(&s), &QuadParams::default()).is_empty());
    }

    #[test]
    fn no_quad_across_a_patch_seam_or_a_fold() {
        let mut s = grid(4, 0.0);
        // Left half one patch, right half another: the seam runs along x = 2.
        for (t, tri) in s.triangles.iter().enumerate() {
            let x = tri.iter().map(|&v| s.points[v as usize].x).sum::<f64>() / 3.0;
            s.patch[t] = (x > 2.0) as u32;
        }
        s.patch_names.push("other".into());
        // Fold the sheet by 40° along y = 2.
        for p in s.points.iter_mut() {
            if p.y > 2.0 {
                let d = p.y - 2.0;
                let a = 40f64.to_radians();
                p.y = 2.0 + d * a.cos();
                p.z = d * a.sin();
            }
        }
        let q = recombine(&s, &params(&s), &QuadParams::default());
        assert!(!q.is_empty());
        for quad in &q {
            let [t, u] = quad.triangles;
            assert_eq!(s.patch[t as usize], s.patch[u as usize]);
            let cy = |t: u32| {
                s.triangles[t as usize]
                    .iter()
                    .map(|&v| s.points[v as usize].y)
                    .sum::<f64>()
            };
            assert_eq!(cy(t) > 6.0, cy(u) > 6.0, "quad across the fold: {quad:?}");
        }
    }

    /// A strip of `k` rhombi of 60°/120° (two equilateral triangles each).
    fn rhombus_strip(k: usize) -> Surface {
        let h = 3f64.sqrt() / 2.0;
        let mut points = Vec::new();
        for i in 0..=k {
            points.push(DVec3::new(i as f64, 0.0, 0.0));
            points.push(DVec3::new(i as f64 + 0.5, h, 0.0));
        }
        let mut triangles = Vec::new();
        for i in 0..k as u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            triangles.push([a, b, d]);
            triangles.push([b, c, d]);
        }
        Surface::one_patch(points, triangles, "wall")
    }

    #[test]
    fn rhombi_of_equilateral_triangles_are_refused() {
        let s = rhombus_strip(6);
        let qp = QuadParams {
            min_patch_share: 0.0,
            ..QuadParams::default()
        };
        assert!(recombine(&s, &params(&s), &qp).is_empty());
        // The old 45° window took them.
        let wide = QuadParams {
            min_angle: 45.0,
            ..qp
        };
        assert!(!recombine(&s, &params(&s), &wide).is_empty());
    }

    #[test]
    fn a_patch_mostly_left_as_triangles_keeps_no_quads() {
        // Two squares (split) beside a strip of rhombi, one patch: the
        // squares are under half the area, so the patch stays triangles;
        // with no share asked, the squares pair.
        let mut s = rhombus_strip(6);
        let base = s.points.len() as u32;
        for (x, y) in [
            (-2.0, 0.0),
            (-1.0, 0.0),
            (-2.0, 1.0),
            (-1.0, 1.0),
            (0.0, 1.0),
        ] {
            s.points.push(DVec3::new(x, y, 0.0));
        }
        // Squares (-2..-1) and (-1..0) by the strip's first point (0, 0).
        let (p00, p10, p01, p11, p21) = (base, base + 1, base + 2, base + 3, base + 4);
        s.triangles.extend([
            [p00, p10, p11],
            [p00, p11, p01],
            [p10, 0, p21],
            [p10, p21, p11],
        ]);
        s.patch.extend([0; 4]);
        assert!(recombine(&s, &params(&s), &QuadParams::default()).is_empty());
        let all = QuadParams {
            min_patch_share: 0.0,
            ..QuadParams::default()
        };
        assert_eq!(recombine(&s, &params(&s), &all).len(), 2);
    }

    #[test]
    fn kept_triangles_are_never_paired() {
        let s = grid(3, 0.0);
        let mut p = params(&s);
        // Keep the first square's two triangles and one of the second's.
        p.keep_triangles = vec![false; s.triangles.len()];
        for f in [0, 1, 2] {
            p.keep_triangles[f] = true;
        }
        let q = recombine(&s, &p, &QuadParams::default());
        assert_eq!(q.len(), 9 - 2);
        for quad in &q {
            assert!(quad.triangles.iter().all(|&t| t > 2), "{quad:?}");
        }
    }

    #[test]
    fn faces_at_a_fanned_column_are_kept_as_triangles() {
        // A 3 x 3 grid whose inner vertex (1, 1) fans: its six faces (both
        // of the two squares whose diagonal ends there, one of each of two
        // others) stay triangles, and the caller's kept face 17; no other.
        let s = grid(3, 0.0);
        let p = params(&s);
        let topo = Topology::build(&s, &p);
        let fanned = 4 + 1; // vertex id of (1, 1)
        let groups: Vec<u32> = topo
            .col_vertex
            .iter()
            .map(|&v| if v == fanned { 2 } else { 1 })
            .collect();
        let mut keep = vec![false; 18];
        keep[17] = true;
        let kept = kept_faces(&topo, &keep, &groups);
        for (f, of) in topo.faces.iter().enumerate() {
            let at_fan = of.v.contains(&fanned);
            assert_eq!(kept[f], at_fan || f == 17, "face {f}: {:?}", of.v);
        }
        assert_eq!(kept.iter().filter(|&&k| k).count(), 6 + 1);
    }

    #[test]
    fn faces_that_may_not_pair_do_not_count_against_the_share() {
        // A 4 x 4 grid with its outer ring of squares kept as triangles (as
        // round a box's fanned edges): the four inner squares are a quarter
        // of the area, but all of the area that may pair, so they stay quads.
        let s = grid(4, 0.0);
        let mut p = params(&s);
        p.keep_triangles = s
            .triangles
            .iter()
            .map(|t| {
                t.iter().any(|&v| {
                    let q = s.points[v as usize];
                    q.x == 0.0 || q.y == 0.0 || q.x == 4.0 || q.y == 4.0
                })
            })
            .collect();
        let q = recombine(&s, &p, &QuadParams::default());
        assert_eq!(q.len(), 4);
    }

    #[test]
    fn augmenting_paths_pair_what_greedy_leaves() {
        // A strip of 2k triangles alternating up and down: greedy by quality
        // can strand triangles, augmenting leaves none unpaired.
        let k = 5;
        let mut points = Vec::new();
        for i in 0..=k {
            points.push(DVec3::new(i as f64, 0.0, 0.0));
            points.push(DVec3::new(i as f64 + 0.1 * (i % 3) as f64, 1.0, 0.0));
        }
        let mut triangles = Vec::new();
        for i in 0..k as u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
        let s = Surface::one_patch(points, triangles, "wall");
        let q = recombine(&s, &params(&s), &QuadParams::default());
        assert_eq!(q.len(), k);
    }
}
