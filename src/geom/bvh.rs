//! A bounding-volume hierarchy over primitives given by their boxes.
//!
//! Built once by median splits along the longest axis; queries walk it with
//! an explicit stack. It knows nothing about the primitives: callers pass a
//! closure that does the exact or metric test on a candidate index.

use super::Aabb;
use glam::DVec3;

const LEAF_SIZE: usize = 4;

/// Nodes a depth-first walk may hold at once. The build splits every range
/// at its median, so a tree over `n < 2^32` primitives is at most 31 levels
/// deep, and a walk holds at most one waiting sibling per level.
const STACK: usize = 64;

#[derive(Clone, Copy, Debug)]
struct Node {
    bbox: Aabb,
    /// For a leaf: first primitive slot in `order`; for an inner node: the
    /// index of its left child (the right child is `left + 1`).
    first: u32,
    /// Number of primitives for a leaf, 0 for an inner node.
    count: u32,
}

/// A BVH over `n` primitives; primitive ids are indices into the slice of
/// boxes it was built from.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    /// The primitives' own boxes, by primitive id.
    boxes: Vec<Aabb>,
}

impl Bvh {
    /// Builds the hierarchy over `boxes` (one per primitive).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let centers: Vec<DVec3> = boxes.iter().map(|b| b.center()).collect();
        let mut nodes = Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1);
        if boxes.is_empty() {
            return Bvh {
                nodes,
                order,
                boxes: vec![],
            };
        }
        nodes.push(Node {
            bbox: Aabb::EMPTY,
            first: 0,
            count: 0,
        });
        // (node index, range start, range end)
        let mut stack = vec![(0usize, 0usize, boxes.len())];
        while let Some((ni, s, e)) = stack.pop() {
            let mut bb = Aabb::EMPTY;
            let mut cb = Aabb::EMPTY;
            for &p in &order[s..e] {
                bb = bb.union(&boxes[p as usize]);
                cb.grow(centers[p as usize]);
            }
            nodes[ni].bbox = bb;
            if e - s <= LEAF_SIZE {
                nodes[ni].first = s as u32;
                nodes[ni].count = (e - s) as u32;
                continue;
            }
            let ext = cb.size();
            let axis = super::dominant_axis(ext);
            let mid = (s + e) / 2;
            order[s..e].select_nth_unstable_by(mid - s, |&a, &b| {
                centers[a as usize][axis].total_cmp(&centers[b as usize][axis])
            });
            let left = nodes.len();
            let blank = Node {
                bbox: Aabb::EMPTY,
                first: 0,
                count: 0,
            };
            nodes.push(blank);
            nodes.push(blank);
            nodes[ni].first = left as u32;
            nodes[ni].count = 0;
            stack.push((left, s, mid));
            stack.push((left + 1, mid, e));
        }
        Bvh {
            nodes,
            order,
            boxes: boxes.to_vec(),
        }
    }

    /// Whether the hierarchy holds no primitive.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The box around everything, empty for an empty hierarchy.
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bbox)
    }

    /// Calls `f` with every primitive whose box overlaps `query`.
    pub fn query_box(&self, query: &Aabb, mut f: impl FnMut(u32)) {
        self.walk(
            |b| b.overlaps(query),
            |p| {
                if self.boxes[p as usize].overlaps(query) {
                    f(p);
                }
                true
            },
        );
    }

    /// The box primitive `i` was built with.
    pub fn primitive_box(&self, i: u32) -> &Aabb {
        &self.boxes[i as usize]
    }

    /// Depth-first walk: descends into nodes whose box passes `enter`, calls
    /// `visit` on each primitive of an entered leaf (test its own box with
    /// `primitive_box` if needed); `visit` returning false
    /// stops the walk.
    pub fn walk(&self, mut enter: impl FnMut(&Aabb) -> bool, mut visit: impl FnMut(u32) -> bool) {
        if self.nodes.is_empty() {
            return;
        }
        // On the stack, not the heap: the size field asks this for every
        // cube the octree refines, and an allocation per call was a tenth
        // of the refinement.
        let mut stack = [0u32; STACK];
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let n = &self.nodes[stack[len] as usize];
            if !enter(&n.bbox) {
                continue;
            }
            if n.count > 0 {
                for &p in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    if !visit(p) {
                        return;
                    }
                }
            } else {
                stack[len] = n.first + 1;
                stack[len + 1] = n.first;
                len += 2;
            }
        }
    }

    /// Nearest primitive to `p` within `max_dist`. `dist2(i)` returns the
    /// squared distance from `p` to primitive `i` (or any measure never
    /// below the squared distance to its node's box: nodes are pruned by
    /// it). Returns `(id, distance²)`; of equal distances, the one met last
    /// (nearer child first, depth first).
    pub fn nearest(
        &self,
        p: DVec3,
        max_dist: f64,
        dist2: impl FnMut(u32) -> f64,
    ) -> Option<(u32, f64)> {
        self.nearest_impl::<false>(p, max_dist, dist2)
    }

    /// [`nearest`](Self::nearest) for a `dist2` never below the squared
    /// distance to the primitive's own box (a point's distance to what the
    /// box bounds, as a triangle's closest point): a primitive whose box is
    /// farther than the best so far is skipped before `dist2` runs.
    pub fn nearest_within_boxes(
        &self,
        p: DVec3,
        max_dist: f64,
        dist2: impl FnMut(u32) -> f64,
    ) -> Option<(u32, f64)> {
        self.nearest_impl::<true>(p, max_dist, dist2)
    }

    fn nearest_impl<const BOX_TEST: bool>(
        &self,
        p: DVec3,
        max_dist: f64,
        mut dist2: impl FnMut(u32) -> f64,
    ) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best = (u32::MAX, max_dist * max_dist);
        let d0 = self.nodes[0].bbox.distance_squared(p);
        if d0 > best.1 {
            return None;
        }
        // A child farther than the best when it would be pushed stays
        // farther (the best only shrinks), so it is never pushed: the
        // visits are those of a stack that pushes both children.
        let mut stack = [(0u32, 0.0f64); STACK];
        stack[0] = (0, d0);
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let (ni, d) = stack[len];
            if d > best.1 {
                continue;
            }
            let n = &self.nodes[ni as usize];
            if n.count > 0 {
                for &q in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    if BOX_TEST && self.boxes[q as usize].distance_squared(p) > best.1 {
                        continue;
                    }
                    let dq = dist2(q);
                    if dq <= best.1 {
                        best = (q, dq);
                    }
                }
            } else {
                let (l, r) = (n.first, n.first + 1);
                let dl = self.nodes[l as usize].bbox.distance_squared(p);
                let dr = self.nodes[r as usize].bbox.distance_squared(p);
                // The farther goes below the nearer, which is explored first.
                let (near, far) = if dl < dr {
                    ((l, dl), (r, dr))
                } else {
                    ((r, dr), (l, dl))
                };
                if far.1 <= best.1 {
                    stack[len] = far;
                    len += 1;
                }
                if near.1 <= best.1 {
                    stack[len] = near;
                    len += 1;
                }
            }
        }
        (best.0 != u32::MAX).then_some(best)
    }

    /// First hit along the ray `o + t·dir`, `t ∈ [0, tmax]`. `hit(i, tmax)`
    /// returns the ray parameter where primitive `i` is hit, if below `tmax`.
    pub fn ray_cast(
        &self,
        o: DVec3,
        dir: DVec3,
        tmax: f64,
        mut hit: impl FnMut(u32, f64) -> Option<f64>,
    ) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = DVec3::ONE / dir;
        let mut best = (u32::MAX, tmax);
        let mut stack = [0u32; STACK];
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let n = &self.nodes[stack[len] as usize];
            match n.bbox.ray_entry(o, inv, best.1) {
                Some(_) => {}
                None => continue,
            }
            if n.count > 0 {
                for &q in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    if let Some(t) = hit(q, best.1) {
                        if t <= best.1 {
                            best = (q, t);
                        }
                    }
                }
            } else {
                stack[len] = n.first + 1;
                stack[len + 1] = n.first;
                len += 2;
            }
        }
        (best.0 != u32::MAX).then_some(best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point_boxes(n: usize) -> (Vec<DVec3>, Vec<Aabb>) {
        // Deterministic scattered points.
        let pts: Vec<DVec3> = (0..n)
            .map(|i| {
                let f = i as f64;
                DVec3::new(
                    (f * 0.618).fract(),
                    (f * 0.414).fract(),
                    (f * 0.732).fract(),
                )
            })
            .collect();
        let boxes = pts.iter().map(|&p| Aabb::new(p, p)).collect();
        (pts, boxes)
    }

    #[test]
    fn nearest_matches_brute_force() {
        let (pts, boxes) = point_boxes(1000);
        let bvh = Bvh::build(&boxes);
        for k in 0..50 {
            let q = DVec3::new(0.02 * k as f64, 0.5, 0.3);
            let (id, d2) = bvh
                .nearest(q, 10.0, |i| pts[i as usize].distance_squared(q))
                .unwrap();
            let brute = pts
                .iter()
                .map(|p| p.distance_squared(q))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d2, brute);
            assert_eq!(pts[id as usize].distance_squared(q), brute);
        }
    }

    #[test]
    fn box_tested_nearest_agrees_on_triangles() {
        use crate::geom::triangle::closest_point;
        let (pts, _) = point_boxes(900);
        let tris: Vec<[DVec3; 3]> = pts
            .chunks(3)
            .map(|c| {
                [
                    c[0],
                    c[0] + 0.05 * (c[1] - c[0]),
                    c[0] + 0.05 * (c[2] - c[0]),
                ]
            })
            .collect();
        let boxes: Vec<Aabb> = tris.iter().map(|t| Aabb::from_points(t.iter())).collect();
        let bvh = Bvh::build(&boxes);
        for k in 0..200 {
            let q = DVec3::new(0.005 * k as f64, 0.37, 0.61 - 0.002 * k as f64);
            let d2 = |i: u32| {
                let [a, b, c] = tris[i as usize];
                closest_point(q, a, b, c).distance_squared(q)
            };
            for reach in [0.02, 0.1, 10.0] {
                let plain = bvh.nearest(q, reach, d2);
                assert_eq!(bvh.nearest_within_boxes(q, reach, d2), plain);
                let brute = (0..tris.len() as u32)
                    .map(d2)
                    .filter(|&d| d <= reach * reach)
                    .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))));
                assert_eq!(plain.map(|p| p.1), brute);
            }
        }
    }

    #[test]
    fn box_query_finds_all_overlaps() {
        let (pts, boxes) = point_boxes(500);
        let bvh = Bvh::build(&boxes);
        let q = Aabb::new(DVec3::splat(0.2), DVec3::splat(0.6));
        let mut got = vec![];
        bvh.query_box(&q, |i| got.push(i));
        got.sort();
        let want: Vec<u32> = (0..pts.len() as u32)
            .filter(|&i| q.contains(pts[i as usize]))
            .collect();
        assert_eq!(got, want);
    }
}
