//! An independent f64 evaluation for tests: the same network and loss, with ∇ₓf from forward-mode
//! tangents (one per input axis) instead of the reverse pass, so that the hand-derived passes can
//! be held to it and to finite differences of it.

use crate::loss::LossWeights;
use crate::siren::Siren;

/// f and ∇ₓf at `x` in f64, by forward-mode tangents.
pub fn value_gradient(net: &Siren, params: &[f64], x: [f64; 3]) -> (f64, [f64; 3]) {
    let c = net.config;
    let w0 = c.omega0 as f64;
    let mut h: Vec<f64> = x.to_vec();
    // dh/dx_i, one tangent per axis.
    let mut dh: Vec<[f64; 3]> = (0..3).map(|i| std::array::from_fn(|j| if i == j { 1.0 } else { 0.0 })).collect();
    for l in 0..c.layers {
        let (n_in, n_out) = c.shape(l);
        let o = c.offset(l);
        let (w, b) = (&params[o..o + n_in * n_out], &params[o + n_in * n_out..o + n_in * n_out + n_out]);
        let mut nh = vec![0.0; n_out];
        let mut ndh = vec![[0.0; 3]; n_out];
        for j in 0..n_out {
            let mut z = b[j];
            let mut dz = [0.0; 3];
            for i in 0..n_in {
                z += w[j * n_in + i] * h[i];
                for t in 0..3 {
                    dz[t] += w[j * n_in + i] * dh[i][t];
                }
            }
            nh[j] = (w0 * z).sin();
            let s = w0 * (w0 * z).cos();
            ndh[j] = dz.map(|d| s * d);
        }
        h = nh;
        dh = ndh;
    }
    let o = c.offset(c.layers);
    let n = c.width;
    let (wo, bo) = (&params[o..o + n], params[o + n]);
    let f = bo + (0..n).map(|j| wo[j] * h[j]).sum::<f64>();
    let g = std::array::from_fn(|t| (0..n).map(|j| wo[j] * dh[j][t]).sum());
    (f, g)
}

/// The batch loss in f64 (the same formula as [`crate::loss::point_loss`], summed); `signs` are
/// the off-surface rows' known signs (0 unknown).
pub fn loss(
    net: &Siren,
    params: &[f64],
    w: &LossWeights,
    points: &[[f64; 3]],
    normals: &[Option<[f64; 3]>],
    signs: &[f32],
) -> f64 {
    let b = points.len() as f64;
    let mut total = 0.0;
    for ((p, n), &s) in points.iter().zip(normals).zip(signs) {
        let (f, g) = value_gradient(net, params, *p);
        let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        total += w.eikonal as f64 * (gn - 1.0).abs();
        match n {
            Some(n) => {
                let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-8);
                let cos = (g[0] * n[0] + g[1] * n[1] + g[2] * n[2]) / (gn.max(1e-8) * nn);
                total += w.sdf as f64 * f.abs() + w.normal as f64 * (1.0 - cos);
            }
            None => {
                total += w.inter as f64 * (-(w.inter_alpha as f64) * f.abs()).exp();
                total += w.sign as f64 * (-(s as f64) * f).max(0.0);
            }
        }
    }
    total / b
}
