//! The GPU passes against the CPU reference on the shared meshes. Each test needs an adapter: it
//! skips with a message when none exists, and fails instead when LEVELSETS_REQUIRE_GPU=1 (CI).

mod common;
use common::gpu;
use compute::bake::GpuBaker;
use compute::collide::{GpuCollider, GridStorage};
use compute::taubin::GpuSmoother;
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::io::read_mesh;
use geometry::sign::SignMethod;
use geometry::smooth::taubin::{Mode, Schedule, Smoother};
use geometry::{Adjacency, GridSpec, Mesh, MeshDistance, Placement};
use glam::Vec3;
use std::path::PathBuf;

fn load(name: &str) -> Mesh {
    read_mesh(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name)).unwrap()
}

#[test]
fn bake_matches_the_cpu() {
    let Some(ctx) = gpu() else { return };
    for (name, n) in [
        ("armadillo.off", 40),
        ("bunny.off", 32),
        ("spot.ply", 32),
        ("knot.off", 32),
        ("teapot_open.obj", 32),
        ("bunny_scan_res4_open.ply", 24),
        ("suzanne.obj", 32),
    ] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&m.bounds(), n, None).unwrap();
        let cpu = bake(&md, spec, true, &|_| {});
        let gpu = GpuBaker::new(&ctx, &md).unwrap().bake(spec, true).unwrap();
        let diag = m.bounds().diagonal();
        let cv = cpu.vff.as_ref().unwrap();
        let gv = gpu.vff.as_ref().unwrap();
        for i in 0..cpu.values.len() {
            let (c, g) = (cpu.values[i], gpu.values[i]);
            assert!((c - g).abs() <= 1e-5 * diag, "{name} sample {i}: cpu {c} gpu {g}");
            assert_eq!(c < 0.0, g < 0.0, "{name} sample {i}: sign differs (cpu {c}, gpu {g}, sign {})", md.sign);
            assert!((cv[i] - gv[i]).length() < 1e-3, "{name} sample {i}: vff {} vs {}", cv[i], gv[i]);
        }
    }
}

#[test]
fn sparse_bricks_match_the_cpu() {
    use geometry::grid::sparse::bake::{fill_values, plan, prepare};
    let Some(ctx) = gpu() else { return };
    for (name, n) in [("armadillo.off", 64), ("teapot_open.obj", 48), ("bunny_scan_res4_open.ply", 40)] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&m.bounds(), n, None).unwrap();
        let p = plan(&md, spec, 8, 3.0 * spec.spacing);
        let md = prepare(md, &p);
        let cpu = fill_values(&md, &p, &|_| {});
        let gpu = GpuBaker::new(&ctx, &md).unwrap().sparse_values(&p, &|_| {}).unwrap();
        assert_eq!(cpu.len(), gpu.len());
        let tol = 1e-5 * m.bounds().diagonal();
        for (i, (c, g)) in cpu.iter().zip(&gpu).enumerate() {
            assert!((c - g).abs() <= tol, "{name} value {i}: cpu {c} gpu {g}");
            if c.abs() > tol {
                assert_eq!(*c < 0.0, *g < 0.0, "{name} value {i}: sign (cpu {c}, gpu {g})");
            }
        }
        // Beyond the band both hold it.
        assert!(gpu.iter().all(|v| v.abs() <= p.band), "{name}");
    }
}

#[test]
fn point_records_match_the_cpu() {
    use geometry::distance::record::PointRecord;
    use geometry::query::point_triangle::closest_on_triangle;
    let Some(ctx) = gpu() else { return };
    for name in ["spot.ply", "knot.off", "teapot_open.obj", "bunny_scan_res4_open.ply"] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let b = m.bounds().padded(0.1 * m.bounds().diagonal());
        // Spread through the box, and the mesh's own vertices (on the surface).
        let mut pts: Vec<Vec3> = (0..20_000)
            .map(|k| {
                let t = k as f32 / 20_000.0;
                b.min + b.size() * Vec3::new(t, (37.0 * t).fract(), (101.0 * t).fract())
            })
            .collect();
        pts.extend(m.positions.iter().step_by(7));
        let mut cpu = vec![PointRecord::NONE; pts.len()];
        md.records(&pts, &mut cpu);
        let baker = GpuBaker::new(&ctx, &md).unwrap();
        let mut gpu = vec![PointRecord::NONE; pts.len()];
        baker.records(&md, &pts, &mut gpu).unwrap();
        let tol = 1e-5 * m.bounds().diagonal();
        let mut same_triangle = 0;
        for (k, (c, g)) in cpu.iter().zip(&gpu).enumerate() {
            let p = pts[k];
            assert!((c.distance - g.distance).abs() <= tol, "{name} {p}: cpu {} gpu {}", c.distance, g.distance);
            if c.distance.abs() > tol {
                assert_eq!(c.distance < 0.0, g.distance < 0.0, "{name} {p}: sign");
            }
            // The same triangle, or one as near (a tie).
            let [ta, tb, tc] = m.corners(g.triangle as usize).map(glam::Vec3A::from);
            let (q, _) = closest_on_triangle(p.into(), ta, tb, tc);
            assert!((q.distance(p.into()) - c.distance.abs()).abs() <= tol, "{name} {p}: triangle {}", g.triangle);
            // Different triangles at one closest point: a shared corner or edge, a tie.
            same_triangle += usize::from(c.triangle == g.triangle || c.point.distance(g.point) <= tol);
            assert!((g.barycentric.element_sum() - 1.0).abs() < 1e-5 && g.mesh == 0);
        }
        eprintln!("{name}: {same_triangle} of {} at the same triangle or a shared feature", pts.len());
        assert!(same_triangle * 1000 >= pts.len() * 999, "{name}: {same_triangle} of {}", pts.len());
        // In slabs of a few hundred points: the same answers.
        let mut slabbed = vec![PointRecord::NONE; pts.len()];
        GpuBaker::new(&ctx, &md).unwrap().with_binding_limit(16 * 300).records(&md, &pts, &mut slabbed).unwrap();
        assert!(slabbed == gpu, "{name}: slabs");
    }
}

#[test]
fn bake_in_slabs_equals_one_pass() {
    let Some(ctx) = gpu() else { return };
    let m = load("spot.ply");
    let md = MeshDistance::new(&m, SignMethod::Auto);
    let spec = GridSpec::for_bounds(&m.bounds(), 24, None).unwrap();
    let whole = GpuBaker::new(&ctx, &md).unwrap().bake(spec, false).unwrap();
    // A binding limit of a few rows forces many slabs.
    let slabbed =
        GpuBaker::new(&ctx, &md).unwrap().with_binding_limit(4 * spec.dims.z as u64 * 7).bake(spec, false).unwrap();
    assert_eq!(whole.values, slabbed.values);
}

#[test]
fn collide_matches_the_cpu_in_buffers_and_textures() {
    let Some(ctx) = gpu() else { return };
    let a = load("armadillo.off");
    let md = MeshDistance::new(&a, SignMethod::Auto);
    let grid = bake(&md, GridSpec::for_bounds(&a.bounds(), 48, None).unwrap(), true, &|_| {});
    for b_name in ["sphere_162.off", "suzanne.obj", "cube_7526.off"] {
        let b = load(b_name);
        let scale = 0.3 * a.bounds().diagonal() / b.bounds().diagonal();
        let mut cpu = SdfCollider::new(grid.clone(), a.bounds(), &b);
        for storage in [GridStorage::Buffer, GridStorage::Texture] {
            let mut g = GpuCollider::with_storage(&ctx, &grid, a.bounds(), &b, storage).unwrap();
            for (t, rot) in [
                (a.positions[100], Vec3::new(10.0, 20.0, 30.0)),
                (a.positions[9000], Vec3::ZERO),
                (Vec3::splat(500.0), Vec3::ZERO),
            ] {
                let pl = Placement::from_degrees(scale, rot, t - b.bounds().centre());
                for interp in [Interp::Trilinear, Interp::Idw] {
                    let (mut c, mut gc) = (SdfContact::default(), SdfContact::default());
                    cpu.query(&pl, interp, 2.0, &mut c);
                    g.query(&pl, interp, 2.0, &mut gc).unwrap();
                    assert_eq!(c.aabb_overlap, gc.aabb_overlap);
                    assert_eq!(c.b_in_a, gc.b_in_a, "{b_name} {storage:?} {interp:?}");
                    let scale_f = c.total.length().max(1e-3);
                    assert!(
                        (c.total - gc.total).length() <= 1e-4 * scale_f + 1e-5,
                        "{b_name}: {} vs {}",
                        c.total,
                        gc.total
                    );
                    let tscale = c.torque.length().max(scale_f * a.bounds().diagonal());
                    assert!(
                        (c.torque - gc.torque).length() <= 1e-3 * tscale,
                        "{b_name}: torque {} vs {}",
                        c.torque,
                        gc.torque
                    );
                    assert!((c.point - gc.point).length() <= 1e-5 * a.bounds().diagonal());
                }
            }
        }
    }
}

#[test]
fn taubin_matches_the_cpu() {
    let Some(ctx) = gpu() else { return };
    for name in ["bunny.off", "spot.ply", "teapot_open.obj"] {
        let m = load(name);
        let adj = Adjacency::from_mesh(&m);
        for (mode, l, mu) in [(Mode::Taubin, 0.6307, 0.6732), (Mode::Shrink, 0.5, 0.0), (Mode::Inflate, 0.25, 0.30)] {
            let sched = Schedule::constant(l);
            let mut cpu = Smoother::new(&m.positions, adj.clone());
            // 150 iterations = 300 passes: more than one submission of 256.
            cpu.run(mode, &sched, mu, 150);
            let mut gpu = GpuSmoother::new(&ctx, &m.positions, &adj).unwrap();
            gpu.run(mode, &sched, mu, 150);
            let got = gpu.read_positions().unwrap();
            let diag = m.bounds().diagonal();
            let worst = cpu.positions().iter().zip(&got).map(|(a, b)| (*a - *b).length()).fold(0.0, f32::max);
            // The CPU sums each ring in another order (Morton renumbering, two accumulators), so
            // rounding differs per pass and accumulates over the passes.
            assert!(worst <= 2e-5 * diag, "{name} {mode:?}: largest difference {worst} (diag {diag})");
        }
    }
}

/// A cube and an icosahedron whose vertices, edge midpoints and face planes hold grid samples
/// (the icosahedron with the golden ratio taken as 13/8, so its corners sit on the grid): rays
/// from samples in face planes and on edges graze the surface, where the watertight test's tie
/// rules decide. The GPU's signs must be the CPU's at every sample, by parity and by winding
/// numbers. Samples on the surface (within rounding of it: 1e-6 of the box's diagonal, where
/// the winding number is ½ and either sign is right) have no sign to compare.
#[test]
fn bake_signs_match_the_cpu_on_grazing_samples() {
    let Some(ctx) = gpu() else { return };
    let cube = load("cube.off");
    let ico = load("icosahedron.off");
    let on_grid = |v: f32| {
        if v.abs() < 0.1 {
            0.0
        } else if v.abs() < 0.7 {
            v.signum()
        } else {
            v.signum() * 1.625
        }
    };
    let ico = Mesh::new(
        ico.positions.iter().map(|p| Vec3::new(on_grid(p.x), on_grid(p.y), on_grid(p.z))).collect(),
        ico.triangles,
    )
    .unwrap();
    let cases = [
        ("cube", &cube, GridSpec { origin: Vec3::splat(-1.5), spacing: 0.125, dims: glam::UVec3::splat(25) }),
        ("icosahedron", &ico, GridSpec { origin: Vec3::splat(-2.0), spacing: 0.0625, dims: glam::UVec3::splat(65) }),
    ];
    for (name, m, spec) in cases {
        for sign in [SignMethod::Parity, SignMethod::Winding] {
            let md = MeshDistance::new(m, sign);
            let cpu = bake(&md, spec, false, &|_| {});
            let gpu = GpuBaker::new(&ctx, &md).unwrap().bake(spec, false).unwrap();
            let eps = 1e-6 * m.bounds().diagonal();
            let (mut on_surface, mut inside) = (0, 0);
            for (i, (&c, &g)) in cpu.values.iter().zip(&gpu.values).enumerate() {
                if c.abs() <= eps {
                    on_surface += 1;
                    assert!(g.abs() <= eps, "{name} {sign} sample {i}: on the surface, gpu {g}");
                    continue;
                }
                assert_eq!(c < 0.0, g < 0.0, "{name} {sign} sample {i} at {}: cpu {c}, gpu {g}", {
                    let (nz, ny) = (spec.dims.z, spec.dims.y);
                    let s = i as u32;
                    spec.point(s / (ny * nz), (s / nz) % ny, s % nz)
                });
                inside += (c < 0.0) as usize;
            }
            assert!(on_surface > 50 && inside > 1000, "{name} {sign}: {on_surface} on the surface, {inside} inside");
        }
    }
}
