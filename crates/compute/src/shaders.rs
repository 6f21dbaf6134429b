//! The WGSL sources, compiled into the crate from the top-level `shaders/` folder. The bake shader
//! mirrors CPU code whose constants (the pruning's rounding slack, the parity rays, the winding
//! number's error bounds, the traversal stack) are not copied into it: [`bake`] prepends a
//! header that declares them from the Rust definitions, written as exact hexadecimal literals,
//! so the two cannot drift apart.

use geometry::query::slack::Slack;
use geometry::sign::parity::RAY_DIRECTIONS;
use geometry::sign::winding::{GPU_ATAN_ERROR, SOLID_ANGLE_ROUNDING};
use std::fmt::Write;

/// One Laplacian pass on the CSR one-ring (Taubin).
pub const TAUBIN: &str = include_str!("../../../shaders/taubin.wgsl");
/// Whole-grid exact SDF and VFF, without its constants header (see [`bake`]).
pub const BAKE_BODY: &str = include_str!("../../../shaders/bake.wgsl");
/// Per-vertex transform, φ / VFF lookup, penalty force and its reduction.
pub const COLLIDE: &str = include_str!("../../../shaders/collide.wgsl");

/// SIREN: matrix products, the element-wise passes, the loss and Adam (after
/// [`siren_constants`]: see [`siren`]).
pub const SIREN_BODY: &str = include_str!("../../../shaders/siren.wgsl");

/// The 3D view: lit meshes, lines, instanced arrows.
pub const RENDER: &str = include_str!("../../../shaders/render.wgsl");

/// Nodes the bake shader's traversal stacks hold (trees deeper than this are refused).
pub const BAKE_STACK: usize = 64;

/// `x` as a WGSL f32 literal that denotes exactly `x`: hexadecimal mantissa and binary exponent
/// (`0x1.8p-20f`), so no decimal rounding stands between the Rust value and the shader's.
pub fn wgsl_f32(x: f32) -> String {
    if x == 0.0 {
        return if x.is_sign_negative() { "-0.0f".into() } else { "0.0f".into() };
    }
    assert!(x.is_finite(), "WGSL has no literal for {x}");
    let bits = x.to_bits();
    let sign = if bits >> 31 != 0 { "-" } else { "" };
    let exp = ((bits >> 23) & 0xff) as i32;
    let man = bits & 0x7f_ffff;
    // Subnormals: 0.m × 2^-126; normals: 1.m × 2^(e − 127). Six hex digits hold the 23 bits
    // shifted left by one.
    let (lead, e) = if exp == 0 { (0, -126) } else { (1, exp - 127) };
    format!("{sign}0x{lead}.{:06x}p{e}f", man << 1)
}

/// The constants `shaders/bake.wgsl` shares with the CPU bake, as WGSL declarations.
pub fn bake_constants() -> String {
    let mut h = String::from("// Generated from the Rust constants by compute::shaders::bake_constants.\n");
    let mut line = |name: &str, v: f32| writeln!(h, "const {name}: f32 = {};", wgsl_f32(v)).unwrap();
    // geometry::query::slack::Slack: subtrees stay open within best² · GROW + floor, with
    // floor = (REL · (|p|∞ + extent))² · FLOOR_FACTOR.
    line("SLACK_REL", Slack::REL);
    line("SLACK_GROW", Slack::GROW);
    line("SLACK_FLOOR_FACTOR", 1.0 + 1.0 / Slack::T);
    // geometry::sign::winding: the near triangles' rounding multiple and the arctangent's error
    // budget on a GPU, in the certified bound that decides when the exact sum is taken.
    line("SOLID_ANGLE_ROUNDING", SOLID_ANGLE_ROUNDING);
    line("ATAN_ERROR", GPU_ATAN_ERROR);
    line("F32_MIN_POSITIVE", f32::MIN_POSITIVE);
    line("F32_EPSILON", f32::EPSILON);
    line("F32_MAX", f32::MAX);
    line("PI", std::f32::consts::PI);
    writeln!(h, "const STACK: u32 = {BAKE_STACK}u;").unwrap();
    // geometry::sign::parity::RAY_DIRECTIONS.
    let dirs: Vec<String> = RAY_DIRECTIONS
        .iter()
        .map(|d| format!("vec3<f32>({}, {}, {})", wgsl_f32(d.x), wgsl_f32(d.y), wgsl_f32(d.z)))
        .collect();
    writeln!(h, "const RAY_DIRECTIONS = array<vec3<f32>, 3>({});", dirs.join(", ")).unwrap();
    h
}

/// The bake shader: [`bake_constants`] followed by `shaders/bake.wgsl`.
pub fn bake() -> String {
    format!("{}\n{BAKE_BODY}", bake_constants())
}

/// The constants of `neural::kernels::sincos` that `shaders/siren.wgsl` follows, as WGSL
/// declarations, so the GPU's sine is the CPU's operation for operation.
pub fn siren_constants() -> String {
    use neural::kernels::{COS_POLY, FRAC_2_PI, PIO2, SIN_POLY};
    let mut h = String::from("// Generated from the Rust constants by compute::shaders::siren_constants.\n");
    let mut line = |name: &str, v: f32| writeln!(h, "const {name}: f32 = {};", wgsl_f32(v)).unwrap();
    line("FRAC_2_PI", FRAC_2_PI);
    for (k, v) in PIO2.iter().enumerate() {
        line(&format!("PIO2_{}", k + 1), *v);
    }
    for (k, v) in SIN_POLY.iter().enumerate() {
        line(&format!("SIN_P{k}"), *v);
    }
    for (k, v) in COS_POLY.iter().enumerate() {
        line(&format!("COS_P{k}"), *v);
    }
    h
}

/// The SIREN shader: [`siren_constants`] followed by `shaders/siren.wgsl`.
pub fn siren() -> String {
    format!("{}\n{SIREN_BODY}", siren_constants())
}

/// Every shader as it is compiled, with its file name in `shaders/`, for validation.
pub fn all() -> [(&'static str, String); 5] {
    [
        ("taubin.wgsl", TAUBIN.into()),
        ("bake.wgsl", bake()),
        ("collide.wgsl", COLLIDE.into()),
        ("render.wgsl", RENDER.into()),
        ("siren.wgsl", siren()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_literals_are_exact() {
        for x in [1.0f32, 1.5, -0.75, Slack::GROW, Slack::REL, f32::MIN_POSITIVE, f32::MAX, 1e-40, 0.1] {
            let s = wgsl_f32(x);
            // Parse the literal back: sign, lead digit, hex fraction, binary exponent.
            let t = s.trim_end_matches('f');
            let (neg, t) = t.strip_prefix('-').map_or((false, t), |r| (true, r));
            let t = t.strip_prefix("0x").unwrap();
            let (mant, exp) = t.split_once('p').unwrap();
            let (lead, frac) = mant.split_once('.').unwrap();
            let m = lead.parse::<f64>().unwrap() + u32::from_str_radix(frac, 16).unwrap() as f64 / 16f64.powi(6);
            let v = m * 2f64.powi(exp.parse().unwrap());
            assert_eq!((if neg { -v } else { v }) as f32, x, "{s}");
        }
        assert_eq!(wgsl_f32(1.0), "0x1.000000p0f");
        assert_eq!(wgsl_f32(0.0), "0.0f");
    }
}
