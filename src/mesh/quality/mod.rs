//! Mesh quality computed the way OpenFOAM's `checkMesh` computes it.
//!
//! Face centres and area vectors, cell centres and volumes ([`geometry`])
//! follow OpenFOAM's decompositions; non-orthogonality, skewness, face
//! pyramids, closedness, aspect ratio, face weights and volume ratio
//! ([`metrics`], [`report`]) follow OpenFOAM's definitions
//! (primitiveMeshTools, polyMeshTools), so hexdom's report and checkMesh's
//! agree to the digits checkMesh prints ([`text`], its `%g` in `number`).
//! Shapes are counted with OpenFOAM's rules ([`shape`]).

pub mod geometry;
pub mod metrics;
mod number;
pub mod report;
pub mod shape;
pub mod text;

pub use geometry::{cell_centre, cell_geometry, face_centre_area, face_geometry};
pub use metrics::Metrics;
pub use number::g;
pub use report::{QualityFigures, QualityReport, Thresholds};
pub use shape::{cell_shape, cell_shapes, CellShape, ShapeClass, ShapeCounts};

pub(crate) const VSMALL: f64 = 1e-300;
pub(crate) const ROOTVSMALL: f64 = 1e-150;
pub(crate) const SMALL: f64 = 1e-15;
