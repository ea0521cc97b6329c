//! The cap of a cavity that reaches a domain plane (a symmetry plane, a
//! centre plane, the ground): the shell's open boundary loops lying in the
//! plane bound a planar region with holes, which is triangulated in 2D by a
//! constrained Delaunay triangulation (`spade`). The loops' edges are kept
//! exactly (never split); with a refinement size, points are added inside
//! the region (exactly on the plane) until its triangles are no larger than
//! that and no sharper than the angle limit allows: a cap under a body
//! spans its whole footprint, and triangles over the loop vertices alone
//! would be long slivers the tetrahedra there must keep.

use crate::geom::cdt::{CdtError, IdCdt};
use glam::DVec3;
use rustc_hash::FxHashMap;
use spade::{AngleLimit, RefinementParameters, Triangulation};

/// Smallest angle the refinement aims for (triangles next to sharp loop
/// corners may stay below it: loop edges are never split).
const CAP_MIN_ANGLE_DEG: f64 = 25.0;

/// An axis-aligned plane of the domain box, with the patch its faces get.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DomainPlane {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// The plane is `p[axis] == value`, compared exactly.
    pub value: f64,
    /// Patch of the cap faces in the output mesh.
    pub patch: u32,
}

impl DomainPlane {
    /// Whether `p` lies exactly on the plane.
    #[inline]
    pub fn contains(&self, p: DVec3) -> bool {
        p[self.axis] == self.value
    }

    /// In-plane coordinates, cyclic after `axis` so that counter-clockwise in
    /// 2D means a normal along `+axis`.
    #[inline]
    fn uv(&self, p: DVec3) -> (f64, f64) {
        match self.axis {
            0 => (p.y, p.z),
            1 => (p.z, p.x),
            _ => (p.x, p.y),
        }
    }

    /// The point of the plane at in-plane coordinates `(u, v)`; its plane
    /// coordinate is `value` exactly.
    fn point(&self, u: f64, v: f64) -> DVec3 {
        match self.axis {
            0 => DVec3::new(self.value, u, v),
            1 => DVec3::new(v, self.value, u),
            _ => DVec3::new(u, v, self.value),
        }
    }
}

/// A cap's triangles, and the points added inside it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CapMesh {
    /// Triangles over the loop vertices and the new points; new point `i`
    /// has id `first_new + i`.
    pub triangles: Vec<[u32; 3]>,
    pub new_points: Vec<DVec3>,
}

/// Why a cap could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CapError {
    #[error("plane axis {0} is not 0, 1 or 2")]
    BadAxis(usize),
    #[error("open edges in the plane do not form closed loops: vertex {vertex} at {coord:?} has {ins} incoming and {outs} outgoing open edges")]
    UnclosedLoop {
        vertex: u32,
        coord: DVec3,
        ins: u32,
        outs: u32,
    },
    #[error("vertices {a} and {b} coincide in the plane at {coord:?}")]
    Coincident { a: u32, b: u32, coord: DVec3 },
    #[error("cannot insert vertex {vertex} at {coord:?} into the 2D triangulation: {reason}")]
    Insert {
        vertex: u32,
        coord: DVec3,
        reason: String,
    },
    #[error("loop edge {a}-{b} ({pa:?} to {pb:?}) crosses another loop edge in the plane")]
    Crossing {
        a: u32,
        b: u32,
        pa: DVec3,
        pb: DVec3,
    },
    #[error("loop edge {a}-{b} ({pa:?} to {pb:?}) is not an edge of the cap triangulation (a loop vertex lies on it)")]
    EdgeSplit {
        a: u32,
        b: u32,
        pa: DVec3,
        pb: DVec3,
    },
    #[error("the cavity lies on both sides of the plane: cap orientation is ambiguous ({keep} loop edges say one side, {flip} the other)")]
    Orientation { keep: u32, flip: u32 },
}

/// Closes the open chains of `edges` (directed, in `plane`) that end on the
/// line where `plane` meets another domain plane (a cavity in a corner of the
/// domain): along each such line the chain ends, sorted, pair up into the
/// intervals inside the cap, and each pair gets a straight edge from the
/// chain's end to the next chain's start. No point is added; the edge is
/// shared with the other plane's cap, built after this one.
pub fn close_chains_on_lines(
    points: &[DVec3],
    edges: &mut Vec<(u32, u32)>,
    plane: &DomainPlane,
    others: &[DomainPlane],
) -> Result<(), CapError> {
    let mut balance: FxHashMap<u32, i32> = FxHashMap::default();
    for &(a, b) in edges.iter() {
        *balance.entry(a).or_default() += 1;
        *balance.entry(b).or_default() -= 1;
    }
    let mut loose: Vec<(u32, i32)> = balance.into_iter().filter(|&(_, d)| d != 0).collect();
    loose.sort_unstable();
    if loose.is_empty() {
        return Ok(());
    }
    for other in others {
        if other.axis == plane.axis || other.axis > 2 {
            continue;
        }
        let along = 3 - plane.axis - other.axis;
        let mut on: Vec<(u32, i32)> = loose
            .iter()
            .copied()
            .filter(|&(v, _)| other.contains(points[v as usize]))
            .collect();
        if on.is_empty() {
            continue;
        }
        on.sort_by(|a, b| points[a.0 as usize][along].total_cmp(&points[b.0 as usize][along]));
        for pair in on.chunks(2) {
            let bad = |v: u32, d: i32| CapError::UnclosedLoop {
                vertex: v,
                coord: points[v as usize],
                ins: d.min(0).unsigned_abs(),
                outs: d.max(0) as u32,
            };
            match pair {
                // A chain end has one more incoming edge (-1); a start one
                // more outgoing (+1).
                [(a, -1), (b, 1)] => edges.push((*a, *b)),
                [(a, 1), (b, -1)] => edges.push((*b, *a)),
                [(v, d), ..] => return Err(bad(*v, *d)),
                [] => {}
            }
        }
        loose.retain(|&(v, _)| !other.contains(points[v as usize]));
    }
    Ok(())
}

/// Triangulates the region bounded by `loop_edges` in `plane`: directed
/// edges `a -> b` as the shell's triangles run along them. Returns triangles
/// oriented so that each loop edge is used the other way (closing the
/// shell, normals into the cavity). Without `refine` they use the loop
/// vertices only; with `refine = Some(h)`, points are added inside (ids
/// from `first_new`) so that triangles are at most about `h` across, and
/// the loop edges are still kept whole.
/// Precondition: every loop vertex lies exactly on the plane.
pub fn cap_plane(
    points: &[DVec3],
    loop_edges: &[(u32, u32)],
    plane: &DomainPlane,
    refine: Option<f64>,
    first_new: u32,
) -> Result<CapMesh, CapError> {
    if plane.axis > 2 {
        return Err(CapError::BadAxis(plane.axis));
    }
    if loop_edges.is_empty() {
        return Ok(CapMesh::default());
    }
    let p = |v: u32| points[v as usize];

    // Loops must be closed: in-degree equals out-degree everywhere, or the
    // inside/outside parity below is meaningless.
    let mut degree: FxHashMap<u32, (u32, u32)> = FxHashMap::default();
    for &(a, b) in loop_edges {
        degree.entry(a).or_default().1 += 1;
        degree.entry(b).or_default().0 += 1;
    }
    let mut verts: Vec<u32> = degree.keys().copied().collect();
    verts.sort_unstable();
    for &v in &verts {
        let (ins, outs) = degree[&v];
        if ins != outs {
            return Err(CapError::UnclosedLoop {
                vertex: v,
                coord: p(v),
                ins,
                outs,
            });
        }
    }

    let cdt_error = |e: CdtError| match e {
        CdtError::Insert { id, reason } => CapError::Insert {
            vertex: id,
            coord: p(id),
            reason,
        },
        CdtError::Coincident { a, b } => CapError::Coincident { a, b, coord: p(b) },
        CdtError::Crossing { a, b } => CapError::Crossing {
            a,
            b,
            pa: p(a),
            pb: p(b),
        },
    };
    let IdCdt { mut cdt, id_of, .. } = {
        let mut t = IdCdt::with_points(&verts, |v| plane.uv(p(v))).map_err(cdt_error)?;
        for &(a, b) in loop_edges {
            if !t.constrain(a, b).map_err(cdt_error)? {
                return Err(CapError::EdgeSplit {
                    a,
                    b,
                    pa: p(a),
                    pb: p(b),
                });
            }
        }
        t
    };

    let n_loop = id_of.len();
    if let Some(h) = refine.filter(|h| h.is_finite() && *h > 0.0) {
        let params = RefinementParameters::new()
            .keep_constraint_edges()
            .exclude_outer_faces(true)
            .with_angle_limit(AngleLimit::from_deg(CAP_MIN_ANGLE_DEG))
            .with_max_allowed_area(0.5 * h * h)
            .with_max_additional_vertices(20 * n_loop + 1000);
        cdt.refine(params);
    }
    // New points get ids only once a kept triangle uses them.
    let mut new_id: Vec<u32> = vec![u32::MAX; cdt.num_vertices().saturating_sub(n_loop)];
    let mut new_points: Vec<DVec3> = Vec::new();

    // Inside = odd number of loop crossings from the unbounded face.
    let nf = cdt.num_all_faces();
    let mut parity: Vec<Option<bool>> = vec![None; nf];
    let mut stack = Vec::new();
    for f in cdt.inner_faces() {
        for e in f.adjacent_edges() {
            if e.rev().face().is_outer() && parity[f.fix().index()].is_none() {
                parity[f.fix().index()] = Some(e.as_undirected().is_constraint_edge());
                stack.push(f.fix());
            }
        }
    }
    while let Some(fh) = stack.pop() {
        let f = cdt.face(fh);
        let pf = parity[fh.index()].unwrap_or(false);
        for e in f.adjacent_edges() {
            if let Some(g) = e.rev().face().as_inner() {
                if parity[g.fix().index()].is_none() {
                    parity[g.fix().index()] = Some(pf ^ e.as_undirected().is_constraint_edge());
                    stack.push(g.fix());
                }
            }
        }
    }

    let directed: rustc_hash::FxHashSet<(u32, u32)> = loop_edges.iter().copied().collect();
    let mut tris = Vec::new();
    let (mut keep, mut flip) = (0u32, 0u32);
    for f in cdt.inner_faces() {
        if parity[f.fix().index()] != Some(true) {
            continue;
        }
        let t = f.vertices().map(|v| {
            let i = v.fix().index();
            if i < n_loop {
                return id_of[i];
            }
            if new_id[i - n_loop] == u32::MAX {
                new_id[i - n_loop] = first_new + new_points.len() as u32;
                let q = v.position();
                new_points.push(plane.point(q.x, q.y));
            }
            new_id[i - n_loop]
        });
        // spade's inner faces run counter-clockwise in (u, v); the shell
        // decides which side of the plane the cavity is on.
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if directed.contains(&(a, b)) {
                flip += 1;
            } else if directed.contains(&(b, a)) {
                keep += 1;
            }
        }
        tris.push(t);
    }
    if keep > 0 && flip > 0 {
        return Err(CapError::Orientation { keep, flip });
    }
    if flip > 0 {
        for t in &mut tris {
            t.swap(1, 2);
        }
    }
    Ok(CapMesh {
        triangles: tris,
        new_points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed area of triangles in the z = const plane (positive when they
    /// run counter-clockwise seen from +z).
    fn z_area(pts: &[DVec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pts[i as usize]);
                crate::geom::triangle::area_vector(a, b, c).z
            })
            .sum()
    }

    #[test]
    fn square_annulus_is_capped_without_new_points() {
        // Outer square 4x4 (counter-clockwise seen from +z), inner square 2x2
        // (clockwise): the annulus between them.
        let pts: Vec<DVec3> = [
            (0.0, 0.0),
            (4.0, 0.0),
            (4.0, 4.0),
            (0.0, 4.0),
            (1.0, 1.0),
            (3.0, 1.0),
            (3.0, 3.0),
            (1.0, 3.0),
        ]
        .iter()
        .map(|&(x, y)| DVec3::new(x, y, 0.0))
        .collect();
        // Shell edges run the opposite way to the cap: the cap must be
        // counter-clockwise on the outer square, so the shell's are clockwise.
        let edges = [
            (1, 0),
            (2, 1),
            (3, 2),
            (0, 3),
            (4, 5),
            (5, 6),
            (6, 7),
            (7, 4),
        ];
        let plane = DomainPlane {
            axis: 2,
            value: 0.0,
            patch: 0,
        };
        let tris = cap_plane(&pts, &edges, &plane, None, 8).unwrap().triangles;
        // Euler: a region with one hole and 8 boundary vertices has 8 triangles.
        assert_eq!(tris.len(), 8);
        let area = z_area(&pts, &tris);
        assert!((area - 12.0).abs() < 1e-12, "area {area}");
    }

    /// A 10 x 10 square round a 2 x 2 hole, refined to 1: new points lie
    /// in the plane exactly and strictly inside the region, every loop edge
    /// is used once (unsplit), the area is kept, and away from the loop the
    /// triangles are no longer slivers.
    #[test]
    fn refined_cap_keeps_loop_edges_and_adds_inner_points() {
        let mut pts = Vec::new();
        let mut edges = Vec::new();
        // Unit loop edges: the outer square counter-clockwise, the hole
        // clockwise.
        for (half, ccw) in [(5i32, true), (1, false)] {
            let base = pts.len() as u32;
            let n = 8 * half as u32;
            for i in 0..n as i32 {
                let (side, t) = (i / (2 * half), i % (2 * half) - half);
                let (x, y) = match side {
                    0 => (t, -half),
                    1 => (half, t),
                    2 => (-t, half),
                    _ => (-half, -t),
                };
                pts.push(DVec3::new(x as f64, y as f64, 0.25));
            }
            for i in 0..n {
                let (a, b) = (base + i, base + (i + 1) % n);
                edges.push(if ccw { (a, b) } else { (b, a) });
            }
        }
        let plane = DomainPlane {
            axis: 2,
            value: 0.25,
            patch: 0,
        };
        let mesh = cap_plane(&pts, &edges, &plane, Some(1.0), pts.len() as u32).unwrap();
        assert!(mesh.new_points.len() > 30, "{}", mesh.new_points.len());
        for p in &mesh.new_points {
            assert_eq!(p.z, 0.25);
            assert!(p.x.abs().max(p.y.abs()) < 5.0 && p.x.abs().max(p.y.abs()) > 1.0);
        }
        let all: Vec<DVec3> = pts.iter().chain(&mesh.new_points).copied().collect();
        let area = z_area(&all, &mesh.triangles).abs();
        assert!((area - 96.0).abs() < 1e-9, "area {area}");
        for &(a, b) in &edges {
            let uses = mesh
                .triangles
                .iter()
                .filter(|t| (0..3).any(|k| t[k] == b && t[(k + 1) % 3] == a))
                .count();
            assert_eq!(uses, 1, "loop edge {a}-{b}");
        }
        let worst = mesh
            .triangles
            .iter()
            .map(|t| {
                crate::geom::triangle::min_angle_deg(
                    all[t[0] as usize],
                    all[t[1] as usize],
                    all[t[2] as usize],
                )
            })
            .fold(f64::INFINITY, f64::min);
        assert!(worst > 20.0, "min angle {worst}");
    }

    #[test]
    fn open_chain_is_rejected() {
        let pts = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        let plane = DomainPlane {
            axis: 2,
            value: 0.0,
            patch: 0,
        };
        assert!(matches!(
            cap_plane(&pts, &[(0, 1), (1, 2)], &plane, None, 3),
            Err(CapError::UnclosedLoop { .. })
        ));
    }
}
