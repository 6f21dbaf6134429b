//! The sampling grid over a mesh's padded box (SPEC's rule), and the `SdfGrid` of φ (and
//! optionally the vector force field) with trilinear and inverse-distance lookups.
//!
//! Layout: value[i, j, k] is at `origin + h·(i, j, k)`, stored in C order (k fastest), exactly as
//! the `.npy` files hold it.

pub mod bake;
pub mod corner_table;

use crate::mesh::Bounds;
use glam::{IVec3, UVec3, Vec3, Vec3A};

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
    #[error("--samples-x must be at least 2, got {0}")]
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
        let d = self.dims.as_ivec3();
        CellLookup {
            origin: self.origin.into(),
            inv_spacing: 1.0 / self.spacing,
            max: (d - IVec3::ONE).as_vec3a(),
            last: (d - IVec3::splat(2)).max(IVec3::ZERO),
            ny: d.y,
            nz: d.z,
            sy: self.dims.z as usize,
            sx: self.dims.z as usize * self.dims.y as usize,
        }
    }

    /// The box the samples span.
    pub fn bounds(&self) -> Bounds {
        Bounds { min: self.origin, max: self.point(self.dims.x - 1, self.dims.y - 1, self.dims.z - 1) }
    }

    /// The cell holding `p` and the fractions within it, or `None` when `p` is outside the grid.
    #[inline(always)]
    pub fn locate(&self, p: Vec3) -> Option<(UVec3, Vec3)> {
        let g = (p - self.origin) / self.spacing;
        let max = (self.dims - UVec3::ONE).as_vec3();
        if !(g.cmpge(Vec3::ZERO).all() && g.cmple(max).all()) {
            return None;
        }
        // The last sample belongs to the last cell, so the cell index stops at dims − 2; g ≥ 0,
        // so truncation is floor (and avoids a libm call per lane on baseline x86-64).
        let cell = g.as_uvec3().min(self.dims.saturating_sub(UVec3::splat(2)));
        Some((cell, g - cell.as_vec3()))
    }
}

/// A grid's geometry prepared for per-point lookups in hot loops (the per-vertex SDF method):
/// everything a lookup needs precomputed, in SIMD lanes and signed integers (x86-64 has no
/// packed unsigned conversions).
#[derive(Debug, Clone, Copy)]
pub struct CellLookup {
    pub(crate) origin: Vec3A,
    /// 1 / spacing.
    pub(crate) inv_spacing: f32,
    /// dims − 1: the largest grid coordinate inside.
    pub(crate) max: Vec3A,
    /// dims − 2: the last cell (the last sample belongs to it).
    pub(crate) last: IVec3,
    pub(crate) ny: i32,
    pub(crate) nz: i32,
    /// Index strides for +1 along y and x (z is 1).
    sy: usize,
    sx: usize,
}

impl CellLookup {
    /// The linear index of the cell's (0, 0, 0) corner and the fractions within it, or `None`
    /// outside the grid.
    #[inline(always)]
    pub fn cell(&self, p: Vec3A) -> Option<(usize, Vec3A)> {
        // A reciprocal, not a division (a third of the lookup's latency): a point within rounding
        // of a cell boundary may land in either cell, where trilinear values agree, and one
        // within rounding of the grid's edge lies in the padding, where φ > 0 either way.
        let g = (p - self.origin) * self.inv_spacing;
        if !(g.cmpge(Vec3A::ZERO) & g.cmple(self.max)).all() {
            return None;
        }
        // g ≥ 0 here, so truncation is floor; it avoids a libm call per lane on baseline x86-64.
        let (c, cf) = truncate(g, self.last);
        Some((((c[0] * self.ny + c[1]) * self.nz + c[2]) as usize, g - cf))
    }

    /// Trilinear interpolation of `data` (φ or the VFF, in the grid's C order) in the cell at
    /// `base` with fractions `f`, as seven lerps.
    #[inline(always)]
    pub fn lerp<T>(&self, data: &[T], base: usize, f: Vec3A) -> T
    where
        T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T> + std::ops::Sub<Output = T>,
    {
        let (sy, sx) = (self.sy, self.sx);
        // One bounds check for the whole cell: every corner lies in this window.
        let d = &data[base..base + sx + sy + 2];
        // SAFETY: the largest offset read is sx + sy + 1 < d.len() = sx + sy + 2. (Checked
        // indexing here cost eight compare-and-branch pairs per lookup, a sixth of the SDF
        // method's instructions, which the compiler could not prove redundant.)
        let at = |k: usize| unsafe { *d.get_unchecked(k) };
        let l = |a: T, b: T, t: f32| a + (b - a) * t;
        let c00 = l(at(0), at(1), f.z);
        let c01 = l(at(sy), at(sy + 1), f.z);
        let c10 = l(at(sx), at(sx + 1), f.z);
        let c11 = l(at(sx + sy), at(sx + sy + 1), f.z);
        l(l(c00, c01, f.y), l(c10, c11, f.y), f.x)
    }

    /// [`CellLookup::lerp`] of vectors (the VFF) with the three components in SIMD lanes: the
    /// same operations per component, so the same bits.
    #[inline(always)]
    pub fn lerp_vec3(&self, data: &[Vec3], base: usize, f: Vec3A) -> Vec3 {
        let (sy, sx) = (self.sy, self.sx);
        let d = &data[base..base + sx + sy + 2];
        // SAFETY: as in `lerp`, every offset read is below d.len().
        let at = |k: usize| Vec3A::from(unsafe { *d.get_unchecked(k) });
        let l = |a: Vec3A, b: Vec3A, t: f32| a + (b - a) * t;
        let c00 = l(at(0), at(1), f.z);
        let c01 = l(at(sy), at(sy + 1), f.z);
        let c10 = l(at(sx), at(sx + 1), f.z);
        let c11 = l(at(sx + sy), at(sx + sy + 1), f.z);
        l(l(c00, c01, f.y), l(c10, c11, f.y), f.x).into()
    }

    /// Trilinear `data` at `p` (None outside the grid).
    #[inline(always)]
    pub fn trilinear(&self, data: &[f32], p: Vec3A) -> Option<f32> {
        let (base, f) = self.cell(p)?;
        Some(self.lerp(data, base, f))
    }
}

/// `g` truncated to integers (in range and not NaN: the caller checked) and capped at `last`,
/// as integers and as floats. On x86-64 with packed SSE2 conversions: the portable
/// `as_ivec3` saturates lane by lane, a third of the whole lookup's instructions.
#[inline(always)]
pub(crate) fn truncate(g: Vec3A, last: IVec3) -> ([i32; 3], Vec3A) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of the x86-64 baseline, so the target feature is always present.
    unsafe {
        truncate_sse2(g, last)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let c = g.as_ivec3().min(last);
        (c.to_array(), c.as_vec3a())
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
fn truncate_sse2(g: Vec3A, last: IVec3) -> ([i32; 3], Vec3A) {
    use std::arch::x86_64::*;
    let lim = _mm_set_epi32(0, last.z, last.y, last.x);
    let t = _mm_cvttps_epi32(g.into());
    // min(t, lim) on signed lanes (SSE2 has no pminsd).
    let gt = _mm_cmpgt_epi32(t, lim);
    let t = _mm_or_si128(_mm_and_si128(gt, lim), _mm_andnot_si128(gt, t));
    let c = [
        _mm_cvtsi128_si32(t),
        _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b01>(t)),
        _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b10>(t)),
    ];
    (c, Vec3A::from(_mm_cvtepi32_ps(t)))
}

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
    /// The seed's inverse-distance weights w_i = 1/|p − corner_i| (a corner hit exactly takes its value).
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

impl SdfGrid {
    /// The 8 corner weights of `p`'s cell (same order as [`SdfGrid::corner_indices`]), or `None`
    /// outside the grid.
    #[inline(always)]
    pub fn weights(&self, p: Vec3, interp: Interp) -> Option<([usize; 8], [f32; 8])> {
        let (c, f) = self.spec.locate(p)?;
        let idx = self.corner_indices(c);
        let w = match interp {
            Interp::Trilinear => {
                let (x, y, z) = (f.x, f.y, f.z);
                let (ix, iy, iz) = (1.0 - x, 1.0 - y, 1.0 - z);
                [ix * iy * iz, ix * iy * z, ix * y * iz, ix * y * z, x * iy * iz, x * iy * z, x * y * iz, x * y * z]
            }
            Interp::Idw => idw_weights(f, self.spec.spacing),
        };
        Some((idx, w))
    }

    /// Linear indices of the 8 corners of cell `c`: (di, dj, dk) in binary order 000, 001, …, 111.
    #[inline(always)]
    pub fn corner_indices(&self, c: UVec3) -> [usize; 8] {
        let base = self.spec.index(c.x, c.y, c.z);
        let (sz, sy) = (1usize, self.spec.dims.z as usize);
        let sx = sy * self.spec.dims.y as usize;
        [base, base + sz, base + sy, base + sy + sz, base + sx, base + sx + sz, base + sx + sy, base + sx + sy + sz]
    }

    /// The linear index of the cell's (0, 0, 0) corner and the fractions within it, or `None`
    /// outside the grid (see [`CellLookup::cell`]).
    #[inline(always)]
    pub fn cell(&self, p: Vec3) -> Option<(usize, Vec3)> {
        self.spec.lookup().cell(p.into()).map(|(b, f)| (b, f.into()))
    }

    /// Trilinear interpolation of `data` (φ or the VFF) in the cell at `base` with fractions `f`
    /// (see [`CellLookup::lerp`]).
    #[inline(always)]
    pub fn lerp_cell<T>(&self, data: &[T], base: usize, f: Vec3) -> T
    where
        T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T> + std::ops::Sub<Output = T>,
    {
        self.spec.lookup().lerp(data, base, f.into())
    }

    /// Trilinear φ at `p` (None outside the grid): [`SdfGrid::sample`] with
    /// [`Interp::Trilinear`], through the per-vertex loops' fast path.
    #[inline(always)]
    pub fn trilinear(&self, p: Vec3) -> Option<f32> {
        let (base, f) = self.cell(p)?;
        Some(self.lerp_cell(&self.values, base, f))
    }

    /// φ at `p` (None outside the grid).
    #[inline]
    pub fn sample(&self, p: Vec3, interp: Interp) -> Option<f32> {
        let (idx, w) = self.weights(p, interp)?;
        Some((0..8).map(|k| w[k] * self.values[idx[k]]).sum())
    }

    /// The VFF at `p`, interpolated the same way (None outside the grid or without a VFF).
    #[inline]
    pub fn sample_vff(&self, p: Vec3, interp: Interp) -> Option<Vec3> {
        let vff = self.vff.as_ref()?;
        let (idx, w) = self.weights(p, interp)?;
        Some((0..8).map(|k| w[k] * vff[idx[k]]).sum())
    }
}

/// Inverse-distance weights of the 8 corners for fractions `f` in a cell of side `h`, normalised.
#[inline]
fn idw_weights(f: Vec3, h: f32) -> [f32; 8] {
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

    #[test]
    fn vector_lerp_in_lanes_gives_the_generic_bits() {
        let spec = GridSpec { origin: Vec3::new(0.1, -0.2, 0.3), spacing: 0.25, dims: UVec3::new(4, 5, 6) };
        let n = spec.len().unwrap();
        let vff: Vec<Vec3> =
            (0..n).map(|s| Vec3::new((s % 7) as f32 * 0.3 - 1.0, (s % 11) as f32 * 0.1, -(s as f32).sqrt())).collect();
        let lk = spec.lookup();
        let b = spec.bounds();
        for a in 0..200 {
            let t = Vec3::new((a * 37 % 200) as f32, (a * 91 % 200) as f32, a as f32) / 200.0;
            let Some((base, f)) = lk.cell((b.min + b.size() * t).into()) else { continue };
            let want: Vec3 = lk.lerp(&vff, base, f);
            assert_eq!(lk.lerp_vec3(&vff, base, f).to_array().map(f32::to_bits), want.to_array().map(f32::to_bits));
        }
    }
}
