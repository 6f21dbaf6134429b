//! levelsets' CPU geometry: meshes and their files, topology, one-ring adjacency, differential
//! coordinates, Taubin smoothing, exact signed distance through a BVH, and collision.
//!
//! Conventions everywhere: f32 positions in the mesh's own units; triangles counter-clockwise
//! seen from outside; signed distances negative inside.

#![warn(missing_docs)]

pub mod io;
pub mod mesh;

pub use mesh::{Bounds, Mesh, MeshError};
pub mod adjacency;
pub mod laplacian;
pub mod taubin;
pub mod topology;
mod union_find;

pub use adjacency::Adjacency;
pub use topology::Topology;
pub mod bake;
pub mod batch;
pub mod bvh;
pub mod bvh16;
pub mod bvh4;
pub mod closest_point;
pub mod corner_table;
pub mod distance;
pub mod grid;
pub mod nearest_vertex;
pub mod occupancy;
pub mod packet;
mod pages;
pub mod point_tree;
pub mod sign;
pub mod tri_box;

pub use distance::MeshDistance;
pub use grid::{GridSpec, SdfGrid};
pub mod collide;
pub mod force;
pub mod placement;
pub mod reorder;
pub mod sample;

pub use placement::Placement;
