//! The frontal (advancing-front) tetrahedral mesher that fills a cavity
//! while keeping every boundary face exactly, and its tet-only quality pass.
