//! levelsets' CPU geometry: meshes and their files, topology, one-ring adjacency, differential
//! coordinates, Taubin smoothing, exact signed distance through a BVH, and collision.
//!
//! Conventions everywhere: f32 positions in the mesh's own units; triangles counter-clockwise
//! seen from outside; signed distances negative inside.
//!
//! # Map, in the order data flows
//! | module | what it holds |
//! |---|---|
//! | [`io`] | one file format a file (OBJ, OFF, PLY, STL, `.npy`, point clouds), one error type with the line or byte |
//! | [`mesh`] | [`Mesh`], [`Bounds`], [`Topology`], components, one-ring [`Adjacency`], the Morton order, surface samples |
//! | [`smooth`] | differential coordinates δ, Taubin's shrink / inflate / λ\|μ filters and their padded sweep |
//! | [`bvh`] | the triangle BVH: its build, oriented boxes, the 4- and 16-wide node layouts, the traversal stack, the point tree |
//! | [`query`] | one question a file: point–triangle, point–box, point–mesh (one point and packets), the rounding slack, ray–, box– and triangle–triangle |
//! | `simd` | the lane types the packet code is written in, packed truncation, large pages |
//! | [`sign`] | inside or outside: ray parity, the winding number, the slope bound near an open mesh's boundary |
//! | [`occupancy`] | inside/outside/surface cells: build, cells, per-cell local decisions, clipping, clearance |
//! | [`distance`] | [`MeshDistance`]: exact signed distance and containment at one point or many, per-point records, refit |
//! | [`grid`] | [`GridSpec`], cell lookup, [`SdfGrid`], the exact bake, the corner table |
//! | [`scene`] | several meshes placed as instances under a two-level tree, scene files, per-point records over them |
//! | [`collide`] | contact of two meshes by the meshes and by A's SDF, penalty forces, B's [`Placement`], the pair's distance, depth, contacts and time of impact, the JSON records |
//! | [`baseline`] | the study's nearest-vertex SDF and inverse-distance weights, kept as references |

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
pub mod scene;
pub mod sign;
pub(crate) mod simd;
pub mod smooth;

pub use collide::placement::Placement;
pub use distance::MeshDistance;
pub use grid::{GridSpec, SdfGrid};
pub use mesh::adjacency::Adjacency;
pub use mesh::topology::{EdgeCounts, Topology};
pub use mesh::{Bounds, Mesh, MeshError};
