//! levelsets' neural signed distance fields: a SIREN (Sitzmann et al. 2020) fitted to an oriented
//! point cloud with the paper's SDF loss, its gradients derived by hand (no autodiff here does a
//! backward pass through a backward pass), and what uses the fit: model files, queries and a
//! moving sphere's collisions.
//!
//! # Map, in the order data flows
//! | module | what it holds |
//! |---|---|
//! | [`cloud`] | the oriented cloud mapped so its box's largest side spans [−1, 1] |
//! | [`siren`] | the architecture, its parameters in one vector, the paper's initialisation |
//! | [`linalg`] | row-major matrix products on the `gemm` crate |
//! | [`kernels`] | fused element-wise passes and a vectorising sin/cos, dispatched per CPU |
//! | [`prior`] | the cloud's own winding number: signs away from it, the ghost check |
//! | [`loss`] | the paper's four terms, the robust sign term, their derivatives in f and ∇f |
//! | [`pass`] | forward, ∇ₓf, and the second-order adjoint, by hand |
//! | [`adam`] | the optimiser |
//! | [`train`] | batches, blocks of rows over all cores, deterministic steps |
//! | [`quality`] | a fit against a mesh or its own cloud: inside IoU, ghosts, Chamfer, the reconstruction |
//! | [`model`] | the MODEL file: network, hyper-parameters, normalisation, optimiser, checksum |
//! | [`field`] | a fitted model as a field in the cloud's coordinates: values, gradients, a Lipschitz bound |
//! | [`trajectory`] | a moving sphere against a field: sampled, exact and swept tests |
//! | [`oracle`] | an independent f64 evaluation by forward tangents, for tests |
//!
//! Design notes and the measured choices (GEMM crate, threads, block size) are in the crate's
//! `README.md`.

#![warn(missing_docs)]

pub mod adam;
pub mod cloud;
pub mod field;
pub mod kernels;
pub mod linalg;
pub mod loss;
pub mod model;
pub mod oracle;
pub mod pass;
pub mod prior;
pub mod quality;
pub mod siren;
pub mod train;
pub mod trajectory;

pub use cloud::{Normalization, NormalizedCloud};
pub use loss::{LossTerms, LossWeights};
pub use siren::{Siren, SirenConfig};
pub use train::{TrainOptions, Trainer};
