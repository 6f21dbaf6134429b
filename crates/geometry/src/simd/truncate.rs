//! Truncation of non-negative coordinates to integer cell indices, capped at the last cell, with
//! packed SSE2 conversions on x86-64.

use glam::{IVec3, Vec3A};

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
