//! The cap of a cavity that reaches a domain plane (a symmetry plane, a
//! centre plane, the ground): the shell's open boundary loops lying in the
//! plane bound a planar region with holes, which is triangulated in 2D by a
//! constrained Delaunay triangulation (`spade`) over the loop vertices only:
//! no point is added, so the cap's edges are exactly the loops' edges.

use glam::DVec3;
use rustc_hash::FxHashMap;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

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
/// over the loop vertices only, oriented so that each loop edge is used the
/// other way (closing the shell, normals into the cavity).
/// Precondition: every loop vertex lies exactly on the plane.
pub fn cap_plane(
    points: &[DVec3],
    loop_edges: &[(u32, u32)],
    plane: &DomainPlane,
) -> Result<Vec<[u32; 3]>, CapError> {
    if plane.axis > 2 {
        return Err(CapError::BadAxis(plane.axis));
    }
    if loop_edges.is_empty() {
        return Ok(Vec::new());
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

    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut id_of: Vec<u32> = Vec::with_capacity(verts.len());
    let mut handle: FxHashMap<u32, spade::handles::FixedVertexHandle> = FxHashMap::default();
    for &v in &verts {
        let (u, w) = plane.uv(p(v));
        let h = cdt
            .insert(Point2::new(u, w))
            .map_err(|e| CapError::Insert {
                vertex: v,
                coord: p(v),
                reason: format!("{e:?}"),
            })?;
        if h.index() != id_of.len() {
            // spade merges equal positions; two ids at one spot would leave
            // the cap unable to close both.
            return Err(CapError::Coincident {
                a: id_of[h.index()],
                b: v,
                coord: p(v),
            });
        }
        id_of.push(v);
        handle.insert(v, h);
    }
    for &(a, b) in loop_edges {
        let (ha, hb) = (handle[&a], handle[&b]);
        if cdt.exists_constraint(ha, hb) {
            continue;
        }
        if !cdt.can_add_constraint(ha, hb) {
            return Err(CapError::Crossing {
                a,
                b,
                pa: p(a),
                pb: p(b),
            });
        }
        cdt.add_constraint(ha, hb);
        if !cdt.exists_constraint(ha, hb) {
            return Err(CapError::EdgeSplit {
                a,
                b,
                pa: p(a),
                pb: p(b),
            });
        }
    }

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
        let t = f.vertices().map(|v| id_of[v.fix().index()]);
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
    Ok(tris)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let tris = cap_plane(&pts, &edges, &plane).unwrap();
        // Euler: a region with one hole and 8 boundary vertices has 8 triangles.
        assert_eq!(tris.len(), 8);
        let area: f64 = tris
            .iter()
            .map(|t| {
                crate::geom::triangle::area_vector(
                    pts[t[0] as usize],
                    pts[t[1] as usize],
                    pts[t[2] as usize],
                )
                .z
            })
            .sum();
        assert!((area - 12.0).abs() < 1e-12, "area {area}");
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
            cap_plane(&pts, &[(0, 1), (1, 2)], &plane),
            Err(CapError::UnclosedLoop { .. })
        ));
    }
}
