//! Fitting a cloud: a sphere's cloud within seconds gives φ(centre) ≈ −r and φ ≈ 0 on the
//! surface; training is deterministic; the model file round-trips and refuses corrupt bytes.

use glam::Vec3;
use neural::field::{Field, NeuralField};
use neural::model::{Header, Model, ModelError};
use neural::{NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};

/// 20k points on a sphere of radius 0.8 about (0.1, 0.2, -0.3), exact normals.
fn analytic_sphere() -> Vec<(Vec3, Vec3)> {
    let mut rng = geometry::mesh::sample::SplitMix64(9);
    (0..20_000)
        .map(|_| {
            let z = rng.next_f64() as f32 * 2.0 - 1.0;
            let a = rng.next_f64() as f32 * std::f32::consts::TAU;
            let s = (1.0 - z * z).sqrt();
            let n = Vec3::new(s * a.cos(), s * a.sin(), z);
            (Vec3::new(0.1, 0.2, -0.3) + 0.8 * n, n)
        })
        .collect()
}

/// ω0 = 10 and lr 5e-4: the paper's ω0 = 30 and 1e-4 need thousands of steps before the inside
/// is a distance (PyTorch's run of the same setting agrees), too long for a test.
fn trainer(width: usize, seed: u64) -> Trainer {
    let cloud = NormalizedCloud::new(&analytic_sphere()).unwrap();
    let net = Siren::new(SirenConfig { width, omega0: 10.0, ..SirenConfig::default() }, seed);
    Trainer::new(net, cloud, TrainOptions { batch: 2000, seed, lr: 5e-4, ..TrainOptions::default() })
}

#[test]
fn the_sphere_cloud_fits_in_seconds() {
    let cloud = analytic_sphere();
    let (centre, r) = (Vec3::new(0.1, 0.2, -0.3), 0.8);
    let mut t = trainer(64, 1);
    let first = t.step().total();
    let mut last = first;
    for _ in 0..1500 {
        last = t.step().total();
    }
    assert!(last < 0.1 * first, "loss {first} -> {last}");
    let field = NeuralField { net: t.net.clone(), normalization: t.cloud.normalization };
    let at_centre = field.values(&[centre])[0];
    // A fit is not a distance far from its data: within 20 % at the deepest point.
    assert!((at_centre + r).abs() < 0.2 * r, "φ(centre) = {at_centre}, r = {r}");
    let surface: Vec<Vec3> = cloud.iter().step_by(50).map(|(p, _)| *p).collect();
    let v = field.values(&surface);
    let mean = v.iter().map(|v| v.abs()).sum::<f32>() / v.len() as f32;
    assert!(mean < 0.01 * r, "mean |φ| on the surface {mean}");
    // Off the surface it behaves as a distance: φ(centre + 1.2 r·e) ≈ 0.2 r.
    let out = field.values(&[centre + Vec3::new(1.2 * r, 0.0, 0.0)])[0];
    assert!((out - 0.2 * r).abs() < 0.1 * r, "{out}");
}

#[test]
fn training_is_deterministic_whatever_the_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut t = trainer(32, 4);
            for _ in 0..5 {
                t.step();
            }
            t.net.params
        })
    };
    assert_eq!(run(1), run(2));
    assert_eq!(run(2), run(3));
}

#[test]
fn a_model_round_trips_and_corrupt_files_are_refused() {
    let mut t = trainer(16, 2);
    t.step();
    let header = Header {
        config: t.net.config,
        normalization: t.cloud.normalization,
        training: t.options,
        steps: t.steps(),
        final_loss: 1.5,
        optimizer: true,
    };
    let m = Model { header, net: t.net.clone(), adam: Some(t.adam.clone()) };
    let bytes = m.to_bytes();
    assert_eq!(Model::from_bytes(&bytes).unwrap(), m);
    let light = Model { adam: None, ..m.clone() };
    let lb = light.to_bytes();
    let back = Model::from_bytes(&lb).unwrap();
    assert!(back.adam.is_none() && back.net == m.net);

    assert_eq!(Model::from_bytes(b"P3 not a model"), Err(ModelError::NotAModel));
    assert!(matches!(
        Model::from_bytes(&bytes[..bytes.len() / 2]),
        Err(ModelError::Truncated(_) | ModelError::Checksum { .. })
    ));
    let mut flipped = bytes.clone();
    let i = flipped.len() - 100;
    flipped[i] ^= 0x10;
    assert!(matches!(Model::from_bytes(&flipped), Err(ModelError::Checksum { .. })));
    let mut v2 = bytes.clone();
    v2[8] = 2;
    assert_eq!(Model::from_bytes(&v2), Err(ModelError::Version(2)));
    for cut in [0, 7, 8, 12, 19, 20] {
        assert!(Model::from_bytes(&bytes[..cut]).is_err());
    }
}
