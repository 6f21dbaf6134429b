//! Where a grid's samples are: SPEC's rule for the padded box, one spacing on every axis, and
//! the linear index of a sample.
//!
//! Layout: value[i, j, k] is at `origin + h·(i, j, k)`, stored in C order (k fastest), exactly
//! as the `.npy` files hold it.

use super::cell::CellLookup;
use crate::mesh::Bounds;
use glam::{UVec3, Vec3};

/// Where the samples are: origin, one spacing on all axes, and the counts per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// Position of sample (0, 0, 0).
    pub origin: Vec3,
    /// Distance between neighbouring samples, the same on every axis.
    pub spacing: f32,
    /// Samples per axis (nx, ny, nz), each at least 2.
    pub dims: UVec3,
}

/// Why a grid cannot be laid out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// Fewer than 2 samples along x.
    #[error("a grid needs at least 2 samples along x, got {0}")]
    TooFewSamples(u32),
    /// The padding is negative or not finite.
    #[error("the padding must be a finite number >= 0, got {0}")]
    BadPadding(f32),
    /// The mesh's box has zero length along x and no padding.
    #[error("the mesh's padded box has zero length along x")]
    Flat,
    /// The counts overflow.
    #[error("the grid would have more than 2^32 samples along an axis or 2^63 in total")]
    Overflow,
}

impl GridSpec {
    /// SPEC's rule: the box grown by `padding` on every side (`None`: 5 % of its largest side),
    /// h = padded x length / (N − 1), and along y and z n = ceil(padded length / h) + 1.
    pub fn for_bounds(bounds: &Bounds, samples_x: u32, padding: Option<f32>) -> Result<GridSpec, GridError> {
        if samples_x < 2 {
            return Err(GridError::TooFewSamples(samples_x));
        }
        let pad = padding.unwrap_or(0.05 * bounds.size().max_element());
        if !(pad.is_finite() && pad >= 0.0) {
            return Err(GridError::BadPadding(pad));
        }
        let min = bounds.min - Vec3::splat(pad);
        let len = bounds.size() + Vec3::splat(2.0 * pad);
        if len.x <= 0.0 {
            return Err(GridError::Flat);
        }
        let h = len.x / (samples_x - 1) as f32;
        let count = |l: f32| -> Result<u32, GridError> {
            let n = (l / h).ceil() as f64 + 1.0;
            if n > u32::MAX as f64 { Err(GridError::Overflow) } else { Ok(n as u32) }
        };
        let dims = UVec3::new(samples_x, count(len.y)?.max(2), count(len.z)?.max(2));
        let spec = GridSpec { origin: min, spacing: h, dims };
        spec.len().ok_or(GridError::Overflow)?;
        Ok(spec)
    }

    /// Total samples nx·ny·nz (None on overflow).
    pub fn len(&self) -> Option<usize> {
        (self.dims.x as usize).checked_mul(self.dims.y as usize)?.checked_mul(self.dims.z as usize)
    }

    /// Whether the grid has no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == Some(0)
    }

    /// Bytes a bake needs: 4 per sample for φ, 12 more with the VFF, and the same again for the
    /// file written (the `.npy` bytes are assembled in memory).
    pub fn bytes_needed(&self, with_vff: bool) -> u128 {
        let n = self.dims.x as u128 * self.dims.y as u128 * self.dims.z as u128;
        let per = if with_vff { 16 } else { 4 };
        n * per * 2
    }

    /// Linear index of sample (i, j, k) in C order.
    #[inline(always)]
    pub fn index(&self, i: u32, j: u32, k: u32) -> usize {
        (i as usize * self.dims.y as usize + j as usize) * self.dims.z as usize + k as usize
    }

    /// Position of sample (i, j, k).
    #[inline(always)]
    pub fn point(&self, i: u32, j: u32, k: u32) -> Vec3 {
        self.origin + self.spacing * Vec3::new(i as f32, j as f32, k as f32)
    }

    /// The lookup the per-point loops use.
    pub fn lookup(&self) -> CellLookup {
        CellLookup::new(self.origin, self.spacing, self.dims)
    }

    /// The box the samples span.
    pub fn bounds(&self) -> Bounds {
        Bounds { min: self.origin, max: self.point(self.dims.x - 1, self.dims.y - 1, self.dims.z - 1) }
    }
}

/// Work refused before anything is allocated: what it would need and the limit, in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryRefusal {
    /// Bytes the work would need.
    pub need: u128,
    /// The limit it exceeds.
    pub limit: u64,
}

impl std::fmt::Display for MemoryRefusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let human = |b: u128| {
            let g = b as f64 / (1u64 << 30) as f64;
            if g >= 1.0 { format!("{g:.2} GiB") } else { format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64) }
        };
        write!(f, "needs about {} but the limit is {}", human(self.need), human(self.limit as u128))
    }
}

/// Refuses `need` bytes above `max` (default: a quarter of [`physical_memory`]): the guard the
/// CLI's `--max-memory` and the Python module's `max_memory` share.
pub fn check_memory(need: u128, max: Option<u64>) -> Result<(), MemoryRefusal> {
    let limit = max.unwrap_or_else(|| physical_memory() / 4);
    if need > limit as u128 { Err(MemoryRefusal { need, limit }) } else { Ok(()) }
}

/// MemTotal from /proc/meminfo in bytes, or 8 GiB when it cannot be read: the base of the
/// default memory limit (a quarter of it) that the grid commands and bindings check a grid's
/// [`GridSpec::bytes_needed`] against before allocating.
pub fn physical_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map_or(8 << 30, |kb| kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_rule_by_hand() {
        let b = Bounds { min: Vec3::ZERO, max: Vec3::new(2.0, 1.0, 0.5) };
        let g = GridSpec::for_bounds(&b, 11, Some(0.0)).unwrap();
        assert_eq!(g.spacing, 0.2);
        // y: ceil(1.0 / 0.2) + 1 = 6; z: ceil(0.5 / 0.2) + 1 = 4.
        assert_eq!(g.dims, UVec3::new(11, 6, 4));
        let g = GridSpec::for_bounds(&b, 11, None).unwrap();
        assert!((g.origin - Vec3::splat(-0.1)).length() < 1e-7);
        assert!(GridSpec::for_bounds(&b, 1, None).is_err());
    }
}
