//! Agglomeration of the fill's tetrahedra into convex polyhedral cells:
//! fewer cells in the transition band, as poly-hexcore meshers do, with no
//! new points and no face of the cavity's boundary touched.
//!
//! Only faces between two tets of the fill disappear; every cell keeps the
//! triangles of its tets that face another cell, the cavity's boundary or a
//! wall, so the cells beyond still meet it over the same triangles and the
//! assembly matches them as before. A merged cell is kept only when it is
//! *strictly convex* (every one of its vertices off a face's plane lies
//! strictly inside it, decided by exact `orient3d`; for two tets this is
//! the segment between the two apexes crossing the shared triangle's
//! interior), so checkMesh's concave-cell checks pass and no two of its
//! faces are coplanar, and only when the non-orthogonality and skewness of
//! its faces, judged with its volume centroid against the centres beyond as
//! checkMesh computes them, stay within [`MergeParams`]' bounds.
//!
//! Merges are greedy, in a fixed order: first pairs of tets, best first by
//! the merged cell's worst face (ties by tet ids), so that a good matching
//! is found before any cluster grows; then rounds that join any two
//! adjacent cells into one of at most [`MergeParams::max_tets`] tets, again
//! best first. Each merge is judged against the cells as they are when it
//! is taken, so a face between two merged cells is judged with both final
//! centres by the later of the two merges.

use super::check::sorted3;
use crate::geom::predicates::orient3d;
use crate::geom::DVec3;
use rustc_hash::{FxHashMap, FxHashSet};

const NONE: u32 = u32::MAX;

/// The kinds of merge round: pairs of single tets, the cells round an
/// edge, any two adjacent cells.
const ROUND_KINDS: usize = 3;
const TET_PAIRS: usize = 0;
const EDGE_RINGS: usize = 1;
const CELL_PAIRS: usize = 2;

/// How far merging may go.
#[derive(Clone, Copy, Debug)]
pub struct MergeParams {
    /// A merged cell's faces may reach this non-orthogonality (degrees),
    /// or the worst of the faces they replace if that is higher, but never
    /// more than [`MergeParams::max_non_ortho_deg`].
    pub free_non_ortho_deg: f64,
    /// No merged cell's face goes above this non-orthogonality (degrees).
    pub max_non_ortho_deg: f64,
    /// A merged cell's faces may reach this skewness (checkMesh's), or the
    /// worst of the faces they replace if that is higher.
    pub free_skewness: f64,
    /// The most tets one cell may be made of.
    pub max_tets: usize,
}

impl Default for MergeParams {
    /// 60 degrees is well under checkMesh's "severe" 70 and at the fills'
    /// worst tet-tet faces without merging (sphere 55.1, SUBOFF 59.9), so
    /// merging never raises the mesh's worst face. Up to 50 degrees a
    /// merge may make its faces worse than the ones it replaces: OpenFOAM's
    /// explicit non-orthogonal correction stays a modest part of the flux
    /// there (tan 50° = 1.2), and 40 left examples/sphere.toml's tets at
    /// 15.8% of its cells against 14.3%. Skewness may grow to 1 (checkMesh
    /// fails at 4).
    /// Eight tets make at most a cell of 12 or so faces, as the edge rings
    /// of a Delaunay-like fill hold 4 to 7.
    fn default() -> Self {
        MergeParams {
            free_non_ortho_deg: 50.0,
            max_non_ortho_deg: 60.0,
            free_skewness: 1.0,
            max_tets: 8,
        }
    }
}

/// What lies beyond a tet's face.
#[derive(Clone, Copy, Debug)]
enum Beyond {
    /// Another tet of the fill.
    Tet(u32),
    /// A cell outside the cavity, by its centre.
    Outer(DVec3),
    /// No cell: a wall or a cap on a domain plane.
    Boundary,
}

/// The fill's tets grouped into cells.
#[derive(Clone, Debug, Default)]
pub struct Agglomeration {
    /// The tets of each cell, ascending; cells in the order of their first
    /// tet, so a fill with nothing merged keeps its tets' order.
    pub cells: Vec<Vec<u32>>,
    /// Cells made of two tets or more.
    pub merged_cells: usize,
    /// Tets in those cells.
    pub merged_tets: usize,
}

/// The four faces of a positively oriented tet, each outward.
#[inline]
pub fn tet_faces(t: [u32; 4]) -> [[u32; 3]; 4] {
    let [a, b, c, d] = t;
    [[a, c, b], [a, b, d], [b, c, d], [a, d, c]]
}

/// The outward faces of a cell made of `cell`'s tets: their faces that no
/// other tet of the cell shares, in tet order. A one-tet cell gives its
/// four faces as [`tet_faces`] does.
pub fn cell_faces(tets: &[[u32; 4]], cell: &[u32]) -> Vec<[u32; 3]> {
    if let [t] = cell {
        return tet_faces(tets[*t as usize]).to_vec();
    }
    let mut count: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for &t in cell {
        for f in tet_faces(tets[t as usize]) {
            *count.entry(sorted3(f)).or_insert(0) += 1;
        }
    }
    cell.iter()
        .flat_map(|&t| tet_faces(tets[t as usize]))
        .filter(|f| count[&sorted3(*f)] == 1)
        .collect()
}

/// Whether the union of tets `abcd` and `abce` (sharing triangle `abc`,
/// on opposite sides of it) is strictly convex: the segment `de` crosses
/// the triangle's interior. Exact.
pub fn pair_is_convex(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> bool {
    let s = [
        orient3d(d, e, a, b),
        orient3d(d, e, b, c),
        orient3d(d, e, c, a),
    ];
    (s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0))
        && orient3d(a, b, c, d) * orient3d(a, b, c, e) < 0.0
}

/// Whether the closed triangle surface `faces` (outward) bounds a strictly
/// convex body: every vertex not on a face lies strictly inside its plane.
/// Exact.
fn strictly_convex(points: &[DVec3], faces: &[[u32; 3]], verts: &[u32]) -> bool {
    faces.iter().all(|f| {
        let [a, b, c] = f.map(|v| points[v as usize]);
        verts
            .iter()
            .filter(|v| !f.contains(v))
            .all(|&v| orient3d(a, b, c, points[v as usize]) < 0.0)
    })
}

/// The cosine of the non-orthogonality of a face with outward area `s`
/// from a cell centred at `own` to the cell centred at `nei`, as checkMesh
/// computes the angle (-1 when the centres or the face are degenerate).
/// Bounds are compared as cosines, so no angle is taken per face.
fn non_ortho_cos(own: DVec3, nei: DVec3, s: DVec3) -> f64 {
    let d = nei - own;
    let l = d.length() * s.length();
    if l == 0.0 {
        return -1.0;
    }
    (d.dot(s) / l).clamp(-1.0, 1.0)
}

/// checkMesh's skewness of a face (centre `fc`, area `s`, corners `corners`)
/// of the cell centred at `own`, with the cell beyond centred at `nei`
/// (`None` on a boundary).
fn skewness(fc: DVec3, s: DVec3, corners: [DVec3; 3], own: DVec3, nei: Option<DVec3>) -> f64 {
    const TINY: f64 = 1e-300;
    let cpf = fc - own;
    let (d, fd0) = match nei {
        Some(n) => {
            let d = n - own;
            (d, 0.2 * d.length())
        }
        None => {
            let nrm = s / (s.length() + TINY);
            let d = nrm * nrm.dot(cpf);
            (d, 0.4 * d.length())
        }
    };
    let sv = cpf - (s.dot(cpf) / (s.dot(d) + TINY)) * d;
    let sv_hat = sv / (sv.length() + TINY);
    let fd = corners
        .iter()
        .map(|&p| sv_hat.dot(p - fc).abs())
        .fold(fd0 + TINY, f64::max);
    sv.length() / fd
}

/// A face as [`skewness`] measures it: centre, area, corners, the centre of
/// its cell and of the cell beyond (if any).
type SkewFace = (DVec3, DVec3, [DVec3; 3], DVec3, Option<DVec3>);

/// A cell being built: its tets, volume and volume centroid.
#[derive(Clone, Debug)]
struct Cluster {
    tets: Vec<u32>,
    vol: f64,
    centre: DVec3,
}

/// The fill's tets with what lies beyond each face and the cells so far.
struct State<'a> {
    points: &'a [DVec3],
    tets: &'a [[u32; 4]],
    beyond: Vec<[Beyond; 4]>,
    /// Cluster of each tet (a cluster's id is one of its tets').
    of: Vec<u32>,
    clusters: Vec<Cluster>,
    /// Tets that stay cells of their own (on a face in `fixed`).
    fixed: Vec<bool>,
    /// Per kind of round (pairs of tets, edge rings, pairs of cells), the
    /// clusters changed since the last round of that kind.
    changed: [Vec<bool>; ROUND_KINDS],
    params: MergeParams,
    /// The cosines of `params`' two angle bounds.
    free_cos: f64,
    max_cos: f64,
}

/// Judged merge: the cosine of the merged cell's worst non-orthogonality,
/// for ordering (best first: the highest).
#[derive(Clone, Copy, Debug)]
struct Verdict {
    worst_cos: f64,
}

impl<'a> State<'a> {
    fn new(
        points: &'a [DVec3],
        tets: &'a [[u32; 4]],
        outer: &FxHashMap<[u32; 3], DVec3>,
        fixed: &FxHashSet<[u32; 3]>,
        params: MergeParams,
    ) -> Self {
        let mut by_face: FxHashMap<[u32; 3], [u32; 2]> = FxHashMap::default();
        for (t, &tet) in tets.iter().enumerate() {
            for f in tet_faces(tet) {
                let e = by_face.entry(sorted3(f)).or_insert([NONE, NONE]);
                if e[0] == NONE {
                    e[0] = t as u32;
                } else {
                    e[1] = t as u32;
                }
            }
        }
        let beyond = tets
            .iter()
            .enumerate()
            .map(|(t, &tet)| {
                tet_faces(tet).map(|f| {
                    let k = sorted3(f);
                    let [u, v] = by_face[&k];
                    let other = if u == t as u32 { v } else { u };
                    match outer.get(&k) {
                        // A cavity boundary triangle is never merged away.
                        Some(c) if c.is_nan() => Beyond::Boundary,
                        Some(c) => Beyond::Outer(*c),
                        None if other != NONE => Beyond::Tet(other),
                        None => Beyond::Boundary,
                    }
                })
            })
            .collect();
        let clusters = tets
            .iter()
            .enumerate()
            .map(|(t, &tet)| {
                let [a, b, c, d] = tet.map(|v| points[v as usize]);
                Cluster {
                    tets: vec![t as u32],
                    vol: orient3d_fast(a, b, c, d) / 6.0,
                    centre: (a + b + c + d) / 4.0,
                }
            })
            .collect();
        let fixed = tets
            .iter()
            .map(|&tet| tet_faces(tet).iter().any(|f| fixed.contains(&sorted3(*f))))
            .collect();
        State {
            points,
            tets,
            beyond,
            of: (0..tets.len() as u32).collect(),
            clusters,
            fixed,
            changed: std::array::from_fn(|_| vec![true; tets.len()]),
            params,
            free_cos: params.free_non_ortho_deg.to_radians().cos(),
            max_cos: params.max_non_ortho_deg.to_radians().cos(),
        }
    }

    /// The cell the clusters `group` (distinct, ascending) would make,
    /// judged: `None` when it holds a fixed tet, is too large, is not
    /// strictly convex, meets one cell over two faces, or its faces'
    /// non-orthogonality or skewness break the bounds.
    fn judge(&self, group: &[u32]) -> Option<Verdict> {
        let members = || group.iter().map(|&g| &self.clusters[g as usize]);
        if members().map(|c| c.tets.len()).sum::<usize>() > self.params.max_tets
            || group.iter().any(|&g| self.fixed[g as usize])
        {
            return None;
        }
        let vol: f64 = members().map(|c| c.vol).sum();
        let pair = self.tet_pair_convex(group);
        if vol <= 0.0 || pair == Some(false) {
            return None;
        }
        let centre = members().map(|c| c.vol * c.centre).sum::<DVec3>() / vol;
        let pts = self.points;
        let mut faces: Vec<[u32; 3]> = Vec::with_capacity(16);
        let mut verts: Vec<u32> = Vec::with_capacity(16);
        let mut beyond_cells: Vec<(u64, u64, u64)> = Vec::with_capacity(16);
        let (mut before_cos, mut after_cos) = (1.0f64, 1.0f64);
        // The faces' skewness before the merge is needed only where the
        // merged cell's passes the free bound: kept to measure then.
        let mut before_faces: Vec<SkewFace> = Vec::with_capacity(32);
        let mut after_skew = 0.0f64;
        for &t in members().flat_map(|c| c.tets.iter()) {
            let own = self.of[t as usize];
            let own_before = self.clusters[own as usize].centre;
            let tet = self.tets[t as usize];
            for (i, f) in tet_faces(tet).into_iter().enumerate() {
                let corners = f.map(|v| pts[v as usize]);
                let s = 0.5 * (corners[1] - corners[0]).cross(corners[2] - corners[0]);
                let fc = (corners[0] + corners[1] + corners[2]) / 3.0;
                let nei = match self.beyond[t as usize][i] {
                    Beyond::Tet(u) => {
                        let cu = self.of[u as usize];
                        if cu == own {
                            // Inside one of the clusters already.
                            continue;
                        }
                        let c = self.clusters[cu as usize].centre;
                        if group.binary_search(&cu).is_ok() {
                            // Removed by this merge: its angle counts as
                            // replaced.
                            before_cos = before_cos.min(non_ortho_cos(own_before, c, s));
                            before_faces.push((fc, s, corners, own_before, Some(c)));
                            continue;
                        }
                        beyond_cells.push((0, cu as u64, 0));
                        Some(c)
                    }
                    Beyond::Outer(c) => {
                        beyond_cells.push((1, c.x.to_bits(), c.y.to_bits() ^ c.z.to_bits()));
                        Some(c)
                    }
                    Beyond::Boundary => None,
                };
                faces.push(f);
                for v in f {
                    if !verts.contains(&v) {
                        verts.push(v);
                    }
                }
                if let Some(n) = nei {
                    before_cos = before_cos.min(non_ortho_cos(own_before, n, s));
                    after_cos = after_cos.min(non_ortho_cos(centre, n, s));
                    if after_cos < self.max_cos {
                        // Over the cap whatever the faces replaced.
                        return None;
                    }
                }
                before_faces.push((fc, s, corners, own_before, nei));
                after_skew = after_skew.max(skewness(fc, s, corners, centre, nei));
            }
        }
        let p = &self.params;
        // The angle bound max(before, free) capped at max, as cosines.
        let cos_bound = before_cos.min(self.free_cos).max(self.max_cos);
        if after_cos < cos_bound
            || (after_skew > p.free_skewness
                && before_faces.iter().all(|&(fc, s, corners, own, nei)| {
                    after_skew > skewness(fc, s, corners, own, nei)
                }))
        {
            return None;
        }
        beyond_cells.sort_unstable();
        if beyond_cells.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
        if pair.is_none() && !strictly_convex(pts, &faces, &verts) {
            return None;
        }
        Some(Verdict {
            worst_cos: after_cos,
        })
    }

    /// For two single tets, whether their union is strictly convex by the
    /// quick exact test of [`pair_is_convex`], made before the faces are
    /// measured and in place of the full test (which agrees with it);
    /// `None` for any other group.
    fn tet_pair_convex(&self, group: &[u32]) -> Option<bool> {
        let [x, y] = group else { return None };
        let (cx, cy) = (&self.clusters[*x as usize], &self.clusters[*y as usize]);
        if cx.tets.len() != 1 || cy.tets.len() != 1 {
            return None;
        }
        let (tx, ty) = (
            self.tets[cx.tets[0] as usize],
            self.tets[cy.tets[0] as usize],
        );
        let (Some(&d), Some(&e)) = (
            tx.iter().find(|v| !ty.contains(v)),
            ty.iter().find(|v| !tx.contains(v)),
        ) else {
            return None;
        };
        let shared: Vec<u32> = tx.iter().copied().filter(|v| ty.contains(v)).collect();
        let [a, b, c] = shared[..] else { return None };
        let p = |v: u32| self.points[v as usize];
        Some(pair_is_convex(p(a), p(b), p(c), p(d), p(e)))
    }

    /// Joins the clusters of `group` (ascending) into its first.
    fn join(&mut self, group: &[u32]) {
        let x = group[0];
        for &y in &group[1..] {
            let cy = std::mem::replace(
                &mut self.clusters[y as usize],
                Cluster {
                    tets: vec![],
                    vol: 0.0,
                    centre: DVec3::ZERO,
                },
            );
            for &t in &cy.tets {
                self.of[t as usize] = x;
            }
            let cx = &mut self.clusters[x as usize];
            let vol = cx.vol + cy.vol;
            cx.centre = (cx.vol * cx.centre + cy.vol * cy.centre) / vol;
            cx.vol = vol;
            cx.tets.extend_from_slice(&cy.tets);
        }
        self.clusters[x as usize].tets.sort_unstable();
    }

    /// The pairs of adjacent clusters, each once, as `[lower, higher]`
    /// ids, where both pass `keep`; ascending.
    fn adjacent_pairs(&self, keep: impl Fn(&Cluster) -> bool) -> Vec<Vec<u32>> {
        let mut pairs: Vec<Vec<u32>> = Vec::new();
        for (t, b) in self.beyond.iter().enumerate() {
            let x = self.of[t];
            for be in b {
                if let Beyond::Tet(u) = *be {
                    let y = self.of[u as usize];
                    if x < y && keep(&self.clusters[x as usize]) && keep(&self.clusters[y as usize])
                    {
                        pairs.push(vec![x, y]);
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        pairs
    }

    /// The clusters round each edge of the fill that more than two share,
    /// each group once, ascending: the cells round an edge (three tets
    /// round an edge whose pairs are all reflex can still be convex).
    fn edge_rings(&self) -> Vec<Vec<u32>> {
        let mut by_edge: FxHashMap<(u32, u32), Vec<u32>> = FxHashMap::default();
        for (t, tet) in self.tets.iter().enumerate() {
            for (i, j) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
                let e = (tet[i].min(tet[j]), tet[i].max(tet[j]));
                by_edge.entry(e).or_default().push(self.of[t]);
            }
        }
        let mut rings: Vec<Vec<u32>> = by_edge
            .into_values()
            .filter_map(|mut g| {
                g.sort_unstable();
                g.dedup();
                (g.len() > 2).then_some(g)
            })
            .collect();
        rings.sort_unstable();
        rings.dedup();
        rings
    }

    /// One greedy round of kind `kind` over `groups`: judged as the cells
    /// are now, best first, each taken if none of its clusters changed
    /// since the round began and it still passes. A group is judged only
    /// where one of its clusters, or a cluster next to one, changed since
    /// the last round of its kind: elsewhere the verdict is the one that
    /// round gave, and it was not taken. Returns the merges made.
    fn round(&mut self, kind: usize, groups: Vec<Vec<u32>>) -> usize {
        use rayon::prelude::*;
        let near = self.near_changed(kind);
        let mut judged: Vec<(f64, Vec<u32>)> = groups
            .into_par_iter()
            .filter(|g| g.iter().any(|&c| near[c as usize]))
            .filter_map(|g| self.judge(&g).map(|v| (v.worst_cos, g)))
            .collect();
        // Larger groups first at equal quality would be arbitrary; the
        // order is by worst angle (the highest cosine first), then ids, so
        // it is fixed.
        judged.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
        let mut touched = vec![false; self.clusters.len()];
        let mut made = 0;
        for (_, g) in judged {
            if g.iter().any(|&c| touched[c as usize]) {
                continue;
            }
            if self.judge(&g).is_some() {
                self.join(&g);
                for &c in &g {
                    touched[c as usize] = true;
                }
                for changed in &mut self.changed {
                    changed[g[0] as usize] = true;
                }
                made += 1;
            }
        }
        made
    }

    /// Per cluster: whether it or a cluster next to it changed since the
    /// last round of kind `kind`, which this clears.
    fn near_changed(&mut self, kind: usize) -> Vec<bool> {
        let changed = std::mem::replace(&mut self.changed[kind], vec![false; self.clusters.len()]);
        let mut near = changed.clone();
        for (c, cl) in self.clusters.iter().enumerate() {
            if !changed[c] {
                continue;
            }
            for &t in &cl.tets {
                for b in &self.beyond[t as usize] {
                    if let Beyond::Tet(u) = *b {
                        near[self.of[u as usize] as usize] = true;
                    }
                }
            }
        }
        near
    }
}

/// Six times the signed volume of `abcd`, in floating point (the tets are
/// known positive; this only weighs the centroids).
#[inline]
fn orient3d_fast(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a)
}

/// Groups the fill's tets (positively oriented, over `points`) into convex
/// cells. `outer` holds every cavity boundary triangle by its sorted
/// vertex ids with the centre of the cell beyond it, NaN where there is
/// none (a wall, a cap): those faces are never merged away, and are judged
/// as boundary faces. A tet with a face in `fixed` (sorted vertex ids) stays
/// a cell of its own: there a wall is bare but has cells beyond it that the
/// merge does not see (another meshed region's), so a merged cell's centre
/// could not be judged against them; fixing the tets keeps such a wall's
/// faces as the fill made them, on both sides.
pub fn agglomerate(
    points: &[DVec3],
    tets: &[[u32; 4]],
    outer: &FxHashMap<[u32; 3], DVec3>,
    fixed: &FxHashSet<[u32; 3]>,
    params: &MergeParams,
) -> Agglomeration {
    let mut st = State::new(points, tets, outer, fixed, *params);
    // Pairs first: a matching of single tets, best first.
    loop {
        let pairs = st.adjacent_pairs(|c| c.tets.len() == 1);
        if pairs.is_empty() || st.round(TET_PAIRS, pairs) == 0 {
            break;
        }
    }
    // Then the cells round an edge, and any two adjacent cells, up to the
    // size bound.
    loop {
        let rings = st.edge_rings();
        let made = st.round(EDGE_RINGS, rings);
        let pairs = st.adjacent_pairs(|c| !c.tets.is_empty());
        if made + st.round(CELL_PAIRS, pairs) == 0 {
            break;
        }
    }
    let mut cells: Vec<Vec<u32>> = st
        .clusters
        .into_iter()
        .filter(|c| !c.tets.is_empty())
        .map(|c| c.tets)
        .collect();
    cells.sort_unstable_by_key(|c| c[0]);
    let merged: Vec<&Vec<u32>> = cells.iter().filter(|c| c.len() > 1).collect();
    Agglomeration {
        merged_cells: merged.len(),
        merged_tets: merged.iter().map(|c| c.len()).sum(),
        cells,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(p: &[[f64; 3]]) -> Vec<DVec3> {
        p.iter().map(|&q| DVec3::from(q)).collect()
    }

    /// Two tets on one triangle, apexes at `d` and `e`.
    fn two_tets(d: [f64; 3], e: [f64; 3]) -> (Vec<DVec3>, Vec<[u32; 4]>) {
        let p = pts(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], d, e]);
        // abcd with d above abc is positive; abce with e below is abec's mirror.
        (p, vec![[0, 1, 2, 3], [0, 2, 1, 4]])
    }

    /// Every face of `tets` that no two of them share, as a wall.
    fn as_boundary(tets: &[[u32; 4]]) -> FxHashMap<[u32; 3], DVec3> {
        let mut count: FxHashMap<[u32; 3], u32> = FxHashMap::default();
        for &t in tets {
            for f in tet_faces(t) {
                *count.entry(sorted3(f)).or_insert(0) += 1;
            }
        }
        count
            .into_iter()
            .filter(|&(_, n)| n == 1)
            .map(|(k, _)| (k, DVec3::NAN))
            .collect()
    }

    /// The tets merged with every face they do not share a boundary.
    fn merge_alone(p: &[DVec3], t: &[[u32; 4]]) -> Agglomeration {
        let (fixed, params) = (FxHashSet::default(), MergeParams::default());
        agglomerate(p, t, &as_boundary(t), &fixed, &params)
    }

    #[test]
    fn convex_pair_merges_and_reflex_pair_does_not() {
        // Apexes straight above and below the triangle's centroid: convex.
        let (p, t) = two_tets([0.3, 0.3, 1.0], [0.3, 0.3, -1.0]);
        assert!(pair_is_convex(p[0], p[1], p[2], p[3], p[4]));
        let a = merge_alone(&p, &t);
        assert_eq!(a.cells, vec![vec![0, 1]]);
        assert_eq!((a.merged_cells, a.merged_tets), (1, 2));
        let faces = cell_faces(&t, &a.cells[0]);
        assert_eq!(faces.len(), 6);
        assert!(!faces.iter().any(|f| sorted3(*f) == [0, 1, 2]));

        // The lower apex far past edge bc: the segment misses the triangle,
        // the union has a reflex edge.
        let (p, t) = two_tets([0.3, 0.3, 1.0], [2.0, 2.0, -0.2]);
        assert!(!pair_is_convex(p[0], p[1], p[2], p[3], p[4]));
        let a = merge_alone(&p, &t);
        assert_eq!(a.cells, vec![vec![0], vec![1]]);
        assert_eq!(a.merged_cells, 0);

        // The segment through edge ab exactly: two coplanar faces, not
        // strictly convex.
        let (p, t) = two_tets([0.5, 0.5, 1.0], [0.5, -0.5, -1.0]);
        assert!(!pair_is_convex(p[0], p[1], p[2], p[3], p[4]));
        let a = merge_alone(&p, &t);
        assert_eq!(a.merged_cells, 0);
    }

    #[test]
    fn pair_test_agrees_with_the_face_test() {
        let mut rng = crate::geom::pseudo_random::uniform(7);
        let mut seen = [0usize; 2];
        for _ in 0..2000 {
            let mut q = || [rng() * 2.0 - 0.5, rng() * 2.0 - 0.5];
            let (u, v) = (q(), q());
            let (p, t) = two_tets([u[0], u[1], 0.7], [v[0], v[1], -0.4]);
            let convex = pair_is_convex(p[0], p[1], p[2], p[3], p[4]);
            let faces = cell_faces(&t, &[0, 1]);
            assert_eq!(convex, strictly_convex(&p, &faces, &[0, 1, 2, 3, 4]));
            seen[convex as usize] += 1;
        }
        assert!(seen[0] > 100 && seen[1] > 100, "{seen:?}");
    }

    #[test]
    fn a_wall_face_between_two_tets_is_never_merged_away() {
        let (p, t) = two_tets([0.3, 0.3, 1.0], [0.3, 0.3, -1.0]);
        let mut outer = as_boundary(&t);
        outer.insert([0, 1, 2], DVec3::NAN);
        let a = agglomerate(
            &p,
            &t,
            &outer,
            &FxHashSet::default(),
            &MergeParams::default(),
        );
        assert_eq!(a.merged_cells, 0);
    }

    #[test]
    fn a_tet_on_a_fixed_face_stays_single() {
        // The convex pair of the first test, one of its outer faces fixed
        // (an interface): nothing merges; without it, the pair does.
        let (p, t) = two_tets([0.3, 0.3, 1.0], [0.3, 0.3, -1.0]);
        let outer = as_boundary(&t);
        let face = sorted3(tet_faces(t[1])[1]);
        assert!(outer.contains_key(&face));
        let fixed: FxHashSet<[u32; 3]> = [face].into_iter().collect();
        let a = agglomerate(&p, &t, &outer, &fixed, &MergeParams::default());
        assert_eq!(a.cells, vec![vec![0], vec![1]]);
        assert_eq!(merge_alone(&p, &t).merged_cells, 1);
    }
}
