//! Mesh-to-mesh distance (the surfaces' exact distance and witnesses) and the pair query's
//! depth and contacts, B against armadillo: B scaled to a fifth of A's diagonal, apart from A
//! by 2 % of A's diagonal, grazing it (10⁻⁵) or crossing its surface; cold (no witnesses
//! kept) and warm (a physics-like walk of small steps, each query starting from the last
//! one's witnesses).
//! coal's and python-fcl's OBBRSS distance are timed on the same placements by
//! `benches/peers/distance_peers.py` (Python, every library in one process; the report's
//! `distance` part).

use criterion::{Criterion, criterion_group, criterion_main};
use geometry::collide::pair::MeshPair;
use geometry::query::mesh_mesh::{PairScratch, mesh_distance};
use geometry::sign::SignMethod;
use geometry::{Mesh, Placement};
use glam::Vec3;
use levelsets_bench::asset;
use std::hint::black_box;

/// B scaled to a fifth of A's diagonal, rotated, its box centre on the ray from A's box centre
/// through A's vertex 1000, moved out along it until the surfaces are `gap` apart (or crossing
/// for a negative `gap`: then B's centre is on that vertex).
pub fn placement(pair: &mut MeshPair, a: &Mesh, b: &Mesh, gap: f32) -> Placement {
    let scale = 0.2 * a.bounds().diagonal() / b.bounds().diagonal();
    let rotation_deg = Vec3::new(20.0, 30.0, 40.0);
    let at = |t: Vec3| Placement::from_degrees(scale, rotation_deg, t - b.bounds().centre());
    let v = a.positions[1000];
    if gap < 0.0 {
        return at(v);
    }
    let dir = (v - a.bounds().centre()).normalize();
    let want = gap * a.bounds().diagonal();
    // Bisection on the offset along `dir`: the distance grows with it once B has left A.
    let (mut lo, mut hi) = (0.0f32, a.bounds().diagonal());
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if (pair.distance(&at(v + dir * mid)).distance as f32) < want {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    at(v + dir * hi)
}

fn bench(c: &mut Criterion) {
    let a = asset("armadillo.off");
    let mut g = c.benchmark_group("distance/armadillo");
    for b_name in ["sphere_642.obj", "suzanne.obj", "bunny.off"] {
        let b = asset(b_name);
        let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
        let apart = placement(&mut pair, &a, &b, 0.02);
        let crossing = placement(&mut pair, &a, &b, -1.0);
        let xf = pair.transform(&apart);
        let mut scratch = PairScratch::default();
        g.bench_function(format!("apart_cold/{b_name}"), |bch| {
            bch.iter(|| {
                scratch.reset();
                black_box(mesh_distance(&pair.a().bvh, &pair.b().bvh, &xf, &mut scratch))
            })
        });
        // 64 steps of a thousandth of A's diagonal along a tangent, then back: one query each.
        let step = Vec3::new(1.0, -1.0, 0.5).normalize() * 1e-3 * a.bounds().diagonal();
        let walk: Vec<Placement> = (0..128)
            .map(|i| {
                let k = if i < 64 { i } else { 127 - i } as f32;
                Placement { translation: apart.translation + step * k, ..apart }
            })
            .collect();
        let xfs: Vec<_> = walk.iter().map(|p| pair.transform(p)).collect();
        g.bench_function(format!("apart_warm_per_step/{b_name}"), |bch| {
            bch.iter_custom(|iters| {
                let t = std::time::Instant::now();
                for i in 0..iters {
                    black_box(mesh_distance(&pair.a().bvh, &pair.b().bvh, &xfs[i as usize % xfs.len()], &mut scratch));
                }
                t.elapsed()
            })
        });
        // Grazing: 10⁻⁵ of the diagonal apart, where the box bounds prune least.
        let touching = placement(&mut pair, &a, &b, 1e-5);
        let xt = pair.transform(&touching);
        g.bench_function(format!("touching_cold/{b_name}"), |bch| {
            bch.iter(|| {
                scratch.reset();
                black_box(mesh_distance(&pair.a().bvh, &pair.b().bvh, &xt, &mut scratch))
            })
        });
        let xc = pair.transform(&crossing);
        g.bench_function(format!("crossing_cold/{b_name}"), |bch| {
            bch.iter(|| {
                scratch.reset();
                black_box(mesh_distance(&pair.a().bvh, &pair.b().bvh, &xc, &mut scratch))
            })
        });
        g.bench_function(format!("apart_query/{b_name}"), |bch| bch.iter(|| black_box(pair.query(&apart).depth)));
        g.bench_function(format!("crossing_depth_contacts/{b_name}"), |bch| {
            bch.iter(|| black_box(pair.query(&crossing).depth))
        });
        // Shallow, as a physics step meets it: the apart placement moved 3 % of A's diagonal
        // back towards A's centre, through the 2 % gap into a shallow overlap.
        let inward = (a.bounds().centre() - a.positions[1000]).normalize() * 0.03 * a.bounds().diagonal();
        let shallow = Placement { translation: apart.translation + inward, ..apart };
        g.bench_function(format!("shallow_depth_contacts/{b_name}"), |bch| {
            bch.iter(|| black_box(pair.query(&shallow).depth))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(20, 2);
    targets = bench
}
criterion_main!(benches);
