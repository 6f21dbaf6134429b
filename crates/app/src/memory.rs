//! The memory guard of the grid commands: a grid's size is checked before anything is allocated.

use anyhow::Result;
use geometry::GridSpec;

/// Refuses a grid whose `need` bytes exceed the limit: `max_memory` ("4G", "512M", a byte
/// count) or, by default, a quarter of physical memory. The message says what it would need.
pub fn check_grid(spec: &GridSpec, need: u128, max_memory: Option<&str>) -> Result<()> {
    let what = format!(
        "the grid {}x{}x{} ({} samples)",
        spec.dims.x,
        spec.dims.y,
        spec.dims.z,
        spec.dims.x as u128 * spec.dims.y as u128 * spec.dims.z as u128
    );
    check_bytes(&what, need, max_memory)
}

/// Refuses work described by `what` whose `need` bytes exceed the limit (see [`check_grid`]).
pub fn check_bytes(what: &str, need: u128, max_memory: Option<&str>) -> Result<()> {
    let max = max_memory.map(parse_bytes).transpose().map_err(|e| anyhow::anyhow!("--max-memory: {e}"))?;
    geometry::grid::spec::check_memory(need, max)
        .map_err(|e| anyhow::anyhow!("{what} {e} (a quarter of physical memory unless --max-memory says otherwise)"))
}

/// The grid over `bounds` by SPEC's rule, its errors named by the flags that set them.
pub fn grid_spec(bounds: &geometry::Bounds, samples_x: u32, padding: Option<f32>) -> Result<GridSpec> {
    use geometry::grid::GridError;
    GridSpec::for_bounds(bounds, samples_x, padding).map_err(|e| match e {
        GridError::TooFewSamples(_) => anyhow::anyhow!("--samples-x: {e}"),
        GridError::BadPadding(_) => anyhow::anyhow!("--padding: {e}"),
        GridError::Flat => anyhow::anyhow!("{e}; give a --padding"),
        GridError::Overflow => anyhow::anyhow!("--samples-x {samples_x}: {e}"),
    })
}

/// "4G", "512M", "1000000" → bytes.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let s = s.trim();
    let (num, mul) = match s.chars().last() {
        Some('K' | 'k') => (&s[..s.len() - 1], 1u64 << 10),
        Some('M' | 'm') => (&s[..s.len() - 1], 1 << 20),
        Some('G' | 'g') => (&s[..s.len() - 1], 1 << 30),
        Some('T' | 't') => (&s[..s.len() - 1], 1 << 40),
        _ => (s, 1),
    };
    let v: f64 = num.parse().map_err(|_| format!("'{s}' is not a size such as 4G"))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("'{s}' is not a positive size"));
    }
    Ok((v * mul as f64) as u64)
}
