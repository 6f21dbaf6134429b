//! `levelsets siren train|query|mesh|eval|trajectory`: fit a SIREN neural SDF to an oriented
//! cloud, query it, reconstruct its zero level set, measure the fit, and test a moving sphere
//! against it (SPEC).

use crate::backend::{Backend, Choice};
use crate::output::{
    check_extension, emit_json, load_mesh, load_model, ms_since, progress, write_mesh_output, write_output,
};
use anyhow::{Context, Result, anyhow, bail};
use compute::siren::GpuSiren;
use geometry::grid::marching_cubes;
use geometry::io::{npy_f32_bytes, parse_trajectory, read_cloud, read_file, read_points};
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance};
use glam::Vec3;
use neural::field::{Field, MeshField, NeuralField};
use neural::model::{Header, Model};
use neural::prior::{GhostCheck, SignPrior};
use neural::quality::Quality;
use neural::trajectory::{Mode, Test, compare, run, swept_bounds};
use neural::{LossTerms, NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Fit a SIREN to an oriented cloud (`x y z nx ny nz`): the paper's network and SDF loss.
    Train(TrainArgs),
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
pub struct TrainArgs {
    /// The oriented cloud (.xyz, .pwn or PLY with normals).
    cloud: PathBuf,
    /// The model file to write (checkpoints go to the same file).
    #[arg(short, long)]
    output: PathBuf,
    /// Steps to take (default 1000 unless --seconds is given; with both, whichever ends first).
    #[arg(long)]
    steps: Option<u64>,
    /// Seconds of training at most.
    #[arg(long)]
    seconds: Option<f64>,
    /// Units per sine layer.
    #[arg(long, default_value_t = 256)]
    width: usize,
    /// Sine layers.
    #[arg(long, default_value_t = 3)]
    layers: usize,
    /// ω0 of every sine layer.
    #[arg(long, default_value_t = 30.0)]
    omega0: f32,
    /// Seed of the initialisation and of the batches.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Points per batch: half from the cloud, half uniform in the box.
    #[arg(long, default_value_t = 10_000)]
    batch: usize,
    /// Adam's learning rate.
    #[arg(long, default_value_t = 1e-4)]
    lr: f32,
    /// Go on from this model's parameters and optimiser state (its architecture and seed win).
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Write the network without Adam's state (a third the size; such a model cannot be resumed).
    #[arg(long)]
    weights_only: bool,
    /// Write the model every N steps as well as at the end.
    #[arg(long)]
    checkpoint_every: Option<u64>,
    /// The loss log: CSV with step, seconds and each term.
    #[arg(long)]
    log: Option<PathBuf>,
    /// The loss plot: PNG, log scale (total white, sdf red, inter green, normal blue, eikonal yellow).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// cpu, gpu or auto: the same steps in WGSL on the GPU.
    #[arg(long, default_value = "auto")]
    backend: Backend,
    /// robust (the paper's terms, plus the sign the cloud's own winding number gives away from
    /// it, samples 10 % past the cloud's cube) or paper (the paper's four terms, samples in the cube).
    #[arg(long, default_value = "robust")]
    loss: LossChoice,
    /// At the end, the fit's quality against this mesh (as `siren eval --mesh`).
    #[arg(long)]
    eval_mesh: Option<PathBuf>,
    #[command(flatten)]
    common: crate::output::Common,
}

/// The loss a fit minimises.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LossChoice {
    /// The paper's terms and the cloud's own sign away from it.
    Robust,
    /// Sitzmann et al.'s four terms.
    Paper,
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
        Command::Train(a) => train(a),
        Command::Query(a) => query(a),
        Command::Mesh(a) => mesh(a),
        Command::Eval(a) => eval(a),
        Command::Trajectory(a) => trajectory(a),
    }
}

fn train(a: TrainArgs) -> Result<()> {
    if let Some(p) = &a.log {
        check_extension(p, &["csv"], "--log")?;
    }
    if let Some(p) = &a.plot {
        check_extension(p, &["png"], "--plot")?;
    }
    if a.batch < 2 {
        bail!("--batch must be at least 2");
    }
    if !(a.lr.is_finite() && a.lr > 0.0) {
        bail!("--lr must be a positive number");
    }
    if let Some(s) = a.seconds
        && !(s.is_finite() && s > 0.0)
    {
        bail!("--seconds must be a positive number");
    }
    let raw = read_cloud(&a.cloud)?;
    let cloud = NormalizedCloud::new(&raw).with_context(|| format!("{}", a.cloud.display()))?;
    if cloud.dropped > 0 && !a.common.quiet {
        eprintln!("warning: {}: {} points without a usable normal left out", a.cloud.display(), cloud.dropped);
    }
    let base = match a.loss {
        LossChoice::Robust => TrainOptions::default(),
        LossChoice::Paper => TrainOptions::paper(),
    };
    let options = TrainOptions { batch: a.batch, lr: a.lr, seed: a.seed, ..base };
    let eval_mesh =
        a.eval_mesh.as_ref().map(|p| load_mesh(p, crate::output::Input::default(), a.common.quiet)).transpose()?;
    let mut trainer = match &a.resume {
        Some(path) => {
            let m = load_model(path)?;
            let Some(adam) = m.adam else {
                bail!("{}: the model holds no optimiser state to resume from", path.display());
            };
            let options = TrainOptions { lr: a.lr, ..m.header.training };
            Trainer::resume(m.net, adam, cloud, options)
        }
        None => {
            let config = SirenConfig { inputs: 3, width: a.width, layers: a.layers, omega0: a.omega0 };
            config.validate().map_err(anyhow::Error::msg)?;
            Trainer::new(Siren::new(config, a.seed), cloud, options)
        }
    };
    let budget = match (a.steps, a.seconds) {
        (None, None) => Some(1000),
        (s, _) => s,
    };
    let choice = crate::backend::choose(a.backend, a.common.quiet)?;
    let mut gpu = match &choice {
        Choice::Gpu(ctx) => {
            let mut g = GpuSiren::new(ctx, &trainer.net, trainer.options.batch, trainer.options.lr)?;
            g.weights = trainer.options.weights;
            g.set_adam(&trainer.adam);
            Some(g)
        }
        Choice::Cpu => None,
    };
    if !a.common.quiet && !a.common.json {
        match &trainer.prior {
            Some(p) => eprintln!(
                "robust loss: the cloud's own winding number gives the sign of {:.0} % of the sampling box (the rest is near the cloud or undecided)",
                100.0 * p.known_fraction()
            ),
            None => eprintln!("paper loss: no sign term (ghost \"inside\" blobs away from the cloud are possible)"),
        }
    }
    let first = trainer.steps();
    let pb = progress(budget.unwrap_or(0), a.common.quiet, "siren");
    let t0 = Instant::now();
    let mut log = Vec::new();
    let mut last = LossTerms::default();
    loop {
        let done = trainer.steps() - first;
        if budget.is_some_and(|b| done >= b) || a.seconds.is_some_and(|s| t0.elapsed().as_secs_f64() >= s) {
            break;
        }
        last = match gpu.as_mut() {
            Some(g) => {
                let batch = trainer.batch();
                let t = g.step(&batch)?;
                trainer.adam.t = g.adam.t;
                t
            }
            None => trainer.step(),
        };
        if !last.total().is_finite() {
            bail!("{}: the loss diverged at step {} (try a smaller --lr)", a.cloud.display(), trainer.steps());
        }
        log.push(neural::train::LogRow { step: trainer.steps(), seconds: t0.elapsed().as_secs_f64(), terms: last });
        pb.set_position(done + 1);
        if budget.is_none() {
            pb.set_message("siren (timed)");
        }
        if let Some(n) = a.checkpoint_every
            && n > 0
            && (trainer.steps() - first).is_multiple_of(n)
        {
            sync_from_gpu(&mut trainer, gpu.as_ref())?;
            write_output(&a.output, &model_of(&trainer, last.total(), a.weights_only).to_bytes())?;
        }
    }
    sync_from_gpu(&mut trainer, gpu.as_ref())?;
    pb.finish_and_clear();
    let total = ms_since(t0);
    let steps = trainer.steps() - first;
    let loss = if steps > 0 { last.total() } else { final_loss_of(&a) };
    write_output(&a.output, &model_of(&trainer, loss, a.weights_only).to_bytes())?;
    if let Some(p) = &a.log {
        write_output(p, loss_csv(&log).as_bytes())?;
    }
    if let Some(p) = &a.plot {
        let img = crate::plot::loss_plot(&log, 800, 400);
        let mut bytes = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
        write_output(p, &bytes)?;
    }
    let field = NeuralField { net: trainer.net.clone(), normalization: trainer.cloud.normalization };
    let t1 = Instant::now();
    let ghosts = ghost_check(&field, &trainer);
    let quality = eval_mesh
        .as_ref()
        .map(|m| neural::quality::against_mesh(&field, m, None, 128).map_err(anyhow::Error::msg))
        .transpose()?;
    let t_check = ms_since(t1);
    let loss_name = if trainer.options.weights.uses_sign() { "robust" } else { "paper" };
    if !a.common.quiet && !a.common.json {
        eprintln!(
            "{steps} steps ({} in all) on {} in {:.1} s ({:.1} steps/s), {loss_name} loss {:.4} [sdf {:.3}, inter {:.3}, normal {:.3}, eikonal {:.3}, sign {:.3}]",
            trainer.steps(),
            choice.name(),
            total / 1e3,
            steps as f64 / (total / 1e3).max(1e-9),
            last.total(),
            last.sdf,
            last.inter,
            last.normal,
            last.eikonal,
            last.sign
        );
        if let Some(q) = &quality {
            eprintln!("{}", quality_line(q));
        }
    }
    if !a.common.quiet && ghosts.haunted() {
        eprintln!("warning: {}", ghost_line(&ghosts, trainer.options.weights.uses_sign()));
    }
    emit_json(
        a.common.json,
        &json!({"steps": steps, "total_steps": trainer.steps(), "final_loss": loss, "loss": loss_name,
                "terms": {"sdf": last.sdf, "inter": last.inter, "normal": last.normal, "eikonal": last.eikonal, "sign": last.sign},
                "steps_per_second": steps as f64 / (total / 1e3).max(1e-9),
                "config": trainer.net.config, "batch": trainer.options.batch, "backend": choice.name(),
                "ghosts": ghosts, "eval": quality,
                "ms": {"total": total, "per_step": total / steps.max(1) as f64, "checks": t_check}}),
    );
    Ok(())
}

/// The ghost check against the cloud's own winding number (the trainer's prior, or one built
/// for it when the loss had no sign term).
fn ghost_check(field: &NeuralField, trainer: &Trainer) -> GhostCheck {
    let built;
    let prior = match &trainer.prior {
        Some(p) => p,
        None => {
            built = SignPrior::new(&trainer.cloud, TrainOptions::ROBUST_DOMAIN);
            &built
        }
    };
    let nz = trainer.cloud.normalization;
    let corners: Vec<Vec3> = prior.corners().iter().map(|c| nz.inverse(Vec3::from(*c))).collect();
    prior.ghosts(&field.values(&corners))
}

fn ghost_line(g: &GhostCheck, robust: bool) -> String {
    format!(
        "ghosts: {:.2} % of the box, away from every cloud point, is inside where the cloud's own winding number says outside (or the reverse); \
         largest blob {} lattice points, {:.2} across (the cloud's largest side is 2); {} zero crossings where there is no data. {}",
        100.0 * g.ghost_fraction,
        g.largest_blob_points,
        g.largest_blob_extent,
        g.far_crossings,
        if robust { "Train longer" } else { "Train with --loss robust, or longer" }
    )
}

fn quality_line(q: &Quality) -> String {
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

/// Copies the GPU's parameters and Adam state into the trainer (for a checkpoint or the end).
fn sync_from_gpu(t: &mut Trainer, gpu: Option<&GpuSiren>) -> Result<()> {
    if let Some(g) = gpu {
        t.net.params = g.params()?;
        t.adam = g.adam_state()?;
    }
    Ok(())
}

/// The loss a resumed model was saved with (a run of zero steps keeps it).
fn final_loss_of(a: &TrainArgs) -> f64 {
    a.resume.as_ref().and_then(|p| load_model(p).ok()).map_or(f64::NAN, |m| m.header.final_loss)
}

fn model_of(t: &Trainer, loss: f64, weights_only: bool) -> Model {
    let header = Header {
        config: t.net.config,
        normalization: t.cloud.normalization,
        training: t.options,
        steps: t.steps(),
        final_loss: loss,
        optimizer: !weights_only,
    };
    Model { header, net: t.net.clone(), adam: (!weights_only).then(|| t.adam.clone()) }
}

fn loss_csv(log: &[neural::train::LogRow]) -> String {
    let mut s = String::from("step,seconds,sdf,inter,normal,eikonal,sign,total\n");
    for r in log {
        let t = r.terms;
        let _ = writeln!(
            s,
            "{},{:.4},{},{},{},{},{},{}",
            r.step,
            r.seconds,
            t.sdf,
            t.inter,
            t.normal,
            t.eikonal,
            t.sign,
            t.total()
        );
    }
    s
}

fn field_of(m: Model) -> NeuralField {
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
