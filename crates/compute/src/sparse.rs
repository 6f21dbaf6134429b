//! The narrow-band sparse bake on the GPU: the CPU's plan (which bricks hold the band, the sign
//! of every other: cheap, and the same structure), then every stored sample the plan did not
//! fix asked of the bake shader's `query` entry (φ by the bake's search and sign rule) and held
//! to ±band beyond the band. Mirrors `geometry::grid::sparse::bake::fill_values`.

use crate::GpuError;
use crate::bake::GpuBaker;
use geometry::grid::sparse::bake::Plan;
use glam::Vec3;

/// Stored bricks asked for per round (bounds the points held at once).
const BRICKS_PER_ROUND: usize = 1 << 13;

impl GpuBaker {
    /// The stored bricks' values of `plan` (brick³ each, in `plan.stored`'s order), computed on
    /// the GPU; `progress` gets the number of bricks done.
    pub fn sparse_values(&self, plan: &Plan, progress: &(dyn Fn(usize) + Sync)) -> Result<Vec<f32>, GpuError> {
        let per = (plan.brick as usize).pow(3);
        let band = plan.band;
        let mut values = vec![0.0f32; plan.stored.len() * per];
        let mut pts: Vec<Vec3> = Vec::new();
        let mut at: Vec<usize> = Vec::new();
        for first in (0..plan.stored.len()).step_by(BRICKS_PER_ROUND) {
            let last = (first + BRICKS_PER_ROUND).min(plan.stored.len());
            pts.clear();
            at.clear();
            for k in first..last {
                for (s, (p, code)) in plan.brick_points(k).into_iter().enumerate() {
                    match code {
                        -1 | 1 => values[k * per + s] = code as f32 * band,
                        _ => {
                            pts.push(p);
                            at.push(k * per + s);
                        }
                    }
                }
            }
            for (&i, (phi, _)) in at.iter().zip(self.query_points(&pts)?) {
                values[i] = phi.clamp(-band, band);
            }
            progress(last);
        }
        Ok(values)
    }
}
