//! The batched passes over a block of rows: the forward pass, the gradient ∇ₓf by reverse mode,
//! and, for training, the adjoint of both (the second-order pass the normal and eikonal terms
//! need). All by hand, on row-major buffers, around [`matmul`].
//!
//! With Z_l = H_{l−1} W_lᵀ + b_l, H_l = sin(ω0 Z_l), S_l = ω0 cos(ω0 Z_l), f = H_L w_o + b_o:
//! - gradient: G_L = w_o broadcast, A_l = G_l ⊙ S_l, G_{l−1} = A_l W_l; ∇ₓf = G_0.
//! - its adjoint, layer 1 up to L (given Ḡ_0 from the loss): Ā_l = Ḡ_{l−1} W_lᵀ,
//!   W̄_l += A_lᵀ Ḡ_{l−1}, Ḡ_l = Ā_l ⊙ S_l, and through S_l: Z̄_l = −ω0² (Ā_l ⊙ G_l) ⊙ H_l;
//!   w̄_o += Σ_rows Ḡ_L.
//! - the forward adjoint, L down to 1 (given f̄): H̄_L = f̄ w_oᵀ, w̄_o += H_Lᵀ f̄, b̄_o += Σ f̄;
//!   Z̄_l += H̄_l ⊙ S_l, W̄_l += Z̄_lᵀ H_{l−1}, b̄_l += Σ_rows Z̄_l, H̄_{l−1} = Z̄_l W_l.
//!
//! That is six products per hidden layer, as a framework's double backward does.

use crate::kernels::{forward_adjoint, gradient_adjoint, hadamard, sine_activation};
use crate::linalg::{Mat, matmul};
use crate::loss::{LossTerms, LossWeights, point_loss};
use crate::siren::{Siren, SirenConfig, layers_mut};

/// Training rows: positions and normals (rows × 3 each, flat), which rows lie on the surface (the
/// others are uniform samples, their normals unused), and the uniform rows' known signs.
#[derive(Clone, Copy)]
pub struct Rows<'a> {
    /// Positions in the network's frame.
    pub points: &'a [f32],
    /// Unit normals of the surface rows.
    pub normals: &'a [f32],
    /// On-surface rows.
    pub surface: &'a [bool],
    /// Per row: the sign the cloud knows there (+1 outside, −1 inside, 0 unknown or on-surface).
    pub signs: &'a [f32],
}

impl<'a> Rows<'a> {
    /// Rows `a..b`.
    pub fn slice(&self, a: usize, b: usize) -> Rows<'a> {
        Rows {
            points: &self.points[3 * a..3 * b],
            normals: &self.normals[3 * a..3 * b],
            surface: &self.surface[a..b],
            signs: &self.signs[a..b],
        }
    }
}

/// Buffers for up to `capacity` rows of one network shape; reused across calls.
pub struct Workspace {
    config: SirenConfig,
    capacity: usize,
    /// H_l, l = 0..=L (H_0 = the inputs).
    h: Vec<Vec<f32>>,
    /// S_l, l = 1..=L (index 0 unused).
    s: Vec<Vec<f32>>,
    /// G_l, l = 0..=L; Ḡ_l in place during the adjoint.
    g: Vec<Vec<f32>>,
    /// A_l, l = 1..=L; Z̄_l in place during the adjoint.
    a: Vec<Vec<f32>>,
    /// Ā_l, then H̄_l.
    t: Vec<f32>,
    /// f per row.
    f: Vec<f32>,
    /// f̄ per row.
    fbar: Vec<f32>,
}

impl Workspace {
    /// Buffers for `capacity` rows of `config`'s network.
    pub fn new(config: SirenConfig, capacity: usize) -> Workspace {
        let l = config.layers;
        let w = config.width;
        let per = |n: usize| vec![0.0f32; capacity * n];
        let mut h = vec![per(config.inputs)];
        let mut g = vec![per(config.inputs)];
        let mut s = vec![Vec::new()];
        let mut a = vec![Vec::new()];
        for _ in 1..=l {
            h.push(per(w));
            g.push(per(w));
            s.push(per(w));
            a.push(per(w));
        }
        Workspace { config, capacity, h, s, g, a, t: per(w), f: vec![0.0; capacity], fbar: vec![0.0; capacity] }
    }

    /// Rows it holds at most.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The network shape it is for.
    pub fn config(&self) -> &SirenConfig {
        &self.config
    }

    /// The forward pass on `points` (rows × inputs): f per row, kept in the workspace.
    pub fn forward(&mut self, net: &Siren, points: &[f32]) -> &[f32] {
        let c = net.config;
        assert_eq!(c, self.config, "workspace and network shapes");
        let rows = points.len() / c.inputs;
        assert!(rows <= self.capacity && points.len() == rows * c.inputs);
        self.h[0][..points.len()].copy_from_slice(points);
        for l in 1..=c.layers {
            let (n_in, n_out) = c.shape(l - 1);
            let (w, b) = net.layer(l - 1);
            let (prev, rest) = self.h.split_at_mut(l);
            let h = &mut rest[0][..rows * n_out];
            matmul(h, Mat::new(&prev[l - 1], rows, n_in), Mat::new(w, n_out, n_in).t(), false);
            sine_activation(h, &mut self.s[l][..rows * n_out], b, c.omega0);
        }
        let (wo, bo) = net.layer(c.layers);
        let n = c.width;
        for (r, f) in self.f[..rows].iter_mut().enumerate() {
            let hr = &self.h[c.layers][r * n..(r + 1) * n];
            *f = hr.iter().zip(wo).map(|(h, w)| h * w).sum::<f32>() + bo[0];
        }
        &self.f[..rows]
    }

    /// The forward pass and ∇ₓf: (f per row, ∇f as rows × inputs).
    pub fn forward_gradient(&mut self, net: &Siren, points: &[f32]) -> (&[f32], &[f32]) {
        let rows = points.len() / net.config.inputs;
        self.forward(net, points);
        self.gradient(net, rows);
        (&self.f[..rows], &self.g[0][..rows * net.config.inputs])
    }

    fn gradient(&mut self, net: &Siren, rows: usize) {
        let c = net.config;
        let (wo, _) = net.layer(c.layers);
        let n = c.width;
        for r in 0..rows {
            self.g[c.layers][r * n..(r + 1) * n].copy_from_slice(wo);
        }
        for l in (1..=c.layers).rev() {
            let (n_in, n_out) = c.shape(l - 1);
            hadamard(&mut self.a[l][..rows * n_out], &self.g[l][..rows * n_out], &self.s[l][..rows * n_out]);
            let (w, _) = net.layer(l - 1);
            matmul(
                &mut self.g[l - 1][..rows * n_in],
                Mat::new(&self.a[l], rows, n_out),
                Mat::new(w, n_out, n_in),
                false,
            );
        }
    }

    /// The training pass: loss terms over these rows (each divided by `batch`, the whole
    /// batch's size) and their gradient with respect to every parameter, added to `grad`.
    pub fn loss_gradient(
        &mut self,
        net: &Siren,
        weights: &LossWeights,
        batch: usize,
        rows: Rows,
        grad: &mut [f32],
    ) -> LossTerms {
        let Rows { points, normals, surface, signs } = rows;
        let c = net.config;
        assert_eq!(c.inputs, 3, "the SDF loss is for 3-D points");
        let rows = surface.len();
        assert!(points.len() == rows * 3 && normals.len() == rows * 3 && signs.len() == rows);
        assert_eq!(grad.len(), c.parameters());
        self.forward(net, points);
        self.gradient(net, rows);

        let mut terms = LossTerms::default();
        for r in 0..rows {
            let g = [self.g[0][3 * r], self.g[0][3 * r + 1], self.g[0][3 * r + 2]];
            let n = surface[r].then(|| [normals[3 * r], normals[3 * r + 1], normals[3 * r + 2]]);
            let (t, fbar, gbar) = point_loss(weights, batch as f32, self.f[r], g, n, signs[r]);
            terms.add(&t);
            self.fbar[r] = fbar;
            self.g[0][3 * r..3 * r + 3].copy_from_slice(&gbar);
        }

        let mut grads = layers_mut(&c, grad);
        let w0 = c.omega0;
        // The gradient pass's adjoint, upwards.
        for l in 1..=c.layers {
            let (n_in, n_out) = c.shape(l - 1);
            let (w, _) = net.layer(l - 1);
            let t = &mut self.t[..rows * n_out];
            matmul(t, Mat::new(&self.g[l - 1], rows, n_in), Mat::new(w, n_out, n_in).t(), false);
            matmul(grads[l - 1].0, Mat::new(&self.a[l], rows, n_out).t(), Mat::new(&self.g[l - 1], rows, n_in), true);
            let n = rows * n_out;
            gradient_adjoint(&mut self.g[l][..n], &mut self.a[l][..n], t, &self.s[l][..n], &self.h[l][..n], w0);
        }
        let (wo, _) = net.layer(c.layers);
        let n = c.width;
        let (gwo, gbo) = &mut grads[c.layers];
        for r in 0..rows {
            let gb = &self.g[c.layers][r * n..(r + 1) * n];
            let h = &self.h[c.layers][r * n..(r + 1) * n];
            let fb = self.fbar[r];
            for ((o, g), h) in gwo.iter_mut().zip(gb).zip(h) {
                *o += g + fb * h;
            }
            gbo[0] += fb;
            let t = &mut self.t[r * n..(r + 1) * n];
            for (t, w) in t.iter_mut().zip(wo) {
                *t = fb * w;
            }
        }
        // The forward pass's adjoint, downwards.
        for l in (1..=c.layers).rev() {
            let (n_in, n_out) = c.shape(l - 1);
            let (w, _) = net.layer(l - 1);
            let n = rows * n_out;
            let (gw, gb) = &mut grads[l - 1];
            forward_adjoint(&mut self.a[l][..n], &self.t[..n], &self.s[l][..n], gb);
            matmul(gw, Mat::new(&self.a[l], rows, n_out).t(), Mat::new(&self.h[l - 1], rows, n_in), true);
            if l > 1 {
                matmul(&mut self.t[..rows * n_in], Mat::new(&self.a[l], rows, n_out), Mat::new(w, n_out, n_in), false);
            }
        }
        terms
    }
}
