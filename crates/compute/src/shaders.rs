//! The WGSL sources, compiled into the crate from the top-level `shaders/` folder.

/// One Laplacian pass on the CSR one-ring (Taubin).
pub const TAUBIN: &str = include_str!("../../../shaders/taubin.wgsl");
/// Every shader with its file name, for validation.
pub const ALL: [(&str, &str); 1] = [("taubin.wgsl", TAUBIN)];
