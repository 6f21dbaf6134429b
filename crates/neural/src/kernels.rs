//! The element-wise passes around the matrix products, fused so each buffer is read once, and a
//! SIMD-friendly sin/cos (Cody–Waite reduction by π/2, Cephes' minimax polynomials: about
//! 1 ulp on the range SIREN's pre-activations take). Each pass is compiled three times (AVX-512,
//! AVX2 + FMA, baseline) and picked at run time, so the compiler vectorises it at the machine's
//! width.

/// Defines `pub fn $name` that runs `$body` compiled for the best instruction set present.
macro_rules! dispatch {
    ($(#[$doc:meta])* fn $name:ident($($arg:ident : $ty:ty),*) $body:block) => {
        $(#[$doc])*
        pub fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
                fn v4($($arg: $ty),*) { body($($arg),*) }
                #[target_feature(enable = "avx2,fma")]
                fn v3($($arg: $ty),*) { body($($arg),*) }
                if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl") {
                    // SAFETY: the features v4 is compiled for were detected just now.
                    return unsafe { v4($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                    // SAFETY: as above, for v3's features.
                    return unsafe { v3($($arg),*) };
                }
            }
            body($($arg),*)
        }
    };
}

/// 2/π, the reduction's quadrant scale (`shaders/siren.wgsl` is generated with these constants).
pub const FRAC_2_PI: f32 = std::f32::consts::FRAC_2_PI;
/// π/2 in three parts, the first two with trailing zero bits, so j·part is exact for |j| < 2^15.
pub const PIO2: [f32; 3] = [1.570_312_5, 4.837_513e-4, 7.549_79e-8];
/// Cephes' sine polynomial on [−π/4, π/4]: sin r ≈ r + r³ (S0 + r² (S1 + r² S2)).
pub const SIN_POLY: [f32; 3] = [-1.666_665_5e-1, 8.332_161e-3, -1.951_529_6e-4];
/// Cephes' cosine polynomial: cos r ≈ 1 − r²/2 + r⁴ (C0 + r² (C1 + r² C2)).
pub const COS_POLY: [f32; 3] = [4.166_664_6e-2, -1.388_731_6e-3, 2.443_315_7e-5];
/// 1.5·2^23: adding it rounds to an integer (to nearest, ties to even) for |v| < 2^22.
const ROUND: f32 = 12_582_912.0;

/// (sin x, cos x), branch-free so that loops over it vectorise.
#[inline(always)]
pub fn sincos(x: f32) -> (f32, f32) {
    let y = x * FRAC_2_PI + ROUND;
    let q = y.to_bits(); // low bits: the quadrant j mod 4
    let j = y - ROUND;
    let r = ((x - j * PIO2[0]) - j * PIO2[1]) - j * PIO2[2];
    let r2 = r * r;
    let s = r + r * r2 * (SIN_POLY[0] + r2 * (SIN_POLY[1] + r2 * SIN_POLY[2]));
    let c = 1.0 - 0.5 * r2 + r2 * r2 * (COS_POLY[0] + r2 * (COS_POLY[1] + r2 * COS_POLY[2]));
    let swap = q & 1 != 0;
    let (sv, cv) = if swap { (c, s) } else { (s, c) };
    let sin = if q & 2 != 0 { -sv } else { sv };
    let cos = if q.wrapping_add(1) & 2 != 0 { -cv } else { cv };
    (sin, cos)
}

dispatch! {
    /// One sine layer's activation, in place: `h ← sin(ω0 (h + b))` row by row (h holds the
    /// product x·Wᵀ on entry), and `s ← ω0 cos(ω0 (h + b))`, the derivative.
    fn sine_activation(h: &mut [f32], s: &mut [f32], bias: &[f32], omega0: f32) {
        let n = bias.len();
        for (hr, sr) in h.chunks_exact_mut(n).zip(s.chunks_exact_mut(n)) {
            for ((hv, sv), b) in hr.iter_mut().zip(sr.iter_mut()).zip(bias) {
                let (sn, cs) = sincos(omega0 * (*hv + b));
                *hv = sn;
                *sv = omega0 * cs;
            }
        }
    }
}

dispatch! {
    /// `a = g ⊙ s`, element by element.
    fn hadamard(a: &mut [f32], g: &[f32], s: &[f32]) {
        for ((a, g), s) in a.iter_mut().zip(g).zip(s) {
            *a = g * s;
        }
    }
}

dispatch! {
    /// The adjoint of `a = g ⊙ s` with s = ω0 cos(ω0 z), given ā in `abar`: `g ← ā ⊙ s` (ḡ) and
    /// `a ← −ω0² (ā ⊙ g) ⊙ h` (the part of z̄ that comes through s, with sin″ = −sin), in place.
    fn gradient_adjoint(g: &mut [f32], a: &mut [f32], abar: &[f32], s: &[f32], h: &[f32], omega0: f32) {
        for ((((g, a), ab), s), h) in g.iter_mut().zip(a.iter_mut()).zip(abar).zip(s).zip(h) {
            let gold = *g;
            *g = ab * s;
            // ω0 applied twice rather than ω0² once keeps the product's rounding to one place.
            *a = -(omega0 * (omega0 * (ab * gold))) * h;
        }
    }
}

dispatch! {
    /// z̄ = h̄ ⊙ s + z̄ₐ in `zbar` (which holds z̄ₐ on entry), and the bias gradient
    /// `bbar[j] += Σ_r z̄[r, j]`.
    fn forward_adjoint(zbar: &mut [f32], hbar: &[f32], s: &[f32], bbar: &mut [f32]) {
        let n = bbar.len();
        for ((zr, hr), sr) in zbar.chunks_exact_mut(n).zip(hbar.chunks_exact(n)).zip(s.chunks_exact(n)) {
            for (((z, hb), s), bb) in zr.iter_mut().zip(hr).zip(sr).zip(bbar.iter_mut()) {
                *z += hb * s;
                *bb += *z;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sincos_matches_f64_over_the_range_siren_uses() {
        let mut worst = 0.0f64;
        for i in 0..200_001 {
            let x = -300.0 + i as f32 * 0.003;
            let (s, c) = sincos(x);
            let (se, ce) = (x as f64).sin_cos();
            worst = worst.max((s as f64 - se).abs()).max((c as f64 - ce).abs());
        }
        assert!(worst < 4e-7, "{worst}");
    }

    #[test]
    fn the_dispatched_pass_equals_the_scalar_formula() {
        let n = 37;
        let mut h: Vec<f32> = (0..n * 3).map(|i| (i as f32 * 0.173).sin()).collect();
        let z = h.clone();
        let bias: Vec<f32> = (0..n).map(|j| j as f32 * 0.01).collect();
        let mut s = vec![0.0; h.len()];
        sine_activation(&mut h, &mut s, &bias, 30.0);
        for (i, &zv) in z.iter().enumerate() {
            let (se, ce) = sincos(30.0 * (zv + bias[i % n]));
            assert!((h[i] - se).abs() < 1e-6 && (s[i] - 30.0 * ce).abs() < 3e-5);
        }
    }
}
