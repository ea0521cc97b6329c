//! A constrained Delaunay triangulation (`spade`) over points that carry
//! ids: the points are inserted in the order given, each must land on a
//! vertex of its own (spade merges equal positions, and two ids at one
//! spot could not both be closed), and constraint edges are named by ids.
//! Both planar triangulations of hexdom (the cavity's caps on domain planes,
//! the faces of the box that closes open sheets) are built through it.

use rustc_hash::FxHashMap;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// Why the triangulation could not take a point or an edge.
#[derive(Clone, Debug, PartialEq)]
pub enum CdtError {
    /// spade refused point `id` (a non-finite or too large coordinate).
    Insert { id: u32, reason: String },
    /// Point `b` landed on the vertex of the earlier point `a`.
    Coincident { a: u32, b: u32 },
    /// Edge `a`-`b` crosses a constraint edge added before it.
    Crossing { a: u32, b: u32 },
}

/// The triangulation and the id of each of its first vertices.
pub struct IdCdt {
    pub cdt: ConstrainedDelaunayTriangulation<Point2<f64>>,
    /// The id of vertex `i`, for the vertices inserted from ids (spade's
    /// refinement adds vertices after them, with no id).
    pub id_of: Vec<u32>,
    handle: FxHashMap<u32, FixedVertexHandle>,
}

impl IdCdt {
    /// Inserts the points `ids`, point `id` at `uv(id)`, in that order.
    pub fn with_points(ids: &[u32], uv: impl Fn(u32) -> (f64, f64)) -> Result<IdCdt, CdtError> {
        let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
            ConstrainedDelaunayTriangulation::new();
        let mut id_of: Vec<u32> = Vec::with_capacity(ids.len());
        let mut handle: FxHashMap<u32, FixedVertexHandle> = FxHashMap::default();
        for &id in ids {
            let (u, v) = uv(id);
            let h = cdt
                .insert(Point2::new(u, v))
                .map_err(|e| CdtError::Insert {
                    id,
                    reason: format!("{e:?}"),
                })?;
            if h.index() != id_of.len() {
                return Err(CdtError::Coincident {
                    a: id_of[h.index()],
                    b: id,
                });
            }
            id_of.push(id);
            handle.insert(id, h);
        }
        Ok(IdCdt { cdt, id_of, handle })
    }

    /// Makes edge `a`-`b` (ids given to [`IdCdt::with_points`]) a
    /// constraint. True when the edge stands whole afterwards; false when
    /// spade had to split it at a vertex lying on it.
    pub fn constrain(&mut self, a: u32, b: u32) -> Result<bool, CdtError> {
        let (ha, hb) = (self.handle[&a], self.handle[&b]);
        if self.cdt.exists_constraint(ha, hb) {
            return Ok(true);
        }
        if !self.cdt.can_add_constraint(ha, hb) {
            return Err(CdtError::Crossing { a, b });
        }
        self.cdt.add_constraint(ha, hb);
        Ok(self.cdt.exists_constraint(ha, hb))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_with_its_diagonal_makes_two_triangles() {
        let uv = |i: u32| [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)][i as usize];
        let mut t = IdCdt::with_points(&[3, 1, 0, 2], uv).unwrap();
        assert_eq!(t.id_of, vec![3, 1, 0, 2]);
        assert!(t.constrain(1, 3).unwrap());
        assert_eq!(t.cdt.num_inner_faces(), 2);
    }

    #[test]
    fn coincident_points_and_crossing_edges_are_errors() {
        let uv = |i: u32| [(0.0, 0.0), (1.0, 0.0), (0.0, 0.0)][i as usize];
        assert!(matches!(
            IdCdt::with_points(&[0, 1, 2], uv),
            Err(CdtError::Coincident { a: 0, b: 2 })
        ));
        let uv = |i: u32| [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)][i as usize];
        let mut t = IdCdt::with_points(&[0, 1, 2, 3], uv).unwrap();
        assert!(t.constrain(0, 2).unwrap());
        assert_eq!(t.constrain(1, 3), Err(CdtError::Crossing { a: 1, b: 3 }));
    }

    #[test]
    fn an_edge_through_a_vertex_is_split() {
        let uv = |i: u32| [(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 1.0)][i as usize];
        let mut t = IdCdt::with_points(&[0, 1, 2, 3], uv).unwrap();
        assert!(!t.constrain(0, 1).unwrap());
    }
}
