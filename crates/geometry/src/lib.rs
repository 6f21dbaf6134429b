//! levelsets' CPU geometry: meshes and their files, topology, one-ring adjacency, differential
//! coordinates, Taubin smoothing, exact signed distance through a BVH, and collision.
//!
//! Conventions everywhere: f32 positions in the mesh's own units; triangles counter-clockwise
//! seen from outside; signed distances negative inside.

#![warn(missing_docs)]

pub mod baseline;
pub mod bvh;
pub mod collide;
pub mod distance;
pub mod grid;
pub mod io;
pub mod mesh;
pub mod occupancy;
pub mod query;
pub mod sign;
pub(crate) mod simd;
pub mod smooth;

pub use collide::placement::Placement;
pub use distance::MeshDistance;
pub use grid::{GridSpec, SdfGrid};
pub use mesh::adjacency::Adjacency;
pub use mesh::topology::Topology;
pub use mesh::{Bounds, Mesh, MeshError};
