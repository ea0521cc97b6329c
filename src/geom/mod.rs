//! Geometry kernel: vectors, exact predicates, boxes, triangle queries, a
//! bounding-volume hierarchy, the planar constrained triangulation over
//! points with ids, and the two small structures every stage
//! groups things with (incidence lists, disjoint sets). Every sign that decides topology (orientation,
//! in/out, intersection) is computed in `predicates` and nowhere else.

pub mod aabb;
pub mod bvh;
pub mod cdt;
pub mod incidence;
pub mod intersect;
pub mod polygon;
pub mod predicates;
#[cfg(test)]
pub(crate) mod pseudo_random;
pub mod tri_box;
pub mod triangle;
pub mod union_find;

pub use aabb::Aabb;
pub use bvh::Bvh;
pub use glam::DVec3;
pub use incidence::Incidence;
pub use polygon::dominant_axis;
pub use union_find::UnionFind;
