//! Tets on two boundary faces of one outer cell, taken apart by a flip.
//!
//! Such a tet (over both halves of a hexahedron's split top, or of a layer
//! cell's split side) joins the two cells by two faces; where it is flat
//! as well, checkMesh fails its aspect ratio (the wing's trailing edge
//! gave 5,584). A pocket the Delaunay-first fill leaves to the advance can
//! close one in. Each is flipped away: a 2-3 flip across one of its two
//! other faces, or the removal of its edge off both twin faces, whichever
//! keeps the tiling and makes no such tet itself; the quality pass and the
//! repair that follow mend the shapes. A Delaunay-first fill that keeps
//! one meets the guard (the advance fills the cavity too).

use super::adjacency::TetAdjacency;
use super::check::{sorted3, TET_FACES};
use super::flips;
use super::ortho::OuterCells;
use super::quality::tet_quality;
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// The two faces (indices in `TET_FACES`) of tet `t` that are boundary
/// faces of one outer cell, if any.
pub(crate) fn twin_faces(outer: &OuterCells, t: [u32; 4]) -> Option<[usize; 2]> {
    let centres = TET_FACES.map(|fc| outer.get(&sorted3(fc.map(|j| t[j]))).map(|(o, _)| o));
    for i in 0..4 {
        for j in i + 1..4 {
            if centres[i].is_some() && centres[i] == centres[j] {
                return Some([i, j]);
            }
        }
    }
    None
}

/// How many tets of `tets` are on two faces of one outer cell.
pub(crate) fn count(tets: &[[u32; 4]], outer: &OuterCells) -> usize {
    if outer.is_empty() {
        return 0;
    }
    tets.iter()
        .filter(|&&t| twin_faces(outer, t).is_some())
        .count()
}

/// Flips away every tet of `tets` on two faces of one outer cell; returns
/// how many were mended and how many are left (no flip kept the tiling).
/// `tets` is untouched when there is none.
pub(crate) fn untwin(
    pts: &[DVec3],
    tets: &mut Vec<[u32; 4]>,
    outer: &OuterCells,
) -> (usize, usize) {
    if outer.is_empty() {
        return (0, 0);
    }
    let twins: Vec<u32> = (0..tets.len() as u32)
        .filter(|&i| twin_faces(outer, tets[i as usize]).is_some())
        .collect();
    if twins.is_empty() {
        return (0, 0);
    }
    let mut adj = TetAdjacency::new(pts.len(), tets);
    let clean = |new: &[[u32; 4]]| new.iter().all(|&t| twin_faces(outer, t).is_none());
    let mut mended = 0;
    for t in twins {
        if !adj.alive(t) {
            continue;
        }
        let tv = adj.tet(t);
        let Some([k1, k2]) = twin_faces(outer, tv) else {
            continue;
        };
        let done = flip_across(pts, &mut adj, t, [k1, k2], &clean)
            || flip_edge(pts, &mut adj, tv, [k1, k2], &clean);
        mended += usize::from(done);
    }
    *tets = adj.into_alive();
    (mended, count(tets, outer))
}

/// A 2-3 flip of tet `t` across one of its faces other than `twin`.
fn flip_across(
    pts: &[DVec3],
    adj: &mut TetAdjacency,
    t: u32,
    twin: [usize; 2],
    clean: &dyn Fn(&[[u32; 4]]) -> bool,
) -> bool {
    let tv = adj.tet(t);
    for k in (0..4).filter(|k| !twin.contains(k)) {
        let Some(u) = adj.partner(&sorted3(TET_FACES[k].map(|j| tv[j])), t) else {
            continue;
        };
        if let Some(new) = flips::flip23(pts, adj, t, k, u) {
            if clean(&new) {
                adj.kill(t);
                adj.kill(u);
                for n in new {
                    adj.add(n);
                }
                return true;
            }
        }
    }
    false
}

/// The edge of tet `tv` on neither twin face (it joins the two corners
/// they leave out) removed: a 3-2 flip, or its ring of four to six tets
/// replaced by the tets joining its ends to a triangulation of the ring's
/// equator, the one with the best worst mean ratio.
fn flip_edge(
    pts: &[DVec3],
    adj: &mut TetAdjacency,
    tv: [u32; 4],
    twin: [usize; 2],
    clean: &dyn Fn(&[[u32; 4]]) -> bool,
) -> bool {
    let (u, w) = (tv[flips::OPP[twin[0]]], tv[flips::OPP[twin[1]]]);
    let ring = adj.edge_ring(u, w);
    let new = if ring.len() == 3 {
        flips::flip32(pts, adj, u, w).map(|(_, new)| new.to_vec())
    } else if (4..=MAX_RING).contains(&ring.len()) {
        flips::equator(pts, adj, u, w, &ring).and_then(|cyc| {
            flips::polygon_triangulations(cyc.len())
                .into_iter()
                .map(|tri| {
                    tri.iter()
                        .flat_map(|&[i, j, k]| {
                            let (a, b, c) = (cyc[i], cyc[j], cyc[k]);
                            [[a, b, c, u], [a, c, b, w]]
                        })
                        .collect::<Vec<_>>()
                })
                .filter(|new| new.iter().all(|&t| positive(pts, t)))
                .map(|new| (worst_quality(pts, &new), new))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, new)| new)
        })
    } else {
        None
    };
    let Some(new) = new.filter(|new| clean(new)) else {
        return false;
    };
    for r in ring {
        adj.kill(r);
    }
    for n in new {
        adj.add(n);
    }
    true
}

/// Rings round an edge up to this many tets are re-tiled.
const MAX_RING: usize = 6;

fn positive(pts: &[DVec3], t: [u32; 4]) -> bool {
    let [a, b, c, d] = t.map(|i| pts[i as usize]);
    orient3d(a, b, c, d) > 0.0
}

fn worst_quality(pts: &[DVec3], tets: &[[u32; 4]]) -> f64 {
    tets.iter()
        .map(|&t| tet_quality(pts, t))
        .fold(f64::INFINITY, f64::min)
}
