//! The study's inverse-distance interpolation inside a grid cell: each of the 8 corners weighted
//! by 1 / (its distance to the point), normalised; a point on a corner takes that corner's value.
//! Kept as the reference the trilinear lookups are compared with.

use glam::Vec3;

/// Inverse-distance weights of the 8 corners for fractions `f` in a cell of side `h`, normalised.
#[inline]
pub fn idw_weights(f: Vec3, h: f32) -> [f32; 8] {
    let mut w = [0.0f32; 8];
    let mut sum = 0.0;
    for (k, wk) in w.iter_mut().enumerate() {
        let corner = Vec3::new(((k >> 2) & 1) as f32, ((k >> 1) & 1) as f32, (k & 1) as f32);
        let d = ((f - corner) * h).length();
        if d == 0.0 {
            let mut exact = [0.0; 8];
            exact[k] = 1.0;
            return exact;
        }
        *wk = 1.0 / d;
        sum += *wk;
    }
    w.iter_mut().for_each(|x| *x /= sum);
    w
}

/// Σ w_k · data\[idx_k\] over a cell's 8 corners, in corner order (φ or the VFF).
#[inline]
pub fn weighted_sum<T>(idx: &[usize; 8], w: &[f32; 8], data: &[T]) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::iter::Sum<T>,
{
    (0..8).map(|k| data[idx[k]] * w[k]).sum()
}
