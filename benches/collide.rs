//! The study's timing table redone: sphere_162, cube_7526 and suzanne against armadillo, placed to
//! overlap its surface, by the mesh method and the SDF method; plus the per-point costs the peers
//! are measured by (point containment; trilinear lookups of the Nx=128 grid on one core).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::collide::mesh::{MeshCollider, MeshContact};
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::grid::corner_table::CornerTable;
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance, Placement};
use glam::{Vec3, Vec3A};
use levelsets_bench::asset;
use rayon::prelude::*;
use std::hint::black_box;

/// B scaled to a fifth of A's diagonal, centred on one of A's surface vertices.
fn placement(a: &geometry::Mesh, b: &geometry::Mesh) -> Placement {
    let scale = 0.2 * a.bounds().diagonal() / b.bounds().diagonal();
    Placement::from_degrees(scale, Vec3::new(20.0, 30.0, 40.0), a.positions[1000] - b.bounds().centre())
}

fn bench(c: &mut Criterion) {
    let a = asset("armadillo.off");
    let md = MeshDistance::new(&a, SignMethod::Parity).with_occupancy();
    let spec = GridSpec::for_bounds(&a.bounds(), 64, None).unwrap();
    let grid = bake(&md, spec, true, &|_| {});
    let table = CornerTable::new(&grid.spec, &grid.values);
    let mut g = c.benchmark_group("collide/armadillo");
    // cube.off (8 vertices) is most likely the study's cube; cube_7526 is the issue's.
    for b_name in ["sphere_162.off", "cube_7526.off", "cube.off", "suzanne.obj"] {
        let b = asset(b_name);
        let pl = placement(&a, &b);
        // Trilinear φ alone at B's placed vertices, handed over already moved: what scipy's
        // map_coordinates is timed on (benches/peers/peers.py, seed_table_us).
        let xf = pl.transform(b.bounds().centre());
        let moved: Vec<Vec3A> = b.positions.iter().map(|p| Vec3A::from(xf.apply(*p))).collect();
        let mut phi = vec![0.0f32; moved.len()];
        g.bench_function(format!("phi_batch/{b_name}"), |bch| {
            bch.iter(|| {
                table.trilinear_batch(&moved, &mut phi);
                black_box(phi[0])
            })
        });
        let mut mc = MeshCollider::new(&a, &b, SignMethod::Auto);
        let mut mcon = MeshContact::default();
        g.bench_function(format!("mesh/{b_name}"), |bch| bch.iter(|| mc.query(&pl, &mut mcon)));
        let mut sc = SdfCollider::new(grid.clone(), a.bounds(), &b);
        let mut scon = SdfContact::default();
        g.bench_function(format!("sdf/{b_name}"), |bch| bch.iter(|| sc.query(&pl, Interp::Trilinear, 1.0, &mut scon)));
    }
    // Point containment per point, as Open3D's compute_occupancy is measured: B's vertices in A.
    let pts = levelsets_bench::containment_points(&a);
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function("contains/10242_points_all_threads", |bch| {
        bch.iter(|| black_box(pts.par_iter().filter(|p| md.inside(**p)).count()))
    });
    g.bench_function("contains/armadillo_vertices_in_spot", |bch| {
        let spot = asset("spot.ply");
        let sd = MeshDistance::new(&spot, SignMethod::Parity).with_occupancy();
        let s = 0.8 * spot.bounds().diagonal() / a.bounds().diagonal();
        let moved: Vec<Vec3> =
            a.positions.iter().map(|p| spot.bounds().centre() + (*p - a.bounds().centre()) * s).collect();
        bch.iter(|| black_box(moved.par_iter().filter(|p| sd.inside(**p)).count()))
    });
    g.finish();

    // Trilinear φ of the Nx=128 grid at 1e6 random points in the grid, one core (scipy's
    // map_coordinates(order=1) is measured the same way).
    let spec128 = GridSpec::for_bounds(&a.bounds(), 128, None).unwrap();
    let grid128 = bake(&md, spec128, true, &|_| {});
    let bb = spec128.bounds();
    let mut s = 0x2545F4914F6CDD1Du64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let q: Vec<Vec3> = (0..1_000_000).map(|_| bb.min + bb.size() * Vec3::new(rnd(), rnd(), rnd())).collect();
    let mut g = c.benchmark_group("interp/armadillo_128");
    g.throughput(Throughput::Elements(q.len() as u64));
    g.bench_function("trilinear_phi_1e6_one_core", |bch| {
        bch.iter(|| black_box(q.iter().map(|p| grid128.trilinear(*p).unwrap_or(0.0)).sum::<f32>()))
    });
    // The same through the corner table (a cell's 8 corners in 32 contiguous bytes), one point at
    // a time and as a batch (eight points a step with AVX2; the portable batch requests the
    // lines of points 16 places on).
    let table = CornerTable::new(&grid128.spec, &grid128.values);
    let qa: Vec<Vec3A> = q.iter().map(|p| Vec3A::from(*p)).collect();
    let mut out = vec![0.0f32; qa.len()];
    g.bench_function("corner_table_phi_1e6_one_core", |bch| {
        bch.iter(|| black_box(qa.iter().map(|p| table.trilinear(*p).unwrap_or(0.0)).sum::<f32>()))
    });
    g.bench_function("corner_table_batch_phi_1e6_one_core", |bch| {
        bch.iter(|| {
            table.trilinear_batch(&qa, &mut out);
            black_box(out[out.len() / 2])
        })
    });
    g.bench_function("corner_table_batch_portable_phi_1e6_one_core", |bch| {
        bch.iter(|| {
            table.trilinear_batch_portable(&qa, &mut out);
            black_box(out[out.len() / 2])
        })
    });
    // The same on 1e6 points in mesh order (a torus's vertices across the grid): the access
    // pattern of a moving mesh's vertices, where neighbours share cache lines.
    let torus = levelsets_bench::torus(1000);
    let coherent: Vec<Vec3> = torus.positions.iter().map(|p| bb.centre() + *p * 0.3 * bb.size()).collect();
    g.bench_function("trilinear_phi_1e6_mesh_order_one_core", |bch| {
        bch.iter(|| black_box(coherent.iter().map(|p| grid128.trilinear(*p).unwrap_or(0.0)).sum::<f32>()))
    });
    let ca: Vec<Vec3A> = coherent.iter().map(|p| Vec3A::from(*p)).collect();
    g.bench_function("corner_table_phi_1e6_mesh_order_one_core", |bch| {
        bch.iter(|| black_box(ca.iter().map(|p| table.trilinear(*p).unwrap_or(0.0)).sum::<f32>()))
    });
    g.bench_function("corner_table_batch_phi_1e6_mesh_order_one_core", |bch| {
        bch.iter(|| {
            table.trilinear_batch(&ca, &mut out);
            black_box(out[out.len() / 2])
        })
    });
    // The SDF method per vertex on one core: 1e6 vertices, all inside the grid, half inside A.
    let cloud = geometry::Mesh { positions: q.clone(), triangles: vec![[0, 1, 2]] };
    let mut sc = SdfCollider::new(grid128.clone(), a.bounds(), &cloud);
    let mut scon = SdfContact::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    g.bench_function("sdf_method_per_vertex_1e6_one_core", |bch| {
        bch.iter(|| pool.install(|| sc.query(&Placement::default(), Interp::Trilinear, 1.0, &mut scon)))
    });
    // The same on the mesh-order points scipy is also measured on, and the portable pass (the
    // reference the SIMD pass is tested against) beside it.
    let torus_cloud = geometry::Mesh { positions: coherent.clone(), triangles: vec![[0, 1, 2]] };
    let mut sc = SdfCollider::new(grid128.clone(), a.bounds(), &torus_cloud);
    g.bench_function("sdf_method_per_vertex_1e6_mesh_order_one_core", |bch| {
        bch.iter(|| pool.install(|| sc.query(&Placement::default(), Interp::Trilinear, 1.0, &mut scon)))
    });
    let mut sc = sc.without_simd();
    g.bench_function("sdf_method_portable_per_vertex_1e6_mesh_order_one_core", |bch| {
        bch.iter(|| pool.install(|| sc.query(&Placement::default(), Interp::Trilinear, 1.0, &mut scon)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = levelsets_bench::config(20, 2);
    targets = bench
}
criterion_main!(benches);
