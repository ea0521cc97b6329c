//! hexdom: a hex-dominant mesh generator for CFD.
//!
//! Boundary-layer prisms grown from the wall, the interior filled with the
//! leaves of a non-conformal octree kept as hexahedra, and the slim cavity
//! between them filled with frontal tetrahedra; written as an OpenFOAM
//! polyMesh. See `Architecture.md` for how the modules fit together.

pub mod cavity;
pub mod cli;
pub mod config;
pub mod geom;
pub mod io;
pub mod layers;
pub mod mesh;
pub mod octree;
pub mod pipeline;
pub mod report;
pub mod sizing;
pub mod surface;
pub mod tetra;
