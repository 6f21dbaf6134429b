//! The GPU SIREN against the CPU passes: query values within 1e-5, the loss terms and the
//! gradient of a batch (through ∇ₓf: second order), and a few training steps. Skips without an
//! adapter, fails instead when LEVELSETS_REQUIRE_GPU=1 (CI, on lavapipe).

mod common;
use common::gpu;
use compute::siren::GpuSiren;
use glam::Vec3;
use neural::pass::Workspace;
use neural::{NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};

/// An oriented cloud on a torus-like blob, for batches.
fn cloud() -> NormalizedCloud {
    let pts: Vec<(Vec3, Vec3)> = (0..3000)
        .map(|i| {
            let (u, v) = (i as f32 * 0.618_034 * std::f32::consts::TAU, i as f32 * 0.414_214 * std::f32::consts::TAU);
            let n = Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
            (Vec3::new((1.0 + 0.4 * v.cos()) * u.cos(), (1.0 + 0.4 * v.cos()) * u.sin(), 0.4 * v.sin()), n)
        })
        .collect();
    NormalizedCloud::new(&pts).unwrap()
}

#[test]
fn queries_match_the_cpu_within_1e_5() {
    let Some(ctx) = gpu() else { return };
    for (width, layers) in [(64, 3), (256, 3), (33, 2)] {
        let net = Siren::new(SirenConfig { width, layers, ..SirenConfig::default() }, 5);
        let pts: Vec<f32> = (0..3 * 5000).map(|i| ((i as f32 * 0.754_877_7).fract() * 2.0 - 1.0) * 1.1).collect();
        let mut g = GpuSiren::new(&ctx, &net, 4096, 1e-4).unwrap();
        let gv = g.query(&pts).unwrap();
        let mut ws = Workspace::new(net.config, 5000);
        let cv = ws.forward(&net, &pts);
        let worst = gv.iter().zip(cv).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst <= 1e-5, "width {width}: worst |Δf| {worst}");
    }
}

#[test]
fn loss_gradient_and_steps_match_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let cloud = cloud();
    // Several workgroups of 256 points and a partial last one (on lavapipe every pass costs in
    // proportion to the batch).
    const BATCH: usize = 1500;
    for width in [32, 128] {
        let net = Siren::new(SirenConfig { width, ..SirenConfig::default() }, 7);
        // The default (robust) loss: the sign term is on, and the batch carries known signs.
        let mut cpu =
            Trainer::new(net.clone(), cloud.clone(), TrainOptions { batch: BATCH, seed: 2, ..TrainOptions::default() });
        let batch = cpu.batch();
        assert!(batch.signs.contains(&1.0) && batch.signs.contains(&-1.0), "the prior knows signs both ways");
        let ct = cpu.loss_gradient(&batch);
        assert!(ct.sign > 0.0, "the untrained field contradicts some known signs");
        let mut g = GpuSiren::new(&ctx, &net, BATCH, 1e-4).unwrap();
        let gt = g.loss_gradient(&batch).unwrap();
        assert!((ct.total() - gt.total()).abs() < 1e-4 * ct.total(), "{ct:?} vs {gt:?}");
        let gg = g.gradient().unwrap();
        let cg = cpu.gradient();
        let max = cg.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let worst = gg.iter().zip(cg).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-3 * max, "width {width}: worst |Δ∇| {worst} of {max}");

        // Five steps each: the losses track each other and the parameters stay close.
        let mut g = GpuSiren::new(&ctx, &net, BATCH, 1e-4).unwrap();
        for step in 0..5 {
            let b = cpu.batch();
            let c = cpu.step().total();
            let gl = g.step(&b).unwrap().total();
            assert!((c - gl).abs() < 1e-3 * c, "step {step}: {c} vs {gl}");
        }
        let gp = g.params().unwrap();
        let dp = gp.iter().zip(&cpu.net.params).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        // Five Adam steps move a parameter by at most 5·lr; a gradient sign flip costs 2·lr.
        assert!(dp < 1e-4, "width {width}: parameters differ by {dp}");
    }
}
