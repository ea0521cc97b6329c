//! Geometry kernel: vectors, exact predicates, boxes, triangle queries, a
//! bounding-volume hierarchy, and the disjoint sets the stages group
//! things with. Every sign that decides topology (orientation,
//! in/out, intersection) is computed in `predicates` and nowhere else.

pub mod aabb;
pub mod bvh;
pub mod intersect;
pub mod predicates;
pub mod tri_box;
pub mod triangle;
pub mod union_find;

pub use aabb::Aabb;
pub use bvh::Bvh;
pub use glam::DVec3;
pub use union_find::UnionFind;
