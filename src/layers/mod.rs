//! Boundary layers: prisms grown from the wall along smoothed normals,
//! honouring first-layer height, growth ratio and layer count.
