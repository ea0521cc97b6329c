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

use super::tree::{Octree, OctreeError, FACE_DIRS};
use crate::geom::{tri_box::triangle_box_overlap, Aabb, Bvh, DVec3};
use crate::surface::Surface;
use rayon::prelude::*;
use std::collections::VecDeque;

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

impl TriangleSet {
    /// Gathers triangles `ids` of `surface`; errors on an id out of range.
    pub fn new(surface: &Surface, ids: &[u32]) -> Result<TriangleSet, OctreeError> {
        let mut corners = Vec::with_capacity(ids.len());
        for &t in ids {
            let tri = surface
                .triangles
                .get(t as usize)
                .ok_or(OctreeError::BadTriangle(t))?;
            if tri.iter().any(|&v| v as usize >= surface.points.len()) {
                return Err(OctreeError::BadTriangle(t));
            }
            corners.push(surface.corners(t as usize));
        }
        Ok(Self::from_corners(corners, ids.to_vec()))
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

    /// True when some triangle of the set overlaps the closed box `b` (exact).
    pub fn overlaps_box(&self, b: &Aabb) -> bool {
        let mut hit = false;
        self.bvh.walk(
            |nb| nb.overlaps(b),
            |i| {
                if self.bvh.primitive_box(i).overlaps(b)
                    && triangle_box_overlap(&self.corners[i as usize], b)
                {
                    hit = true;
                    return false;
                }
                true
            },
        );
        hit
    }

    /// Distance from `p` to the nearest triangle, if within `max_dist`.
    pub fn distance(&self, p: DVec3, max_dist: f64) -> Option<f64> {
        self.bvh
            .nearest(p, max_dist, |i| {
                let [a, b, c] = self.corners[i as usize];
                crate::geom::triangle::closest_point(p, a, b, c).distance_squared(p)
            })
            .map(|(_, d2)| d2.sqrt())
    }
}

/// For each leaf, whether its closed box overlaps a triangle of `set`.
pub fn cut_leaves(tree: &Octree, set: &TriangleSet) -> Vec<bool> {
    (0..tree.len())
        .into_par_iter()
        .map(|i| set.overlaps_box(&tree.leaf_box(i)))
        .collect()
}

/// Labels uncut leaves by a face-connected flood fill from the leaf holding
/// `seed`: reached leaves are inside, the others outside. Errors when the
/// seed is outside the grid or in a cut leaf.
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
    let mut class: Vec<LeafClass> = cut
        .iter()
        .map(|&c| {
            if c {
                LeafClass::Cut
            } else {
                LeafClass::Outside
            }
        })
        .collect();
    class[start] = LeafClass::Inside;
    let mut queue = VecDeque::from([start]);
    let mut nb = Vec::with_capacity(16);
    while let Some(i) = queue.pop_front() {
        for d in FACE_DIRS {
            nb.clear();
            tree.neighbours(i, d, &mut nb);
            for &j in &nb {
                if class[j] == LeafClass::Outside {
                    class[j] = LeafClass::Inside;
                    queue.push_back(j);
                }
            }
        }
    }
    Ok(class)
}

/// Classifies every leaf of `tree` against `region` (triangles of
/// `surface` plus an inside seed).
pub fn classify(
    tree: &Octree,
    surface: &Surface,
    region: &Region,
) -> Result<Vec<LeafClass>, OctreeError> {
    let set = TriangleSet::new(surface, &region.triangles)?;
    let cut = cut_leaves(tree, &set);
    flood_fill(tree, &cut, region.seed)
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
