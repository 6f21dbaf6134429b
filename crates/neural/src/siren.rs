//! The network: SIREN (Sitzmann et al. 2020), `layers` sine layers of `width` units, then a
//! linear output. f(x) = w_o · h_L + b_o with h_0 = x and h_l = sin(ω0 (W_l h_{l−1} + b_l)).

use geometry::mesh::sample::SplitMix64;
use serde::{Deserialize, Serialize};

/// The architecture. The paper's SDF fit: 3 sine layers of 256, ω0 = 30.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SirenConfig {
    /// Input dimension (3 for points).
    pub inputs: usize,
    /// Units in each sine layer.
    pub width: usize,
    /// Number of sine layers (at least 1).
    pub layers: usize,
    /// The frequency ω0, the same in every layer.
    pub omega0: f32,
}

impl Default for SirenConfig {
    fn default() -> Self {
        SirenConfig { inputs: 3, width: 256, layers: 3, omega0: 30.0 }
    }
}

impl SirenConfig {
    /// (inputs, outputs) of layer `l`; `l == layers` is the linear output.
    pub fn shape(&self, l: usize) -> (usize, usize) {
        let n_in = if l == 0 { self.inputs } else { self.width };
        let n_out = if l == self.layers { 1 } else { self.width };
        (n_in, n_out)
    }

    /// Offset of layer `l`'s weights (row-major, outputs × inputs) in the parameter vector; its
    /// bias follows them.
    pub fn offset(&self, l: usize) -> usize {
        (0..l).map(|i| self.shape(i)).map(|(a, b)| a * b + b).sum()
    }

    /// Number of parameters (132 865 for the paper's network).
    pub fn parameters(&self) -> usize {
        self.offset(self.layers + 1)
    }

    /// Whether the numbers make a network.
    pub fn validate(&self) -> Result<(), String> {
        if self.inputs == 0 || self.width == 0 || self.layers == 0 {
            return Err(format!("inputs, width and layers must be at least 1, got {:?}", self));
        }
        if self.width > 4096 || self.layers > 64 {
            return Err(format!("width at most 4096 and layers at most 64, got {} and {}", self.width, self.layers));
        }
        if !(self.omega0.is_finite() && self.omega0 > 0.0) {
            return Err(format!("omega0 must be a positive number, got {}", self.omega0));
        }
        Ok(())
    }
}

/// A SIREN: its architecture and its parameters in one vector (see [`SirenConfig::offset`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Siren {
    /// The architecture.
    pub config: SirenConfig,
    /// Every weight and bias, layer by layer.
    pub params: Vec<f32>,
}

impl Siren {
    /// The paper's initialisation: first layer weights U(−1/n_in, 1/n_in), later ones
    /// U(−√(6/n_in)/ω0, √(6/n_in)/ω0) (the output layer too), biases U(−1/√n_in, 1/√n_in) as
    /// PyTorch's `nn.Linear` leaves them. Deterministic for a seed.
    pub fn new(config: SirenConfig, seed: u64) -> Siren {
        let mut rng = SplitMix64(seed ^ 0x5173_E11D_0000_0000);
        let mut params = Vec::with_capacity(config.parameters());
        for l in 0..=config.layers {
            let (n_in, n_out) = config.shape(l);
            let bound = if l == 0 { 1.0 / n_in as f64 } else { (6.0 / n_in as f64).sqrt() / config.omega0 as f64 };
            params.extend((0..n_in * n_out).map(|_| ((rng.next_f64() * 2.0 - 1.0) * bound) as f32));
            let bb = 1.0 / (n_in as f64).sqrt();
            params.extend((0..n_out).map(|_| ((rng.next_f64() * 2.0 - 1.0) * bb) as f32));
        }
        Siren { config, params }
    }

    /// Layer `l`'s weights (outputs × inputs, row-major) and bias.
    pub fn layer(&self, l: usize) -> (&[f32], &[f32]) {
        let (n_in, n_out) = self.config.shape(l);
        let o = self.config.offset(l);
        (&self.params[o..o + n_in * n_out], &self.params[o + n_in * n_out..o + n_in * n_out + n_out])
    }
}

/// Splits a parameter-shaped vector into each layer's (weights, bias), mutably.
pub fn layers_mut<'a>(config: &SirenConfig, v: &'a mut [f32]) -> Vec<(&'a mut [f32], &'a mut [f32])> {
    let mut out = Vec::with_capacity(config.layers + 1);
    let mut rest = v;
    for l in 0..=config.layers {
        let (n_in, n_out) = config.shape(l);
        let (w, r) = rest.split_at_mut(n_in * n_out);
        let (b, r) = r.split_at_mut(n_out);
        out.push((w, b));
        rest = r;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_network_has_its_parameter_count() {
        let c = SirenConfig::default();
        assert_eq!(c.parameters(), 132_865);
        let s = Siren::new(c, 1);
        assert_eq!(s.params.len(), 132_865);
        let (w0, _) = s.layer(0);
        assert!(w0.iter().all(|w| w.abs() <= 1.0 / 3.0));
        let (w1, _) = s.layer(1);
        let bound = (6.0f32 / 256.0).sqrt() / 30.0;
        assert!(w1.iter().all(|w| w.abs() <= bound) && w1.iter().any(|w| w.abs() > 0.9 * bound));
        assert_eq!(Siren::new(c, 1), s);
        assert_ne!(Siren::new(c, 2).params, s.params);
    }
}
