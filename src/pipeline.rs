//! Runs the stages for each region, timing each one.
