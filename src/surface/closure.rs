//! Closing a surface by the domain box: the box's six faces, triangulated
//! so that they meet the surface only along its own vertices and edges.
//!
//! Sheets whose open edges lie on the box planes (interface sheets of a
//! multi-region case, a hemisphere on the ground, a half hull on its centre
//! plane) bound regions only together with the box. Adding the box as
//! triangles turns every such region into a closed one, so the exact region
//! finder works unchanged. Each face of the box is triangulated in its own
//! plane (a constrained Delaunay triangulation, `spade`) over the surface
//! vertices on that face and the box corners, keeping every surface edge
//! that lies in the face; points are compared with the plane exactly, and
//! the 2D coordinates are the 3D ones, so no point moves.

use super::edges::EdgeMap;
use super::Surface;
use crate::geom::cdt::{CdtError, IdCdt};
use glam::DVec3;
use rustc_hash::{FxHashMap, FxHashSet};
use spade::Triangulation;

/// Why the box could not close the surface.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ClosureError {
    #[error("surface vertex {vertex} at ({:.6}, {:.6}, {:.6}) is outside the domain box; clip the surface to the box first", .point.x, .point.y, .point.z)]
    Outside { vertex: usize, point: DVec3 },
    #[error("surface vertices {a} and {b} are both at ({:.6}, {:.6}, {:.6}) on the domain box's {face} face; merge coincident vertices first", .point.x, .point.y, .point.z)]
    Coincident {
        a: u32,
        b: u32,
        point: DVec3,
        face: &'static str,
    },
    #[error("surface edges cross on the domain box's {face} face, e.g. the edge from ({:.6}, {:.6}, {:.6}) to ({:.6}, {:.6}, {:.6}); the surface self-intersects there", .a.x, .a.y, .a.z, .b.x, .b.y, .b.z)]
    Crossing {
        face: &'static str,
        a: DVec3,
        b: DVec3,
    },
    #[error("could not triangulate the domain box's {face} face: {reason}")]
    Triangulation { face: &'static str, reason: String },
}

/// Names of the box faces, in the order `2 * axis + (max side)`.
pub const FACE_NAMES: [&str; 6] = ["x-min", "x-max", "y-min", "y-max", "z-min", "z-max"];

/// `surface` with the faces of the box `[lo, hi]` appended as triangles
/// (patch `patch_names.len()` of the input, named `domain box`), oriented
/// out of the box. The input's points and triangles come first, unchanged;
/// new points are box corners not already surface vertices. A surface
/// triangle lying in a box face takes the place of the box there (the box
/// triangle with its three vertices is left out).
pub fn close_by_box(surface: &Surface, lo: DVec3, hi: DVec3) -> Result<Surface, ClosureError> {
    if let Some(vertex) = surface
        .points
        .iter()
        .position(|p| !(p.cmpge(lo).all() && p.cmple(hi).all()))
    {
        return Err(ClosureError::Outside {
            vertex,
            point: surface.points[vertex],
        });
    }
    let mut out = surface.clone();
    let box_patch = out.patch_names.len() as u32;
    out.patch_names.push("domain box".into());
    // The eight corners: a surface vertex where there is one, else a new point.
    let mut at_point: FxHashMap<[u64; 3], u32> = FxHashMap::default();
    for (i, p) in surface.points.iter().enumerate() {
        at_point.entry(key(*p)).or_insert(i as u32);
    }
    let mut corner_id = [0u32; 8];
    for (c, id) in corner_id.iter_mut().enumerate() {
        let p = DVec3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        );
        *id = *at_point.entry(key(p)).or_insert_with(|| {
            out.points.push(p);
            (out.points.len() - 1) as u32
        });
    }
    let edges = EdgeMap::build(&surface.triangles);
    let existing: FxHashSet<[u32; 3]> = surface
        .triangles
        .iter()
        .map(|t| {
            let mut k = *t;
            k.sort_unstable();
            k
        })
        .collect();
    for (face, &name) in FACE_NAMES.iter().enumerate() {
        let axis = face / 2;
        let max_side = face % 2 == 1;
        let value = if max_side { hi[axis] } else { lo[axis] };
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut verts: Vec<u32> = (0..surface.points.len() as u32)
            .filter(|&i| surface.points[i as usize][axis] == value)
            .collect();
        for (c, &id) in corner_id.iter().enumerate() {
            let on = (c >> axis) & 1 == max_side as usize;
            if on && !verts.contains(&id) {
                verts.push(id);
            }
        }
        let cdt_error = |e: CdtError| match e {
            CdtError::Insert { reason, .. } => ClosureError::Triangulation { face: name, reason },
            CdtError::Coincident { a, b } => ClosureError::Coincident {
                a,
                b,
                point: out.points[b as usize],
                face: name,
            },
            CdtError::Crossing { a, b } => ClosureError::Crossing {
                face: name,
                a: surface.points[a as usize],
                b: surface.points[b as usize],
            },
        };
        let mut t = IdCdt::with_points(&verts, |i| {
            let p = out.points[i as usize];
            (p[u], p[v])
        })
        .map_err(cdt_error)?;
        for &(a, b) in &edges.ends {
            let on = |i: u32| surface.points[i as usize][axis] == value;
            if on(a) && on(b) {
                // Whether spade split the edge at a vertex on it does not
                // matter here: the face is triangulated either way.
                t.constrain(a, b).map_err(cdt_error)?;
            }
        }
        let IdCdt { cdt, id_of, .. } = t;
        for f in cdt.inner_faces() {
            let [a, b, c] = f.vertices().map(|h| id_of[h.fix().index()]);
            // spade's faces run counter-clockwise in (u, v), so their
            // normal is +axis: out of the box on the max side.
            let tri = if max_side { [a, b, c] } else { [a, c, b] };
            let mut k = tri;
            k.sort_unstable();
            if existing.contains(&k) {
                continue;
            }
            out.triangles.push(tri);
            out.patch.push(box_patch);
        }
    }
    Ok(out)
}

/// Exact position key (`-0.0` and `0.0` are one point).
fn key(p: DVec3) -> [u64; 3] {
    [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::topology::Topology;

    #[test]
    fn empty_surface_becomes_a_closed_box() {
        let s = Surface::default();
        let c = close_by_box(&s, DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0)).unwrap();
        assert_eq!(c.points.len(), 8);
        assert_eq!(c.triangles.len(), 12);
        let topo = Topology::build(&c);
        assert!(topo.is_closed_manifold());
        assert!((topo.shells[0].volume - 6.0).abs() < 1e-12);
    }

    #[test]
    fn sheet_across_the_box_keeps_its_edges_on_the_faces() {
        // A square sheet at z = 0.5 spanning the unit box.
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.5);
        let s = Surface {
            points: vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            patch: vec![0, 0],
            patch_names: vec!["sheet".into()],
        };
        let c = close_by_box(&s, DVec3::ZERO, DVec3::ONE).unwrap();
        let topo = Topology::build(&c);
        assert!(topo.open_edges.is_empty());
        // The sheet's four edges are used by the sheet and two box faces.
        assert_eq!(topo.non_manifold_edges.len(), 4);
    }

    #[test]
    fn vertex_outside_is_an_error() {
        let s = Surface {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::splat(2.0)],
            triangles: vec![[0, 1, 2]],
            patch: vec![0],
            patch_names: vec!["a".into()],
        };
        let e = close_by_box(&s, DVec3::ZERO, DVec3::ONE).unwrap_err();
        assert!(matches!(e, ClosureError::Outside { vertex: 2, .. }), "{e}");
    }
}
