//! Classification of leaves against a region: cut, inside or outside.
//!
//! A leaf is *cut* when its closed box shares a point with one of the
//! region's triangles (exact test, `geom::tri_box`; BVH for candidates).
//! Uncut leaves are labelled by a flood fill across faces from the leaf
//! holding the region's seed point: two uncut face neighbours are on the
//! same side of a closed surface, because a surface separating them would
//! have to cross their common (closed) face and so cut both. The result
//! can be confirmed leaf by leaf with an exact point-in-shell test at the
//! centres of uncut leaves (the tests do).

use super::morton;
use super::tree::{Octree, OctreeError};
use crate::geom::{tri_box::triangle_box_overlap, Aabb, Bvh, DVec3};
use crate::surface::Surface;
use rayon::prelude::*;

/// A region to mesh: the triangles that bound it (ids into a `Surface`)
/// and a point known to be inside it.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub triangles: Vec<u32>,
    pub seed: DVec3,
}

/// Where a leaf lies with respect to a region.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LeafClass {
    Inside,
    Outside,
    /// The leaf's closed box touches a boundary triangle.
    Cut,
}

/// The triangles `ids` of `surface` with a BVH over them; primitive `i`
/// of the BVH is `ids[i]`.
#[derive(Clone, Debug)]
pub struct TriangleSet {
    pub corners: Vec<[DVec3; 3]>,
    pub ids: Vec<u32>,
    pub bvh: Bvh,
}

/// The corners of triangles `ids` of `surface`; errors on an id or a
/// vertex out of range.
fn checked_corners(surface: &Surface, ids: &[u32]) -> Result<Vec<[DVec3; 3]>, OctreeError> {
    ids.iter()
        .map(|&t| {
            let tri = surface
                .triangles
                .get(t as usize)
                .ok_or(OctreeError::BadTriangle(t))?;
            if tri.iter().any(|&v| v as usize >= surface.points.len()) {
                return Err(OctreeError::BadTriangle(t));
            }
            Ok(surface.corners(t as usize))
        })
        .collect()
}

impl TriangleSet {
    /// Gathers triangles `ids` of `surface`; errors on an id out of range.
    pub fn new(surface: &Surface, ids: &[u32]) -> Result<TriangleSet, OctreeError> {
        Ok(Self::from_corners(
            checked_corners(surface, ids)?,
            ids.to_vec(),
        ))
    }

    /// A set from explicit triangle corners (e.g. a boundary-layer front),
    /// with caller ids.
    pub fn from_corners(corners: Vec<[DVec3; 3]>, ids: Vec<u32>) -> TriangleSet {
        let boxes: Vec<Aabb> = corners
            .iter()
            .map(|c| Aabb::from_points(c.iter()))
            .collect();
        let bvh = Bvh::build(&boxes);
        TriangleSet { corners, ids, bvh }
    }

    /// Distance from `p` to the nearest triangle, if within `max_dist`.
    pub fn distance(&self, p: DVec3, max_dist: f64) -> Option<f64> {
        // A triangle's closest point lies in its box: its box is tested first.
        self.bvh
            .nearest_within_boxes(p, max_dist, |i| {
                let [a, b, c] = self.corners[i as usize];
                crate::geom::triangle::closest_point(p, a, b, c).distance_squared(p)
            })
            .map(|(_, d2)| d2.sqrt())
    }
}

/// For each leaf, whether its closed box overlaps a triangle of `set`.
pub fn cut_leaves(tree: &Octree, set: &TriangleSet) -> Vec<bool> {
    let boxes: Vec<Aabb> = (0..set.corners.len() as u32)
        .map(|i| *set.bvh.primitive_box(i))
        .collect();
    cut_leaves_by_boxes(tree, &set.corners, &boxes)
}

/// For each leaf, whether its closed box overlaps one of the triangles
/// `corners` (whose boxes are `boxes`).
///
/// Each root cube gets the triangles whose boxes overlap it (a triangle's
/// box spans a small range of roots); the tree is then descended from the
/// roots carrying the triangles whose boxes overlap the current cube (each
/// child filters its parent's list), so the exact test runs only at leaves
/// and only on those candidates: the same candidates a box query per leaf
/// would give, found with work proportional to the cubes near the surface.
fn cut_leaves_by_boxes(tree: &Octree, corners: &[[DVec3; 3]], boxes: &[Aabb]) -> Vec<bool> {
    let side = tree.level_units(0);
    let dims = tree.grid.dims;
    let n_roots = (dims[0] * dims[1] * dims[2]) as usize;
    let root_of = |x: u32, y: u32, z: u32| (x + dims[0] * (y + dims[1] * z)) as usize;
    let root_edge = tree.unit * side as f64;
    // (root, triangle) for every triangle box overlapping a root box, then
    // grouped by root with a counting sort: one list for all roots.
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(2 * boxes.len());
    for (i, b) in boxes.iter().enumerate() {
        if b.is_empty() {
            continue;
        }
        // A root index range one root wider than the box's on each side
        // (the roots' world boxes are rounded), narrowed by the exact test
        // along each axis: boxes overlap exactly when they do along all
        // three, so this keeps the roots the box test would.
        let range = |k: usize| {
            let lo = ((b.min[k] - tree.grid.lo[k]) / root_edge[k]).floor() - 1.0;
            let hi = ((b.max[k] - tree.grid.lo[k]) / root_edge[k]).floor() + 1.0;
            let top = dims[k] as f64 - 1.0;
            let (lo, hi) = (lo.clamp(0.0, top) as u32, hi.clamp(0.0, top) as u32);
            let at = |x: u32| {
                let mut p = [0; 3];
                p[k] = x * side;
                tree.coord(p)[k]
            };
            let meets = |x: u32| b.min[k] <= at(x + 1) && at(x) <= b.max[k];
            let first = (lo..=hi).find(|&x| meets(x))?;
            let last = (first..=hi).rev().find(|&x| meets(x))?;
            Some((first, last))
        };
        let (Some(rx), Some(ry), Some(rz)) = (range(0), range(1), range(2)) else {
            continue;
        };
        for z in rz.0..=rz.1 {
            for y in ry.0..=ry.1 {
                for x in rx.0..=rx.1 {
                    pairs.push((root_of(x, y, z) as u32, i as u32));
                }
            }
        }
    }
    let mut start = vec![0u32; n_roots + 1];
    for &(r, _) in &pairs {
        start[r as usize + 1] += 1;
    }
    for r in 0..n_roots {
        start[r + 1] += start[r];
    }
    let mut fill = start.clone();
    let mut flat = vec![0u32; pairs.len()];
    for &(r, i) in &pairs {
        flat[fill[r as usize] as usize] = i;
        fill[r as usize] += 1;
    }
    let cands = |r: usize| &flat[start[r] as usize..start[r + 1] as usize];
    let tris = Tris { corners, boxes };
    let hits: Vec<Vec<usize>> = (0..n_roots)
        .into_par_iter()
        .filter(|&r| !cands(r).is_empty())
        .map(|r| {
            let (x, y, z) = (
                r as u32 % dims[0],
                (r as u32 / dims[0]) % dims[1],
                r as u32 / (dims[0] * dims[1]),
            );
            let a = [x * side, y * side, z * side];
            let k = morton::encode(a);
            let lo = tree.keys.partition_point(|&x| x < k);
            let hi = lo
                + tree.keys[lo..].partition_point(|&x| x < k + (1u64 << (3 * tree.depth as u32)));
            let mut out = Vec::new();
            descend(
                tree,
                &tris,
                a,
                0,
                lo,
                hi,
                cands(r),
                &mut out,
                &mut Vec::new(),
            );
            out
        })
        .collect();
    let mut cut = vec![false; tree.len()];
    for h in hits {
        for i in h {
            cut[i] = true;
        }
    }
    cut
}

/// Triangles by corners, with their boxes.
struct Tris<'a> {
    corners: &'a [[DVec3; 3]],
    boxes: &'a [Aabb],
}

/// Appends to `out` the cut leaves among `keys[lo..hi]`, the leaves inside
/// the cube at `a`, level `l`, given the triangles whose boxes overlap that
/// cube. `spare` holds candidate lists for reuse, so the serial descent
/// allocates one list per level, not one per cube.
#[allow(clippy::too_many_arguments)]
fn descend(
    tree: &Octree,
    tris: &Tris,
    a: [u32; 3],
    l: u8,
    lo: usize,
    hi: usize,
    cands: &[u32],
    out: &mut Vec<usize>,
    spare: &mut Vec<Vec<u32>>,
) {
    if cands.is_empty() || lo >= hi {
        return;
    }
    if tree.levels[lo] == l {
        let b = tree.cube_box(a, tree.level_units(l));
        // A corner of a triangle in the closed box is a shared point: most
        // cut leaves hold one, and this asks no predicate.
        let holds_corner = || {
            cands
                .iter()
                .any(|&i| tris.corners[i as usize].iter().any(|&p| b.contains(p)))
        };
        if holds_corner()
            || cands
                .iter()
                .any(|&i| triangle_box_overlap(&tris.corners[i as usize], &b))
        {
            out.push(lo);
        }
        return;
    }
    let h = tree.level_units(l + 1);
    let child = |c: u32| {
        [
            a[0] + (c & 1) * h,
            a[1] + ((c >> 1) & 1) * h,
            a[2] + ((c >> 2) & 1) * h,
        ]
    };
    let keys = &tree.keys[lo..hi];
    let mut bounds = [0usize; 9];
    for c in 1..8u32 {
        let k = morton::encode(child(c));
        bounds[c as usize] = keys.partition_point(|&x| x < k);
    }
    bounds[8] = keys.len();
    // Which children each candidate's box overlaps, from the cube's
    // midpoint alone: it overlaps the cube, whose sides are the children's
    // outer sides (the same `coord` values), so along each axis it reaches
    // the lower half when its min is not above the midpoint and the upper
    // half when its max is not below it (the closed-box test child by
    // child, in six comparisons for all eight).
    let mid = tree.coord([a[0] + h, a[1] + h, a[2] + h]);
    let (mut small, mut large) = ([0u8; 256], Vec::new());
    let masks: &mut [u8] = if cands.len() <= small.len() {
        &mut small[..cands.len()]
    } else {
        large.resize(cands.len(), 0);
        &mut large
    };
    for (m, &i) in masks.iter_mut().zip(cands) {
        *m = {
            let b = &tris.boxes[i as usize];
            let mut m = 0xffu8;
            for (k, lower) in [0x55u8, 0x33, 0x0f].into_iter().enumerate() {
                let lo = if b.min[k] <= mid[k] { lower } else { 0 };
                let hi = if b.max[k] >= mid[k] { !lower } else { 0 };
                m &= lo | hi;
            }
            m
        };
    }
    let masks: &[u8] = masks;
    let filter = |c: u32, sub: &mut Vec<u32>| {
        sub.clear();
        sub.extend(
            cands
                .iter()
                .zip(masks)
                .filter(|&(_, &m)| m & (1 << c) != 0)
                .map(|(&i, _)| i),
        );
    };
    let range = |c: u32| (lo + bounds[c as usize], lo + bounds[c as usize + 1]);
    if l < 4 && cands.len() > 64 {
        let parts: Vec<Vec<usize>> = (0..8u32)
            .into_par_iter()
            .map(|c| {
                let (clo, chi) = range(c);
                let (mut found, mut sub, mut spare) = (Vec::new(), Vec::new(), Vec::new());
                if clo < chi {
                    filter(c, &mut sub);
                    descend(
                        tree,
                        tris,
                        child(c),
                        l + 1,
                        clo,
                        chi,
                        &sub,
                        &mut found,
                        &mut spare,
                    );
                }
                found
            })
            .collect();
        for p in parts {
            out.extend(p);
        }
    } else {
        let mut sub = spare.pop().unwrap_or_default();
        for c in 0..8u32 {
            let (clo, chi) = range(c);
            if clo < chi {
                filter(c, &mut sub);
                descend(tree, tris, child(c), l + 1, clo, chi, &sub, out, spare);
            }
        }
        spare.push(sub);
    }
}

/// Labels uncut leaves by face-connectivity to the leaf holding `seed`:
/// connected leaves are inside, the others outside. Errors when the seed
/// is outside the grid or in a cut leaf.
///
/// The fill is a union-find over face adjacencies ([`Octree::face_sets`]:
/// cubes of uncut leaves joined without a search, and the leaves across
/// their positive faces looked up on all threads).
pub fn flood_fill(tree: &Octree, cut: &[bool], seed: DVec3) -> Result<Vec<LeafClass>, OctreeError> {
    if cut.len() != tree.len() {
        return Err(OctreeError::LengthMismatch {
            what: "cut flags",
            got: cut.len(),
            leaves: tree.len(),
        });
    }
    let start = tree
        .find_point(seed)
        .ok_or(OctreeError::SeedOutside(seed))?;
    if cut[start] {
        return Err(OctreeError::SeedCut(seed));
    }
    let t0 = std::time::Instant::now();
    let mut sets = tree.face_sets(|i| !cut[i]);
    tracing::debug!(sets = ?t0.elapsed(), "octree flood");
    let rs = sets.find(start);
    let class = (0..tree.len())
        .map(|i| {
            if cut[i] {
                LeafClass::Cut
            } else if sets.find(i) == rs {
                LeafClass::Inside
            } else {
                LeafClass::Outside
            }
        })
        .collect();
    Ok(class)
}

/// Classifies every leaf of `tree` against `region` (triangles of
/// `surface` plus an inside seed).
pub fn classify(
    tree: &Octree,
    surface: &Surface,
    region: &Region,
) -> Result<Vec<LeafClass>, OctreeError> {
    let t0 = std::time::Instant::now();
    // Only the triangles' boxes are needed (no BVH): see `cut_leaves_by_boxes`.
    let corners = checked_corners(surface, &region.triangles)?;
    let boxes: Vec<Aabb> = corners
        .iter()
        .map(|c| Aabb::from_points(c.iter()))
        .collect();
    let cut = cut_leaves_by_boxes(tree, &corners, &boxes);
    let t1 = std::time::Instant::now();
    let class = flood_fill(tree, &cut, region.seed);
    tracing::debug!(cut = ?t1 - t0, flood = ?t1.elapsed(), "octree classify");
    class
}

/// Classifies leaves against several regions: entry `i` is the index of
/// the region whose inside holds leaf `i`, or `None` (cut, or outside all).
/// Where regions overlap (a caller error), the first region claiming a
/// leaf keeps it.
pub fn assign_regions(
    tree: &Octree,
    surface: &Surface,
    regions: &[Region],
) -> Result<Vec<Option<u32>>, OctreeError> {
    let mut owner = vec![None; tree.len()];
    for (r, region) in regions.iter().enumerate() {
        let class = classify(tree, surface, region)?;
        for (o, c) in owner.iter_mut().zip(&class) {
            if *c == LeafClass::Inside && o.is_none() {
                *o = Some(r as u32);
            }
        }
    }
    Ok(owner)
}
