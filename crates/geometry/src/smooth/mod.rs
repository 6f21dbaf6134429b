//! Smoothing: differential coordinates (the uniform Laplacian) and Taubin's shrink, inflate and
//! λ|μ filters over the one-ring.

pub mod laplacian;
pub mod taubin;
