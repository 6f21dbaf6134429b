//! levelsets' GPU compute on wgpu: the same operations as the `geometry` crate's CPU reference
//! (SDF baking, per-vertex collision and forces, Taubin, SIREN queries and training), written in WGSL (the top-level
//! `shaders/` folder) and tested against that reference.
//!
//! One [`GpuContext`] holds the device and queue; every pass is built once from it and then only
//! writes buffers and records dispatches, so the window can share its device.

#![warn(missing_docs)]

pub mod bake;
pub mod collide;
pub mod context;
pub mod render;
pub mod shaders;
pub mod siren;
pub mod taubin;
mod util;

pub use context::{AdapterPolicy, GpuContext, GpuError};
