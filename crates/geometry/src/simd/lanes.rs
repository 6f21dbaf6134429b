//! The lane types the packet searches and the wide trees are written in: [`Arith`], the
//! arithmetic every lane type has (glam's `Vec4` on any CPU, AVX2 and AVX-512F registers), and
//! [`Simd`], the comparisons, masks and blends of the x86-64 lane types. Each method is one
//! instruction, inlined into a function compiled with the type's target feature.
//!
//! Soundness: an [`Avx512`] or [`Avx2`] value can only be made by [`Simd::splat`] or
//! [`Simd::load`], which are `unsafe` and require the CPU to have the type's feature. Every
//! other method takes such a value (or a mask made from one), so holding it proves the feature:
//! those methods are safe, each intrinsic call in them justified by that one invariant.

/// Sixteen f32 lanes, aligned for one AVX-512 load (AVX2 reads the first eight).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct Lanes16(pub [f32; 16]);

/// Lane-wise f32 arithmetic, the same IEEE operation in every lane.
pub(crate) trait Arith: Copy {
    fn add(a: Self, b: Self) -> Self;
    fn sub(a: Self, b: Self) -> Self;
    fn mul(a: Self, b: Self) -> Self;
    /// The larger of a and b (b where either is NaN, as x86's `maxps`).
    fn max(a: Self, b: Self) -> Self;
    fn abs(a: Self) -> Self;
    /// `x` in every lane, of the same type as `self` (`self` only proves the type is usable).
    fn splat_like(self, x: f32) -> Self;
}

impl Arith for glam::Vec4 {
    #[inline(always)]
    fn add(a: Self, b: Self) -> Self {
        a + b
    }
    #[inline(always)]
    fn sub(a: Self, b: Self) -> Self {
        a - b
    }
    #[inline(always)]
    fn mul(a: Self, b: Self) -> Self {
        a * b
    }
    #[inline(always)]
    fn max(a: Self, b: Self) -> Self {
        a.max(b)
    }
    #[inline(always)]
    fn abs(a: Self) -> Self {
        a.abs()
    }
    #[inline(always)]
    fn splat_like(self, x: f32) -> Self {
        glam::Vec4::splat(x)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{Avx2, Avx512, Simd};

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Arith, Lanes16};
    use std::arch::x86_64::*;

    /// Comparisons, masks and blends over the lanes; `M` is a mask with one element per lane.
    pub(crate) trait Simd: Arith {
        type M: Copy;
        /// Lanes per register.
        const N: usize;
        /// `x` in every lane.
        ///
        /// # Safety
        /// The CPU must have this type's target feature.
        unsafe fn splat(x: f32) -> Self;
        /// The first [`Simd::N`] lanes of `l`.
        ///
        /// # Safety
        /// The CPU must have this type's target feature.
        unsafe fn load(l: &Lanes16) -> Self;
        /// [`Simd::load`] with the feature proven by `self`.
        fn load_like(self, l: &Lanes16) -> Self;
        /// Writes the lanes into the first [`Simd::N`] of `l`.
        fn store(self, l: &mut Lanes16);
        fn div(a: Self, b: Self) -> Self;
        fn sqrt(a: Self) -> Self;
        /// a ≤ b (false where either is NaN).
        fn le(a: Self, b: Self) -> Self::M;
        /// a ≥ b (false where either is NaN).
        fn ge(a: Self, b: Self) -> Self::M;
        /// Not a < b (true where either is NaN).
        fn not_lt(a: Self, b: Self) -> Self::M;
        fn and(a: Self::M, b: Self::M) -> Self::M;
        fn or(a: Self::M, b: Self::M) -> Self::M;
        /// (not a) and b.
        fn and_not(a: Self::M, b: Self::M) -> Self::M;
        /// One bit per lane.
        fn bits(m: Self::M) -> u32;
        /// b where m, a elsewhere.
        fn blend(m: Self::M, a: Self, b: Self) -> Self;
        /// The smallest lane where m (m not empty).
        fn min_where(m: Self::M, a: Self) -> f32;
    }

    /// One intrinsic call in a safe method of a lane type.
    macro_rules! lane_op {
        ($e:expr) => {
            // SAFETY: a value of this lane type exists, so the CPU has its target feature (see
            // the module's comment).
            unsafe { $e }
        };
    }

    /// The arithmetic methods, one intrinsic each.
    macro_rules! arith {
        ($t:ident, $add:ident, $sub:ident, $mul:ident, $max:ident, $set1:ident) => {
            #[inline(always)]
            fn add(a: Self, b: Self) -> Self {
                $t(lane_op!($add(a.0, b.0)))
            }
            #[inline(always)]
            fn sub(a: Self, b: Self) -> Self {
                $t(lane_op!($sub(a.0, b.0)))
            }
            #[inline(always)]
            fn mul(a: Self, b: Self) -> Self {
                $t(lane_op!($mul(a.0, b.0)))
            }
            #[inline(always)]
            fn max(a: Self, b: Self) -> Self {
                $t(lane_op!($max(a.0, b.0)))
            }
            #[inline(always)]
            fn splat_like(self, x: f32) -> Self {
                $t(lane_op!($set1(x)))
            }
        };
    }

    /// Sixteen lanes of AVX-512F, bit masks.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx512(__m512);

    impl Arith for Avx512 {
        arith!(Avx512, _mm512_add_ps, _mm512_sub_ps, _mm512_mul_ps, _mm512_max_ps, _mm512_set1_ps);
        #[inline(always)]
        fn abs(a: Self) -> Self {
            Avx512(lane_op!(_mm512_abs_ps(a.0)))
        }
    }

    impl Simd for Avx512 {
        type M = __mmask16;
        const N: usize = 16;
        #[inline(always)]
        unsafe fn splat(x: f32) -> Self {
            // SAFETY: the caller guarantees AVX-512F.
            Avx512(unsafe { _mm512_set1_ps(x) })
        }
        #[inline(always)]
        unsafe fn load(l: &Lanes16) -> Self {
            // SAFETY: AVX-512F as the caller guarantees; `Lanes16` is 64-byte aligned and holds
            // sixteen floats.
            Avx512(unsafe { _mm512_load_ps(l.0.as_ptr()) })
        }
        #[inline(always)]
        fn load_like(self, l: &Lanes16) -> Self {
            // SAFETY: `self` proves AVX-512F; `Lanes16` is 64-byte aligned and holds sixteen floats.
            Avx512(unsafe { _mm512_load_ps(l.0.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, l: &mut Lanes16) {
            // SAFETY: as for `load_like`.
            unsafe { _mm512_store_ps(l.0.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn div(a: Self, b: Self) -> Self {
            Avx512(lane_op!(_mm512_div_ps(a.0, b.0)))
        }
        #[inline(always)]
        fn sqrt(a: Self) -> Self {
            Avx512(lane_op!(_mm512_sqrt_ps(a.0)))
        }
        #[inline(always)]
        fn le(a: Self, b: Self) -> __mmask16 {
            lane_op!(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(a.0, b.0))
        }
        #[inline(always)]
        fn ge(a: Self, b: Self) -> __mmask16 {
            lane_op!(_mm512_cmp_ps_mask::<_CMP_GE_OQ>(a.0, b.0))
        }
        #[inline(always)]
        fn not_lt(a: Self, b: Self) -> __mmask16 {
            lane_op!(_mm512_cmp_ps_mask::<_CMP_NLT_UQ>(a.0, b.0))
        }
        #[inline(always)]
        fn and(a: __mmask16, b: __mmask16) -> __mmask16 {
            a & b
        }
        #[inline(always)]
        fn or(a: __mmask16, b: __mmask16) -> __mmask16 {
            a | b
        }
        #[inline(always)]
        fn and_not(a: __mmask16, b: __mmask16) -> __mmask16 {
            !a & b
        }
        #[inline(always)]
        fn bits(m: __mmask16) -> u32 {
            m as u32
        }
        #[inline(always)]
        fn blend(m: __mmask16, a: Self, b: Self) -> Self {
            Avx512(lane_op!(_mm512_mask_blend_ps(m, a.0, b.0)))
        }
        #[inline(always)]
        fn min_where(m: __mmask16, a: Self) -> f32 {
            lane_op!(_mm512_mask_reduce_min_ps(m, a.0))
        }
    }

    /// Eight lanes of AVX2, vector masks.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(__m256);

    impl Arith for Avx2 {
        arith!(Avx2, _mm256_add_ps, _mm256_sub_ps, _mm256_mul_ps, _mm256_max_ps, _mm256_set1_ps);
        #[inline(always)]
        fn abs(a: Self) -> Self {
            Avx2(lane_op!(_mm256_andnot_ps(_mm256_set1_ps(-0.0), a.0)))
        }
    }

    impl Simd for Avx2 {
        type M = __m256;
        const N: usize = 8;
        #[inline(always)]
        unsafe fn splat(x: f32) -> Self {
            // SAFETY: the caller guarantees AVX2.
            Avx2(unsafe { _mm256_set1_ps(x) })
        }
        #[inline(always)]
        unsafe fn load(l: &Lanes16) -> Self {
            // SAFETY: AVX2 as the caller guarantees; `Lanes16` is 64-byte aligned and holds
            // sixteen floats (eight are read).
            Avx2(unsafe { _mm256_load_ps(l.0.as_ptr()) })
        }
        #[inline(always)]
        fn load_like(self, l: &Lanes16) -> Self {
            // SAFETY: `self` proves AVX2; alignment and length as for `load`.
            Avx2(unsafe { _mm256_load_ps(l.0.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, l: &mut Lanes16) {
            // SAFETY: as for `load_like`.
            unsafe { _mm256_store_ps(l.0.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn div(a: Self, b: Self) -> Self {
            Avx2(lane_op!(_mm256_div_ps(a.0, b.0)))
        }
        #[inline(always)]
        fn sqrt(a: Self) -> Self {
            Avx2(lane_op!(_mm256_sqrt_ps(a.0)))
        }
        #[inline(always)]
        fn le(a: Self, b: Self) -> __m256 {
            lane_op!(_mm256_cmp_ps::<_CMP_LE_OQ>(a.0, b.0))
        }
        #[inline(always)]
        fn ge(a: Self, b: Self) -> __m256 {
            lane_op!(_mm256_cmp_ps::<_CMP_GE_OQ>(a.0, b.0))
        }
        #[inline(always)]
        fn not_lt(a: Self, b: Self) -> __m256 {
            lane_op!(_mm256_cmp_ps::<_CMP_NLT_UQ>(a.0, b.0))
        }
        #[inline(always)]
        fn and(a: __m256, b: __m256) -> __m256 {
            lane_op!(_mm256_and_ps(a, b))
        }
        #[inline(always)]
        fn or(a: __m256, b: __m256) -> __m256 {
            lane_op!(_mm256_or_ps(a, b))
        }
        #[inline(always)]
        fn and_not(a: __m256, b: __m256) -> __m256 {
            lane_op!(_mm256_andnot_ps(a, b))
        }
        #[inline(always)]
        fn bits(m: __m256) -> u32 {
            lane_op!(_mm256_movemask_ps(m)) as u32
        }
        #[inline(always)]
        fn blend(m: __m256, a: Self, b: Self) -> Self {
            Avx2(lane_op!(_mm256_blendv_ps(a.0, b.0, m)))
        }
        #[inline(always)]
        fn min_where(m: __m256, a: Self) -> f32 {
            lane_op!({
                let v = _mm256_blendv_ps(_mm256_set1_ps(f32::INFINITY), a.0, m);
                let h = _mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
                let h = _mm_min_ps(h, _mm_movehl_ps(h, h));
                _mm_cvtss_f32(_mm_min_ss(h, _mm_shuffle_ps::<1>(h, h)))
            })
        }
    }
}
