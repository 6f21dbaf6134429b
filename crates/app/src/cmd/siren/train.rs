//! `levelsets siren train`: the fit of a SIREN to an oriented cloud on the CPU or the GPU, with
//! checkpoints, a loss log, resuming, the fit's quality and the ghost check at the end (SPEC).

use super::quality_line;
use crate::backend::{Backend, Choice};
use crate::output::{check_extension, emit_json, load_mesh, load_model, ms_since, progress, write_output};
use anyhow::{Context, Result, bail};
use compute::siren::GpuSiren;
use geometry::io::read_cloud;
use glam::Vec3;
use neural::field::{Field, NeuralField};
use neural::model::{Header, Model};
use neural::prior::{GhostCheck, SignPrior};
use neural::{LossTerms, NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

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

pub(super) fn train(a: TrainArgs) -> Result<()> {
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
