//! One Taubin λ|μ iteration and adjacency building on armadillo and bunny, and the memory-bandwidth
//! bound of the CSR sweep: a streaming kernel that moves the same bytes as one pass.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::Adjacency;
use geometry::smooth::taubin::{Mode, Schedule, Smoother};
use levelsets_bench::asset;
use rayon::prelude::*;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    for name in ["armadillo.off", "bunny.off"] {
        let m = asset(name);
        let mut g = c.benchmark_group(format!("taubin/{name}"));
        g.bench_function("adjacency", |b| b.iter(|| black_box(Adjacency::from_mesh(&m))));
        let adj = Adjacency::from_mesh(&m);
        // Bytes one pass must move at least: offsets and neighbour lists once, each position read
        // once and written once (neighbour gathers hit the cache: the ring is local).
        let bytes = (adj.offsets.len() * 4 + adj.neighbors.len() * 4 + m.vertex_count() * 12 * 2) as u64;
        let mut s = Smoother::new(&m.positions, adj.clone());
        g.throughput(Throughput::Bytes(2 * bytes));
        // One iteration inside a run (what `smooth` does; the positions are written back in the
        // input's order once per run) and one `step` (the window's: an iteration plus that
        // write-back).
        let constant = Schedule::constant(0.5);
        g.bench_function("lambda_mu_iteration", |b| {
            b.iter_custom(|n| {
                let t = std::time::Instant::now();
                s.run(Mode::Taubin, &constant, 0.53, n as usize);
                t.elapsed()
            })
        });
        g.bench_function("step_with_write_back", |b| b.iter(|| s.step(Mode::Taubin, 0.5, 0.53)));
        // The bound: the same bytes as two passes, streamed (read two arrays, write one) on all threads.
        let words = (bytes / 4) as usize;
        let src: Vec<u32> = (0..words * 2 / 3).map(|i| i as u32).collect();
        let mut dst = vec![0u32; words / 3];
        g.bench_function("stream_same_bytes_x2", |b| {
            b.iter(|| {
                for _ in 0..2 {
                    dst.par_chunks_mut(4096).zip(src.par_chunks(8192)).for_each(|(d, s)| {
                        for (x, pair) in d.iter_mut().zip(s.chunks_exact(2)) {
                            *x = pair[0].wrapping_add(pair[1]);
                        }
                    });
                }
                black_box(&dst);
            })
        });
        g.finish();
    }
    // Main-memory bandwidth with the same read/write mix, on a 192 MiB working set that no cache
    // holds: the bound for meshes too large for the cache.
    let mut g = c.benchmark_group("taubin/memory");
    let words = 48usize << 20;
    let src: Vec<u32> = (0..words * 2 / 3).map(|i| i as u32).collect();
    let mut dst = vec![0u32; words / 3];
    g.throughput(Throughput::Bytes(words as u64 * 4));
    g.sample_size(10);
    g.bench_function("stream_192MiB", |b| {
        b.iter(|| {
            dst.par_chunks_mut(1 << 16).zip(src.par_chunks(1 << 17)).for_each(|(d, s)| {
                for (x, pair) in d.iter_mut().zip(s.chunks_exact(2)) {
                    *x = pair[0].wrapping_add(pair[1]);
                }
            });
            black_box(&dst);
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(30, 2);
    targets = bench
}
criterion_main!(benches);
