//! φ laid out for per-point interpolation: every sample stores its own value with those of its
//! +y, +x and +x+y neighbours, so the 8 corners of a cell are 32 contiguous bytes (two 16-byte
//! quads, one cache line three times in four) instead of four separate rows of the grid.
//!
//! Random lookups are bound by cache misses, one per distinct line touched: the plain C-order
//! grid touches four lines a cell, this table one or two. The price is memory: 16 bytes per
//! sample, four times φ's (36 MB at N = 128 over armadillo). Values are bit-identical to
//! [`CellLookup::lerp`] on the plain grid, in the same order of operations.

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;

use crate::grid::{CellLookup, GridSpec};
use glam::{Vec3A, Vec4};

/// φ of a grid as quads (`φ[i,j,k]`, `φ[i,j+1,k]`, `φ[i+1,j,k]`, `φ[i+1,j+1,k]`) indexed like the grid.
#[derive(Debug, Clone)]
pub struct CornerTable {
    lookup: CellLookup,
    quads: Vec<Vec4>,
}

impl CornerTable {
    /// Builds the table from φ in the grid's C order (`values.len()` must be the grid's).
    pub fn new(spec: &GridSpec, values: &[f32]) -> CornerTable {
        let (nx, ny, nz) = (spec.dims.x as usize, spec.dims.y as usize, spec.dims.z as usize);
        assert_eq!(values.len(), nx * ny * nz, "φ must have one value per sample");
        let (sy, sx) = (nz, ny * nz);
        let mut quads = Vec::with_capacity(values.len());
        for i in 0..nx {
            // On the last row and column the missing neighbours repeat the sample: no cell
            // reads them (the last cell starts at dims − 2).
            let di = if i + 1 < nx { sx } else { 0 };
            for j in 0..ny {
                let dj = if j + 1 < ny { sy } else { 0 };
                let row = i * sx + j * sy;
                quads.extend(
                    (row..row + nz).map(|s| Vec4::new(values[s], values[s + dj], values[s + di], values[s + di + dj])),
                );
            }
        }
        CornerTable { lookup: spec.lookup(), quads }
    }

    /// The lookup (cell index and fractions) the table is indexed by.
    pub fn lookup(&self) -> &CellLookup {
        &self.lookup
    }

    /// The quads as floats: cell `base`'s corners are `[4·base, 4·base + 8)`.
    pub(crate) fn floats(&self) -> &[f32] {
        bytemuck::cast_slice(&self.quads)
    }

    /// Bytes a table over `spec` holds (16 per sample), for memory checks before building.
    pub fn bytes_for(spec: &GridSpec) -> u128 {
        spec.dims.x as u128 * spec.dims.y as u128 * spec.dims.z as u128 * 16
    }

    /// Bytes the table holds.
    pub fn bytes(&self) -> usize {
        self.quads.len() * std::mem::size_of::<Vec4>()
    }

    /// Trilinear φ in the cell at `base` (a [`CellLookup::cell`] index) with fractions `f`:
    /// the same seven lerps as [`CellLookup::lerp`], z first, four at a time.
    #[inline(always)]
    pub fn lerp(&self, base: usize, f: Vec3A) -> f32 {
        // One bounds check for both quads; `base + 1` exists for every cell index.
        let q = &self.quads[base..base + 2];
        let z = q[0] + (q[1] - q[0]) * f.z;
        let y0 = z.x + (z.y - z.x) * f.y;
        let y1 = z.z + (z.w - z.z) * f.y;
        y0 + (y1 - y0) * f.x
    }

    /// Trilinear φ at `p` (None outside the grid).
    #[inline(always)]
    pub fn trilinear(&self, p: Vec3A) -> Option<f32> {
        let (base, f) = self.lookup.cell(p)?;
        Some(self.lerp(base, f))
    }

    /// Trilinear φ at every point of `points` into `out` (NaN outside the grid): eight points a
    /// step where the CPU has AVX2 (the same bits), else one at a time with the cache lines of
    /// the points `AHEAD` places on requested early, so random points overlap their misses.
    pub fn trilinear_batch(&self, points: &[Vec3A], out: &mut [f32]) {
        assert_eq!(points.len(), out.len(), "one output per point");
        #[cfg(target_arch = "x86_64")]
        if avx2::usable(self) {
            // SAFETY: `usable` found AVX2 on this CPU; the lengths are equal (asserted).
            unsafe { avx2::phi_batch(self, points, out) };
            return;
        }
        self.trilinear_batch_portable(points, out);
    }

    /// [`CornerTable::trilinear_batch`] without SIMD (the reference it is tested against).
    pub fn trilinear_batch_portable(&self, points: &[Vec3A], out: &mut [f32]) {
        assert_eq!(points.len(), out.len(), "one output per point");
        const AHEAD: usize = 16;
        for (i, (p, o)) in points.iter().zip(out.iter_mut()).enumerate() {
            if let Some(q) = points.get(i + AHEAD)
                && let Some((b, _)) = self.lookup.cell(*q)
            {
                prefetch(&self.quads[b]);
            }
            *o = self.trilinear(*p).unwrap_or(f32::NAN);
        }
    }
}

/// A hint that `v`'s cache line will be read soon (no effect on other architectures).
#[inline(always)]
fn prefetch<T>(v: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing and cannot fault; SSE is part of the x86-64 baseline.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>((v as *const T).cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{UVec3, Vec3};

    #[test]
    fn equals_the_plain_grid_bit_for_bit() {
        let spec = GridSpec { origin: Vec3::new(-1.0, 0.5, 2.0), spacing: 0.25, dims: UVec3::new(5, 4, 7) };
        let values: Vec<f32> = (0..spec.len().unwrap()).map(|s| ((s * 7919) % 101) as f32 * 0.1 - 5.0).collect();
        let table = CornerTable::new(&spec, &values);
        let lk = spec.lookup();
        let b = spec.bounds();
        let mut tested = 0;
        for a in 0..=20 {
            for c in 0..=20 {
                // Include the far faces and corners (the last cell) and points just outside.
                let t = Vec3::new(a as f32 / 20.0, c as f32 / 20.0, ((a * 3 + c) % 21) as f32 / 20.0);
                let p = Vec3A::from(b.min - 0.01 + (b.size() + 0.02) * t);
                let plain = lk.trilinear(&values, p);
                assert_eq!(table.trilinear(p).map(f32::to_bits), plain.map(f32::to_bits), "{p}");
                tested += plain.is_some() as usize;
            }
        }
        assert!(tested > 300);
        // Batches (SIMD where the CPU has it, and the portable one), a length that is not a
        // multiple of 8, points inside and outside.
        let pts: Vec<Vec3A> =
            (0..53).map(|s| Vec3A::from(b.min - 0.1 + (b.size() + 0.2) * (s as f32 / 52.0))).collect();
        let (mut out, mut portable) = (vec![0.0; pts.len()], vec![0.0; pts.len()]);
        table.trilinear_batch(&pts, &mut out);
        table.trilinear_batch_portable(&pts, &mut portable);
        let mut inside = 0;
        for ((p, o), q) in pts.iter().zip(&out).zip(&portable) {
            let want = lk.trilinear(&values, *p).unwrap_or(f32::NAN);
            assert_eq!(o.to_bits(), want.to_bits(), "{p}");
            assert_eq!(q.to_bits(), want.to_bits(), "{p}");
            inside += want.is_finite() as usize;
        }
        assert!(inside > 30 && inside < 53);
    }
}
