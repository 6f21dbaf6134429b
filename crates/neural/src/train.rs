//! Training: batches of on-surface samples and as many uniform ones in [−1, 1]³ (with the sign
//! the cloud knows there, for the robust loss), the loss and its gradient computed in blocks of
//! rows across all cores, and an Adam step.
//!
//! Deterministic: a batch depends only on the seed and the step number, each block's gradient
//! goes to its own buffer, and the buffers are summed in block order, so a run gives the same
//! parameters bit for bit whatever the number of threads.

use crate::adam::Adam;
use crate::cloud::NormalizedCloud;
use crate::loss::{LossTerms, LossWeights};
use crate::pass::{Rows, Workspace};
use crate::prior::SignPrior;
use crate::siren::Siren;
use geometry::mesh::sample::SplitMix64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// Settings of a fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// Points per batch: half on the surface, half uniform (the paper: 2 × 5000).
    pub batch: usize,
    /// Adam's learning rate.
    pub lr: f32,
    /// Seed of the batches (the initialisation has its own, in [`Siren::new`]).
    pub seed: u64,
    /// The loss weights.
    pub weights: LossWeights,
    /// Rows per block: one thread's unit of work, sized so a block's buffers stay near L2.
    pub block_rows: usize,
    /// The uniform samples are drawn in [−d, d]³ of the network's frame (the paper: 1, the
    /// cloud's cube; the robust loss: [`TrainOptions::ROBUST_DOMAIN`], so the field is also held
    /// in the 5 % margin around the cloud's box where `sdf` grids and evaluations sample).
    #[serde(default = "paper_domain")]
    pub domain: f32,
}

fn paper_domain() -> f32 {
    1.0
}

impl TrainOptions {
    /// The robust loss's sampling half-side.
    pub const ROBUST_DOMAIN: f32 = 1.1;

    /// The paper's settings: its four loss terms, uniform samples in [−1, 1]³.
    pub fn paper() -> TrainOptions {
        TrainOptions { weights: LossWeights::paper(), domain: 1.0, ..TrainOptions::default() }
    }
}

impl Default for TrainOptions {
    /// The robust defaults: the paper's terms and the sign term, samples in [−1.1, 1.1]³.
    fn default() -> Self {
        TrainOptions {
            batch: 10_000,
            lr: 1e-4,
            seed: 0,
            weights: LossWeights::default(),
            block_rows: 512,
            domain: Self::ROBUST_DOMAIN,
        }
    }
}

/// One line of the loss log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogRow {
    /// Step number (1-based, counted from the start of the fit, resumes included).
    pub step: u64,
    /// Seconds of training so far in this run.
    pub seconds: f64,
    /// The batch's loss terms before the step.
    pub terms: LossTerms,
}

/// A batch: points, normals (zero for uniform points), which rows are on the surface, and the
/// uniform rows' known signs.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    /// Flat positions.
    pub points: Vec<f32>,
    /// Flat normals.
    pub normals: Vec<f32>,
    /// On-surface rows.
    pub surface: Vec<bool>,
    /// Per row: +1 known outside, −1 known inside, 0 unknown (and on the surface).
    pub signs: Vec<f32>,
}

impl Batch {
    /// The batch as rows for [`Workspace::loss_gradient`].
    pub fn rows(&self) -> Rows<'_> {
        Rows { points: &self.points, normals: &self.normals, surface: &self.surface, signs: &self.signs }
    }

    /// Step `step`'s batch: ⌈batch/2⌉ cloud points drawn with replacement, then uniform points in
    /// [−domain, domain]³, signed by `prior` where it knows (all unknown without one).
    pub fn draw(
        cloud: &NormalizedCloud,
        prior: Option<&SignPrior>,
        domain: f32,
        batch: usize,
        seed: u64,
        step: u64,
    ) -> Batch {
        let mut rng = SplitMix64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ step.wrapping_mul(0xD1B5_4A32_D192_ED03));
        let on = batch.div_ceil(2);
        let mut b = Batch {
            points: Vec::with_capacity(batch * 3),
            normals: Vec::with_capacity(batch * 3),
            surface: Vec::with_capacity(batch),
            signs: Vec::with_capacity(batch),
        };
        let n = cloud.len() as u64;
        for _ in 0..on {
            let i = (rng.next_u64() % n) as usize;
            b.points.extend_from_slice(&cloud.points[3 * i..3 * i + 3]);
            b.normals.extend_from_slice(&cloud.normals[3 * i..3 * i + 3]);
            b.surface.push(true);
            b.signs.push(0.0);
        }
        for _ in on..batch {
            let p: [f32; 3] = std::array::from_fn(|_| ((rng.next_f64() * 2.0 - 1.0) * domain as f64) as f32);
            b.points.extend(p);
            b.normals.extend([0.0; 3]);
            b.surface.push(false);
            b.signs.push(prior.map_or(0.0, |s| s.sign(p)));
        }
        b
    }
}

/// A fit in progress: the network, the optimiser and the data.
pub struct Trainer {
    /// The network being fitted.
    pub net: Siren,
    /// Adam's state (its step count is the fit's).
    pub adam: Adam,
    /// The settings.
    pub options: TrainOptions,
    /// The data.
    pub cloud: NormalizedCloud,
    /// The cloud's own signs away from it, when the loss has a sign term.
    pub prior: Option<SignPrior>,
    pool: Mutex<Vec<Workspace>>,
    blocks: Vec<Vec<f32>>,
    grad: Vec<f32>,
}

impl Trainer {
    /// A fresh fit of `net`.
    pub fn new(net: Siren, cloud: NormalizedCloud, options: TrainOptions) -> Trainer {
        let adam = Adam::new(net.params.len(), options.lr);
        Trainer::resume(net, adam, cloud, options)
    }

    /// A fit that goes on from `adam`'s state. Builds the cloud's sign prior when the loss has a
    /// sign term.
    pub fn resume(net: Siren, adam: Adam, cloud: NormalizedCloud, options: TrainOptions) -> Trainer {
        assert_eq!(adam.m.len(), net.params.len());
        let options = TrainOptions { block_rows: options.block_rows.max(1), batch: options.batch.max(2), ..options };
        let n_blocks = options.batch.div_ceil(options.block_rows);
        let p = net.params.len();
        let prior = options.weights.uses_sign().then(|| SignPrior::new(&cloud, options.domain));
        Trainer {
            net,
            adam,
            options,
            cloud,
            prior,
            pool: Mutex::new(Vec::new()),
            blocks: vec![vec![0.0; p]; n_blocks],
            grad: vec![0.0; p],
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.adam.t
    }

    /// The loss terms of `batch` and their gradient (kept in the trainer; see [`Trainer::gradient`]).
    pub fn loss_gradient(&mut self, batch: &Batch) -> LossTerms {
        let rows = self.options.block_rows;
        let size = batch.surface.len();
        let (net, pool, weights) = (&self.net, &self.pool, self.options.weights);
        let terms: Vec<LossTerms> = self.blocks[..size.div_ceil(rows)]
            .par_iter_mut()
            .enumerate()
            .map(|(i, g)| {
                let (a, b) = (i * rows, ((i + 1) * rows).min(size));
                let mut ws =
                    pool.lock().ok().and_then(|mut p| p.pop()).unwrap_or_else(|| Workspace::new(net.config, rows));
                g.fill(0.0);
                let t = ws.loss_gradient(net, &weights, size, batch.rows().slice(a, b), g);
                if let Ok(mut p) = pool.lock() {
                    p.push(ws);
                }
                t
            })
            .collect();
        let blocks = &self.blocks[..size.div_ceil(rows)];
        self.grad.par_chunks_mut(4096).enumerate().for_each(|(c, out)| {
            let (base, len) = (c * 4096, out.len());
            out.copy_from_slice(&blocks[0][base..base + len]);
            for b in &blocks[1..] {
                for (o, v) in out.iter_mut().zip(&b[base..base + len]) {
                    *o += v;
                }
            }
        });
        let mut total = LossTerms::default();
        for t in &terms {
            total.add(t);
        }
        total
    }

    /// The gradient of the last [`Trainer::loss_gradient`].
    pub fn gradient(&self) -> &[f32] {
        &self.grad
    }

    /// The next step's batch.
    pub fn batch(&self) -> Batch {
        let o = &self.options;
        Batch::draw(&self.cloud, self.prior.as_ref(), o.domain, o.batch, o.seed, self.adam.t)
    }

    /// One Adam step on the next batch; returns that batch's loss terms before the step.
    pub fn step(&mut self) -> LossTerms {
        let batch = self.batch();
        let terms = self.loss_gradient(&batch);
        self.adam.step(&mut self.net.params, &self.grad);
        terms
    }
}
