//! `levelsets sample-points MESH -n N -o CLOUD.xyz [--seed S]`.

use crate::output::{check_extension, emit_json, load_mesh, ms_since, write_output};
use anyhow::{Result, bail};
use geometry::io::xyz_string;
use geometry::mesh::sample::sample_surface;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The mesh.
    mesh: PathBuf,
    /// Number of points.
    #[arg(short, default_value_t = 10000)]
    n: usize,
    /// The cloud: `x y z nx ny nz` a line (.xyz).
    #[arg(short, long)]
    output: PathBuf,
    /// Random seed (the same seed gives the same cloud).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Refuse a cloud whose points and text need more memory than this, e.g. 8G (default: a
    /// quarter of physical memory).
    #[arg(long)]
    max_memory: Option<String>,
}

/// Bytes a point takes while the cloud is made: its position and normal, and its text line.
const BYTES_PER_POINT: u128 = 24 + 96;

pub fn run(a: Args) -> Result<()> {
    check_extension(&a.output, &["xyz"], "the point cloud")?;
    if a.n == 0 {
        bail!("-n must be at least 1");
    }
    crate::memory::check_bytes(
        &format!("a cloud of {} points", a.n),
        a.n as u128 * BYTES_PER_POINT,
        a.max_memory.as_deref(),
    )?;
    let mesh = load_mesh(&a.mesh, crate::output::Input::default(), true)?;
    let t0 = Instant::now();
    let pts = sample_surface(&mesh, a.n, a.seed);
    if pts.is_empty() {
        bail!("{}: the mesh has zero surface area", a.mesh.display());
    }
    let ms = ms_since(t0);
    write_output(&a.output, xyz_string(&pts).as_bytes())?;
    emit_json(a.json, &json!({"points": pts.len(), "seed": a.seed, "ms": {"total": ms}}));
    Ok(())
}
