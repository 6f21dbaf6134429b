//! The SDF method's per-vertex pass eight vertices at a time (AVX2): the same arithmetic as the
//! scalar pass in the same order (the rigid transform, the cell, the seven lerps; no fused
//! multiply–adds), so φ, the cell and the box agree bit for bit. The corners come by gathers
//! from the corner table.

use super::sdf::Hit;
use crate::corner_table::CornerTable;
use glam::{Affine3A, Vec3A};
use std::arch::x86_64::*;

/// B's vertices in its frame as three coordinate arrays, padded to a multiple of 8 by repeating
/// the last vertex (which leaves the moved box unchanged).
#[derive(Debug, Clone, Default)]
pub(super) struct Soa {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// Vertices before padding.
    n: usize,
}

impl Soa {
    pub(super) fn new(points: &[Vec3A]) -> Soa {
        let n = points.len();
        let padded = n.next_multiple_of(8);
        let at = |i: usize| points[i.min(n.saturating_sub(1))];
        let (mut x, mut y, mut z) =
            (Vec::with_capacity(padded), Vec::with_capacity(padded), Vec::with_capacity(padded));
        for i in 0..if n == 0 { 0 } else { padded } {
            let p = at(i);
            x.push(p.x);
            y.push(p.y);
            z.push(p.z);
        }
        Soa { x, y, z, n }
    }
}

/// Whether the AVX2 pass can run: the CPU has AVX2 and every corner index of the table fits
/// the gathers' 32-bit offsets.
pub(super) fn usable(table: &CornerTable) -> bool {
    is_x86_feature_detected!("avx2") && table.floats().len() < i32::MAX as usize
}

/// Moves B's vertices by `m` and writes each vertex inside A's grid with φ < 0 to `hits` from
/// the start, in vertex order (`hits` holds at least one entry per vertex). Returns B's moved
/// box (min, max) and the number of hits.
///
/// # Safety
/// The CPU must have AVX2 ([`usable`]).
#[target_feature(enable = "avx2")]
pub(super) unsafe fn pass(table: &CornerTable, m: &Affine3A, b: &Soa, hits: &mut [Hit]) -> (Vec3A, Vec3A, usize) {
    let mut count = 0;
    let lk = table.lookup();
    let v = table.floats();
    let set = _mm256_set1_ps;
    let (c0, c1, c2, t) = (m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis, m.translation);
    let (ox, oy, oz, inv) = (set(lk.origin.x), set(lk.origin.y), set(lk.origin.z), set(lk.inv_spacing));
    let (mx, my, mz) = (set(lk.max.x), set(lk.max.y), set(lk.max.z));
    let (lx, ly, lz) = (_mm256_set1_epi32(lk.last.x), _mm256_set1_epi32(lk.last.y), _mm256_set1_epi32(lk.last.z));
    let (ny, nz) = (_mm256_set1_epi32(lk.ny), _mm256_set1_epi32(lk.nz));
    let zero = _mm256_setzero_ps();
    let (mut lo, mut hi) = ([set(f32::INFINITY); 3], [set(f32::NEG_INFINITY); 3]);
    let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let mut tmp = [[0f32; 8]; 4];
    let mut base_tmp = [0i32; 8];
    for start in (0..b.x.len()).step_by(8) {
        // SAFETY (the loads): start + 8 ≤ len, the arrays being padded to a multiple of 8.
        let (px, py, pz) = unsafe {
            (
                _mm256_loadu_ps(b.x.as_ptr().add(start)),
                _mm256_loadu_ps(b.y.as_ptr().add(start)),
                _mm256_loadu_ps(b.z.as_ptr().add(start)),
            )
        };
        // glam's order: ((x_axis·px + y_axis·py) + z_axis·pz) + translation.
        let row = |a: f32, b: f32, c: f32, d: f32| {
            let r = _mm256_add_ps(_mm256_mul_ps(set(a), px), _mm256_mul_ps(set(b), py));
            _mm256_add_ps(_mm256_add_ps(r, _mm256_mul_ps(set(c), pz)), set(d))
        };
        let w = [row(c0.x, c1.x, c2.x, t.x), row(c0.y, c1.y, c2.y, t.y), row(c0.z, c1.z, c2.z, t.z)];
        for d in 0..3 {
            lo[d] = _mm256_min_ps(lo[d], w[d]);
            hi[d] = _mm256_max_ps(hi[d], w[d]);
        }
        let gx = _mm256_mul_ps(_mm256_sub_ps(w[0], ox), inv);
        let gy = _mm256_mul_ps(_mm256_sub_ps(w[1], oy), inv);
        let gz = _mm256_mul_ps(_mm256_sub_ps(w[2], oz), inv);
        let within = |g: __m256, max: __m256| {
            _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(g, zero), _mm256_cmp_ps::<_CMP_LE_OQ>(g, max))
        };
        let real = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32((b.n - start).min(8) as i32), lanes));
        let inside = _mm256_and_ps(_mm256_and_ps(within(gx, mx), within(gy, my)), _mm256_and_ps(within(gz, mz), real));
        if _mm256_movemask_ps(inside) == 0 {
            continue;
        }
        // g ≥ 0 in the lanes that count, so truncation is floor; capped at the last cell.
        let cx = _mm256_min_epi32(_mm256_cvttps_epi32(gx), lx);
        let cy = _mm256_min_epi32(_mm256_cvttps_epi32(gy), ly);
        let cz = _mm256_min_epi32(_mm256_cvttps_epi32(gz), lz);
        let fx = _mm256_sub_ps(gx, _mm256_cvtepi32_ps(cx));
        let fy = _mm256_sub_ps(gy, _mm256_cvtepi32_ps(cy));
        let fz = _mm256_sub_ps(gz, _mm256_cvtepi32_ps(cz));
        let base = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_add_epi32(_mm256_mullo_epi32(cx, ny), cy), nz), cz);
        let off = _mm256_slli_epi32::<2>(base);
        // SAFETY: lanes outside the grid are masked off; inside, 4·base + 7 < v.len() (the
        // cell's two quads exist) and fits i32 (`usable`).
        let g = |k: i32| unsafe {
            _mm256_mask_i32gather_ps::<4>(zero, v.as_ptr(), _mm256_add_epi32(off, _mm256_set1_epi32(k)), inside)
        };
        let l = |a: __m256, b: __m256, t: __m256| _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), t));
        let (z0, z1, z2, z3) = (l(g(0), g(4), fz), l(g(1), g(5), fz), l(g(2), g(6), fz), l(g(3), g(7), fz));
        let phi = l(l(z0, z1, fy), l(z2, z3, fy), fx);
        let hit = _mm256_movemask_ps(_mm256_and_ps(inside, _mm256_cmp_ps::<_CMP_LT_OQ>(phi, zero)));
        if hit == 0 {
            continue;
        }
        // SAFETY: each store writes 8 lanes into an 8-element array.
        unsafe {
            _mm256_storeu_ps(tmp[0].as_mut_ptr(), phi);
            _mm256_storeu_ps(tmp[1].as_mut_ptr(), fx);
            _mm256_storeu_ps(tmp[2].as_mut_ptr(), fy);
            _mm256_storeu_ps(tmp[3].as_mut_ptr(), fz);
            _mm256_storeu_si256(base_tmp.as_mut_ptr().cast(), base);
        }
        let mut bits = hit as u32;
        while bits != 0 {
            let k = bits.trailing_zeros() as usize;
            let f = Vec3A::new(tmp[1][k], tmp[2][k], tmp[3][k]);
            hits[count] = Hit { vertex: (start + k) as u32, phi: tmp[0][k], base: base_tmp[k] as usize, f };
            count += 1;
            bits &= bits - 1;
        }
    }
    let lane_min = |r: __m256| {
        let mut a = [0f32; 8];
        // SAFETY: 8 lanes into an 8-element array.
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), r) };
        a
    };
    let (mut l, mut h) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
    for d in 0..3 {
        let (a, b) = (lane_min(lo[d]), lane_min(hi[d]));
        l[d] = a.iter().copied().fold(f32::INFINITY, f32::min);
        h[d] = b.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    }
    (l, h, count)
}
