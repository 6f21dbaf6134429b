//! The WGSL sources, compiled into the crate from the top-level `shaders/` folder.

/// One Laplacian pass on the CSR one-ring (Taubin).
pub const TAUBIN: &str = include_str!("../../../shaders/taubin.wgsl");
/// Whole-grid exact SDF and VFF: BVH closest point and parity rays or the winding number.
pub const BAKE: &str = include_str!("../../../shaders/bake.wgsl");

/// Per-vertex transform, φ / VFF lookup, penalty force and its reduction.
pub const COLLIDE: &str = include_str!("../../../shaders/collide.wgsl");

/// Every shader with its file name, for validation.
pub const ALL: [(&str, &str); 3] = [("taubin.wgsl", TAUBIN), ("bake.wgsl", BAKE), ("collide.wgsl", COLLIDE)];
