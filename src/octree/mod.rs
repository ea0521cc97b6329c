//! The linear (Morton-ordered) octree: refine to the size field, balance
//! 2:1, classify against the region, carve for the cavity, emit hexahedra.
