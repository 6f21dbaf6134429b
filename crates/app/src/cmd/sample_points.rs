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
}

pub fn run(a: Args) -> Result<()> {
    check_extension(&a.output, &["xyz"], "the point cloud")?;
    if a.n == 0 || a.n > 100_000_000 {
        bail!("-n must be between 1 and 100000000, got {}", a.n);
    }
    let mesh = load_mesh(&a.mesh, false, true)?;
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
