//! Whole-grid SDF on armadillo and bunny at samples-x 64 and 128, all threads: exact (BVH, parity
//! signs; also in packets of eight and one search per sample, what CPUs without AVX-512F run),
//! exact with winding-number signs, and the study's nearest-vertex approximation; exact signed
//! distances at 10^5 random points.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::baseline::nearest_vertex::{NearestVertex, bake_nearest_vertex};
use geometry::grid::bake::{Search, bake, bake_with};
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance};
use glam::Vec3;
use levelsets_bench::asset;
use rayon::prelude::*;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    for name in ["armadillo.off", "bunny.off"] {
        let m = asset(name);
        let parity = MeshDistance::new(&m, SignMethod::Parity);
        let winding = MeshDistance::new(&m, SignMethod::Winding);
        let nv = NearestVertex::new(&m);
        let mut g = c.benchmark_group(format!("sdf/{name}"));
        g.bench_function("build_bvh", |b| b.iter(|| black_box(MeshDistance::new(&m, SignMethod::Parity))));
        for n in [64, 128] {
            let spec = GridSpec::for_bounds(&m.bounds(), n, None).unwrap();
            g.throughput(Throughput::Elements(spec.len().unwrap() as u64));
            g.bench_function(format!("exact_parity/{n}"), |b| {
                b.iter(|| black_box(bake(&parity, spec, false, &|_| {})))
            });
            for (label, search) in
                [("descent", Search::Descent), ("packets8", Search::Packets(8)), ("one_by_one", Search::OneByOne)]
            {
                g.bench_function(format!("exact_parity_{label}/{n}"), |b| {
                    b.iter(|| black_box(bake_with(&parity, spec, false, &|_| {}, search)))
                });
            }
            g.bench_function(format!("exact_parity_vff/{n}"), |b| {
                b.iter(|| black_box(bake(&parity, spec, true, &|_| {})))
            });
            g.bench_function(format!("exact_winding/{n}"), |b| {
                b.iter(|| black_box(bake(&winding, spec, false, &|_| {})))
            });
            // What `levelsets sdf` and the Python `sdf_grid` do from a loaded mesh: topology,
            // the BVH with `auto` signs, the bake (the Python call's overhead is measured
            // against this).
            g.bench_function(format!("grid_from_mesh/{n}"), |b| {
                b.iter(|| {
                    let spec = GridSpec::for_bounds(&m.bounds(), n, None).unwrap();
                    let md = MeshDistance::with_topology(&m, SignMethod::Auto, &geometry::Topology::of(&m));
                    black_box(bake(&md, spec, false, &|_| {}))
                })
            });
            g.bench_function(format!("nearest_vertex/{n}"), |b| {
                b.iter(|| black_box(bake_nearest_vertex(&nv, spec, false, &|_| {})))
            });
        }
        // 10^5 random points in the box padded by a tenth of the diagonal (peers.py's `points`
        // part times the peers on such points): in packets along a Morton curve, and one query
        // at a time on all threads.
        let b = m.bounds().padded(0.1 * m.bounds().diagonal());
        let mut rng = geometry::mesh::sample::SplitMix64(7);
        let mut r = || rng.next_f64() as f32;
        let pts: Vec<Vec3> = (0..100_000).map(|_| b.min + b.size() * Vec3::new(r(), r(), r())).collect();
        let mut out = vec![0.0; pts.len()];
        g.throughput(Throughput::Elements(pts.len() as u64));
        g.bench_function("points_1e5_random", |bch| bch.iter(|| parity.signed_distances(&pts, &mut out)));
        g.bench_function("points_1e5_random_one_by_one", |bch| {
            bch.iter(|| black_box(pts.par_iter().map(|p| parity.signed(*p).distance).collect::<Vec<f32>>()))
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(10, 3);
    targets = bench
}
criterion_main!(benches);
