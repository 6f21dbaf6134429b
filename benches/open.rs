//! Open meshes against closed-mesh cost: on the shared open meshes (suzanne, the bottomless
//! teapot, the bunny scan) and, from `$LEVELSETS_DRAGON_DIR`, the Stanford dragon's four
//! resolutions (open scans), all threads:
//! - 10^6 random points in the box padded by a tenth of the diagonal, signed with the exact
//!   winding number (`winding`) and, on the same mesh and points, with ray parity (`parity`: what a
//!   closed mesh costs; its signs on an open mesh are not the answer), and `closest_points`;
//! - `grid_from_mesh/N`: what `levelsets sdf --samples-x N` does from a loaded mesh (topology, the
//!   BVH with `auto` signs, the bake);
//! - `build_bvh`: the tree alone, ours beside obvhs' own PLOC presets (the tree we start from).
//!
//! `LEVELSETS_OPEN_POINTS` (default 10^6) sets the point count, for quick runs.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::grid::bake::bake;
use geometry::io::read_mesh;
use geometry::mesh::sample::SplitMix64;
use geometry::query::point_mesh::ClosestHit;
use geometry::sign::SignMethod;
use geometry::{GridSpec, Mesh, MeshDistance, Topology};
use glam::Vec3;
use levelsets_bench::asset;
use obvhs::BvhBuildParams;
use obvhs::triangle::Triangle;
use std::hint::black_box;
use std::path::PathBuf;

/// `n` SplitMix64 points in `m`'s box padded by a tenth of its diagonal (`benches/report.py`'s
/// `splitmix_points` draws the same ones for the peers).
fn points(m: &Mesh, n: usize) -> Vec<Vec3> {
    let b = m.bounds().padded(0.1 * m.bounds().diagonal());
    let mut rng = SplitMix64(7);
    let mut r = || rng.next_f64() as f32;
    (0..n).map(|_| b.min + b.size() * Vec3::new(r(), r(), r())).collect()
}

/// The open meshes: the shared ones in `assets/`, then the dragon's resolutions when
/// `$LEVELSETS_DRAGON_DIR` names the unpacked package.
fn meshes() -> Vec<(String, Mesh)> {
    let mut out: Vec<(String, Mesh)> = ["suzanne.obj", "teapot_open.obj", "bunny_scan_res4_open.ply"]
        .into_iter()
        .map(|n| (n.to_string(), asset(n)))
        .collect();
    if let Ok(dir) = std::env::var("LEVELSETS_DRAGON_DIR") {
        for (name, file) in [
            ("dragon_res4", "dragon_vrip_res4.ply"),
            ("dragon_res3", "dragon_vrip_res3.ply"),
            ("dragon_res2", "dragon_vrip_res2.ply"),
            ("dragon_res1", "dragon_vrip.ply"),
        ] {
            let p = PathBuf::from(&dir).join(file);
            out.push((name.to_string(), read_mesh(&p).unwrap_or_else(|e| panic!("{e}"))));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let count: usize = std::env::var("LEVELSETS_OPEN_POINTS").ok().and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    for (name, m) in meshes() {
        let winding = MeshDistance::new(&m, SignMethod::Winding);
        let parity = MeshDistance::new(&m, SignMethod::Parity);
        let pts = points(&m, count);
        let mut out = vec![0.0; pts.len()];
        let mut hits = vec![ClosestHit::NONE; pts.len()];
        let mut g = c.benchmark_group(format!("open/{name}"));
        g.throughput(Throughput::Elements(pts.len() as u64));
        g.bench_function("points/winding", |b| b.iter(|| winding.signed_distances(&pts, &mut out)));
        g.bench_function("points/parity", |b| b.iter(|| parity.signed_distances(&pts, &mut out)));
        g.bench_function("points/closest_points", |b| b.iter(|| winding.closest_points(&pts, &mut hits)));
        for n in [64, 128] {
            let spec = GridSpec::for_bounds(&m.bounds(), n, None).expect("a grid");
            g.throughput(Throughput::Elements(spec.len().expect("fits") as u64));
            g.bench_function(format!("grid_from_mesh/{n}"), |b| {
                b.iter(|| {
                    let md = MeshDistance::with_topology(&m, SignMethod::Auto, &Topology::of(&m));
                    black_box(bake(&md, spec, false, &|_| {}))
                })
            });
        }
        g.throughput(Throughput::Elements(m.triangle_count() as u64));
        g.bench_function("build_bvh/ours", |b| b.iter(|| black_box(geometry::bvh::MeshBvh::new(&m))));
        let tris: Vec<Triangle> = (0..m.triangle_count())
            .map(|t| {
                let [a, b, c] = m.corners(t);
                Triangle { v0: a.into(), v1: b.into(), v2: c.into() }
            })
            .collect();
        // Our Morton builder's bare binary tree, to compare like with like with obvhs' presets.
        let boxes: Vec<obvhs::aabb::Aabb> = tris.iter().map(|t| t.aabb()).collect();
        g.bench_function("build_bvh/morton_binary", |b| {
            b.iter(|| black_box(geometry::bvh::morton_build::build(&boxes, 4)))
        });
        for (label, params) in [
            ("obvhs_fastest", BvhBuildParams::fastest_build()),
            ("obvhs_very_fast", BvhBuildParams::very_fast_build()),
            ("obvhs_fast", BvhBuildParams::fast_build()),
        ] {
            g.bench_function(format!("build_bvh/{label}"), |b| {
                b.iter(|| {
                    let mut t = std::time::Duration::ZERO;
                    black_box(obvhs::bvh2::builder::build_bvh2(&tris, params, &mut t))
                })
            });
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(10, 3);
    targets = bench
}
criterion_main!(benches);
