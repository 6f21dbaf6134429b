//! Sampled signed distance fields: where the samples are ([`spec`]), locating a point's cell
//! ([`cell`]), the field itself ([`sdf_grid`]), the exact bake ([`bake`], its blocks' candidate
//! lists in `descent`), and φ laid out for per-point lookups ([`corner_table`]), a field's zero
//! level set as a mesh ([`marching_cubes()`]), and narrow-band grids stored by bricks
//! ([`sparse`]).

pub mod bake;
pub mod cell;
pub mod corner_table;
mod descent;
pub mod marching_cubes;
pub mod sdf_grid;
pub mod sparse;
pub mod spec;

pub use cell::CellLookup;
pub use marching_cubes::marching_cubes;
pub use sdf_grid::{Interp, SdfGrid};
pub use sparse::SparseGrid;
pub use spec::{GridError, GridSpec};
