//! Narrow-band sparse grids (`sdf --narrow-band 3`) on armadillo (closed, parity) and the open
//! teapot (winding numbers), all threads: the plan (which bricks hold the band) and the fill
//! (the stored bricks' samples) apart, at samples-x 256 and 512, beside the dense bake at 256
//! (what a sparse grid of the same resolution saves). The whole-process comparison with
//! OpenVDB's meshToLevelSet is `benches/peers/sparse_openvdb.py`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::grid::bake::bake;
use geometry::grid::sparse::bake::{fill_values, plan, prepare};
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance};
use levelsets_bench::asset;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    for name in ["armadillo.off", "teapot_open.obj"] {
        let m = asset(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let mut g = c.benchmark_group(format!("sparse/{name}"));
        for n in [256, 512] {
            let spec = GridSpec::for_bounds(&m.bounds(), n, None).unwrap();
            let band = 3.0 * spec.spacing;
            let p = plan(&md, spec, 8, band);
            // As the CLI fills it on the CPU (with the occupancy grid from enough bricks).
            let md = prepare(MeshDistance::new(&m, SignMethod::Auto), &p);
            g.throughput(Throughput::Elements(p.stored.len() as u64 * 512));
            g.bench_function(format!("plan/{n}"), |b| b.iter(|| black_box(plan(&md, spec, 8, band))));
            g.bench_function(format!("fill/{n}"), |b| b.iter(|| black_box(fill_values(&md, &p, &|_| {}))));
        }
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&m.bounds(), 256, None).unwrap();
        g.throughput(Throughput::Elements(spec.len().unwrap() as u64));
        g.bench_function("dense/256", |b| b.iter(|| black_box(bake(&md, spec, false, &|_| {}))));
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(10, 3);
    targets = bench
}
criterion_main!(benches);
