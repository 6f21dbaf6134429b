//! `levelsets siren train|query|mesh|eval|trajectory`: fit a SIREN neural SDF to an oriented
//! cloud, query it, reconstruct its zero level set, measure the fit, and test a moving sphere
//! against it (SPEC).

mod train;

use crate::backend::Backend;
use crate::output::{check_extension, emit_json, load_mesh, load_model, ms_since, write_mesh_output, write_output};
use anyhow::{Context, Result, anyhow, bail};
use compute::siren::GpuSiren;
use geometry::grid::marching_cubes;
use geometry::io::{npy_f32_bytes, parse_trajectory, read_cloud, read_file, read_points};
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance};
use glam::Vec3;
use neural::field::{Field, MeshField, NeuralField};
use neural::model::Model;
use neural::quality::Quality;
use neural::trajectory::{Mode, Test, compare, run, swept_bounds};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Fit a SIREN to an oriented cloud (`x y z nx ny nz`): the paper's network and SDF loss.
    Train(train::TrainArgs),
    /// φ at points given in the cloud's own coordinates: float32 (n,) .npy.
    Query(QueryArgs),
    /// The model's zero level set by marching cubes, in the cloud's coordinates.
    Mesh(MeshArgs),
    /// The fit's quality against a mesh (exact signs) or its own cloud: inside IoU, ghosts, Chamfer.
    Eval(EvalArgs),
    /// Collisions of a moving sphere with the shape: sampled, exact or swept.
    Trajectory(TrajectoryArgs),
}

#[derive(clap::Args)]
pub struct EvalArgs {
    /// The model.
    model: PathBuf,
    /// The mesh the cloud came from: exact signs and distances (signs `auto`).
    #[arg(long, required_unless_present = "cloud")]
    mesh: Option<PathBuf>,
    /// The oriented cloud: the reference when no mesh is given (its winding number for the
    /// sign, its points for the surface); with a mesh, where mean |φ| is taken.
    #[arg(long)]
    cloud: Option<PathBuf>,
    /// Samples along x of the reconstruction the Chamfer distance is measured on.
    #[arg(long, default_value_t = 128)]
    samples_x: u32,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

#[derive(clap::Args)]
pub struct QueryArgs {
    /// The model.
    model: PathBuf,
    /// Points: `x y z` a line (.xyz; normals after them are ignored) or float32 (n, 3) .npy.
    points: PathBuf,
    /// φ per point, float32 (n,) .npy, in the cloud's units.
    #[arg(short, long)]
    output: PathBuf,
    /// Also write ∇φ per point, float32 (n, 3) .npy (on the CPU).
    #[arg(long)]
    gradient: Option<PathBuf>,
    /// cpu, gpu or auto: values by a batched WGSL forward pass on the GPU.
    #[arg(long, default_value = "auto")]
    backend: Backend,
    #[command(flatten)]
    common: crate::output::Common,
}

#[derive(clap::Args)]
pub struct MeshArgs {
    /// The model.
    model: PathBuf,
    /// Samples along x of the grid over the model's box (padded by two cells).
    #[arg(long, default_value_t = 128)]
    samples_x: u32,
    /// The mesh (.obj or .ply).
    #[arg(short, long)]
    output: PathBuf,
    /// cpu, gpu or auto: where the grid's values are computed.
    #[arg(long, default_value = "auto")]
    backend: Backend,
    #[command(flatten)]
    common: crate::output::Common,
}

#[derive(clap::Args)]
pub struct TrajectoryArgs {
    /// The model.
    model: PathBuf,
    /// The trajectory: the radius on the first line, then one centre `x y z` a line.
    trajectory: PathBuf,
    /// Points on the sphere per centre for `sampled`.
    #[arg(long, default_value_t = 16)]
    samples: usize,
    /// sampled (the study's), exact (the field at the centre against L·r) or swept (also between centres).
    #[arg(long, default_value = "exact")]
    mode: Mode,
    /// Compare every step with this mesh's exact SDF: `truth`, `missed`, `false_alarms`.
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Seed of the sampled points.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run_command(c: Command) -> Result<()> {
    match c {
        Command::Train(a) => train::train(a),
        Command::Query(a) => query(a),
        Command::Mesh(a) => mesh(a),
        Command::Eval(a) => eval(a),
        Command::Trajectory(a) => trajectory(a),
    }
}

pub(crate) fn quality_line(q: &Quality) -> String {
    format!(
        "against the {}: inside IoU {:.4}, signs agree at {:.2} %, ghosts {:.3} % of {} uniform points, Chamfer {:.3e} ({:.2e} of the diagonal), mean |φ| on the surface {:.3e}",
        q.reference,
        q.inside_iou,
        100.0 * q.sign_agreement,
        100.0 * q.ghost_fraction,
        q.points,
        q.chamfer,
        q.chamfer_over_diagonal,
        q.mean_abs_phi_surface
    )
}

fn eval(a: EvalArgs) -> Result<()> {
    let model = load_model(&a.model)?;
    let field = field_of(model);
    if a.samples_x < 4 {
        bail!("--samples-x must be at least 4");
    }
    let t0 = Instant::now();
    let cloud = a.cloud.as_ref().map(|p| read_cloud(p)).transpose()?;
    let q = match (&a.mesh, &cloud) {
        (Some(m), c) => {
            let mesh = load_mesh(m, a.input, a.common.quiet)?;
            let on: Option<Vec<Vec3>> = c.as_ref().map(|c| c.iter().map(|(p, _)| *p).collect());
            neural::quality::against_mesh(&field, &mesh, on.as_deref(), a.samples_x)
        }
        (None, Some(c)) => neural::quality::against_cloud(&field, c, a.samples_x),
        (None, None) => bail!("give --mesh or --cloud"),
    }
    .map_err(anyhow::Error::msg)
    .with_context(|| format!("{}", a.model.display()))?;
    let total = ms_since(t0);
    if !a.common.quiet && !a.common.json {
        eprintln!("{} ({total:.0} ms)", quality_line(&q));
    }
    let mut out = serde_json::to_value(q)?;
    out["ms"] = json!({"total": total});
    emit_json(a.common.json, &out);
    Ok(())
}

pub(crate) fn field_of(m: Model) -> NeuralField {
    NeuralField { net: m.net, normalization: m.header.normalization }
}

fn query(a: QueryArgs) -> Result<()> {
    check_extension(&a.output, &["npy"], "the values")?;
    if let Some(g) = &a.gradient {
        check_extension(g, &["npy"], "--gradient")?;
    }
    let field = field_of(load_model(&a.model)?);
    let pts = read_points(&a.points)?;
    let choice = crate::backend::choose(a.backend, a.common.quiet)?;
    let t0 = Instant::now();
    let (values, grads, ran_on) = if a.gradient.is_some() {
        let (v, g) = field.values_gradients(&pts);
        (v, Some(g), "cpu".to_string())
    } else {
        let (v, ran_on) = crate::backend::run_with_fallback(
            &choice,
            a.backend,
            a.common.quiet,
            "the query",
            |ctx| gpu_values(ctx, &field, &pts),
            || field.values(&pts),
        )?;
        (v, None, ran_on)
    };
    let total = ms_since(t0);
    write_output(&a.output, &npy_f32_bytes(&values, &[values.len()]))?;
    if let (Some(p), Some(g)) = (&a.gradient, &grads) {
        let flat: Vec<f32> = g.iter().flat_map(|v| v.to_array()).collect();
        write_output(p, &npy_f32_bytes(&flat, &[g.len(), 3]))?;
    }
    let inside = values.iter().filter(|v| **v < 0.0).count();
    if !a.common.quiet && !a.common.json {
        eprintln!("{} points, {inside} inside, {total:.1} ms on cpu", values.len());
    }
    emit_json(
        a.common.json,
        &json!({"points": values.len(), "inside": inside, "backend": ran_on, "ms": {"total": total}}),
    );
    Ok(())
}

/// φ at points (cloud frame) by the GPU's batched forward pass.
pub fn gpu_values(ctx: &compute::GpuContext, field: &NeuralField, pts: &[Vec3]) -> Result<Vec<f32>> {
    let flat: Vec<f32> = pts.iter().flat_map(|p| field.normalization.forward(*p).to_array()).collect();
    let mut g = GpuSiren::new(ctx, &field.net, pts.len().clamp(1, 1 << 20), 1e-4)?;
    let s = field.normalization.scale;
    Ok(g.query(&flat).map_err(|e| anyhow!("{e}"))?.into_iter().map(|v| v / s).collect())
}

/// The grid `neural::quality::reconstruct` samples, and its points in C order.
pub fn reconstruction_grid(field: &NeuralField, samples_x: u32) -> Result<(GridSpec, Vec<Vec3>)> {
    neural::quality::reconstruction_grid(field, samples_x).map_err(anyhow::Error::msg)
}

fn mesh(a: MeshArgs) -> Result<()> {
    check_extension(&a.output, &["obj", "ply"], "the mesh")?;
    let field = field_of(load_model(&a.model)?);
    let choice = crate::backend::choose(a.backend, a.common.quiet)?;
    let t0 = Instant::now();
    let (spec, pts) = reconstruction_grid(&field, a.samples_x)?;
    let (values, ran_on) = crate::backend::run_with_fallback(
        &choice,
        a.backend,
        a.common.quiet,
        "the grid",
        |ctx| gpu_values(ctx, &field, &pts),
        || field.values(&pts),
    )?;
    let m = marching_cubes(&spec, &values, 0.0);
    let total = ms_since(t0);
    if m.triangles.is_empty() {
        bail!("{}: the model's zero level set does not cross the grid: nothing to write", a.model.display());
    }
    write_mesh_output(&a.output, &m)?;
    let topo = geometry::Topology::of(&m);
    if !a.common.quiet && !a.common.json {
        eprintln!(
            "{} vertices, {} faces, {}, {} components, {:.1} ms on {ran_on}",
            m.positions.len(),
            m.triangles.len(),
            if topo.closed { "closed" } else { "open at the grid's edge" },
            topo.components,
            total
        );
    }
    emit_json(
        a.common.json,
        &json!({"vertices": m.positions.len(), "faces": m.triangles.len(), "closed": topo.closed,
                "components": topo.components, "genus": topo.genus, "dims": spec.dims.to_array(),
                "backend": ran_on, "ms": {"total": total}}),
    );
    Ok(())
}

fn trajectory(a: TrajectoryArgs) -> Result<()> {
    let model = load_model(&a.model)?;
    let bytes = read_file(&a.trajectory)?;
    let (radius, centres) = parse_trajectory(&bytes).map_err(|e| e.in_file(&a.trajectory))?;
    if a.samples == 0 {
        bail!("--samples must be at least 1");
    }
    let mesh = a.mesh.as_ref().map(|p| load_mesh(p, a.input, a.common.quiet)).transpose()?;
    let field = field_of(model);
    let t0 = Instant::now();
    let region = swept_bounds(radius, &centres);
    let lipschitz = match a.mode {
        Mode::Sampled => None,
        _ => Some(field.lipschitz_estimate(&region, &centres)),
    };
    let test = Test { mode: a.mode, samples: a.samples, seed: a.seed, lipschitz: lipschitz.unwrap_or(1.0) };
    let steps = run(&field, radius, &centres, &test);
    let t_test = ms_since(t0);
    let colliding = steps.iter().filter(|s| s.colliding).count();
    let mut out = json!({
        "radius": radius, "mode": a.mode.to_string(), "samples": (a.mode == Mode::Sampled).then_some(a.samples),
        "lipschitz": lipschitz, "margin": lipschitz.map(|l| (l - 1.0) * radius), "colliding_steps": colliding,
    });
    let mut rows: Vec<serde_json::Value> = steps.iter().map(|s| json!(s)).collect();
    let mut ms = json!({"total": t_test});
    if let Some(m) = &mesh {
        let t1 = Instant::now();
        let md = MeshDistance::new(m, SignMethod::Auto);
        let truth_mode = if a.mode == Mode::Swept { Mode::Swept } else { Mode::Exact };
        let truth =
            run(&MeshField(&md), radius, &centres, &Test { mode: truth_mode, samples: 1, seed: 0, lipschitz: 1.0 });
        let (missed, false_alarms) = compare(&steps, &truth);
        for (r, t) in rows.iter_mut().zip(&truth) {
            r["truth"] = json!(t.colliding);
        }
        out["missed"] = json!(missed);
        out["false_alarms"] = json!(false_alarms);
        out["truth_steps"] = json!(truth.iter().filter(|s| s.colliding).count());
        ms["truth"] = json!(ms_since(t1));
    }
    out["steps"] = json!(rows);
    out["ms"] = ms;
    if !a.common.quiet && !a.common.json {
        let mut line = format!("{} steps, radius {radius}, {}: {colliding} colliding", steps.len(), a.mode);
        if let Some(l) = lipschitz {
            let _ = write!(line, " (Lipschitz estimate {l:.3})");
        }
        if mesh.is_some() {
            let _ = write!(
                line,
                "; against the mesh: {} contacts, {} missed, {} false alarms",
                out["truth_steps"], out["missed"], out["false_alarms"]
            );
        }
        eprintln!("{line}");
    }
    emit_json(a.common.json, &out);
    Ok(())
}
