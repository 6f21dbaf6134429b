//! The robust defaults: a sphere's and a torus's cloud fit with the default network and loss in
//! a hundred steps reach an inside IoU of 0.95 against the analytic shape with no ghosts; the
//! ghost check, which needs no mesh, fires on a fit with the paper's loss of a shape with thin
//! parts (the triceratops' horns) that really has ghosts, and stays quiet on the robust fit of
//! the same cloud.

use geometry::io::read_mesh;
use geometry::mesh::sample::{SplitMix64, sample_surface};
use glam::Vec3;
use neural::field::{Field, NeuralField};
use neural::prior::GhostCheck;
use neural::{NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};

/// `n` points of a parametrised surface with their outward normals, drawn uniformly in (u, v).
fn cloud(n: usize, surface: impl Fn(f32, f32) -> (Vec3, Vec3)) -> Vec<(Vec3, Vec3)> {
    let mut rng = SplitMix64(5);
    (0..n).map(|_| surface(rng.next_f64() as f32, rng.next_f64() as f32)).collect()
}

fn fit(raw: &[(Vec3, Vec3)], config: SirenConfig, options: TrainOptions, steps: usize) -> (NeuralField, Trainer) {
    let cloud = NormalizedCloud::new(raw).unwrap();
    let mut t = Trainer::new(Siren::new(config, 0), cloud, options);
    for _ in 0..steps {
        t.step();
    }
    (NeuralField { net: t.net.clone(), normalization: t.cloud.normalization }, t)
}

/// Inside IoU and ghost share (outside, farther than 5 % of the diagonal from the surface, called
/// inside) of `field` on 50k uniform points in `lo..hi`, against the analytic SDF `sdf`.
fn iou_and_ghosts(field: &NeuralField, lo: Vec3, hi: Vec3, sdf: impl Fn(Vec3) -> f32) -> (f64, f64) {
    let mut rng = SplitMix64(11);
    let pts: Vec<Vec3> = (0..50_000)
        .map(|_| lo + (hi - lo) * Vec3::new(rng.next_f64() as f32, rng.next_f64() as f32, rng.next_f64() as f32))
        .collect();
    let phi = field.values(&pts);
    let diag = (hi - lo).length() / 1.1;
    let (mut both, mut either, mut ghosts) = (0, 0, 0);
    for (p, f) in pts.iter().zip(&phi) {
        let d = sdf(*p);
        let (t, q) = (d < 0.0, *f < 0.0);
        both += (t && q) as usize;
        either += (t || q) as usize;
        ghosts += (q && !t && d > 0.05 * diag) as usize;
    }
    (both as f64 / either as f64, ghosts as f64 / pts.len() as f64)
}

/// A shape: its name, cloud, analytic SDF and the box the sign figures sample.
type Case = (&'static str, Vec<(Vec3, Vec3)>, Box<dyn Fn(Vec3) -> f32>, Vec3, Vec3);

#[test]
fn default_fits_of_a_sphere_and_a_torus_reach_iou_0_95_without_ghosts() {
    let tau = std::f32::consts::TAU;
    let c = Vec3::new(0.3, -0.2, 0.1);
    let sphere = cloud(20_000, |u, v| {
        let z = 2.0 * u - 1.0;
        let s = (1.0 - z * z).sqrt();
        let n = Vec3::new(s * (tau * v).cos(), s * (tau * v).sin(), z);
        (c + 0.7 * n, n)
    });
    let (big, small) = (0.8, 0.3);
    let torus = cloud(20_000, |u, v| {
        let (a, b) = (tau * u, tau * v);
        let n = Vec3::new(b.cos() * a.cos(), b.cos() * a.sin(), b.sin());
        (Vec3::new(big * a.cos(), big * a.sin(), 0.0) + small * n, n)
    });
    let cases: [Case; 2] = [
        ("sphere", sphere, Box::new(move |p: Vec3| (p - c).length() - 0.7), c - 0.77, c + 0.77),
        (
            "torus",
            torus,
            Box::new(move |p: Vec3| Vec3::new(p.truncate().length() - big, p.z, 0.0).length() - small),
            Vec3::new(-1.21, -1.21, -0.41),
            Vec3::new(1.21, 1.21, 0.41),
        ),
    ];
    for (name, raw, sdf, lo, hi) in cases {
        let (field, _) = fit(&raw, SirenConfig::default(), TrainOptions::default(), 100);
        let (iou, ghosts) = iou_and_ghosts(&field, lo, hi, sdf);
        eprintln!("{name}: inside IoU {iou:.4}, ghosts {ghosts}");
        assert!(iou >= 0.95, "{name}: inside IoU {iou}");
        assert!(ghosts <= 1e-3, "{name}: {ghosts} of the box are ghosts");
    }
}

#[test]
fn the_ghost_check_fires_on_a_haunted_paper_fit_and_not_on_the_robust_one() {
    let mesh =
        read_mesh(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/triceratops.off")).unwrap();
    let raw = sample_surface(&mesh, 30_000, 3);
    let config = SirenConfig { width: 64, ..SirenConfig::default() };
    let check = |field: &NeuralField, t: &Trainer| -> (GhostCheck, f64) {
        let prior = neural::prior::SignPrior::new(&t.cloud, TrainOptions::ROBUST_DOMAIN);
        let corners: Vec<Vec3> =
            prior.corners().iter().map(|c| t.cloud.normalization.inverse(Vec3::from(*c))).collect();
        let g = prior.ghosts(&field.values(&corners));
        // The independent answer: ghosts against the mesh's exact signed distance.
        let q = neural::quality::against_mesh(field, &mesh, None, 32).unwrap();
        (g, q.ghost_fraction)
    };
    let (paper, tp) = fit(&raw, config, TrainOptions::paper(), 300);
    let (g, truth) = check(&paper, &tp);
    eprintln!("paper: {g:?}, ghosts by the mesh {truth}");
    assert!(truth > 1e-3, "the paper's fit has ghosts by the mesh: {truth}");
    assert!(g.haunted() && g.far_crossings > 0, "the check misses them: {g:?}");
    let (robust, tr) = fit(&raw, config, TrainOptions::default(), 300);
    let (g, truth) = check(&robust, &tr);
    eprintln!("robust: {g:?}, ghosts by the mesh {truth}");
    assert!(truth <= 1e-3, "the robust fit has ghosts by the mesh: {truth}");
    assert!(!g.haunted(), "the check fires on a good fit: {g:?}");
}
