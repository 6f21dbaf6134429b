//! Adam (Kingma and Ba 2015) with bias correction, as `torch.optim.Adam` with default β and ε.

use serde::{Deserialize, Serialize};

/// The optimiser's state: first and second moments per parameter and the step count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// Learning rate.
    pub lr: f32,
    /// β1.
    pub beta1: f32,
    /// β2.
    pub beta2: f32,
    /// ε.
    pub eps: f32,
    /// Steps taken.
    pub t: u64,
    /// First moments.
    pub m: Vec<f32>,
    /// Second moments.
    pub v: Vec<f32>,
}

impl Adam {
    /// Zero moments for `n` parameters.
    pub fn new(n: usize, lr: f32) -> Adam {
        Adam { lr, beta1: 0.9, beta2: 0.999, eps: 1e-8, t: 0, m: vec![0.0; n], v: vec![0.0; n] }
    }

    /// Counts a step and returns its bias-corrected scalars (what the CPU loop below and the
    /// GPU's `adam` kernel in `siren.wgsl` apply per parameter).
    pub fn advance(&mut self) -> AdamStep {
        self.t += 1;
        let t = self.t.min(i32::MAX as u64) as i32;
        let c1 = 1.0 - (self.beta1 as f64).powi(t);
        let c2 = 1.0 - (self.beta2 as f64).powi(t);
        AdamStep {
            step: (self.lr as f64 / c1) as f32,
            c2_sqrt: c2.sqrt() as f32,
            beta1: self.beta1,
            beta2: self.beta2,
            eps: self.eps,
        }
    }

    /// One update of `params` by `grad`.
    pub fn step(&mut self, params: &mut [f32], grad: &[f32]) {
        assert!(params.len() == self.m.len() && grad.len() == self.m.len());
        let s = self.advance();
        for (((p, g), m), v) in params.iter_mut().zip(grad).zip(&mut self.m).zip(&mut self.v) {
            s.update(p, *g, m, v);
        }
    }
}

/// One Adam step's scalars: the learning rate over the first moment's bias correction, the
/// square root of the second's, β1, β2 and ε.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdamStep {
    /// lr / (1 − β1^t).
    pub step: f32,
    /// √(1 − β2^t).
    pub c2_sqrt: f32,
    /// β1.
    pub beta1: f32,
    /// β2.
    pub beta2: f32,
    /// ε.
    pub eps: f32,
}

impl AdamStep {
    /// The update of one parameter `p` with gradient `g` and moments `m`, `v`.
    #[inline(always)]
    pub fn update(&self, p: &mut f32, g: f32, m: &mut f32, v: &mut f32) {
        *m = self.beta1 * *m + (1.0 - self.beta1) * g;
        *v = self.beta2 * *v + (1.0 - self.beta2) * g * g;
        *p -= self.step * *m / (v.sqrt() / self.c2_sqrt + self.eps);
    }

    /// The scalars as the `adam` kernel's `Op` reads them (f0..f4).
    pub fn kernel_constants(&self) -> [f32; 8] {
        [self.step, self.c2_sqrt, self.beta1, self.beta2, self.eps, 0.0, 0.0, 0.0]
    }
}
