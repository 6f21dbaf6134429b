//! One module per command.

pub mod collide;
pub mod diffcoords;
pub mod distance;
pub mod info;
pub mod query;
pub mod render;
pub mod sample_points;
pub mod sample_sdf;
pub mod sdf;
pub mod siren;
pub mod smooth;
