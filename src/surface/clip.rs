//! Clipping a surface to the closed domain box: a body that crosses a box
//! plane (a full hull with the domain cut at its centre plane) keeps only
//! its part inside the box, and its open rim lies exactly on the planes.
//!
//! The box is clipped one plane at a time (x-min, x-max, y-min, …). For
//! each plane, vertices within a tiny tolerance of it are first snapped
//! onto it, so that no sliver is cut off a triangle that merely grazes the
//! plane. Then every vertex is classified by an exact comparison of its
//! coordinate with the plane value (in, on or out); triangles wholly in or
//! on are kept, triangles wholly out or on are dropped (a triangle lying in
//! the plane is dropped too: the plane becomes the boundary there), and a
//! triangle with corners on both sides is cut. The cut point of an edge is
//! computed once per edge, from its endpoints in the order of their vertex
//! ids, and its coordinate across the plane is set to the plane value
//! exactly; both triangles on the edge then share the same new vertex and
//! the surface stays watertight. A cut triangle leaves a triangle or a
//! quadrilateral inside; the quadrilateral is split along its shorter
//! diagonal.

use super::edges::EdgeMap;
use super::topology::Topology;
use super::Surface;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// Snapping tolerance, relative to the largest box extent.
const SNAP_REL: f64 = 1e-12;

/// The box planes in clipping order (x-min, x-max, y-min, …), as (axis, is
/// the max side).
const PLANES: [(usize, bool); 6] = [
    (0, false),
    (0, true),
    (1, false),
    (1, true),
    (2, false),
    (2, true),
];

/// What can go wrong when clipping a surface to a box.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ClipError {
    #[error(
        "domain box is invalid: min {min:?} must be finite and below max {max:?} on every axis"
    )]
    BadBox { min: DVec3, max: DVec3 },
    #[error("surface vertex {vertex} is not finite: {point:?}")]
    NonFinite { vertex: usize, point: DVec3 },
    #[error(
        "surface triangle {triangle} uses vertex {vertex}, but the surface has {n_points} vertices"
    )]
    BadIndex {
        triangle: usize,
        vertex: u32,
        n_points: usize,
    },
    #[error("surface has {triangles} triangles but {patches} patch labels")]
    PatchCount { triangles: usize, patches: usize },
    #[error(
        "body {shell} (patches {patches}; bounding box {:?} .. {:?}) has no part inside the domain box (it lies outside it, only touches its boundary, or encloses the whole box): move the body or change the domain",
        .bounds[0],
        .bounds[1]
    )]
    Outside {
        shell: usize,
        patches: String,
        /// The body's bounding box, min and max corners (boxed: keeps the
        /// error small on the happy path).
        bounds: Box<[DVec3; 2]>,
    },
}

/// The clipped surface and what clipping did.
#[derive(Clone, Debug)]
pub struct ClipResult {
    /// The part of the input inside the closed box, patch labels kept.
    /// Unused vertices are removed; the vertices kept stay in input order,
    /// followed by the cut points.
    pub surface: Surface,
    /// Input triangles that were split by at least one plane (and keep a
    /// piece).
    pub clipped: usize,
    /// Input triangles that left nothing: wholly outside, lying in a box
    /// plane, or cut into degenerate pieces only.
    pub dropped: usize,
    /// Input triangles kept unchanged.
    pub kept: usize,
    /// Input vertices moved onto a box plane by the snapping tolerance.
    pub snapped: usize,
    /// Degenerate (zero-area) pieces discarded.
    pub degenerate: usize,
    /// Open edges of the result lying in a box plane: the rim that the box
    /// plane closes.
    pub rim_edges: usize,
    /// Open edges of the result not in any box plane (open edges the input
    /// already had).
    pub other_open_edges: usize,
    /// Which box faces the result's rim lies on, in the order x-min, x-max,
    /// y-min, y-max, z-min, z-max.
    pub rim_faces: [bool; 6],
}

/// Clips `surface` to the closed box `[min, max]`: keeps what is inside,
/// splits triangles crossing a box plane along it, drops the rest.
///
/// Returns the clipped surface, whose new open rim lies exactly on the box
/// planes (the cut coordinate equals the plane value bit for bit), and
/// counts. Precondition: the surface is a consistent triangle set (indices
/// in range, finite points). Errors on a bad box, bad input, or a body
/// (connected shell) with no part inside the box.
pub fn clip_to_box(surface: &Surface, min: DVec3, max: DVec3) -> Result<ClipResult, ClipError> {
    validate(surface, min, max)?;
    let tol = SNAP_REL * (max - min).max_element();
    let mut work = Piece {
        points: surface.points.clone(),
        triangles: surface.triangles.clone(),
        origin: (0..surface.triangles.len() as u32).collect(),
    };
    let mut split = vec![false; surface.triangles.len()];
    let mut snapped = vec![false; surface.points.len()];
    let mut degenerate = 0;
    for &(axis, is_max) in &PLANES {
        let value = if is_max { max[axis] } else { min[axis] };
        let sign = if is_max { -1.0 } else { 1.0 };
        degenerate += clip_plane(&mut work, axis, value, sign, tol, &mut split, &mut snapped);
    }
    let n_in = surface.triangles.len();
    let mut survives = vec![false; n_in];
    for &o in &work.origin {
        survives[o as usize] = true;
    }
    check_shells(surface, &survives)?;
    let dropped = survives.iter().filter(|&&s| !s).count();
    let clipped = (0..n_in).filter(|&t| survives[t] && split[t]).count();
    let out = compact(surface, work);
    let (rim_edges, other_open_edges, rim_faces) = rim(&out, min, max);
    Ok(ClipResult {
        surface: out,
        clipped,
        dropped,
        kept: n_in - dropped - clipped,
        snapped: snapped.iter().filter(|&&s| s).count(),
        degenerate,
        rim_edges,
        other_open_edges,
        rim_faces,
    })
}

/// The surface while it is clipped: triangles carry the input triangle they
/// came from.
struct Piece {
    points: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    origin: Vec<u32>,
}

fn validate(surface: &Surface, min: DVec3, max: DVec3) -> Result<(), ClipError> {
    if !(min.is_finite() && max.is_finite() && min.cmplt(max).all()) {
        return Err(ClipError::BadBox { min, max });
    }
    if surface.patch.len() != surface.triangles.len() {
        return Err(ClipError::PatchCount {
            triangles: surface.triangles.len(),
            patches: surface.patch.len(),
        });
    }
    if let Some((vertex, &point)) = surface
        .points
        .iter()
        .enumerate()
        .find(|(_, p)| !p.is_finite())
    {
        return Err(ClipError::NonFinite { vertex, point });
    }
    let n_points = surface.points.len();
    for (triangle, t) in surface.triangles.iter().enumerate() {
        if let Some(&vertex) = t.iter().find(|&&v| v as usize >= n_points) {
            return Err(ClipError::BadIndex {
                triangle,
                vertex,
                n_points,
            });
        }
    }
    Ok(())
}

/// Where a vertex is relative to the kept half-space.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Side {
    In,
    On,
    Out,
}

/// Clips `work` by the half-space `sign·(p[axis] − value) ≥ 0`. Returns the
/// number of degenerate pieces discarded.
fn clip_plane(
    work: &mut Piece,
    axis: usize,
    value: f64,
    sign: f64,
    tol: f64,
    split: &mut [bool],
    snapped: &mut [bool],
) -> usize {
    // Snap first, so classification and cuts see the final positions.
    for (i, p) in work.points.iter_mut().enumerate() {
        if p[axis] != value && (p[axis] - value).abs() <= tol {
            p[axis] = value;
            if let Some(s) = snapped.get_mut(i) {
                *s = true;
            }
        }
    }
    // Coordinate comparisons with the plane value are exact: no epsilon
    // decides a side.
    let side: Vec<Side> = work
        .points
        .iter()
        .map(|p| {
            let d = sign * (p[axis] - value);
            if p[axis] == value {
                Side::On
            } else if d > 0.0 {
                Side::In
            } else {
                Side::Out
            }
        })
        .collect();
    let mut cuts: FxHashMap<(u32, u32), u32> = FxHashMap::default();
    let mut triangles = Vec::with_capacity(work.triangles.len());
    let mut origin = Vec::with_capacity(work.triangles.len());
    let mut degenerate = 0;
    let old_tris = std::mem::take(&mut work.triangles);
    let old_origin = std::mem::take(&mut work.origin);
    for (t, &o) in old_tris.iter().zip(&old_origin) {
        let s = t.map(|v| side[v as usize]);
        let n_in = s.iter().filter(|&&x| x == Side::In).count();
        let n_out = s.iter().filter(|&&x| x == Side::Out).count();
        if n_out == 0 && n_in > 0 {
            triangles.push(*t);
            origin.push(o);
            continue;
        }
        if n_in == 0 {
            // Wholly outside, or lying in the plane: the plane is the
            // boundary there.
            continue;
        }
        split[o as usize] = true;
        // Walk the corners in order, keeping in/on corners and inserting
        // the cut point of every edge that crosses from in to out or back.
        let mut poly: Vec<u32> = Vec::with_capacity(4);
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (sa, sb) = (s[k], s[(k + 1) % 3]);
            if sa != Side::Out {
                poly.push(a);
            }
            if (sa == Side::In && sb == Side::Out) || (sa == Side::Out && sb == Side::In) {
                poly.push(cut_point(&mut work.points, &mut cuts, a, b, axis, value));
            }
        }
        let pieces: Vec<[u32; 3]> = match poly.len() {
            3 => vec![[poly[0], poly[1], poly[2]]],
            4 => split_quad(&work.points, [poly[0], poly[1], poly[2], poly[3]]).to_vec(),
            n => unreachable!("a triangle cut by a plane leaves 3 or 4 corners, got {n}"),
        };
        for p in pieces {
            if is_degenerate(&work.points, p) {
                degenerate += 1;
            } else {
                triangles.push(p);
                origin.push(o);
            }
        }
    }
    work.triangles = triangles;
    work.origin = origin;
    degenerate
}

/// The point where edge `a`–`b` crosses the plane, made once per edge.
/// It is interpolated from the lower vertex id to the higher one whichever
/// triangle asks first, and its `axis` coordinate is the plane value
/// exactly.
fn cut_point(
    points: &mut Vec<DVec3>,
    cuts: &mut FxHashMap<(u32, u32), u32>,
    a: u32,
    b: u32,
    axis: usize,
    value: f64,
) -> u32 {
    let key = (a.min(b), a.max(b));
    *cuts.entry(key).or_insert_with(|| {
        let (p, q) = (points[key.0 as usize], points[key.1 as usize]);
        let t = (value - p[axis]) / (q[axis] - p[axis]);
        let mut c = p + (q - p) * t;
        // Keep coordinates the two ends share exactly (an edge lying on an
        // earlier plane stays on it), and never leave the edge's box.
        for k in 0..3 {
            c[k] = if p[k] == q[k] {
                p[k]
            } else {
                c[k].clamp(p[k].min(q[k]), p[k].max(q[k]))
            };
        }
        c[axis] = value;
        points.push(c);
        (points.len() - 1) as u32
    })
}

/// Splits the convex quadrilateral `q` (corners in order) into two
/// triangles along its shorter diagonal; ties go to the diagonal 0–2.
fn split_quad(points: &[DVec3], q: [u32; 4]) -> [[u32; 3]; 2] {
    let p = q.map(|v| points[v as usize]);
    if p[0].distance_squared(p[2]) <= p[1].distance_squared(p[3]) {
        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    } else {
        [[q[1], q[2], q[3]], [q[1], q[3], q[0]]]
    }
}

/// A piece with a repeated corner or exactly zero area.
fn is_degenerate(points: &[DVec3], t: [u32; 3]) -> bool {
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
        return true;
    }
    let [a, b, c] = t.map(|v| points[v as usize]);
    (b - a).cross(c - a) == DVec3::ZERO
}

/// Fails when some connected shell of the input keeps no triangle.
fn check_shells(surface: &Surface, survives: &[bool]) -> Result<(), ClipError> {
    if survives.iter().all(|&s| s) {
        return Ok(());
    }
    let topo = Topology::build(surface);
    for (k, shell) in topo.shells.iter().enumerate() {
        if shell.triangles.iter().any(|&t| survives[t as usize]) {
            continue;
        }
        let mut bb = crate::geom::Aabb::EMPTY;
        for &t in &shell.triangles {
            for p in surface.corners(t as usize) {
                bb.grow(p);
            }
        }
        let patches = shell
            .patches
            .iter()
            .map(|&p| {
                surface
                    .patch_names
                    .get(p as usize)
                    .cloned()
                    .unwrap_or_else(|| format!("#{p}"))
            })
            .collect::<Vec<_>>()
            .join(", ");
        return Err(ClipError::Outside {
            shell: k,
            patches,
            bounds: Box::new([bb.min, bb.max]),
        });
    }
    Ok(())
}

/// Builds the output surface: vertices still used, input vertices first in
/// their order, then cut points in the order they were made.
fn compact(surface: &Surface, work: Piece) -> Surface {
    let mut map = vec![u32::MAX; work.points.len()];
    for t in &work.triangles {
        for &v in t {
            map[v as usize] = 0;
        }
    }
    let mut points = Vec::new();
    for (i, m) in map.iter_mut().enumerate() {
        if *m == 0 {
            *m = points.len() as u32;
            points.push(work.points[i]);
        }
    }
    let triangles = work
        .triangles
        .iter()
        .map(|t| t.map(|v| map[v as usize]))
        .collect();
    let patch = work
        .origin
        .iter()
        .map(|&o| surface.patch[o as usize])
        .collect();
    Surface {
        points,
        triangles,
        patch,
        patch_names: surface.patch_names.clone(),
    }
}

/// Counts open edges in a box plane and elsewhere, and which box faces hold
/// rim edges.
fn rim(surface: &Surface, min: DVec3, max: DVec3) -> (usize, usize, [bool; 6]) {
    let edges = EdgeMap::build(&surface.triangles);
    let (mut on, mut off) = (0, 0);
    let mut faces = [false; 6];
    for e in 0..edges.n_edges() {
        if edges.uses_of(e).len() != 1 {
            continue;
        }
        let (a, b) = edges.ends[e];
        let (p, q) = (surface.points[a as usize], surface.points[b as usize]);
        let mut found = false;
        for (f, &(axis, is_max)) in PLANES.iter().enumerate() {
            let v = if is_max { max[axis] } else { min[axis] };
            if p[axis] == v && q[axis] == v {
                faces[f] = true;
                found = true;
            }
        }
        if found {
            on += 1;
        } else {
            off += 1;
        }
    }
    (on, off, faces)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tet(points: Vec<DVec3>) -> Surface {
        Surface {
            points,
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            patch: vec![0; 4],
            patch_names: vec!["t".into()],
        }
    }

    fn big() -> (DVec3, DVec3) {
        (DVec3::splat(-10.0), DVec3::splat(10.0))
    }

    #[test]
    fn vertex_within_tolerance_is_snapped_not_cut() {
        // One vertex a hair below y = 0: snapped onto the plane, so the
        // tetrahedron is kept whole with that vertex exactly on it.
        let s = tet(vec![
            DVec3::new(0.0, -1e-13, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 1.0),
            DVec3::new(0.0, 2.0, 0.0),
        ]);
        let (mut lo, hi) = big();
        lo.y = 0.0;
        let r = clip_to_box(&s, lo, hi).unwrap();
        assert_eq!(r.snapped, 1);
        assert_eq!(r.clipped, 0);
        assert_eq!(r.kept, 4);
        assert_eq!(r.surface.points[0].y, 0.0);
        assert_eq!(r.surface.triangles, s.triangles);
    }

    #[test]
    fn vertex_on_plane_cuts_one_edge_only() {
        // Vertex 0 on the plane, 1 in, 2 and 3 out.
        let s = tet(vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, -1.0, 1.0),
            DVec3::new(0.5, -1.0, -1.0),
        ]);
        let (mut lo, hi) = big();
        lo.y = 0.0;
        let r = clip_to_box(&s, lo, hi).unwrap();
        // Cut points on edges 1-2 and 1-3 only; vertex 0 is reused.
        assert_eq!(r.surface.points.len(), 4);
        for p in &r.surface.points {
            assert!(p.y >= 0.0);
        }
        assert_eq!(r.rim_edges, 3);
        assert_eq!(r.rim_faces, [false, false, true, false, false, false]);
    }

    #[test]
    fn bad_box_is_an_error() {
        let s = tet(vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]);
        let e = clip_to_box(&s, DVec3::ONE, DVec3::ZERO).unwrap_err();
        assert!(matches!(e, ClipError::BadBox { .. }));
    }
}
