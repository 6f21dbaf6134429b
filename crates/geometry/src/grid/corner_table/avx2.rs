//! The corner table's lookups eight points at a time (AVX2): the same arithmetic as the scalar
//! path in the same order (B's rigid transform, the cell, the seven lerps; no fused
//! multiply–adds), so φ, the cell and the moved box agree bit for bit. Each point's two quads
//! are loaded whole and transposed into corner lanes (cheaper than gathering each corner).
//!
//! Two callers: the SDF method's per-vertex pass ([`pass`], B's vertices moved and boxed on the
//! way) and [`phi_batch`] (φ at given points).

use super::CornerTable;
use glam::{Affine3A, Vec3, Vec3A};
use std::arch::x86_64::*;

/// B's vertices in its frame as three coordinate arrays along a Morton curve (so that each
/// block of eight lies close together: its cells share cache lines and, away from A's surface,
/// the coarse minima answer it whole), padded to a multiple of 8 by repeating the last vertex
/// (which leaves the moved box unchanged).
#[derive(Debug, Clone, Default)]
pub(crate) struct Soa {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// The vertex index at each position.
    ids: Vec<u32>,
    /// Vertices before padding.
    n: usize,
}

impl Soa {
    pub(crate) fn new(points: &[Vec3A]) -> Soa {
        let n = points.len();
        let mut ids = crate::mesh::morton::morton_order(&points.iter().map(|p| Vec3::from(*p)).collect::<Vec<_>>());
        if let Some(&last) = ids.last() {
            ids.resize(n.next_multiple_of(8), last);
        }
        let coord = |d: usize| ids.iter().map(|&i| points[i as usize][d]).collect();
        Soa { x: coord(0), y: coord(1), z: coord(2), ids, n }
    }
}

/// Whether the AVX2 paths can run: the CPU has AVX2 and every corner index of the table fits
/// the gathers' 32-bit offsets.
pub(crate) fn usable(table: &CornerTable) -> bool {
    is_x86_feature_detected!("avx2") && table.floats().len() < i32::MAX as usize
}

/// The table's lookup constants in lanes.
#[derive(Clone, Copy)]
struct Lanes {
    origin: [__m256; 3],
    inv: __m256,
    max: [__m256; 3],
    last: [__m256i; 3],
    ny: __m256i,
    nz: __m256i,
    coarse_ny: __m256i,
    coarse_nz: __m256i,
}

/// Eight lookups: φ, which lanes lie in the grid, the cells and the fractions.
struct Eight {
    phi: __m256,
    inside: __m256,
    base: __m256i,
    f: [__m256; 3],
}

#[target_feature(enable = "avx2")]
fn lanes(table: &CornerTable) -> Lanes {
    let lk = table.lookup();
    let s = _mm256_set1_ps;
    let i = _mm256_set1_epi32;
    Lanes {
        origin: [s(lk.origin.x), s(lk.origin.y), s(lk.origin.z)],
        inv: s(lk.inv_spacing),
        max: [s(lk.max.x), s(lk.max.y), s(lk.max.z)],
        last: [i(lk.last.x), i(lk.last.y), i(lk.last.z)],
        ny: i(lk.ny),
        nz: i(lk.nz),
        coarse_ny: i(table.coarse().1),
        coarse_nz: i(table.coarse().2),
    }
}

/// Eight points as x, y, z lanes: each loaded whole (a Vec3A is four floats) and transposed,
/// cheaper than gathering each coordinate.
///
/// # Safety
/// `p` must point at eight readable `Vec3A`s.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load8(p: *const Vec3A) -> [__m256; 3] {
    // SAFETY: the caller guarantees eight points; each is 16 bytes, read unaligned.
    let r = |i: usize| unsafe { _mm_loadu_ps(p.add(i).cast()) };
    let pair = |lo: usize, hi: usize| _mm256_set_m128(r(hi), r(lo));
    let (r04, r15, r26, r37) = (pair(0, 4), pair(1, 5), pair(2, 6), pair(3, 7));
    let (t0, t1) = (_mm256_unpacklo_ps(r04, r15), _mm256_unpacklo_ps(r26, r37));
    let (t2, t3) = (_mm256_unpackhi_ps(r04, r15), _mm256_unpackhi_ps(r26, r37));
    [
        _mm256_shuffle_ps::<0b01_00_01_00>(t0, t1),
        _mm256_shuffle_ps::<0b11_10_11_10>(t0, t1),
        _mm256_shuffle_ps::<0b01_00_01_00>(t2, t3),
    ]
}

/// φ at eight world points `w` of which the lanes in `real` count (the others are not read).
/// With `coarse` (the table's block minima), lanes whose block has no φ below zero may come
/// back with φ = 0 instead: when no lane's block does, the corners are not read at all.
#[target_feature(enable = "avx2")]
#[inline]
fn lookup(v: &[f32], c: &Lanes, w: [__m256; 3], real: __m256, coarse: Option<&[f32]>) -> Eight {
    let zero = _mm256_setzero_ps();
    let g: [__m256; 3] = std::array::from_fn(|d| _mm256_mul_ps(_mm256_sub_ps(w[d], c.origin[d]), c.inv));
    let within =
        |d: usize| _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(g[d], zero), _mm256_cmp_ps::<_CMP_LE_OQ>(g[d], c.max[d]));
    let inside = _mm256_and_ps(_mm256_and_ps(within(0), within(1)), _mm256_and_ps(within(2), real));
    if _mm256_movemask_ps(inside) == 0 {
        return Eight { phi: zero, inside, base: _mm256_setzero_si256(), f: [zero; 3] };
    }
    // g ≥ 0 in the lanes that count, so truncation is floor; capped at the last cell.
    let cell: [__m256i; 3] = std::array::from_fn(|d| _mm256_min_epi32(_mm256_cvttps_epi32(g[d]), c.last[d]));
    if let Some(coarse) = coarse {
        let b: [__m256i; 3] = std::array::from_fn(|d| _mm256_srli_epi32::<{ super::BLOCK_SHIFT as i32 }>(cell[d]));
        let block = _mm256_add_epi32(
            _mm256_mullo_epi32(_mm256_add_epi32(_mm256_mullo_epi32(b[0], c.coarse_ny), b[1]), c.coarse_nz),
            b[2],
        );
        // SAFETY: a lane in the grid has cell ≤ last on each axis, so its block index is below
        // coarse.len() (blocks = last / BLOCK + 1 per axis); the other lanes are masked off.
        let least = unsafe { _mm256_mask_i32gather_ps::<4>(zero, coarse.as_ptr(), block, inside) };
        if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(least, zero)) == 0 {
            return Eight { phi: zero, inside, base: _mm256_setzero_si256(), f: [zero; 3] };
        }
    }
    let f: [__m256; 3] = std::array::from_fn(|d| _mm256_sub_ps(g[d], _mm256_cvtepi32_ps(cell[d])));
    let base = _mm256_add_epi32(
        _mm256_mullo_epi32(_mm256_add_epi32(_mm256_mullo_epi32(cell[0], c.ny), cell[1]), c.nz),
        cell[2],
    );
    let corners = corners(v, base, inside);
    let l = |a: __m256, b: __m256, t: __m256| _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), t));
    let z = [0, 1, 2, 3].map(|k| l(corners[k], corners[k + 4], f[2]));
    let phi = l(l(z[0], z[1], f[1]), l(z[2], z[3], f[1]), f[0]);
    Eight { phi, inside, base, f }
}

/// The 8 corners of each lane's cell, corner k of every lane in `[k]`: each lane's two quads
/// loaded whole and transposed (cheaper than 64 gathered elements). Lanes outside the grid read
/// cell 0.
#[target_feature(enable = "avx2")]
#[inline]
fn corners(v: &[f32], base: __m256i, inside: __m256) -> [__m256; 8] {
    let base = _mm256_and_si256(base, _mm256_castps_si256(inside));
    let mut b = [0u32; 8];
    // SAFETY: 8 lanes into an 8-element array.
    unsafe { _mm256_storeu_si256(b.as_mut_ptr().cast(), base) };
    // SAFETY: every lane's 4·base + 8 ≤ v.len(): a cell's two quads exist, and cell 0 exists.
    let quad = |lane: usize, q: usize| unsafe { _mm_loadu_ps(v.as_ptr().add(4 * b[lane] as usize + 4 * q)) };
    let mut out = [_mm256_setzero_ps(); 8];
    for q in 0..2 {
        // Rows: lane k's quad in the low half, lane k + 4's in the high half.
        let r: [__m256; 4] = std::array::from_fn(|k| _mm256_set_m128(quad(k + 4, q), quad(k, q)));
        let t0 = _mm256_unpacklo_ps(r[0], r[1]);
        let t1 = _mm256_unpacklo_ps(r[2], r[3]);
        let t2 = _mm256_unpackhi_ps(r[0], r[1]);
        let t3 = _mm256_unpackhi_ps(r[2], r[3]);
        out[4 * q] = _mm256_shuffle_ps::<0x44>(t0, t1);
        out[4 * q + 1] = _mm256_shuffle_ps::<0xEE>(t0, t1);
        out[4 * q + 2] = _mm256_shuffle_ps::<0x44>(t2, t3);
        out[4 * q + 3] = _mm256_shuffle_ps::<0xEE>(t2, t3);
    }
    out
}

/// Lanes below `n − start` (the real points of the block at `start`).
#[target_feature(enable = "avx2")]
#[inline]
fn real_lanes(n: usize, start: usize) -> __m256 {
    let count = _mm256_set1_epi32((n - start).min(8) as i32);
    _mm256_castsi256_ps(_mm256_cmpgt_epi32(count, _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7)))
}

/// Moves B's vertices by `m` and calls `hit(vertex, φ, cell, fractions, moved position)` for
/// each vertex inside A's grid with φ < 0, in `b`'s (Morton) order. Returns B's moved box
/// (min, max).
///
/// # Safety
/// The CPU must have AVX2 ([`usable`]).
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) unsafe fn pass(
    table: &CornerTable,
    m: &Affine3A,
    b: &Soa,
    mut hit: impl FnMut(u32, f32, usize, Vec3A, Vec3A),
) -> (Vec3A, Vec3A) {
    let (c, v, coarse) = (lanes(table), table.floats(), table.coarse().0);
    let set = _mm256_set1_ps;
    let (c0, c1, c2, t) = (m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis, m.translation);
    let (mut lo, mut hi) = ([set(f32::INFINITY); 3], [set(f32::NEG_INFINITY); 3]);
    let mut tmp = [[0f32; 8]; 7];
    let mut base_tmp = [0i32; 8];
    for start in (0..b.x.len()).step_by(8) {
        // SAFETY: start + 8 ≤ len, the arrays being padded to a multiple of 8.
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
        let e = lookup(v, &c, w, real_lanes(b.n, start), Some(coarse));
        let found =
            _mm256_movemask_ps(_mm256_and_ps(e.inside, _mm256_cmp_ps::<_CMP_LT_OQ>(e.phi, _mm256_setzero_ps())));
        if found == 0 {
            continue;
        }
        // SAFETY: each store writes 8 lanes into an 8-element array.
        unsafe {
            _mm256_storeu_ps(tmp[0].as_mut_ptr(), e.phi);
            for d in 0..3 {
                _mm256_storeu_ps(tmp[1 + d].as_mut_ptr(), e.f[d]);
                _mm256_storeu_ps(tmp[4 + d].as_mut_ptr(), w[d]);
            }
            _mm256_storeu_si256(base_tmp.as_mut_ptr().cast(), e.base);
        }
        let mut bits = found as u32;
        while bits != 0 {
            let k = bits.trailing_zeros() as usize;
            let f = Vec3A::new(tmp[1][k], tmp[2][k], tmp[3][k]);
            let p = Vec3A::new(tmp[4][k], tmp[5][k], tmp[6][k]);
            hit(b.ids[start + k], tmp[0][k], base_tmp[k] as usize, f, p);
            bits &= bits - 1;
        }
    }
    let lanes_of = |r: __m256| {
        let mut a = [0f32; 8];
        // SAFETY: 8 lanes into an 8-element array.
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), r) };
        a
    };
    let (mut l, mut h) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
    for d in 0..3 {
        l[d] = lanes_of(lo[d]).iter().copied().fold(f32::INFINITY, f32::min);
        h[d] = lanes_of(hi[d]).iter().copied().fold(f32::NEG_INFINITY, f32::max);
    }
    (l, h)
}

/// φ at every point of `points` into `out` (NaN outside the grid; `out.len() == points.len()`).
///
/// # Safety
/// The CPU must have AVX2 ([`usable`]).
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn phi_batch(table: &CornerTable, points: &[Vec3A], out: &mut [f32]) {
    let (c, v) = (lanes(table), table.floats());
    let nan = _mm256_set1_ps(f32::NAN);
    let all = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    let full = points.len() / 8 * 8;
    for start in (0..full).step_by(8) {
        // SAFETY: the block's eight points exist (start + 8 ≤ full).
        let w = unsafe { load8(points.as_ptr().add(start)) };
        let e = lookup(v, &c, w, all, None);
        // SAFETY: start + 8 ≤ out.len().
        unsafe { _mm256_storeu_ps(out.as_mut_ptr().add(start), _mm256_blendv_ps(nan, e.phi, e.inside)) };
    }
    for (p, o) in points[full..].iter().zip(&mut out[full..]) {
        *o = table.trilinear(*p).unwrap_or(f32::NAN);
    }
}
