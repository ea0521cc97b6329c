//! Geometry kernel: vectors, exact predicates, boxes, triangle queries and a
//! bounding-volume hierarchy. Every sign that decides topology (orientation,
//! in/out, intersection) is computed in `predicates` and nowhere else.

pub mod aabb;
pub mod bvh;
pub mod intersect;
pub mod predicates;
pub mod tri_box;
pub mod triangle;

pub use aabb::Aabb;
pub use bvh::Bvh;
pub use glam::DVec3;
