//! The Delaunay resort's fill of a cavity: the Delaunay tetrahedralization
//! of its points (`delaunay`), its boundary recovered by flips (`recover`),
//! the inside told by a flood from the recovered triangles, and the pocket
//! round the triangles still missing filled the same way over its own
//! points, round after round while it shrinks.

use super::delaunay::{face_of, Delaunay, InsertError, NONE};
use crate::geom::predicates::orient3d;
use glam::DVec3;

/// What the Delaunay fill made of a cavity.
pub(crate) struct Outcome {
    /// Tets inside the cavity (corners are cavity points).
    pub tets: Vec<[u32; 4]>,
    /// What is left to fill, as a closed surface with normals into it: the
    /// boundary triangles not recovered with the tets at them taken out
    /// (empty when every boundary triangle was recovered).
    pub pocket: Vec<[u32; 3]>,
    /// Boundary triangles not recovered.
    pub missing: usize,
}

/// Fill the cavity bounded by `boundary` (normals inward) with the
/// Delaunay tets of its points, its boundary recovered by flips. Where a
/// triangle is not recovered, the tets that meet it or touch its corners
/// are left out, and the hole they leave is returned as `pocket`. None if
/// the inside cannot be told (the tets reached from the boundary's inner
/// sides leak out).
pub(crate) fn fill(
    points: &[DVec3],
    boundary: &[[u32; 3]],
) -> Result<Option<Outcome>, InsertError> {
    use super::check::{face_conflicts_tet, sorted3, Tet};
    let mut d = Delaunay::new(points)?;
    let left = super::recover::recover(&mut d, boundary);
    let faces = d.face_map();
    let key = |b: &[u32; 3]| sorted3(*b);
    let is_wall: rustc_hash::FxHashSet<[u32; 3]> = boundary.iter().map(key).collect();
    // Tets left out round the triangles not recovered.
    let mut out = vec![false; d.tets.len()];
    for &bi in &left {
        let b = boundary[bi];
        let bp = b.map(|x| d.pts[x as usize]);
        let mut queue = Vec::new();
        for &x in &b {
            let t = d.vt[x as usize];
            if t != NONE && !d.dead[t as usize] && d.tets[t as usize].contains(&x) {
                for s in d.star(x, t) {
                    if !out[s as usize] {
                        out[s as usize] = true;
                        queue.push(s);
                    }
                }
            }
        }
        while let Some(t) = queue.pop() {
            for &n in &d.nbr[t as usize] {
                if n == NONE || out[n as usize] {
                    continue;
                }
                let v = d.tets[n as usize];
                let tet = Tet::new(v, v.map(|x| d.pts[x as usize]));
                if face_conflicts_tet(b, bp, &tet) {
                    out[n as usize] = true;
                    queue.push(n);
                }
            }
        }
    }
    // Flood from the recovered triangles' inner sides.
    let mut inside = vec![false; d.tets.len()];
    let mut stack = Vec::new();
    for b in boundary {
        let Some(&(t, i)) = faces.get(&key(b)) else {
            continue;
        };
        let [p0, p1, p2] = b.map(|x| d.pts[x as usize]);
        let opp = d.pts[d.tets[t as usize][i] as usize];
        stack.push(if orient3d(p0, p1, p2, opp) > 0.0 {
            t
        } else {
            d.nbr[t as usize][i]
        });
    }
    while let Some(t) = stack.pop() {
        if t == NONE || inside[t as usize] || out[t as usize] {
            continue;
        }
        inside[t as usize] = true;
        let v = d.tets[t as usize];
        for i in 0..4 {
            if !is_wall.contains(&face_of(v, i)) {
                stack.push(d.nbr[t as usize][i]);
            }
        }
    }
    let n = d.n_input as u32;
    let tets: Vec<[u32; 4]> = d
        .live()
        .filter(|&t| inside[t as usize])
        .map(|t| d.tets[t as usize])
        .collect();
    if tets.iter().any(|v| v.iter().any(|&x| x >= n)) {
        return Ok(None);
    }
    // The pocket: boundary triangles with no inside tet on them, and the
    // inside tets' faces towards the tets left out, facing away from them.
    let mut pocket = Vec::new();
    for b in boundary {
        let covered = faces.get(&key(b)).is_some_and(|&(t, i)| {
            let nb = d.nbr[t as usize][i];
            let [p0, p1, p2] = b.map(|x| d.pts[x as usize]);
            let opp = d.pts[d.tets[t as usize][i] as usize];
            let inner = if orient3d(p0, p1, p2, opp) > 0.0 {
                t
            } else {
                nb
            };
            inner != NONE && inside[inner as usize]
        });
        if !covered {
            pocket.push(*b);
        }
    }
    for t in d.live().filter(|&t| inside[t as usize]) {
        let v = d.tets[t as usize];
        for i in 0..4 {
            let nb = d.nbr[t as usize][i];
            if (nb != NONE && inside[nb as usize]) || is_wall.contains(&face_of(v, i)) {
                continue;
            }
            let mut f = [v[(i + 1) % 4], v[(i + 2) % 4], v[(i + 3) % 4]];
            let [a, b, c] = f.map(|x| d.pts[x as usize]);
            if orient3d(a, b, c, d.pts[v[i] as usize]) > 0.0 {
                f.swap(0, 1);
            }
            pocket.push(f);
        }
    }
    Ok(Some(Outcome {
        tets,
        pocket,
        missing: left.len(),
    }))
}

/// Most rounds of `fill_rounds`.
const POCKET_ROUNDS: usize = 8;

/// `fill` over the cavity's own points only (the caller's array may hold
/// many more, the whole mesh's, and every point given is inserted), then
/// the pocket it leaves filled the same way over the pocket's own points
/// (the points round it no longer in the way), round after round while
/// the pocket shrinks. Tets and pocket are over the caller's ids.
pub(crate) fn fill_rounds(
    points: &[DVec3],
    boundary: &[[u32; 3]],
) -> Result<Option<Outcome>, InsertError> {
    let Some(mut out) = fill_own_points(points, boundary)? else {
        return Ok(None);
    };
    for _ in 0..POCKET_ROUNDS {
        if out.pocket.is_empty() {
            break;
        }
        let Ok(Some(o)) = fill_own_points(points, &out.pocket) else {
            break;
        };
        if o.pocket.len() >= out.pocket.len() {
            break;
        }
        out.tets.extend(o.tets);
        out.pocket = o.pocket;
        out.missing = o.missing;
    }
    Ok(Some(out))
}

/// `fill` of the surface `boundary` over just the points it uses.
fn fill_own_points(
    points: &[DVec3],
    boundary: &[[u32; 3]],
) -> Result<Option<Outcome>, InsertError> {
    let mut ids: Vec<u32> = boundary.iter().flatten().copied().collect();
    ids.sort_unstable();
    ids.dedup();
    let local = |x: u32| ids.binary_search(&x).map_or(u32::MAX, |i| i as u32);
    let pts: Vec<DVec3> = ids.iter().map(|&x| points[x as usize]).collect();
    let tris: Vec<[u32; 3]> = boundary.iter().map(|t| t.map(local)).collect();
    let global = |x: u32| ids[x as usize];
    Ok(fill(&pts, &tris)?.map(|o| Outcome {
        tets: o.tets.into_iter().map(|t| t.map(global)).collect(),
        pocket: o.pocket.into_iter().map(|f| f.map(global)).collect(),
        missing: o.missing,
    }))
}
