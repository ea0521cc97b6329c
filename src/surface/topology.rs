//! Surface topology diagnostics on top of [`EdgeMap`]: open (boundary)
//! edges, non-manifold edges, inconsistently oriented edges, connected
//! shells through manifold edges, whether each shell is closed, and the
//! volume each shell encloses.

use super::edges::EdgeMap;
use super::Surface;
use crate::geom::{Incidence, UnionFind};
use glam::DVec3;

/// One connected shell: triangles joined through edges used exactly twice.
#[derive(Clone, Debug)]
pub struct Shell {
    /// Triangle ids, ascending.
    pub triangles: Vec<u32>,
    /// Every edge of the shell is used an even number of times by the
    /// shell's own triangles, as often in each direction: the shell bounds
    /// a volume.
    pub closed: bool,
    /// No edge inside the shell is used twice in the same direction.
    pub consistently_oriented: bool,
    /// Σ a·(b×c)/6 over the shell's triangles (about the shell's box centre,
    /// which changes nothing for a closed shell but limits cancellation).
    /// Positive when a closed shell's normals point outward.
    pub volume: f64,
    pub area: f64,
    /// Patch ids present in the shell, ascending.
    pub patches: Vec<u32>,
}

/// Edge classification and shells of a surface.
#[derive(Clone, Debug)]
pub struct Topology {
    pub edges: EdgeMap,
    /// Edges used by one triangle.
    pub open_edges: Vec<u32>,
    /// Edges used by three or more triangles.
    pub non_manifold_edges: Vec<u32>,
    /// Edges used by two triangles running the same way along them.
    pub inconsistent_edges: Vec<u32>,
    pub shells: Vec<Shell>,
    /// Shell id of each triangle.
    pub shell_of: Vec<u32>,
}

impl Topology {
    /// Builds edges, classifies them and finds the shells of `surface`.
    pub fn build(surface: &Surface) -> Topology {
        let edges = EdgeMap::build(&surface.triangles);
        let mut open_edges = Vec::new();
        let mut non_manifold_edges = Vec::new();
        let mut inconsistent_edges = Vec::new();
        for e in 0..edges.n_edges() {
            let u = edges.uses_of(e);
            match u.len() {
                1 => open_edges.push(e as u32),
                2 => {
                    if u[0].forward == u[1].forward {
                        inconsistent_edges.push(e as u32);
                    }
                }
                _ => non_manifold_edges.push(e as u32),
            }
        }
        let (shell_of, n_shells) = components(&edges, surface.triangles.len());
        let members = Incidence::from_pairs(n_shells, || {
            shell_of.iter().enumerate().map(|(t, &s)| (s, t as u32))
        });
        let shells = (0..n_shells)
            .map(|s| make_shell(surface, &edges, members.row(s).to_vec()))
            .collect();
        Topology {
            edges,
            open_edges,
            non_manifold_edges,
            inconsistent_edges,
            shells,
            shell_of,
        }
    }

    /// True when every edge is used by two triangles in opposite directions.
    pub fn is_closed_manifold(&self) -> bool {
        self.open_edges.is_empty()
            && self.non_manifold_edges.is_empty()
            && self.inconsistent_edges.is_empty()
    }

    /// The two end positions of edge `e`.
    pub fn edge_points(&self, surface: &Surface, e: u32) -> [DVec3; 2] {
        let (a, b) = self.edges.ends[e as usize];
        [surface.points[a as usize], surface.points[b as usize]]
    }
}

/// Connected components of triangles through edges with exactly two uses,
/// by `geom::UnionFind`. Returns the component of each triangle (numbered by
/// first triangle) and their count.
fn components(edges: &EdgeMap, n_tri: usize) -> (Vec<u32>, usize) {
    let mut sets = UnionFind::new(n_tri);
    for e in 0..edges.n_edges() {
        let u = edges.uses_of(e);
        if u.len() == 2 {
            sets.union(u[0].triangle as usize, u[1].triangle as usize);
        }
    }
    let mut id = vec![u32::MAX; n_tri];
    let mut out = vec![0u32; n_tri];
    let mut n = 0;
    for (t, slot) in out.iter_mut().enumerate() {
        let r = sets.find(t);
        if id[r] == u32::MAX {
            id[r] = n;
            n += 1;
        }
        *slot = id[r];
    }
    (out, n as usize)
}

fn make_shell(surface: &Surface, edges: &EdgeMap, triangles: Vec<u32>) -> Shell {
    let mut bb = crate::geom::Aabb::EMPTY;
    for &t in &triangles {
        for p in surface.corners(t as usize) {
            bb.grow(p);
        }
    }
    let o = bb.center();
    let mut volume = 0.0;
    let mut area = 0.0;
    let mut patches: Vec<u32> = Vec::new();
    for &t in &triangles {
        let [a, b, c] = surface.corners(t as usize).map(|p| p - o);
        volume += a.dot(b.cross(c)) / 6.0;
        area += 0.5 * (b - a).cross(c - a).length();
        patches.push(surface.patch[t as usize]);
    }
    patches.sort_unstable();
    patches.dedup();
    // Closed: on every edge the shell's own uses balance (as many forward
    // as backward), which for a manifold edge means two opposite uses.
    let in_shell = |t: u32| triangles.binary_search(&t).is_ok();
    let mut closed = true;
    let mut consistent = true;
    let mut seen: Vec<u32> = Vec::with_capacity(triangles.len() * 3);
    for &t in &triangles {
        seen.extend_from_slice(&edges.tri_edges[t as usize]);
    }
    seen.sort_unstable();
    seen.dedup();
    for &e in &seen {
        let uses = edges.uses_of(e as usize);
        let (mut fwd, mut bwd) = (0, 0);
        for u in uses.iter().filter(|u| in_shell(u.triangle)) {
            if u.forward {
                fwd += 1;
            } else {
                bwd += 1;
            }
        }
        if fwd != bwd {
            closed = false;
        }
        if uses.len() == 2 && uses[0].forward == uses[1].forward {
            consistent = false;
        }
    }
    // An inconsistently oriented shell can still be closed as a set of
    // triangles; count it closed when every edge is used an even number of
    // times, but its volume is then meaningless.
    if !closed && !consistent {
        closed = seen.iter().all(|&e| {
            edges
                .uses_of(e as usize)
                .iter()
                .filter(|u| in_shell(u.triangle))
                .count()
                % 2
                == 0
        });
    }
    Shell {
        triangles,
        closed,
        consistently_oriented: consistent,
        volume,
        area,
        patches,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tet() -> Surface {
        Surface::unit_tet("t")
    }

    #[test]
    fn tetrahedron_is_one_closed_shell_of_volume_one_sixth() {
        let t = Topology::build(&tet());
        assert!(t.is_closed_manifold());
        assert_eq!(t.shells.len(), 1);
        assert!(t.shells[0].closed);
        assert!((t.shells[0].volume - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn flipped_triangle_is_reported() {
        let mut s = tet();
        s.triangles[0] = [0, 1, 2];
        let t = Topology::build(&s);
        assert_eq!(t.inconsistent_edges.len(), 3);
        assert_eq!(t.shells.len(), 1);
        assert!(!t.shells[0].consistently_oriented);
        assert!(t.shells[0].closed);
    }

    #[test]
    fn missing_face_opens_three_edges() {
        let mut s = tet();
        s.triangles.pop();
        s.patch.pop();
        let t = Topology::build(&s);
        assert_eq!(t.open_edges.len(), 3);
        assert!(!t.shells[0].closed);
    }
}
