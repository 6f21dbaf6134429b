//! SIREN training steps on the CPU, the paper's network at widths 64, 128 and 256 with batches of
//! 5k surface + 5k uniform points on `armadillo_100k.xyz`: the figure the PyTorch peer
//! (`peers/siren_torch.py`, same architecture, batch and loss) is compared with. Also the block
//! size of the hand-written pass, and one forward query of 100k points.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::io::read_cloud;
use neural::pass::Workspace;
use neural::train::Batch;
use neural::{NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};
use std::hint::black_box;
use std::path::PathBuf;

fn cloud() -> NormalizedCloud {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/pointclouds/armadillo_100k.xyz");
    NormalizedCloud::new(&read_cloud(&p).unwrap_or_else(|e| panic!("{e}"))).unwrap()
}

fn bench(c: &mut Criterion) {
    let cloud = cloud();
    let mut g = c.benchmark_group("siren/train_step");
    g.sample_size(10);
    g.throughput(Throughput::Elements(10_000));
    let blocks: &[usize] =
        if std::env::var_os("SIREN_BLOCKS").is_some() { &[128, 256, 512, 1024, 2048] } else { &[512] };
    for width in [64, 128, 256] {
        for &block_rows in blocks {
            let net = Siren::new(SirenConfig { width, ..SirenConfig::default() }, 0);
            let mut t = Trainer::new(net, cloud.clone(), TrainOptions { block_rows, ..TrainOptions::default() });
            let name =
                if blocks.len() > 1 { format!("width_{width}/block_{block_rows}") } else { format!("width_{width}") };
            g.bench_function(name, |b| b.iter(|| black_box(t.step())));
        }
    }
    g.finish();

    let mut g = c.benchmark_group("siren/query");
    g.sample_size(10);
    g.throughput(Throughput::Elements(100_000));
    let net = Siren::new(SirenConfig::default(), 0);
    let pts = Batch::draw(&cloud, None, 1.0, 100_000, 1, 0).points;
    g.bench_function("width_256_100k", |b| {
        b.iter(|| {
            use rayon::prelude::*;
            let f: Vec<f32> = pts
                .par_chunks(3 * 1024)
                .map_init(|| Workspace::new(net.config, 1024), |ws, p| ws.forward(&net, p).to_vec())
                .flatten()
                .collect();
            black_box(f)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
