//! Checks that a triangle set bounds a volume: closed (every edge used
//! exactly twice), consistently oriented (once each way), 2-manifold at every
//! vertex (one fan of triangles per vertex), no zero-area triangle; splits it
//! into connected shells and measures the volume they enclose.
//!
//! Convention: the triangles' right-hand normals point *into* the cavity, so
//! the enclosed volume is minus the divergence-theorem sum.

use crate::geom::Incidence;
use std::fmt;

use glam::DVec3;

use crate::geom::predicates::orient2d_dropped;
use crate::surface::edges::EdgeMap;

/// One connected component of the cavity boundary.
#[derive(Clone, Debug, PartialEq)]
pub struct Shell {
    /// Indices into the checked triangle list, ascending.
    pub triangles: Vec<u32>,
    /// Volume on the side the normals point to: positive for a shell that
    /// encloses the cavity, negative for a body (a hole) inside a cavity.
    pub volume: f64,
}

/// What is wrong with one edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeFault {
    /// Used by one triangle only: the shell has a hole here.
    Open,
    /// Used by more than two triangles.
    NonManifold(u32),
    /// Used twice, both times in the same direction.
    Misoriented,
}

/// One faulty edge, with coordinates so the message says where.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeProblem {
    pub ends: (u32, u32),
    pub coords: (DVec3, DVec3),
    pub fault: EdgeFault,
    pub triangles: Vec<u32>,
}

/// A vertex where the triangles form more than one fan (two shells touching
/// at a point), which no tetrahedral mesh can fill conformingly.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexProblem {
    pub vertex: u32,
    pub coord: DVec3,
    pub fans: u32,
    /// Every triangle at the vertex.
    pub triangles: Vec<u32>,
}

/// Every fault found in one check, and the triangles involved.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ShellFaults {
    pub degenerate: Vec<(u32, [u32; 3])>,
    pub edges: Vec<EdgeProblem>,
    pub vertices: Vec<VertexProblem>,
}

impl ShellFaults {
    fn is_empty(&self) -> bool {
        self.degenerate.is_empty() && self.edges.is_empty() && self.vertices.is_empty()
    }

    /// Triangles that carry a fault (ascending, unique).
    pub fn offending_triangles(&self) -> Vec<u32> {
        let mut t: Vec<u32> = self.degenerate.iter().map(|d| d.0).collect();
        for e in &self.edges {
            t.extend_from_slice(&e.triangles);
        }
        for v in &self.vertices {
            t.extend_from_slice(&v.triangles);
        }
        t.sort_unstable();
        t.dedup();
        t
    }
}

impl fmt::Display for ShellFaults {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const SHOW: usize = 20;
        write!(
            f,
            "{} zero-area triangles, {} bad edges, {} non-manifold vertices",
            self.degenerate.len(),
            self.edges.len(),
            self.vertices.len()
        )?;
        for (t, v) in self.degenerate.iter().take(SHOW) {
            write!(f, "\n  triangle {t} {v:?} has zero area")?;
        }
        for e in self.edges.iter().take(SHOW) {
            let what = match e.fault {
                EdgeFault::Open => "open (one triangle)".to_string(),
                EdgeFault::NonManifold(n) => format!("non-manifold ({n} triangles)"),
                EdgeFault::Misoriented => "misoriented (both triangles run the same way)".into(),
            };
            write!(
                f,
                "\n  edge {}-{} ({:?} to {:?}) is {what}; triangles {:?}",
                e.ends.0, e.ends.1, e.coords.0, e.coords.1, e.triangles
            )?;
        }
        if self.edges.len() > SHOW {
            write!(f, "\n  ... and {} more edges", self.edges.len() - SHOW)?;
        }
        for v in self.vertices.iter().take(SHOW) {
            write!(
                f,
                "\n  vertex {} at {:?} joins {} separate fans",
                v.vertex, v.coord, v.fans
            )?;
        }
        Ok(())
    }
}

/// Whether triangle `abc` has exactly zero area: all three coordinate-plane
/// projections (the components of the cross product) vanish, decided exactly.
pub fn is_degenerate(a: DVec3, b: DVec3, c: DVec3) -> bool {
    (0..3).all(|d| orient2d_dropped(a, b, c, d) == 0.0)
}

/// Checks `tris` (normals into the cavity) and splits them into shells.
/// Returns the shells, or every fault found. Precondition: ids index `points`.
pub fn check_shells(points: &[DVec3], tris: &[[u32; 3]]) -> Result<Vec<Shell>, ShellFaults> {
    let mut faults = ShellFaults::default();
    let p = |v: u32| points[v as usize];
    for (i, t) in tris.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || is_degenerate(p(t[0]), p(t[1]), p(t[2]))
        {
            faults.degenerate.push((i as u32, *t));
        }
    }
    let em = EdgeMap::build(tris);
    for e in 0..em.ends.len() {
        let uses = &em.uses[em.start[e] as usize..em.start[e + 1] as usize];
        let fault = match uses.len() {
            1 => Some(EdgeFault::Open),
            2 if uses[0].forward == uses[1].forward => Some(EdgeFault::Misoriented),
            2 => None,
            n => Some(EdgeFault::NonManifold(n as u32)),
        };
        if let Some(fault) = fault {
            let (a, b) = em.ends[e];
            faults.edges.push(EdgeProblem {
                ends: (a, b),
                coords: (p(a), p(b)),
                fault,
                triangles: uses.iter().map(|u| u.triangle).collect(),
            });
        }
    }
    // The fan walk needs two uses per edge and three distinct corners.
    if faults.edges.is_empty() && faults.degenerate.is_empty() {
        faults.vertices = vertex_fans(points, tris, &em);
    }
    if !faults.is_empty() {
        return Err(faults);
    }
    Ok(components(points, tris, &em))
}

/// Vertices whose incident triangles form more than one fan. Needs every
/// edge to have exactly two uses.
fn vertex_fans(points: &[DVec3], tris: &[[u32; 3]], em: &EdgeMap) -> Vec<VertexProblem> {
    let nv = points.len();
    // Corners (triangle, k) grouped by vertex.
    let Incidence {
        start,
        items: corners,
    } = Incidence::from_pairs(nv, || {
        tris.iter()
            .enumerate()
            .flat_map(|(i, t)| (0..3).map(move |k| (t[k], (i as u32, k as u8))))
    });
    let other = |t: u32, e: u32| {
        let u = &em.uses[em.start[e as usize] as usize..em.start[e as usize + 1] as usize];
        if u[0].triangle == t {
            u[1].triangle
        } else {
            u[0].triangle
        }
    };
    let mut problems = Vec::new();
    for v in 0..nv {
        let cs = &corners[start[v] as usize..start[v + 1] as usize];
        if cs.is_empty() {
            continue;
        }
        // Walk the fan from the first corner: leave each triangle through its
        // edge v -> next, whose twin triangle holds the next corner.
        let (t0, _) = cs[0];
        let mut t = t0;
        let mut len = 0usize;
        loop {
            let k = tris[t as usize]
                .iter()
                .position(|&x| x as usize == v)
                .unwrap();
            t = other(t, em.tri_edges[t as usize][k]);
            len += 1;
            if t == t0 || len > cs.len() {
                break;
            }
        }
        if len != cs.len() {
            // Count the fans for the message.
            let mut seen = vec![false; cs.len()];
            let mut fans = 0;
            for s in 0..cs.len() {
                if seen[s] {
                    continue;
                }
                fans += 1;
                let t0 = cs[s].0;
                let mut t = t0;
                loop {
                    if let Some(j) = cs.iter().position(|c| c.0 == t) {
                        seen[j] = true;
                    }
                    let k = tris[t as usize]
                        .iter()
                        .position(|&x| x as usize == v)
                        .unwrap();
                    t = other(t, em.tri_edges[t as usize][k]);
                    if t == t0 {
                        break;
                    }
                }
            }
            problems.push(VertexProblem {
                vertex: v as u32,
                coord: points[v],
                fans,
                triangles: cs.iter().map(|c| c.0).collect(),
            });
        }
    }
    problems
}

/// Edge-connected components and their enclosed volumes.
fn components(points: &[DVec3], tris: &[[u32; 3]], em: &EdgeMap) -> Vec<Shell> {
    let mut comp = vec![u32::MAX; tris.len()];
    let mut shells = Vec::new();
    let mut stack = Vec::new();
    for s in 0..tris.len() {
        if comp[s] != u32::MAX {
            continue;
        }
        let id = shells.len() as u32;
        comp[s] = id;
        stack.push(s as u32);
        let mut members = Vec::new();
        while let Some(t) = stack.pop() {
            members.push(t);
            for &e in &em.tri_edges[t as usize] {
                for u in &em.uses[em.start[e as usize] as usize..em.start[e as usize + 1] as usize]
                {
                    if comp[u.triangle as usize] == u32::MAX {
                        comp[u.triangle as usize] = id;
                        stack.push(u.triangle);
                    }
                }
            }
        }
        members.sort_unstable();
        let volume = enclosed_volume(points, members.iter().map(|&t| tris[t as usize]));
        shells.push(Shell {
            triangles: members,
            volume,
        });
    }
    shells
}

/// Volume enclosed by closed triangles whose normals point into the volume
/// (minus the divergence-theorem sum; taken about the first vertex to keep
/// round-off relative to the shell's size rather than its distance from 0).
pub fn enclosed_volume(points: &[DVec3], tris: impl IntoIterator<Item = [u32; 3]>) -> f64 {
    let mut it = tris.into_iter().peekable();
    let Some(first) = it.peek() else {
        return 0.0;
    };
    let o = points[first[0] as usize];
    let mut six_v = 0.0;
    for t in it {
        let (a, b, c) = (
            points[t[0] as usize] - o,
            points[t[1] as usize] - o,
            points[t[2] as usize] - o,
        );
        six_v += a.dot(b.cross(c));
    }
    -six_v / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit tetrahedron with inward normals (a cavity).
    fn tet() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let t = vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]];
        (p, t)
    }

    #[test]
    fn closed_tet_has_its_volume() {
        let (p, t) = tet();
        let s = check_shells(&p, &t).unwrap();
        assert_eq!(s.len(), 1);
        assert!((s[0].volume - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn flipped_face_is_misoriented() {
        let (p, mut t) = tet();
        t[2] = [1, 2, 3];
        let f = check_shells(&p, &t).unwrap_err();
        assert_eq!(f.edges.len(), 3);
        assert!(f.edges.iter().all(|e| e.fault == EdgeFault::Misoriented));
    }

    #[test]
    fn two_tets_touching_at_a_vertex_are_non_manifold() {
        let (mut p, mut t) = tet();
        // Second tet sharing vertex 0, mirrored through the origin.
        p.extend([-DVec3::X, -DVec3::Y, -DVec3::Z]);
        t.extend([[0, 5, 4], [0, 4, 6], [4, 5, 6], [0, 6, 5]]);
        let f = check_shells(&p, &t).unwrap_err();
        assert!(f.edges.is_empty());
        assert_eq!(f.vertices.len(), 1);
        assert_eq!(f.vertices[0].vertex, 0);
        assert_eq!(f.vertices[0].fans, 2);
    }
}
