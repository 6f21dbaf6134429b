//! `levelsets smooth MESH -o OUT --mode shrink|inflate|taubin --lambda L [--mu M] --iterations N
//! [--schedule S]`.

use crate::backend::Backend;
use crate::output::{check_extension, emit_json, load_mesh, ms_since, progress};
use anyhow::{Result, bail};
use geometry::io::write_mesh;
use geometry::mesh::signed_volume;
use geometry::smooth::taubin::{Mode, Schedule, Smoother};
use geometry::{Adjacency, Mesh};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The mesh.
    mesh: PathBuf,
    /// The smoothed mesh (.obj or .ply), vertices in the input's order.
    #[arg(short, long)]
    output: PathBuf,
    /// shrink (v − λδ), inflate (v + μδ then − λδ) or taubin (− λδ then + μδ).
    #[arg(long, default_value = "taubin")]
    mode: Mode,
    /// λ. Default: 0.5 for shrink, 0.25 for inflate, 0.6307 for taubin.
    #[arg(long)]
    lambda: Option<f32>,
    /// μ. Default: 0.30 for inflate, 0.6732 for taubin (k_PB = 0.1).
    #[arg(long)]
    mu: Option<f32>,
    /// Number of iterations (one iteration of inflate or taubin is two passes); at most
    /// --max-iterations.
    #[arg(long, default_value_t = 10)]
    iterations: usize,
    /// The most iterations accepted (a guard against a mistyped count that would run for days).
    #[arg(long, default_value_t = 10_000_000)]
    max_iterations: usize,
    /// λ per iteration, e.g. `10x0.1,0.5` (overrides --lambda).
    #[arg(long)]
    schedule: Option<Schedule>,
    /// cpu, gpu or auto.
    #[arg(long, default_value = "auto")]
    backend: Backend,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run(a: Args) -> Result<()> {
    check_extension(&a.output, &["obj", "ply", "stl"], "the output mesh")?;
    let mu = a.mu.unwrap_or(a.mode.default_mu());
    let schedule = match (&a.schedule, a.lambda) {
        (Some(s), _) => s.clone(),
        (None, l) => Schedule::constant(l.unwrap_or(a.mode.default_lambda())),
    };
    if a.iterations > a.max_iterations {
        bail!(
            "--iterations {} is over the limit of {} (raise it with --max-iterations)",
            a.iterations,
            a.max_iterations
        );
    }
    for l in schedule.lambdas() {
        if let Err(e) = a.mode.check(l, mu) {
            bail!("{e}");
        }
    }
    let mesh = load_mesh(&a.mesh, a.input, a.common.quiet)?;
    crate::output::warn_degenerate(&a.mesh, &geometry::EdgeCounts::of(&mesh), a.common.quiet);
    let volume_before = mesh.signed_volume();
    let t0 = Instant::now();
    let adj = Adjacency::from_mesh(&mesh);
    let t_adj = ms_since(t0);
    let choice = crate::backend::choose(a.backend, a.common.quiet)?;
    let t1 = Instant::now();
    let (positions, backend_name) = crate::backend::run_with_fallback(
        &choice,
        a.backend,
        a.common.quiet,
        "smoothing",
        |ctx| {
            let mut gpu = compute::taubin::GpuSmoother::new(ctx, &mesh.positions, &adj)?;
            gpu.run(a.mode, &schedule, mu, a.iterations);
            Ok(gpu.read_positions()?)
        },
        || {
            let mut s = Smoother::new(&mesh.positions, adj.clone());
            let pb = progress(a.iterations as u64, a.common.quiet, "smooth");
            // Chunks of 64 iterations: a progress bar for long runs at no measurable cost.
            for start in (0..a.iterations).step_by(64) {
                s.run_range(a.mode, &schedule, mu, start..(start + 64).min(a.iterations));
                pb.set_position((start + 64).min(a.iterations) as u64);
            }
            pb.finish_and_clear();
            s.positions().to_vec()
        },
    )?;
    let t_iter = ms_since(t1);
    let total = ms_since(t0);
    let volume_after = signed_volume(&positions, &mesh.triangles);
    let out = Mesh { positions, triangles: mesh.triangles };
    write_mesh(&a.output, &out, None)?;
    let per_iteration = if a.iterations > 0 { t_iter / a.iterations as f64 } else { 0.0 };
    if !a.common.quiet && !a.common.json {
        eprintln!(
            "{} iterations of {:?} on {}: volume {volume_before:.6} -> {volume_after:.6}, {per_iteration:.3} ms/iteration",
            a.iterations, a.mode, backend_name
        );
    }
    emit_json(
        a.common.json,
        &json!({"iterations": a.iterations, "mode": format!("{:?}", a.mode).to_lowercase(),
                "schedule": schedule.to_string(), "mu": mu, "backend": backend_name,
                "volume_before": volume_before, "volume_after": volume_after,
                "ms": {"total": total, "adjacency": t_adj, "iterations": t_iter, "per_iteration": per_iteration}}),
    );
    Ok(())
}
