//! levelsets' GPU compute on wgpu: the same operations as the `geometry` crate's CPU reference
//! (SDF baking, per-vertex collision and forces, Taubin, SIREN queries and training), written in WGSL (the top-level
//! `shaders/` folder) and tested against that reference.
//!
//! One [`GpuContext`] holds the device and queue; every pass is built once from it and then only
//! writes buffers and records dispatches, so the window can share its device.
//!
//! # Map, with the CPU reference each mirrors
//! | module | what it runs | CPU reference |
//! |---|---|---|
//! | [`context`] | the device and queue, headless or a window's; the adapter policy | — |
//! | [`shaders`] | the WGSL sources, with the constants generated from the CPU code | — |
//! | [`bake`] | the exact SDF grid (and VFF) per sample, in slabs | `geometry::grid::bake` |
//! | [`sparse`] | the narrow-band sparse grid's stored bricks, from the CPU's plan | `geometry::grid::sparse::bake` |
//! | [`collide`] | B moved, φ and the VFF looked up in A's grid, flags, forces, reductions | `geometry::collide::sdf` |
//! | [`taubin`] | Taubin passes over the CSR one-ring | `geometry::smooth::taubin` |
//! | [`siren`] | SIREN queries and training steps | `neural::pass`, `neural::train` |
//! | [`render`] | the 3D view: lit meshes, lines and instanced arrows, offscreen | — |

#![warn(missing_docs)]

pub mod bake;
pub mod collide;
pub mod context;
pub mod render;
pub mod shaders;
pub mod siren;
pub mod sparse;
pub mod taubin;
mod util;

pub use context::{AdapterPolicy, GpuContext, GpuError};
