//! The size field: target edge length at any point of the domain.
