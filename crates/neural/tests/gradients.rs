//! The hand-derived passes against an independent f64 evaluation: ∇ₓf against forward-mode
//! tangents, and the training gradient (through ∇ₓf, i.e. second order) against central finite
//! differences of the f64 loss.

use neural::loss::LossWeights;
use neural::oracle;
use neural::pass::{Rows, Workspace};
use neural::{Siren, SirenConfig};

fn points(n: usize, seed: u32) -> Vec<f32> {
    (0..n * 3).map(|i| ((i as f32 + 0.5) * 0.618_034 + seed as f32 * 0.1).fract() * 2.0 - 1.0).collect()
}

#[test]
fn reverse_mode_gradient_matches_forward_tangents() {
    for (width, layers, omega0) in [(16, 3, 30.0), (7, 1, 30.0), (32, 4, 10.0)] {
        let net = Siren::new(SirenConfig { inputs: 3, width, layers, omega0 }, 3);
        let p64: Vec<f64> = net.params.iter().map(|&p| p as f64).collect();
        let pts = points(50, 1);
        let mut ws = Workspace::new(net.config, 64);
        let (f, g) = ws.forward_gradient(&net, &pts);
        for r in 0..50 {
            let x = [pts[3 * r] as f64, pts[3 * r + 1] as f64, pts[3 * r + 2] as f64];
            let (fe, ge) = oracle::value_gradient(&net, &p64, x);
            let scale = ge.iter().map(|v| v.abs()).fold(1.0, f64::max);
            assert!((f[r] as f64 - fe).abs() < 1e-5, "f {} vs {fe}", f[r]);
            for t in 0..3 {
                assert!((g[3 * r + t] as f64 - ge[t]).abs() < 2e-5 * scale, "{width}: g {} vs {}", g[3 * r + t], ge[t]);
            }
        }
    }
}

#[test]
fn training_gradient_matches_finite_differences_of_the_f64_loss() {
    let w = LossWeights::default();
    for (width, layers, omega0, rows) in [(8, 2, 30.0, 10), (6, 3, 30.0, 7), (5, 1, 15.0, 4)] {
        let net = Siren::new(SirenConfig { inputs: 3, width, layers, omega0 }, 11);
        let pts = points(rows, 2);
        let normals: Vec<f32> = (0..rows)
            .flat_map(|r| {
                let v = [pts[3 * r] + 0.3, pts[3 * r + 1] - 0.2, pts[3 * r + 2] + 0.5];
                let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                v.map(|c| c / l)
            })
            .collect();
        let surface: Vec<bool> = (0..rows).map(|r| r % 2 == 0).collect();
        // Off-surface rows: known outside, known inside, unknown in turn (the sign term's hinge
        // is active on the rows whose f disagrees).
        let signs: Vec<f32> = (0..rows).map(|r| if r % 2 == 0 { 0.0 } else { [1.0, -1.0, 0.0][r / 2 % 3] }).collect();
        let mut grad = vec![0.0; net.params.len()];
        let mut ws = Workspace::new(net.config, rows);
        let all = Rows { points: &pts, normals: &normals, surface: &surface, signs: &signs };
        let terms = ws.loss_gradient(&net, &w, rows, all, &mut grad);

        let p64: Vec<[f64; 3]> = (0..rows).map(|r| std::array::from_fn(|t| pts[3 * r + t] as f64)).collect();
        let n64: Vec<Option<[f64; 3]>> =
            (0..rows).map(|r| surface[r].then(|| std::array::from_fn(|t| normals[3 * r + t] as f64))).collect();
        let params: Vec<f64> = net.params.iter().map(|&p| p as f64).collect();
        let l0 = oracle::loss(&net, &params, &w, &p64, &n64, &signs);
        assert!((terms.total() - l0).abs() < 1e-4 * l0.abs().max(1.0), "{} vs {l0}", terms.total());
        let max_g = grad.iter().fold(0.0f32, |m, g| m.max(g.abs())) as f64;
        let h = 1e-6;
        let mut worst = 0.0f64;
        for i in 0..params.len() {
            let mut p = params.clone();
            p[i] += h;
            let up = oracle::loss(&net, &p, &w, &p64, &n64, &signs);
            p[i] -= 2.0 * h;
            let down = oracle::loss(&net, &p, &w, &p64, &n64, &signs);
            let fd = (up - down) / (2.0 * h);
            worst = worst.max((grad[i] as f64 - fd).abs());
        }
        assert!(worst < 2e-4 * max_g, "width {width}: worst {worst} of max {max_g}");
    }
}

#[test]
fn blocks_and_batches_add_up() {
    // One block of 12 rows and three of 4 give the same loss and gradient.
    let net = Siren::new(SirenConfig { inputs: 3, width: 16, layers: 2, omega0: 30.0 }, 5);
    let w = LossWeights::default();
    let pts = points(12, 3);
    let normals: Vec<f32> = (0..12).flat_map(|_| [0.0, 0.0, 1.0]).collect();
    let surface: Vec<bool> = (0..12).map(|r| r < 6).collect();
    let mut whole = vec![0.0; net.params.len()];
    let signs: Vec<f32> = (0..12).map(|r| if r < 6 { 0.0 } else { [1.0, -1.0][r % 2] }).collect();
    let all = Rows { points: &pts, normals: &normals, surface: &surface, signs: &signs };
    let t1 = Workspace::new(net.config, 12).loss_gradient(&net, &w, 12, all, &mut whole);
    let mut parts = vec![0.0; net.params.len()];
    let mut ws = Workspace::new(net.config, 4);
    let mut t2 = neural::LossTerms::default();
    for b in 0..3 {
        let t = ws.loss_gradient(&net, &w, 12, all.slice(4 * b, 4 * b + 4), &mut parts);
        t2.add(&t);
    }
    assert!((t1.total() - t2.total()).abs() < 1e-4 * t1.total());
    let m = whole.iter().fold(0.0f32, |m, g| m.max(g.abs()));
    for (a, b) in whole.iter().zip(&parts) {
        assert!((a - b).abs() < 1e-4 * m);
    }
}
