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
    /// The least φ over each block of 2^`BLOCK_SHIFT` cells a side (its corners included; with
    /// `BLOCK_SHIFT` = 0, one cell: the least of its 8 corners), indexed like the blocks in C
    /// order: a point whose block's least φ is ≥ 0 has trilinear φ ≥ 0 (each lerp
    /// of non-negative values with a fraction in [0, 1] rounds to a non-negative value), so
    /// the per-vertex pass answers "not inside" from one float instead of eight.
    coarse: Vec<f32>,
    /// Blocks along y and z.
    coarse_ny: i32,
    coarse_nz: i32,
}

/// log2 of the cells per block edge in [`CornerTable`]'s coarse minima: 0, blocks of one cell
/// (one float per cell, a quarter of the quads' memory), the size that served the SDF method
/// best; larger blocks answer fewer lanes.
pub(crate) const BLOCK_SHIFT: u32 = 0;

impl CornerTable {
    /// Builds the table from φ in the grid's C order (`values.len()` must be the grid's).
    pub fn new(spec: &GridSpec, values: &[f32]) -> CornerTable {
        let (nx, ny, nz) = (spec.dims.x as usize, spec.dims.y as usize, spec.dims.z as usize);
        assert_eq!(values.len(), nx * ny * nz, "φ must have one value per sample");
        let (sy, sx) = (nz, ny * nz);
        let mut quads = crate::simd::pages::with_capacity(values.len());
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
        let lookup = spec.lookup();
        let (coarse, [_, coarse_ny, coarse_nz]) = coarse_minima(spec, &lookup, values);
        CornerTable { lookup, quads, coarse, coarse_ny, coarse_nz }
    }

    /// The coarse minima and the number of blocks along each axis.
    pub(crate) fn coarse(&self) -> (&[f32], i32, i32) {
        (&self.coarse, self.coarse_ny, self.coarse_nz)
    }

    /// The lookup (cell index and fractions) the table is indexed by.
    pub fn lookup(&self) -> &CellLookup {
        &self.lookup
    }

    /// The quads as floats: cell `base`'s corners are `[4·base, 4·base + 8)`.
    pub(crate) fn floats(&self) -> &[f32] {
        bytemuck::cast_slice(&self.quads)
    }

    /// Bytes a table over `spec` holds (16 per sample, and 4 per block of the coarse minima, at
    /// most one block per sample), for memory checks before building.
    pub fn bytes_for(spec: &GridSpec) -> u128 {
        spec.dims.x as u128 * spec.dims.y as u128 * spec.dims.z as u128 * 20
    }

    /// Bytes the table holds.
    pub fn bytes(&self) -> usize {
        self.quads.len() * std::mem::size_of::<Vec4>() + self.coarse.len() * 4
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

/// The least φ over each block of cells (see [`CornerTable::coarse`]) and the blocks along x,
/// y, z: with B = 2^`BLOCK_SHIFT`, block b spans cells [b·B, (b + 1)·B) up to the last cell, so
/// the samples [b·B, (b + 1)·B] up to the last sample.
fn coarse_minima(spec: &GridSpec, lookup: &CellLookup, values: &[f32]) -> (Vec<f32>, [i32; 3]) {
    let d = spec.dims.as_ivec3();
    let blocks = (lookup.last >> BLOCK_SHIFT as i32) + 1;
    let step = 1 << BLOCK_SHIFT;
    let mut out = Vec::with_capacity((blocks.x * blocks.y * blocks.z) as usize);
    let span = |b: i32, n: i32| (b * step).min(n - 1)..=((b + 1) * step).min(n - 1);
    for bi in 0..blocks.x {
        for bj in 0..blocks.y {
            for bk in 0..blocks.z {
                let mut m = f32::INFINITY;
                for i in span(bi, d.x) {
                    for j in span(bj, d.y) {
                        let row = ((i * d.y + j) * d.z) as usize;
                        let ks = span(bk, d.z);
                        let r = &values[row + *ks.start() as usize..=row + *ks.end() as usize];
                        // NaN samples (none in a baked grid) would read as not below zero.
                        m = r.iter().fold(m, |m, &v| m.min(v));
                    }
                }
                out.push(m);
            }
        }
    }
    (out, blocks.to_array())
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

    #[test]
    fn coarse_minima_are_the_least_corner_of_their_cells() {
        // Dimensions that leave partial blocks on every axis, and blocks of a single sample row.
        for dims in [UVec3::new(9, 6, 11), UVec3::new(2, 5, 3)] {
            let spec = GridSpec { origin: Vec3::ZERO, spacing: 0.5, dims };
            let values: Vec<f32> = (0..spec.len().unwrap()).map(|s| ((s * 7919) % 101) as f32 - 50.0).collect();
            let table = CornerTable::new(&spec, &values);
            let (coarse, ny, nz) = table.coarse();
            let last = spec.lookup().last;
            let mut want = vec![f32::INFINITY; coarse.len()];
            // Every cell's 8 corners, into its block (brute force over cells).
            for i in 0..=last.x {
                for j in 0..=last.y {
                    for k in 0..=last.z {
                        let b = (((i >> BLOCK_SHIFT) * ny + (j >> BLOCK_SHIFT)) * nz + (k >> BLOCK_SHIFT)) as usize;
                        for c in 0..8 {
                            let (di, dj, dk) = (c >> 2 & 1, c >> 1 & 1, c & 1);
                            let at = |v: i32, d: i32, n: u32| (v + d).min(n as i32 - 1) as u32;
                            let s = spec.index(at(i, di, dims.x), at(j, dj, dims.y), at(k, dk, dims.z));
                            want[b] = want[b].min(values[s]);
                        }
                    }
                }
            }
            assert_eq!(coarse, &want[..], "{dims}");
        }
    }
}
