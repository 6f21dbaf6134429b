//! GPU against CPU for the three operations, per-point records, sparse grids and SIREN training, labelled with the adapter's name. On lavapipe the
//! figures only show that it runs and how it scales; on a real GPU they are the targets' figures.

use compute::GpuContext;
use compute::bake::GpuBaker;
use compute::collide::{GpuCollider, GridStorage};
use compute::siren::GpuSiren;
use compute::taubin::GpuSmoother;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::sign::SignMethod;
use geometry::smooth::taubin::{Mode, Smoother};
use geometry::{Adjacency, GridSpec, MeshDistance, Placement};
use glam::Vec3;
use levelsets_bench::{asset, torus};
use neural::train::Batch;
use neural::{NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let ctx = match GpuContext::new() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("SKIPPED gpu benches: {e}");
            return;
        }
    };
    let adapter = ctx.info.name.replace(' ', "_");
    // benches/gpu.sh names the card and driver from this line.
    eprintln!(
        "ADAPTER\t{}\t{:?}\t{:?}\t{}\t{}",
        ctx.info.name, ctx.info.backend, ctx.info.device_type, ctx.info.driver, ctx.info.driver_info
    );
    let big: u32 = std::env::var("LEVELSETS_BENCH_GPU_SAMPLES").ok().and_then(|s| s.parse().ok()).unwrap_or(128);

    let a = asset("armadillo.off");
    let md = MeshDistance::new(&a, SignMethod::Parity);
    let baker = GpuBaker::new(&ctx, &md).unwrap();
    let mut g = c.benchmark_group(format!("gpu/{adapter}/bake_armadillo"));
    let mut sizes = vec![64, 128];
    if big > 128 {
        sizes.push(big);
    }
    for n in sizes {
        let spec = GridSpec::for_bounds(&a.bounds(), n, None).unwrap();
        g.throughput(Throughput::Elements(spec.len().unwrap() as u64));
        g.bench_function(format!("gpu/{n}"), |b| b.iter(|| black_box(baker.bake(spec, false).unwrap())));
        g.bench_function(format!("cpu/{n}"), |b| b.iter(|| black_box(bake(&md, spec, false, &|_| {}))));
    }
    g.finish();

    // Per-point records (`levelsets query --backend gpu`): 10^6 points, and 10^7 with the big
    // settings, in armadillo's box padded by a tenth of its diagonal.
    let mut g = c.benchmark_group(format!("gpu/{adapter}/query_armadillo"));
    g.sample_size(10);
    let counts: &[usize] = if big > 128 { &[1_000_000, 10_000_000] } else { &[1_000_000] };
    for &n in counts {
        let bx = a.bounds().padded(0.1 * a.bounds().diagonal());
        let mut rng = geometry::mesh::sample::SplitMix64(7);
        let mut r = || rng.next_f64() as f32;
        let pts: Vec<Vec3> = (0..n).map(|_| bx.min + bx.size() * Vec3::new(r(), r(), r())).collect();
        let mut recs = vec![geometry::distance::record::PointRecord::NONE; n];
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("gpu/{n}"), |b| b.iter(|| baker.records(&md, &pts, &mut recs).unwrap()));
        g.bench_function(format!("cpu/{n}"), |b| b.iter(|| md.records(&pts, &mut recs)));
    }
    g.finish();

    // Narrow-band sparse grids (`sdf --narrow-band 3`): the stored bricks' samples on the GPU
    // against the CPU, the plan (on the CPU in both) made once. 512, and 1024 and 2048 with the
    // big settings.
    let mut g = c.benchmark_group(format!("gpu/{adapter}/sparse_armadillo"));
    g.sample_size(10);
    let sizes: &[u32] = if big > 128 { &[512, 1024, 2048] } else { &[512] };
    for &n in sizes {
        use geometry::grid::sparse::bake::{fill_values, plan, prepare};
        let spec = GridSpec::for_bounds(&a.bounds(), n, None).unwrap();
        let p = plan(&md, spec, 8, 3.0 * spec.spacing);
        let sparse_md = prepare(MeshDistance::new(&a, SignMethod::Parity), &p);
        g.throughput(Throughput::Elements(p.stored.len() as u64 * 512));
        g.bench_function(format!("gpu/{n}"), |b| b.iter(|| black_box(baker.sparse_values(&p, &|_| {}).unwrap())));
        g.bench_function(format!("cpu/{n}"), |b| b.iter(|| black_box(fill_values(&sparse_md, &p, &|_| {}))));
    }
    g.finish();

    // 1M vertices of a torus moved into armadillo's grid.
    let b = torus(1000);
    let grid = bake(&md, GridSpec::for_bounds(&a.bounds(), 128, None).unwrap(), true, &|_| {});
    let pl = Placement::from_degrees(
        0.3 * a.bounds().diagonal() / b.bounds().diagonal(),
        Vec3::new(10.0, 0.0, 0.0),
        a.bounds().centre() - b.bounds().centre(),
    );
    let mut g = c.benchmark_group(format!("gpu/{adapter}/collide_1M_vertices"));
    g.throughput(Throughput::Elements(b.vertex_count() as u64));
    for storage in [GridStorage::Buffer, GridStorage::Texture] {
        let gc = GpuCollider::with_storage(&ctx, &grid, a.bounds(), &b, storage).unwrap();
        g.bench_function(format!("gpu_{storage:?}_totals"), |bch| {
            bch.iter(|| black_box(gc.query_totals(&pl, Interp::Trilinear, 1.0).unwrap()))
        });
    }
    let mut sc = SdfCollider::new(grid.clone(), a.bounds(), &b);
    let mut con = SdfContact::default();
    g.bench_function("cpu", |bch| bch.iter(|| sc.query(&pl, Interp::Trilinear, 1.0, &mut con)));
    g.finish();

    // One λ|μ iteration on 1M vertices; 20 iterations per sample, submitted together.
    let adj = Adjacency::from_mesh(&b);
    let mut gs = GpuSmoother::new(&ctx, &b.positions, &adj).unwrap();
    let mut cs = Smoother::new(&b.positions, adj);
    let mut g = c.benchmark_group(format!("gpu/{adapter}/taubin_1M_vertices_x20"));
    g.throughput(Throughput::Elements(20 * b.vertex_count() as u64));
    g.bench_function("gpu", |bch| {
        bch.iter(|| {
            for _ in 0..20 {
                gs.step(Mode::Taubin, 0.5, 0.53);
            }
            gs.finish().unwrap();
        })
    });
    g.bench_function("cpu", |bch| bch.iter(|| (0..20).for_each(|_| cs.step(Mode::Taubin, 0.5, 0.53))));
    g.finish();

    // SIREN training steps (5k surface + 5k uniform points) at the peer's widths. On a software
    // adapter only width 64 runs (a step takes seconds there).
    let cloud = siren_cloud();
    let prior = neural::prior::SignPrior::new(&cloud, TrainOptions::ROBUST_DOMAIN);
    let software = ctx.info.device_type == wgpu::DeviceType::Cpu;
    let widths: &[usize] = if software { &[64] } else { &[64, 128, 256] };
    let mut g = c.benchmark_group(format!("gpu/{adapter}/siren_train_step"));
    g.throughput(Throughput::Elements(10_000));
    for &width in widths {
        let net = Siren::new(SirenConfig { width, ..SirenConfig::default() }, 0);
        let mut gpu = GpuSiren::new(&ctx, &net, 10_000, 1e-4).unwrap();
        let mut step = 0;
        g.bench_function(format!("gpu/width_{width}"), |bch| {
            bch.iter(|| {
                let batch = Batch::draw(&cloud, Some(&prior), TrainOptions::ROBUST_DOMAIN, 10_000, 0, step);
                step += 1;
                black_box(gpu.step(&batch).unwrap())
            })
        });
        let mut t = Trainer::new(net, cloud.clone(), TrainOptions::default());
        g.bench_function(format!("cpu/width_{width}"), |bch| bch.iter(|| black_box(t.step())));
    }
    g.finish();
}

fn siren_cloud() -> NormalizedCloud {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/pointclouds/armadillo_100k.xyz");
    NormalizedCloud::new(&geometry::io::read_cloud(&p).unwrap()).unwrap()
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(10, 3);
    targets = bench
}
criterion_main!(benches);
