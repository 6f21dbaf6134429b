//! Scalar fields in a shape's own coordinates that the trajectory tests query: a fitted SIREN
//! (values mapped back to the cloud's units), a mesh's exact signed distance, or any function.

use crate::cloud::Normalization;
use crate::pass::Workspace;
use crate::siren::Siren;
use geometry::{Bounds, MeshDistance};
use glam::Vec3;
use rayon::prelude::*;

/// Rows per block when evaluating many points.
const BLOCK: usize = 1024;

/// A field φ (negative inside) that can be evaluated at many points at once.
pub trait Field: Sync {
    /// φ at each point.
    fn values(&self, points: &[Vec3]) -> Vec<f32>;

    /// An upper bound on ‖∇φ‖ over `region` (1 for a true distance).
    fn lipschitz(&self, region: &Bounds) -> f32;

    /// Whether φ is an exact distance (then min over a ball is φ(centre) − r).
    fn is_exact_distance(&self) -> bool {
        false
    }
}

/// A fitted SIREN as a field in the cloud's coordinates: φ(x) = f(n(x)) / scale, so a network
/// that is a distance in its frame is one in the cloud's too, and ∇φ(x) = ∇f(n(x)).
#[derive(Debug, Clone)]
pub struct NeuralField {
    /// The network.
    pub net: Siren,
    /// The map into its frame.
    pub normalization: Normalization,
}

impl NeuralField {
    fn normalized(&self, points: &[Vec3]) -> Vec<f32> {
        points.iter().flat_map(|p| self.normalization.forward(*p).to_array()).collect()
    }

    /// φ and ∇φ at each point.
    pub fn values_gradients(&self, points: &[Vec3]) -> (Vec<f32>, Vec<Vec3>) {
        let flat = self.normalized(points);
        let s = self.normalization.scale;
        let parts: Vec<(Vec<f32>, Vec<Vec3>)> = flat
            .par_chunks(3 * BLOCK)
            .map_init(
                || Workspace::new(self.net.config, BLOCK),
                |ws, p| {
                    let (f, g) = ws.forward_gradient(&self.net, p);
                    (f.iter().map(|v| v / s).collect(), g.chunks_exact(3).map(Vec3::from_slice).collect())
                },
            )
            .collect();
        let mut v = Vec::with_capacity(points.len());
        let mut g = Vec::with_capacity(points.len());
        for (a, b) in parts {
            v.extend(a);
            g.extend(b);
        }
        (v, g)
    }

    /// A Lipschitz estimate: the largest ‖∇φ‖ on a jittered 24³ lattice over `region` and at
    /// `extra` points, times 1.1 for the maxima between samples. A SIREN's gradient varies on the
    /// scale of 1/ω0 in its frame, so this is an estimate, not a proof; it is reported with
    /// every result that depends on it.
    pub fn lipschitz_estimate(&self, region: &Bounds, extra: &[Vec3]) -> f32 {
        let n = 24;
        let mut pts = Vec::with_capacity(n * n * n + extra.len());
        let size = region.size();
        let mut rng = geometry::mesh::sample::SplitMix64(7);
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let u = Vec3::new(
                        (i as f32 + rng.next_f64() as f32) / n as f32,
                        (j as f32 + rng.next_f64() as f32) / n as f32,
                        (k as f32 + rng.next_f64() as f32) / n as f32,
                    );
                    pts.push(region.min + u * size);
                }
            }
        }
        pts.extend_from_slice(extra);
        let (_, g) = self.values_gradients(&pts);
        1.1 * g.iter().map(|g| g.length()).fold(0.0, f32::max)
    }
}

impl Field for NeuralField {
    fn values(&self, points: &[Vec3]) -> Vec<f32> {
        let flat = self.normalized(points);
        let s = self.normalization.scale;
        flat.par_chunks(3 * BLOCK)
            .map_init(
                || Workspace::new(self.net.config, BLOCK),
                |ws, p| ws.forward(&self.net, p).iter().map(|v| v / s).collect::<Vec<_>>(),
            )
            .flatten()
            .collect()
    }

    fn lipschitz(&self, region: &Bounds) -> f32 {
        self.lipschitz_estimate(region, &[])
    }
}

/// A mesh's exact signed distance (1-Lipschitz).
pub struct MeshField<'a>(pub &'a MeshDistance);

impl Field for MeshField<'_> {
    fn values(&self, points: &[Vec3]) -> Vec<f32> {
        points.par_iter().map(|p| self.0.signed(*p).distance).collect()
    }

    fn lipschitz(&self, _: &Bounds) -> f32 {
        1.0
    }

    fn is_exact_distance(&self) -> bool {
        true
    }
}

/// A field given by a function, its Lipschitz constant, and whether it is an exact distance
/// (analytic shapes in tests).
pub struct FnField<F: Fn(Vec3) -> f32 + Sync>(pub F, pub f32, pub bool);

impl<F: Fn(Vec3) -> f32 + Sync> Field for FnField<F> {
    fn values(&self, points: &[Vec3]) -> Vec<f32> {
        points.par_iter().map(|p| (self.0)(*p)).collect()
    }

    fn lipschitz(&self, _: &Bounds) -> f32 {
        self.1
    }

    fn is_exact_distance(&self) -> bool {
        self.2
    }
}
