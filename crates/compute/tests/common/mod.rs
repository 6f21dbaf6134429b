//! What the GPU tests share.

use compute::GpuContext;

/// The adapter, or `None` after saying why (a panic when the GPU is required:
/// LEVELSETS_REQUIRE_GPU=1, as CI sets it).
pub fn gpu() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(c) => {
            eprintln!("GPU test on {}", c.describe());
            Some(c)
        }
        Err(e) if std::env::var("LEVELSETS_REQUIRE_GPU").is_ok_and(|v| v == "1") => {
            panic!("LEVELSETS_REQUIRE_GPU=1 but {e}")
        }
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            None
        }
    }
}
