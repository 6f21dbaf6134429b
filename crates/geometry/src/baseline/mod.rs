//! The study's own methods, kept as the references they are measured against: the distance to
//! the nearest vertex signed by its normal ([`nearest_vertex`]) and inverse-distance weights in
//! a grid cell ([`idw`]).

pub mod idw;
pub mod nearest_vertex;
