//! The view without a window: the scene (A, B, B's placement, smoothing, A's structures rebuilt
//! in the background, the collision queries of each frame, the physics mode), its camera, the
//! built-in shapes and what is drawn. The window (`ui`) and `levelsets render` both use it.

pub mod built;
pub mod builtin;
pub mod camera;
pub mod draw;
pub mod physics;
pub mod scene;
