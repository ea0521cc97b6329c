//! Runs the stages for each region, timing each one, and writes the case.

pub mod surface_input;
