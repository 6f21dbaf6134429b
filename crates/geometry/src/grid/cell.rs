//! Locating a point's cell in a grid and interpolating inside it, as the per-point loops do it:
//! everything precomputed, in SIMD lanes and signed integers (x86-64 has no packed unsigned
//! conversions).

use crate::simd::truncate::truncate;
use glam::{IVec3, UVec3, Vec3, Vec3A};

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
    /// The lookup for samples at `origin + spacing·(i, j, k)`, `dims` per axis, in C order.
    pub fn new(origin: Vec3, spacing: f32, dims: UVec3) -> CellLookup {
        let d = dims.as_ivec3();
        CellLookup {
            origin: origin.into(),
            inv_spacing: 1.0 / spacing,
            max: (d - IVec3::ONE).as_vec3a(),
            last: (d - IVec3::splat(2)).max(IVec3::ZERO),
            ny: d.y,
            nz: d.z,
            sy: dims.z as usize,
            sx: dims.z as usize * dims.y as usize,
        }
    }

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

    /// Linear indices of the 8 corners of the cell at `base`: (di, dj, dk) in binary order 000,
    /// 001, …, 111 (the order of the study's weights and of `collide.wgsl`).
    #[inline(always)]
    pub fn corners(&self, base: usize) -> [usize; 8] {
        let (sy, sx) = (self.sy, self.sx);
        [base, base + 1, base + sy, base + sy + 1, base + sx, base + sx + 1, base + sx + sy, base + sx + sy + 1]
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

#[cfg(test)]
mod tests {
    use super::super::GridSpec;
    use glam::{UVec3, Vec3};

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
