//! The Rust peers in the same criterion run as ours: `mesh_to_sdf` 0.4 (`generate_grid_sdf`,
//! raycast signs, its own threads) on the samples of our grid at samples-x 64 and 128 of
//! armadillo and bunny, and `parry3d` 0.31 (containment by projection onto an oriented `TriMesh`,
//! all threads through rayon) on the containment bench's 10,242 points. Each `mesh_to_sdf` grid
//! is written to `target/rust_peers/` as float32 `.npy` for the report's exactness check.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::GridSpec;
use geometry::io::npy_f32_bytes;
use levelsets_bench::{asset, containment_points};
use parry3d::query::PointQuery;
use parry3d::shape::{TriMesh, TriMeshFlags};
use rayon::prelude::*;
use std::hint::black_box;
use std::path::PathBuf;

fn bench(c: &mut Criterion) {
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/rust_peers");
    std::fs::create_dir_all(&out).expect("target/rust_peers");
    for name in ["armadillo.off", "bunny.off"] {
        let m = asset(name);
        let verts: Vec<[f32; 3]> = m.positions.iter().map(|p| p.to_array()).collect();
        let idx: Vec<u32> = m.triangles.iter().flatten().copied().collect();
        let mut g = c.benchmark_group(format!("rust_peers/{name}"));
        for n in [64, 128] {
            let spec = GridSpec::for_bounds(&m.bounds(), n, None).expect("a grid");
            g.throughput(Throughput::Elements(spec.len().expect("fits") as u64));
            let d = spec.dims;
            let dims = [d.x as usize, d.y as usize, d.z as usize];
            // Cell "centres" at our samples: origin + spacing·(i, j, k), x slowest as ours.
            let grid = mesh_to_sdf::Grid::new(spec.origin.to_array(), [spec.spacing; 3], dims);
            let mut last = Vec::new();
            g.bench_function(format!("mesh_to_sdf_raycast/{n}"), |b| {
                b.iter(|| {
                    last = mesh_to_sdf::generate_grid_sdf(
                        &verts,
                        mesh_to_sdf::Topology::TriangleList(Some(&idx)),
                        &grid,
                        mesh_to_sdf::SignMethod::Raycast,
                    )
                })
            });
            // Empty when a filter left this one out.
            if !last.is_empty() {
                let file = out.join(format!("mesh_to_sdf_{name}_{n}.npy"));
                std::fs::write(&file, npy_f32_bytes(&last, &dims)).expect("the peer's grid");
            }
        }
        g.finish();
    }
    let a = asset("armadillo.off");
    let pts = containment_points(&a);
    let verts: Vec<parry3d::math::Vector> =
        a.positions.iter().map(|p| parry3d::math::Vector::new(p.x, p.y, p.z)).collect();
    let mesh = TriMesh::with_flags(verts, a.triangles.clone(), TriMeshFlags::ORIENTED).expect("a TriMesh");
    let q: Vec<parry3d::math::Vector> = pts.iter().map(|p| parry3d::math::Vector::new(p.x, p.y, p.z)).collect();
    let mut g = c.benchmark_group("rust_peers/armadillo_contains");
    g.throughput(Throughput::Elements(q.len() as u64));
    g.bench_function("parry3d_project_solid_all_threads", |b| {
        b.iter(|| black_box(q.par_iter().filter(|p| mesh.project_local_point(**p, true).is_inside).count()))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(10, 3);
    targets = bench
}
criterion_main!(benches);
