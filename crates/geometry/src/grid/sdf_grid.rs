//! A sampled signed distance field: φ at every sample of a [`GridSpec`] and, optionally, the
//! vector force field, with trilinear and inverse-distance lookups.

use super::spec::GridSpec;
use crate::baseline::idw::{idw_weights, weighted_sum};
use glam::Vec3;

/// A sampled signed distance field: φ at every sample (negative inside) and, optionally, the
/// vector force field (unit vector toward the nearest surface point at inside samples, else 0).
#[derive(Debug, Clone, PartialEq)]
pub struct SdfGrid {
    /// Where the samples are.
    pub spec: GridSpec,
    /// φ per sample, C order.
    pub values: Vec<f32>,
    /// The VFF per sample, C order, when baked.
    pub vff: Option<Vec<Vec3>>,
}

/// How a value between samples is interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interp {
    /// Trilinear over the 8 corners of the cell.
    Trilinear,
    /// The study's inverse-distance weights w_i = 1/|p − corner_i| (a corner hit exactly takes its value).
    Idw,
}

impl std::str::FromStr for Interp {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "trilinear" => Ok(Interp::Trilinear),
            "idw" => Ok(Interp::Idw),
            _ => Err(format!("unknown interpolation '{s}' (trilinear or idw)")),
        }
    }
}

impl std::fmt::Display for Interp {
    /// The name the command line and the records use: `trilinear` or `idw`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Interp::Trilinear => "trilinear",
            Interp::Idw => "idw",
        })
    }
}

impl SdfGrid {
    /// The 8 corner indices and inverse-distance weights of `p`'s cell (corner order 000, 001,
    /// …, 111 in (di, dj, dk)), or `None` outside the grid: the study's lookup. The cell is found
    /// by [`CellLookup::cell`](super::CellLookup::cell), as for the trilinear lookups.
    #[inline(always)]
    pub fn idw_weights(&self, p: Vec3) -> Option<([usize; 8], [f32; 8])> {
        let lk = self.spec.lookup();
        let (base, f) = lk.cell(p.into())?;
        Some((lk.corners(base), idw_weights(f.into(), self.spec.spacing)))
    }

    /// The linear index of the cell's (0, 0, 0) corner and the fractions within it, or `None`
    /// outside the grid (see [`CellLookup::cell`](super::CellLookup::cell)).
    #[inline(always)]
    pub fn cell(&self, p: Vec3) -> Option<(usize, Vec3)> {
        self.spec.lookup().cell(p.into()).map(|(b, f)| (b, f.into()))
    }

    /// Trilinear φ at `p` (None outside the grid): [`CellLookup::trilinear`](super::CellLookup::trilinear)
    /// over the values, the one trilinear rule every CPU lookup uses.
    #[inline(always)]
    pub fn trilinear(&self, p: Vec3) -> Option<f32> {
        self.spec.lookup().trilinear(&self.values, p.into())
    }

    /// φ at `p` (None outside the grid).
    #[inline]
    pub fn sample(&self, p: Vec3, interp: Interp) -> Option<f32> {
        match interp {
            Interp::Trilinear => self.trilinear(p),
            Interp::Idw => self.idw_weights(p).map(|(idx, w)| weighted_sum(&idx, &w, &self.values)),
        }
    }

    /// The VFF at `p`, interpolated the same way (None outside the grid or without a VFF).
    #[inline]
    pub fn sample_vff(&self, p: Vec3, interp: Interp) -> Option<Vec3> {
        let vff = self.vff.as_ref()?;
        match interp {
            Interp::Trilinear => {
                let lk = self.spec.lookup();
                lk.cell(p.into()).map(|(base, f)| lk.lerp_vec3(vff, base, f))
            }
            Interp::Idw => self.idw_weights(p).map(|(idx, w)| weighted_sum(&idx, &w, vff)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::UVec3;

    #[test]
    fn trilinear_reproduces_a_linear_field_and_idw_hits_corners() {
        let spec = GridSpec { origin: Vec3::ZERO, spacing: 0.5, dims: UVec3::new(3, 4, 5) };
        let f = |p: Vec3| 1.0 + 2.0 * p.x - 3.0 * p.y + 0.5 * p.z;
        let mut values = vec![0.0; spec.len().unwrap()];
        for i in 0..3 {
            for j in 0..4 {
                for k in 0..5 {
                    values[spec.index(i, j, k)] = f(spec.point(i, j, k));
                }
            }
        }
        let g = SdfGrid { spec, values, vff: None };
        for p in [Vec3::new(0.3, 0.7, 1.1), Vec3::new(1.0, 1.5, 2.0), Vec3::ZERO] {
            assert!((g.sample(p, Interp::Trilinear).unwrap() - f(p)).abs() < 1e-5, "{p}");
        }
        assert_eq!(g.sample(Vec3::new(0.5, 1.0, 1.5), Interp::Idw).unwrap(), f(Vec3::new(0.5, 1.0, 1.5)));
        assert!(g.sample(Vec3::new(-0.1, 0.0, 0.0), Interp::Trilinear).is_none());
    }
}
