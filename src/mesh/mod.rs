//! The face-based polyhedral mesh (OpenFOAM's layout), its builder and its
//! quality metrics.
