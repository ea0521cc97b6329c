//! The face-based polyhedral mesh (OpenFOAM's layout), its builder and its
//! quality metrics.

pub mod builder;
pub mod cells;
pub mod hotspots;
pub mod polymesh;
pub mod quality;
pub mod split;
pub mod zip;

pub use builder::{
    build_polymesh, build_polymesh_with, BuildOptions, FaceZoneInput, MeshError, NO_ZONE,
};
pub use cells::{CellSoup, NO_PATCH};
pub use polymesh::{CellZone, FaceZone, Patch, PatchKind, PatchSpec, PolyMesh};
pub use quality::QualityReport;
