//! Per-point records at the cost of the distance, scenes and refit (all threads):
//! - `query/<mesh>/signed_distance` and `/records`: 10^6 random points in the box padded by a
//!   tenth of its diagonal, the distance alone and the whole record (closest point, triangle,
//!   barycentrics, normal) on the same points, on a closed mesh (parity) and open ones (winding);
//! - `query/scene/records`: armadillo and eight placed spheres under the two-level tree, against
//!   `query/scene/armadillo_alone` and `query/scene/flattened` (the nine as one mesh) on the
//!   same points;
//! - `refit/<mesh>`: `MeshBvh::refit` and `MeshDistance::refit` to moved vertices against the
//!   fresh builds they replace, and the scene's `set_placement` (the top level only).
//!
//! `LEVELSETS_QUERY_POINTS` (default 10^6) sets the point count, for quick runs.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::bvh::MeshBvh;
use geometry::distance::record::PointRecord;
use geometry::mesh::sample::SplitMix64;
use geometry::scene::Scene;
use geometry::sign::SignMethod;
use geometry::{Mesh, MeshDistance, Placement};
use glam::Vec3;
use levelsets_bench::asset;
use std::hint::black_box;

fn points(lo: Vec3, hi: Vec3, n: usize) -> Vec<Vec3> {
    let pad = 0.1 * (hi - lo).length();
    let (lo, hi) = (lo - Vec3::splat(pad), hi + Vec3::splat(pad));
    let mut rng = SplitMix64(7);
    let mut r = || rng.next_f64() as f32;
    (0..n).map(|_| lo + (hi - lo) * Vec3::new(r(), r(), r())).collect()
}

/// `m` with every vertex moved a little (a smoothing step's worth).
fn nudged(m: &Mesh) -> Mesh {
    let mut out = m.clone();
    let d = 1e-3 * m.bounds().diagonal();
    for (k, p) in out.positions.iter_mut().enumerate() {
        *p += Vec3::splat(d * ((k as f32) * 0.37).sin());
    }
    out
}

fn bench(c: &mut Criterion) {
    let count: usize = std::env::var("LEVELSETS_QUERY_POINTS").ok().and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    for name in ["armadillo.off", "bunny_scan_res4_open.ply", "teapot_open.obj"] {
        let m = asset(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let b = m.bounds();
        let pts = points(b.min, b.max, count);
        let (mut d, mut recs) = (vec![0.0; pts.len()], vec![PointRecord::NONE; pts.len()]);
        let mut g = c.benchmark_group(format!("query/{name}"));
        g.throughput(Throughput::Elements(pts.len() as u64));
        g.bench_function("signed_distance", |b| b.iter(|| md.signed_distances(&pts, &mut d)));
        g.bench_function("records", |b| b.iter(|| md.records(&pts, &mut recs)));
        g.finish();

        let moved = nudged(&m);
        let mut g = c.benchmark_group(format!("refit/{name}"));
        g.sample_size(10);
        let mut bvh = MeshBvh::new(&m);
        g.bench_function("bvh_refit", |b| b.iter(|| black_box(bvh.refit(&moved).expect("the same mesh"))));
        g.bench_function("bvh_build", |b| b.iter(|| black_box(MeshBvh::new(&moved))));
        let mut refit = MeshDistance::new(&m, SignMethod::Auto);
        g.bench_function("distance_refit", |b| b.iter(|| black_box(refit.refit(&moved).expect("the same mesh"))));
        g.bench_function("distance_build", |b| b.iter(|| black_box(MeshDistance::new(&moved, SignMethod::Auto))));
        g.finish();
    }

    let (arm, ball) = (asset("armadillo.off"), asset("sphere_642.obj"));
    let (ab, bb) = (arm.bounds(), ball.bounds());
    let mut scene = Scene::new();
    let a = scene.add_mesh(MeshDistance::new(&arm, SignMethod::Auto));
    let s = scene.add_mesh(MeshDistance::new(&ball, SignMethod::Auto));
    scene.add_instance(a, Placement::default());
    let scale = 0.15 * ab.diagonal() / bb.diagonal();
    let place = |k: usize, turn: f32| {
        let dir = Vec3::new((k as f32 * 0.785).cos(), (k as f32 * 0.785).sin(), 0.0);
        Placement::from_degrees(
            scale,
            Vec3::new(0.0, 0.0, 10.0 * k as f32 + turn),
            ab.centre() - bb.centre() + 0.6 * ab.diagonal() * dir,
        )
    };
    for k in 0..8 {
        scene.add_instance(s, place(k, 0.0));
    }
    let (mut lo, mut hi) = (ab.min, ab.max);
    for k in 0..8 {
        let c = place(k, 0.0).translation + bb.centre();
        lo = lo.min(c - Vec3::splat(scale * bb.diagonal()));
        hi = hi.max(c + Vec3::splat(scale * bb.diagonal()));
    }
    let pts = points(lo, hi, count);
    let alone = MeshDistance::new(&arm, SignMethod::Auto);
    // The same nine placed as one mesh (what a user without scenes would build, and rebuild
    // whenever one moves).
    let placed: Vec<(u32, Placement)> =
        std::iter::once((0, Placement::default())).chain((0..8).map(|k| (1, place(k, 0.0)))).collect();
    let flat = MeshDistance::new(&Scene::flatten(&[arm.clone(), ball.clone()], &placed), SignMethod::Auto);
    let mut recs = vec![PointRecord::NONE; pts.len()];
    let mut g = c.benchmark_group("query/scene");
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function("records", |b| b.iter(|| scene.records(&pts, &mut recs)));
    g.bench_function("armadillo_alone", |b| b.iter(|| alone.records(&pts, &mut recs)));
    g.bench_function("flattened", |b| b.iter(|| flat.records(&pts, &mut recs)));
    g.finish();
    let mut g = c.benchmark_group("refit/scene");
    let mut turn = 0.0;
    g.bench_function("set_placement", |b| {
        b.iter(|| {
            turn += 1.0;
            scene.set_placement(3, place(3, turn));
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(10, 3);
    targets = bench
}
criterion_main!(benches);
