//! The face-based polyhedral mesh (OpenFOAM's layout), its builder and its
//! quality metrics.

pub mod cells;

pub use cells::{CellSoup, NO_PATCH};
