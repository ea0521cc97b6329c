//! A bounding-volume hierarchy over primitives given by their boxes.
//!
//! Built once by median splits along the longest axis; queries walk it with
//! an explicit stack. It knows nothing about the primitives: callers pass a
//! closure that does the exact or metric test on a candidate index.

use super::Aabb;
use glam::DVec3;

const LEAF_SIZE: usize = 4;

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
        let mut stack = Vec::with_capacity(64);
        stack.push(0u32);
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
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
                stack.push(n.first + 1);
                stack.push(n.first);
            }
        }
    }

    /// Nearest primitive to `p` within `max_dist`. `dist2(i)` returns the
    /// squared distance from `p` to primitive `i`. Returns `(id, distance²)`.
    pub fn nearest(
        &self,
        p: DVec3,
        max_dist: f64,
        mut dist2: impl FnMut(u32) -> f64,
    ) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best = (u32::MAX, max_dist * max_dist);
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, self.nodes[0].bbox.distance_squared(p)));
        while let Some((ni, d)) = stack.pop() {
            if d > best.1 {
                continue;
            }
            let n = &self.nodes[ni as usize];
            if n.count > 0 {
                for &q in &self.order[n.first as usize..(n.first + n.count) as usize] {
                    let dq = dist2(q);
                    if dq <= best.1 {
                        best = (q, dq);
                    }
                }
            } else {
                let (l, r) = (n.first, n.first + 1);
                let dl = self.nodes[l as usize].bbox.distance_squared(p);
                let dr = self.nodes[r as usize].bbox.distance_squared(p);
                // Push the farther first so the nearer is explored first.
                if dl < dr {
                    stack.push((r, dr));
                    stack.push((l, dl));
                } else {
                    stack.push((l, dl));
                    stack.push((r, dr));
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
        let mut stack: Vec<u32> = vec![0];
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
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
                stack.push(n.first + 1);
                stack.push(n.first);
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
