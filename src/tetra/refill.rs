//! The worst spots of a Delaunay-first fill re-filled by the advance.
//!
//! The Delaunay fill uses only the cavity's own points, and the quality
//! pass and the repair mend most of what that leaves. Where the gap is
//! thick for its spacing (a stern's tip, where the layers' fronts close
//! round the axis) a few faces stay well over the rest. Round each such
//! face the tets at its corners are taken out, and the hole they leave,
//! a small cavity whose faces are kept (cavity boundary faces with their
//! outer cells, and the faces of the tets round it with theirs), is
//! filled by the advance with points of its own, then improved and
//! repaired on its own. The new tets replace the old only where the hole's
//! worst face (its boundary faces against the cells outside included) is
//! better than before, so a refill can never make the fill worse.

use super::adjacency::{TetAdjacency, NONE};
use super::advance::Mesher;
use super::check::{sorted3, TET_FACES};
use super::ortho::{boundary_cos, OuterCells};
use super::quality::non_orthogonality_deg;
use super::{face_towards, finish, validate, DelaunayUse, TetParams, TetStats};
use glam::DVec3;
use rustc_hash::{FxHashMap, FxHashSet};
use std::time::Instant;

/// Faces over this many degrees are re-filled.
pub(super) const REFILL_DEG: f64 = 55.0;
/// Most holes re-filled in one fill; the worst faces come first.
const MAX_HOLES: usize = 64;
/// Largest hole (in tets) re-filled: a bigger one is left as it is.
const MAX_HOLE_TETS: usize = 600;
/// Candidate checks a refill's advance may make per face of its hole.
const HOLE_WORK_PER_FACE: usize = 400;

/// Non-orthogonality (degrees) of every face of `tets` that has a tet on
/// both sides or an outer cell, with the tets on it.
fn face_angles(pts: &[DVec3], adj: &TetAdjacency, outer: &OuterCells) -> Vec<(f64, [u32; 2])> {
    let centroid = |t: u32| adj.tet(t).iter().map(|&i| pts[i as usize]).sum::<DVec3>() / 4.0;
    let mut out = Vec::new();
    for (key, [t1, t2]) in adj.faces() {
        if t2 != NONE {
            let [a, b, c] = key.map(|i| pts[i as usize]);
            out.push((
                non_orthogonality_deg(a, b, c, centroid(t1), centroid(t2)),
                [t1, t2],
            ));
        } else if let Some((o, n)) = outer.get(key) {
            out.push((
                boundary_cos(n, o, centroid(t1)).acos().to_degrees(),
                [t1, NONE],
            ));
        }
    }
    out
}

/// Re-fills the holes round the faces of `tets` over [`REFILL_DEG`] (see
/// the module comment); new points are appended to `pts`. Returns how many holes were re-filled.
pub(super) fn refill_worst(
    pts: &mut Vec<DVec3>,
    tets: &mut Vec<[u32; 4]>,
    outer: &OuterCells,
    size: &(dyn Fn(DVec3) -> f64 + Sync),
    params: &TetParams,
    stats: &mut TetStats,
) -> usize {
    let adj = TetAdjacency::new(pts.len(), tets);
    let mut bad: Vec<(f64, [u32; 2])> = face_angles(pts, &adj, outer)
        .into_iter()
        .filter(|f| f.0 > REFILL_DEG)
        .collect();
    if bad.is_empty() {
        return 0;
    }
    bad.sort_by(|a, b| b.0.total_cmp(&a.0));
    // The tets round the corners of the tets on each bad face, the worst
    // first; overlapping sets join into one hole.
    let mut hole_of: FxHashMap<u32, usize> = FxHashMap::default();
    let mut holes: Vec<Vec<u32>> = Vec::new();
    for (_, on) in bad.iter().take(MAX_HOLES) {
        let mut set: Vec<u32> = Vec::new();
        for &t in on.iter().filter(|&&t| t != NONE) {
            for v in adj.tet(t) {
                set.extend_from_slice(adj.around(v));
            }
        }
        set.sort_unstable();
        set.dedup();
        let mut joined: Vec<usize> = set.iter().filter_map(|t| hole_of.get(t).copied()).collect();
        joined.sort_unstable();
        joined.dedup();
        let h = joined.first().copied().unwrap_or(holes.len());
        if h == holes.len() {
            holes.push(Vec::new());
        }
        for &o in joined.iter().skip(1) {
            let moved = std::mem::take(&mut holes[o]);
            for &t in &moved {
                hole_of.insert(t, h);
            }
            holes[h].extend(moved);
        }
        for t in set {
            if hole_of.insert(t, h).is_none() {
                holes[h].push(t);
            }
        }
    }
    holes.retain(|h| !h.is_empty());
    let mut dead: FxHashSet<u32> = FxHashSet::default();
    let mut added: Vec<[u32; 4]> = Vec::new();
    let mut done = 0;
    for hole in holes.iter().filter(|h| h.len() <= MAX_HOLE_TETS) {
        if let Some(new) = refill_hole(pts, &adj, hole, outer, size, params, stats) {
            dead.extend(hole.iter().copied());
            added.extend(new);
            done += 1;
        }
    }
    if done > 0 {
        let mut kept: Vec<[u32; 4]> = (0..tets.len() as u32)
            .filter(|t| !dead.contains(t))
            .map(|t| tets[t as usize])
            .collect();
        kept.extend(added);
        *tets = kept;
    }
    done
}

/// The hole left by the tets `hole` of `adj`, filled anew; the new tets
/// (over `pts`, new points appended) if the hole's worst face is better
/// than before, else None and `pts` as it was.
#[allow(clippy::too_many_arguments)]
fn refill_hole(
    pts: &mut Vec<DVec3>,
    adj: &TetAdjacency,
    hole: &[u32],
    outer: &OuterCells,
    size: &(dyn Fn(DVec3) -> f64 + Sync),
    params: &TetParams,
    stats: &mut TetStats,
) -> Option<Vec<[u32; 4]>> {
    let t0 = Instant::now();
    let inside: FxHashSet<u32> = hole.iter().copied().collect();
    let centroid = |t: u32| adj.tet(t).iter().map(|&i| pts[i as usize]).sum::<DVec3>() / 4.0;
    // The hole's faces, normals into it, each with the centre of the cell
    // beyond it (a kept tet, an outer cell, or none); and the old worst
    // angle over every face the refill can change.
    let mut faces: Vec<([u32; 3], DVec3)> = Vec::new();
    let mut old_worst: f64 = 0.0;
    for &t in hole {
        let v = adj.tet(t);
        for fc in TET_FACES {
            let key = sorted3(fc.map(|i| v[i]));
            let other = adj.partner(&key, t).filter(|&o| o != NONE);
            if other.is_some_and(|o| inside.contains(&o)) {
                let o = other.unwrap_or(NONE);
                if t < o {
                    let [a, b, c] = key.map(|i| pts[i as usize]);
                    old_worst =
                        old_worst.max(non_orthogonality_deg(a, b, c, centroid(t), centroid(o)));
                }
                continue;
            }
            let f = face_towards(pts, v, fc);
            let beyond = match other {
                Some(o) => {
                    let [a, b, c] = key.map(|i| pts[i as usize]);
                    old_worst =
                        old_worst.max(non_orthogonality_deg(a, b, c, centroid(t), centroid(o)));
                    centroid(o)
                }
                None => match outer.get(&key) {
                    Some((o, n)) => {
                        old_worst =
                            old_worst.max(boundary_cos(n, o, centroid(t)).acos().to_degrees());
                        o
                    }
                    None => DVec3::NAN,
                },
            };
            faces.push((f, beyond));
        }
    }
    // The hole over its own points, ids local.
    let mut ids: Vec<u32> = faces.iter().flat_map(|(f, _)| *f).collect();
    ids.sort_unstable();
    ids.dedup();
    let local = |x: u32| ids.binary_search(&x).map_or(u32::MAX, |i| i as u32);
    let lp: Vec<DVec3> = ids.iter().map(|&x| pts[x as usize]).collect();
    let lb: Vec<[u32; 3]> = faces.iter().map(|(f, _)| f.map(local)).collect();
    let lo: Vec<DVec3> = faces.iter().map(|(_, o)| *o).collect();
    if validate(&lp, &lb).is_err() {
        return None;
    }
    // A refill is a try, not a must: its advance gets work for the hole's
    // own faces only (the fill's bound counts 2000 faces more than it has,
    // as much as a whole small cavity) and no last resorts (the seal, the
    // relaxed rounds, the Delaunay resort); a hole its advance and
    // restarts do not close stays as it was.
    let hole_params = TetParams {
        delaunay: DelaunayUse::Resort,
        work_per_face: (HOLE_WORK_PER_FACE * lb.len()).div_ceil(lb.len() + 2000),
        ..params.clone()
    };
    let mut m = Mesher::new(&lp, &lb, size, &hole_params);
    if !m.run_restarts(false) {
        return None;
    }
    let (p, t, s) = m.finish();
    let louter = OuterCells::new(&lp, &lb, &lo);
    let f = finish(lp.len(), p, t, s, t0, &louter, &hole_params);
    tracing::debug!(
        "tetra refill: hole of {} tets, {} faces: worst {old_worst:.2} -> {:.2} deg",
        hole.len(),
        lb.len(),
        f.stats.max_non_orthogonality
    );
    if f.stats.max_non_orthogonality >= old_worst || !f.sound() {
        return None;
    }
    stats.time_advance += f.stats.time_advance;
    stats.time_improve += f.stats.time_improve;
    // Back to global ids: the hole's points, then its new ones appended.
    let mut global: FxHashMap<u32, u32> = FxHashMap::default();
    for (i, &x) in ids.iter().enumerate() {
        global.insert(i as u32, x);
    }
    for (i, q) in f.pts.iter().enumerate().skip(lp.len()) {
        global.insert(i as u32, pts.len() as u32);
        pts.push(*q);
    }
    Some(f.tets.iter().map(|t| t.map(|x| global[&x])).collect())
}
