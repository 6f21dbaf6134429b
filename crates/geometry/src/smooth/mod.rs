//! Smoothing: differential coordinates (the uniform Laplacian, [`laplacian`]), Taubin's shrink,
//! inflate and λ|μ filters with their schedules ([`taubin`]), and the padded sweep that runs them
//! (`sweep`).

pub mod laplacian;
mod sweep;
pub mod taubin;
