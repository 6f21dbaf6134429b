//! The SDF loss and its derivatives with respect to f and ∇f, point by point.
//!
//! Over a batch of B points (on-surface ones with their normals, and off-surface ones):
//! `sdf` = w_sdf·mean(|f|) on the surface, `inter` = w_inter·mean(exp(−α|f|)) off it,
//! `normal` = w_normal·mean(1 − cos(∇f, n)) on it, `eikonal` = w_eik·mean(|‖∇f‖ − 1|) over all;
//! each mean divides by B, as the paper's code does. The robust loss adds
//! `sign` = w_sign·mean(max(0, −s·f)) over off-surface points whose sign s the cloud itself knows
//! ([`crate::prior`]; s = 0 where it does not): a field negative where the cloud says outside
//! (a ghost) pays for it. The paper's loss is the same with w_sign = 0.

use serde::{Deserialize, Serialize};

/// The terms' weights. Defaults: the paper's 3e3, 1e2 (α = 100), 1e2, 5e1, and the robust loss's
/// sign term [`LossWeights::ROBUST_SIGN`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossWeights {
    /// |f| on the surface.
    pub sdf: f32,
    /// exp(−α|f|) off the surface.
    pub inter: f32,
    /// α in the off-surface term.
    pub inter_alpha: f32,
    /// 1 − cos(∇f, n) on the surface.
    pub normal: f32,
    /// |‖∇f‖ − 1| everywhere.
    pub eikonal: f32,
    /// max(0, −s·f) off the surface where the cloud knows the sign s (0: the paper's loss; model
    /// files written before the term read as 0).
    #[serde(default)]
    pub sign: f32,
}

impl LossWeights {
    /// The robust loss's weight on the sign term.
    pub const ROBUST_SIGN: f32 = 3e3;

    /// The paper's four terms alone.
    pub fn paper() -> LossWeights {
        LossWeights { sdf: 3e3, inter: 1e2, inter_alpha: 100.0, normal: 1e2, eikonal: 5e1, sign: 0.0 }
    }

    /// Whether the sign term is on (the trainer then builds the cloud's sign prior).
    pub fn uses_sign(&self) -> bool {
        self.sign > 0.0
    }
}

impl Default for LossWeights {
    fn default() -> Self {
        LossWeights { sign: Self::ROBUST_SIGN, ..LossWeights::paper() }
    }
}

/// The terms of a batch's loss (already weighted); their sum is the loss.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LossTerms {
    /// On-surface |f|.
    pub sdf: f64,
    /// Off-surface exp(−α|f|).
    pub inter: f64,
    /// Normal alignment.
    pub normal: f64,
    /// Eikonal.
    pub eikonal: f64,
    /// Off-surface points on the wrong side of the cloud's known sign.
    #[serde(default)]
    pub sign: f64,
}

impl LossTerms {
    /// The loss.
    pub fn total(&self) -> f64 {
        self.sdf + self.inter + self.normal + self.eikonal + self.sign
    }

    /// Term-wise sum.
    pub fn add(&mut self, o: &LossTerms) {
        self.sdf += o.sdf;
        self.inter += o.inter;
        self.normal += o.normal;
        self.eikonal += o.eikonal;
        self.sign += o.sign;
    }
}

/// ε in the cosine's norms, as `torch.nn.functional.cosine_similarity` has it.
pub const COS_EPS: f32 = 1e-8;

/// sign(x) with sign(0) = 0: the subgradient of |x| that autograd uses.
#[inline]
fn sgn(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// One point's loss terms (weighted, divided by `batch`), and ∂loss/∂f and ∂loss/∂∇f.
/// `normal` is `Some` for on-surface points; `target` is an off-surface point's known sign
/// (+1 outside, −1 inside, 0 unknown).
#[inline]
pub fn point_loss(
    w: &LossWeights,
    batch: f32,
    f: f32,
    g: [f32; 3],
    normal: Option<[f32; 3]>,
    target: f32,
) -> (LossTerms, f32, [f32; 3]) {
    let inv = 1.0 / batch;
    let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let mut t = LossTerms { eikonal: (w.eikonal * (gn - 1.0).abs() * inv) as f64, ..Default::default() };
    let ke = if gn > 0.0 { w.eikonal * sgn(gn - 1.0) * inv / gn } else { 0.0 };
    let mut gbar = g.map(|x| ke * x);
    let fbar;
    match normal {
        Some(n) => {
            t.sdf = (w.sdf * f.abs() * inv) as f64;
            fbar = w.sdf * sgn(f) * inv;
            let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(COS_EPS);
            let gc = gn.max(COS_EPS);
            let dot = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
            let cos = dot / (gc * nn);
            t.normal = (w.normal * (1.0 - cos) * inv) as f64;
            // ∂cos/∂g = n/(‖g‖‖n‖) − cos·g/‖g‖² (the second part vanishes where ‖g‖ is clamped).
            let kn = -w.normal * inv;
            let kg = if gn > COS_EPS { cos / (gn * gn) } else { 0.0 };
            for i in 0..3 {
                gbar[i] += kn * (n[i] / (gc * nn) - kg * g[i]);
            }
        }
        None => {
            let e = (-w.inter_alpha * f.abs()).exp();
            t.inter = (w.inter * e * inv) as f64;
            let mut fb = -w.inter * w.inter_alpha * sgn(f) * e * inv;
            if target * f < 0.0 {
                t.sign = (-w.sign * target * f * inv) as f64;
                fb -= w.sign * target * inv;
            }
            fbar = fb;
        }
    }
    (t, fbar, gbar)
}
