//! The study's own methods, kept as the reference they are measured against.

pub mod nearest_vertex;
