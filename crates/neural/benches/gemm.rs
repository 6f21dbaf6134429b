//! The GEMM crate under the hand-written passes: `gemm` (with its x86-v4 AVX-512 kernels) against
//! `matrixmultiply`, single-threaded, on the products of one 512-row block of the paper's
//! width-256 network (`neural::pass`): Z = H·Wᵀ, G = A·W, and the weight gradient Aᵀ·Ḡ.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neural::linalg::{Mat, matmul};
use std::hint::black_box;

fn data(n: usize, seed: u32) -> Vec<f32> {
    (0..n)
        .map(|i| ((i as u32).wrapping_mul(2_654_435_761).wrapping_add(seed) >> 8) as f32 / (1u32 << 24) as f32 - 0.5)
        .collect()
}

/// c = a·b with matrixmultiply, the same strides as `matmul`.
#[allow(clippy::too_many_arguments)]
fn mm(
    c: &mut [f32],
    m: usize,
    k: usize,
    n: usize,
    a: &[f32],
    (ars, acs): (isize, isize),
    b: &[f32],
    (brs, bcs): (isize, isize),
) {
    assert!(c.len() >= m * n);
    // SAFETY: the strides address a (m·k elements), b (k·n) and c (m·n) within their slices.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            ars,
            acs,
            b.as_ptr(),
            brs,
            bcs,
            0.0,
            c.as_mut_ptr(),
            n as isize,
            1,
        )
    }
}

fn bench(c: &mut Criterion) {
    let (rows, w) = (512, 256);
    let h = data(rows * w, 1);
    let wt = data(w * w, 2);
    let mut out = vec![0.0; rows * w];
    let mut g = c.benchmark_group("gemm/block_512_width_256");
    g.throughput(Throughput::Elements((2 * rows * w * w) as u64));
    g.bench_function("gemm/forward_H_Wt", |b| {
        b.iter(|| matmul(&mut out, Mat::new(&h, rows, w), Mat::new(&wt, w, w).t(), false))
    });
    g.bench_function("matrixmultiply/forward_H_Wt", |b| {
        b.iter(|| mm(&mut out, rows, w, w, &h, (w as isize, 1), &wt, (1, w as isize)))
    });
    g.bench_function("gemm/gradient_A_W", |b| {
        b.iter(|| matmul(&mut out, Mat::new(&h, rows, w), Mat::new(&wt, w, w), false))
    });
    g.bench_function("matrixmultiply/gradient_A_W", |b| {
        b.iter(|| mm(&mut out, rows, w, w, &h, (w as isize, 1), &wt, (w as isize, 1)))
    });
    let mut gw = vec![0.0; w * w];
    g.bench_function("gemm/weights_At_G", |b| {
        b.iter(|| matmul(&mut gw, Mat::new(&h, rows, w).t(), Mat::new(&h, rows, w), true))
    });
    g.bench_function("matrixmultiply/weights_At_G", |b| {
        b.iter(|| mm(&mut gw, w, rows, w, &h, (1, w as isize), &h, (w as isize, 1)))
    });
    g.finish();
    black_box((out, gw));
}

criterion_group!(benches, bench);
criterion_main!(benches);
