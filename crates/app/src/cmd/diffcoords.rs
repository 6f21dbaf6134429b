//! `levelsets diffcoords MESH -o OUT.ply [--values D.npy]`.

use crate::output::{check_extension, emit_json, load_mesh, ms_since, write_output};
use anyhow::Result;
use geometry::Adjacency;
use geometry::io::{npy_f32_bytes, ply_bytes};
use geometry::smooth::laplacian::{delta_colors, differential_coordinates, norm_quantile};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The mesh.
    mesh: PathBuf,
    /// The coloured PLY (white toward blue as |δ| grows).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write δ as float32 (n, 3) .npy.
    #[arg(long)]
    values: Option<PathBuf>,
    /// Quantile of |δ| that maps to full blue (robust maximum).
    #[arg(long, default_value_t = 0.99)]
    quantile: f32,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run(a: Args) -> Result<()> {
    check_extension(&a.output, &["ply"], "the coloured output")?;
    if let Some(v) = &a.values {
        check_extension(v, &["npy"], "--values")?;
    }
    if !(0.0..=1.0).contains(&a.quantile) {
        anyhow::bail!("--quantile must lie in [0, 1], got {}", a.quantile);
    }
    let mesh = load_mesh(&a.mesh, a.input, a.common.quiet)?;
    let t0 = Instant::now();
    let adj = Adjacency::from_mesh(&mesh);
    let t_adj = ms_since(t0);
    let deltas = differential_coordinates(&mesh.positions, &adj);
    let norms: Vec<f32> = deltas.iter().map(|d| d.length()).collect();
    let mean = norms.iter().map(|&n| n as f64).sum::<f64>() / norms.len() as f64;
    let max = norms.iter().copied().fold(0.0f32, f32::max);
    let scale = norm_quantile(&deltas, a.quantile);
    let colors = delta_colors(&deltas, scale);
    let total = ms_since(t0);
    write_output(&a.output, &ply_bytes(&mesh, Some(&colors)))?;
    if let Some(v) = &a.values {
        let flat: Vec<f32> = deltas.iter().flat_map(|d| d.to_array()).collect();
        write_output(v, &npy_f32_bytes(&flat, &[deltas.len(), 3]))?;
    }
    if !a.common.quiet && !a.common.json {
        eprintln!("mean |δ| {mean:.6}  max |δ| {max:.6}  colour scale (q{}) {scale:.6}", a.quantile);
    }
    emit_json(
        a.common.json,
        &json!({"mean_norm": mean, "max_norm": max, "color_scale": scale, "vertices": mesh.vertex_count(),
                "ms": {"total": total, "adjacency": t_adj}}),
    );
    Ok(())
}
