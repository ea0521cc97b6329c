//! Where a mesh's worst faces are: internal faces over non-orthogonality
//! thresholds counted by the shapes of the two cells they join (tet–tet,
//! prism–tet, hex–polyhedron, ...), and the worst few faces with their
//! place. A count by cell pair says which stage made the trouble: the
//! tetrahedra, the layers' last prisms, the octree's split faces.

use super::polymesh::PolyMesh;
use super::quality::{cell_shapes, CellShape, Metrics};
use glam::DVec3;
use std::fmt;

/// The thresholds counted (degrees).
pub const THRESHOLDS: [f64; 4] = [50.0, 60.0, 65.0, 70.0];

/// Faces over each of [`THRESHOLDS`] between cells of two shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct PairCount {
    /// The two shapes, in `CellShape` order.
    pub shapes: (CellShape, CellShape),
    pub over: [usize; 4],
}

/// One bad face: its non-orthogonality, centre and the shapes it joins.
#[derive(Clone, Debug, PartialEq)]
pub struct BadFace {
    pub face: usize,
    pub degrees: f64,
    pub centre: DVec3,
    pub shapes: (CellShape, CellShape),
}

/// The counts by cell pair (pairs with no face over the lowest threshold
/// left out) and the `n_worst` worst faces, worst first.
#[derive(Clone, Debug, PartialEq)]
pub struct Hotspots {
    pub pairs: Vec<PairCount>,
    pub worst: Vec<BadFace>,
}

/// Finds the hotspots of `mesh` from its metrics.
pub fn hotspots(mesh: &PolyMesh, metrics: &Metrics, n_worst: usize) -> Hotspots {
    let shapes = cell_shapes(mesh);
    let mut pairs: Vec<PairCount> = Vec::new();
    let mut bad: Vec<BadFace> = Vec::new();
    for (f, &cos) in metrics.ortho.iter().enumerate() {
        let degrees = cos.clamp(-1.0, 1.0).acos().to_degrees();
        if degrees <= THRESHOLDS[0] {
            continue;
        }
        let (a, b) = (
            shapes[mesh.owner[f] as usize],
            shapes[mesh.neighbour[f] as usize],
        );
        let pair = if a <= b { (a, b) } else { (b, a) };
        let i = match pairs.iter().position(|p| p.shapes == pair) {
            Some(i) => i,
            None => {
                pairs.push(PairCount {
                    shapes: pair,
                    over: [0; 4],
                });
                pairs.len() - 1
            }
        };
        for (k, t) in THRESHOLDS.iter().enumerate() {
            if degrees > *t {
                pairs[i].over[k] += 1;
            }
        }
        bad.push(BadFace {
            face: f,
            degrees,
            centre: metrics.face_centres[f],
            shapes: pair,
        });
    }
    pairs.sort_by_key(|p| std::cmp::Reverse(p.over));
    bad.sort_by(|p, q| q.degrees.total_cmp(&p.degrees).then(p.face.cmp(&q.face)));
    bad.truncate(n_worst);
    Hotspots { pairs, worst: bad }
}

impl fmt::Display for Hotspots {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        if self.pairs.is_empty() {
            return writeln!(f, "no internal face over {} deg", THRESHOLDS[0]);
        }
        writeln!(
            f,
            "non-orthogonal faces by the cells they join     > {}    > {}    > {}    > {}",
            THRESHOLDS[0], THRESHOLDS[1], THRESHOLDS[2], THRESHOLDS[3]
        )?;
        for p in &self.pairs {
            let label = format!("{}-{}", p.shapes.0.name(), p.shapes.1.name());
            writeln!(
                f,
                "  {label:<44} {:>7} {:>7} {:>7} {:>7}",
                p.over[0], p.over[1], p.over[2], p.over[3]
            )?;
        }
        writeln!(f, "worst faces:")?;
        for b in &self.worst {
            writeln!(
                f,
                "  face {:>9}  {:6.2} deg  {}-{}  at ({:.4}, {:.4}, {:.4})",
                b.face,
                b.degrees,
                b.shapes.0.name(),
                b.shapes.1.name(),
                b.centre.x,
                b.centre.y,
                b.centre.z
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builder::build_polymesh;
    use crate::mesh::cells::CellSoup;
    use crate::mesh::polymesh::{PatchKind, PatchSpec};
    use crate::mesh::NO_PATCH;

    /// Two tets on the triangle abc in z = 0, apexes d above and e below,
    /// e shifted by `s` along x: the centroids differ by (e − d) / 4, so the
    /// shared face's non-orthogonality is atan(s / 2).
    fn two_tets(s: f64) -> PolyMesh {
        let mut soup = CellSoup::new();
        for p in [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.3, 0.3, 1.0),
            DVec3::new(0.3 + s, 0.3, -1.0),
        ] {
            soup.add_point(p);
        }
        let (a, b, c, d, e) = (0, 1, 2, 3, 4);
        // Outward faces of abcd (above abc) and of abce (below).
        soup.add_cell(
            [
                (&[a, c, b][..], NO_PATCH),
                (&[a, b, d][..], 0),
                (&[b, c, d][..], 0),
                (&[c, a, d][..], 0),
            ],
            0,
        );
        soup.add_cell(
            [
                (&[a, b, c][..], NO_PATCH),
                (&[a, e, b][..], 0),
                (&[b, e, c][..], 0),
                (&[c, e, a][..], 0),
            ],
            0,
        );
        build_polymesh(&soup, &[PatchSpec::new("walls", PatchKind::Wall)], &[]).unwrap()
    }

    #[test]
    fn a_skewed_tet_pair_is_counted_at_its_angle() {
        // 62 degrees: over 50 and 60, not over 65 or 70.
        let s = 2.0 * 62f64.to_radians().tan();
        let mesh = two_tets(s);
        let h = hotspots(&mesh, &Metrics::compute(&mesh), 5);
        assert_eq!(h.pairs.len(), 1);
        assert_eq!(h.pairs[0].shapes, (CellShape::Tet, CellShape::Tet));
        assert_eq!(h.pairs[0].over, [1, 1, 0, 0]);
        assert_eq!(h.worst.len(), 1);
        assert!((h.worst[0].degrees - 62.0).abs() < 1e-9, "{:?}", h.worst);
        assert!(h.to_string().contains("tet-tet"));
    }

    #[test]
    fn an_orthogonal_pair_has_no_hotspot() {
        let mesh = two_tets(0.0);
        let h = hotspots(&mesh, &Metrics::compute(&mesh), 5);
        assert!(h.pairs.is_empty() && h.worst.is_empty());
        assert!(h.to_string().starts_with("no internal face"));
    }
}
