//! Exact signed distance: analytic shapes, brute force, two sign methods against each other, the
//! grid-aligned cube, open meshes.

mod common;
use common::*;
use geometry::bvh::MeshBvh;
use geometry::grid::bake::{Search, bake, bake_with};
use geometry::query::point_mesh::{any_within, closest_point, closest_point_brute, closest_point_from};
use geometry::query::ray_triangle::WatertightRay;
use geometry::sign::SignMethod;
use geometry::sign::cap_lattice::LatticeCache;
use geometry::sign::parity::count_crossings;
use geometry::sign::winding::Winding;
use geometry::sign::winding::winding_number_brute;
use geometry::{GridSpec, MeshDistance, Topology};
use glam::Vec3;

fn no_progress(_: usize) {}

fn box_sdf(p: Vec3, min: Vec3, max: Vec3) -> f32 {
    let c = (min + max) * 0.5;
    let q = (p - c).abs() - (max - min) * 0.5;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
}

#[test]
fn box_grid_matches_the_analytic_sdf() {
    let (min, max) = (Vec3::new(-0.3, 0.1, -1.0), Vec3::new(0.9, 0.5, 0.2));
    let m = box_mesh(min, max);
    let md = MeshDistance::new(&m, SignMethod::Parity);
    let spec = GridSpec::for_bounds(&m.bounds(), 40, Some(0.2)).unwrap();
    let g = bake(&md, spec, true, &no_progress);
    let diag = m.bounds().diagonal();
    let mut worst = 0.0f32;
    for i in 0..spec.dims.x {
        for j in 0..spec.dims.y {
            for k in 0..spec.dims.z {
                let p = spec.point(i, j, k);
                let exact = box_sdf(p, min, max);
                let got = g.values[spec.index(i, j, k)];
                worst = worst.max((got - exact).abs());
                if exact.abs() > 1e-5 * diag {
                    assert_eq!(got < 0.0, exact < 0.0, "sign at {p}");
                }
            }
        }
    }
    assert!(worst <= 1e-5 * diag, "largest error {worst} > 1e-5 of the diagonal {diag}");
}

#[test]
fn icosphere_grid_matches_analytic_bounds() {
    let r = 1.0;
    let m = icosphere(r, 3);
    // Inside a convex polyhedron φ is exactly max over faces of the plane distance; the polyhedron
    // lies between the sphere and the sphere shrunk by the sagitta.
    let planes: Vec<(Vec3, f32)> = (0..m.triangle_count())
        .map(|t| {
            let [a, b, c] = m.corners(t);
            let n = (b - a).cross(c - a).normalize();
            (n, n.dot(a))
        })
        .collect();
    let sagitta = r - planes.iter().map(|p| p.1).fold(f32::INFINITY, f32::min);
    let md = MeshDistance::new(&m, SignMethod::Auto);
    assert_eq!(md.sign, SignMethod::Parity);
    let spec = GridSpec::for_bounds(&m.bounds(), 33, None).unwrap();
    let g = bake(&md, spec, false, &no_progress);
    let diag = m.bounds().diagonal();
    for i in 0..spec.dims.x {
        for j in 0..spec.dims.y {
            for k in 0..spec.dims.z {
                let p = spec.point(i, j, k);
                let got = g.values[spec.index(i, j, k)];
                let plane = planes.iter().map(|(n, d)| n.dot(p) - d).fold(f32::NEG_INFINITY, f32::max);
                if plane < 0.0 {
                    assert!((got - plane).abs() <= 1e-5 * diag, "inside at {p}: {got} vs {plane}");
                }
                let sphere = p.length() - r;
                assert!(
                    got >= sphere - 1e-5 * diag && got <= sphere + sagitta + 1e-5 * diag,
                    "{p}: {got} vs sphere {sphere}"
                );
            }
        }
    }
}

#[test]
fn closest_points_equal_brute_force_on_every_shared_mesh() {
    let mut rng = Rng::new(42);
    for name in CLOSED.iter().chain(&[
        "teapot_open.obj",
        "bunny_scan_res4_open.ply",
        "suzanne.obj",
        "cube.off",
        "icosahedron.off",
    ]) {
        let m = load(name);
        // Both builders: the searches must not depend on how the tree was made.
        for bvh in [MeshBvh::ploc(&m), MeshBvh::morton(&m)] {
            let b = m.bounds().padded(0.2 * m.bounds().diagonal());
            let diag = m.bounds().diagonal();
            let n = if m.triangle_count() > 20000 { 60 } else { 200 };
            // On armadillo, a point where a box's rounded distance once exceeded the slack-free
            // bound and hid the nearest triangle (30.233946 found as 30.233948).
            let fixed = (*name == "armadillo.off").then_some(Vec3::new(24.394554, 95.285324, 51.76021));
            for p in fixed.into_iter().chain((0..n).map(|_| rng.in_box(b.min, b.max))) {
                let fast = closest_point(&bvh, p, f32::INFINITY).unwrap();
                let slow = closest_point_brute(&m, p);
                // The same bits: the search prunes with a rounding slack, so it finds the smallest
                // computed distance, as the brute force does.
                assert_eq!(fast.distance.to_bits(), slow.distance.to_bits(), "{name} at {p}");
                assert!(((fast.point - p).length() - fast.distance).abs() <= 1e-5 * diag);
                // A bound below the true distance finds nothing; one above finds the same distance.
                let below = slow.distance * 0.99 - 1e-6 * diag;
                assert!(below < 0.0 || closest_point(&bvh, p, below).is_none());
                let bounded = closest_point(&bvh, p, slow.distance * 1.01 + 1e-6 * diag).unwrap();
                assert!((bounded.distance - slow.distance).abs() <= 1e-6 * diag);
                // The early-exit test answers as the bounded search, at bounds about the distance.
                assert!(below < 0.0 || !any_within(&bvh, p, below));
                assert!(any_within(&bvh, p, slow.distance * 1.01 + 1e-6 * diag));
                for t in [0.5f32, 0.999, 1.0, 1.001, 2.0] {
                    let r = slow.distance * t;
                    assert_eq!(any_within(&bvh, p, r), closest_point(&bvh, p, r).is_some(), "{name} at {p}, bound {r}");
                }
            }
        }
    }
}

#[test]
fn sixteen_wide_search_gives_the_four_wide_distances() {
    // Where the CPU has AVX-512F the search walks the sixteen-wide view; the same tree without
    // it walks the four-wide one. Same boxes, same lane arithmetic: the same distance bits, at
    // random points and along grid rows from the previous sample's triangle (the bake's way).
    let mut rng = Rng::new(43);
    let mut tested = 0;
    for name in CLOSED.iter().chain(&["teapot_open.obj", "suzanne.obj", "cube.off"]) {
        let m = load(name);
        let wide = MeshBvh::new(&m);
        if wide.wide16().is_none() {
            // No AVX-512F here (or a one-leaf tree): only the four-wide search exists, and the
            // brute-force test above holds it.
            continue;
        }
        let four = MeshBvh::new(&m).without_wide16();
        let b = m.bounds().padded(0.2 * m.bounds().diagonal());
        let (mut near16, mut near4) = (0, 0);
        for i in 0..3000 {
            let p =
                if i % 100 == 0 { rng.in_box(b.min, b.max) } else { rng.in_box(b.min, b.max) * 0.01 + p_row(&b, i) };
            let (h16, h4) = (closest_point_from(&wide, p, near16), closest_point_from(&four, p, near4));
            let (d16, d4) = (h16.hit(&wide).distance, h4.hit(&four).distance);
            assert_eq!(d16.to_bits(), d4.to_bits(), "{name} at {p}");
            (near16, near4) = (h16.leaf_triangle, h4.leaf_triangle);
        }
        tested += 1;
    }
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx512f") {
        assert!(tested > 5, "the sixteen-wide view exists where AVX-512F does");
    }
    let _ = tested;
}

#[test]
fn grid_bake_equals_single_queries_with_its_vff_on_the_surface() {
    // The bake answers blocks by candidate descent, or sixteen samples per tree walk with
    // AVX-512F, eight with AVX2, one at a time without either (each search where this CPU runs
    // it; the others fall back): every value must be the single signed query's bits, on closed
    // and open meshes (lists short and long enough to walk) and on grids whose sizes leave
    // partial blocks and packets. At inside samples the VFF is a unit vector reaching the surface
    // at the sample's distance (at a tie it may pick either nearest point).
    for (name, n) in
        [("armadillo.off", 23), ("bunny.off", 18), ("knot.off", 21), ("teapot_open.obj", 19), ("cube.off", 9)]
    {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&m.bounds(), n, Some(0.15)).unwrap();
        for search in [Search::Descent, Search::Packets(16), Search::Packets(8), Search::OneByOne] {
            let g = bake_with(&md, spec, true, &no_progress, search);
            let vff = g.vff.as_ref().unwrap();
            let diag = m.bounds().diagonal();
            let mut inside = 0;
            for i in 0..spec.dims.x {
                for j in 0..spec.dims.y {
                    for k in 0..spec.dims.z {
                        let (p, at) = (spec.point(i, j, k), spec.index(i, j, k));
                        let d = g.values[at];
                        assert_eq!(d.to_bits(), md.signed(p).distance.to_bits(), "{name} at {p}");
                        if d < 0.0 {
                            inside += 1;
                            assert!((vff[at].length() - 1.0).abs() < 1e-5, "{name} at {p}: |vff| {}", vff[at].length());
                            let foot = p - vff[at] * d;
                            let off = closest_point(&md.bvh, foot, f32::INFINITY).unwrap().distance;
                            assert!(off <= 1e-5 * diag, "{name} at {p}: the VFF misses the surface by {off}");
                        } else {
                            assert_eq!(vff[at], Vec3::ZERO, "{name} at {p}");
                        }
                    }
                }
            }
            assert!(inside > 0, "{name}: no inside sample");
        }
    }
}

#[test]
fn far_blocks_keep_every_nearest_triangle() {
    // Far from the surface the descent keeps a child's triangles by a slope below 2 (and a
    // root's from the tree by the same rule past four radii): on widely padded boxes, where
    // most blocks are far, every unsigned distance must still be the single query's bits.
    // Coarse meshes (whose lists it shortens) and a finer one; unsigned, so the signs' cost
    // stays out of the test.
    for (name, n, pad) in [("teapot_open.obj", 40, 6.0), ("suzanne.obj", 36, 3.0), ("bunny.off", 28, 0.25)] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&m.bounds(), n, Some(pad)).unwrap();
        let g = bake_with(&md, spec, false, &no_progress, Search::Descent);
        for i in 0..spec.dims.x {
            for j in 0..spec.dims.y {
                for k in 0..spec.dims.z {
                    let p = spec.point(i, j, k);
                    let want = closest_point(&md.bvh, p, f32::INFINITY).unwrap().distance;
                    let got = g.values[spec.index(i, j, k)].abs();
                    assert_eq!(got.to_bits(), want.to_bits(), "{name} at {p}");
                }
            }
        }
    }
}

#[test]
fn batched_signed_distances_equal_single_queries() {
    // Random points (a Morton curve orders them into packets), some on the mesh's own
    // vertices (distance 0), a non-finite one; closed (parity) and open (winding) meshes.
    let mut rng = Rng::new(44);
    for name in ["armadillo.off", "knot.off", "teapot_open.obj", "cube.off"] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let b = m.bounds().padded(0.3 * m.bounds().diagonal());
        let mut pts: Vec<Vec3> = (0..3001).map(|_| rng.in_box(b.min, b.max)).collect();
        pts.extend(m.positions.iter().step_by(97).copied());
        pts.push(Vec3::new(f32::NAN, 0.0, 0.0));
        let mut out = vec![0.0; pts.len()];
        md.signed_distances(&pts, &mut out);
        for (p, got) in pts.iter().zip(&out) {
            if !p.is_finite() {
                assert!(got.is_nan(), "{name}: a non-finite point gets NaN");
                continue;
            }
            assert_eq!(got.to_bits(), md.signed(*p).distance.to_bits(), "{name} at {p}");
        }
        assert!(out.iter().any(|d| *d < 0.0) && out.iter().any(|d| *d > 0.0), "{name}: both signs");
    }
}

#[test]
fn batched_closest_points_equal_single_queries() {
    // The records the packet search leaves: the same distance bits as one query, a point on the
    // named triangle at that distance, and the feature it lies on.
    use geometry::query::point_mesh::ClosestHit;
    use geometry::query::point_triangle::closest_on_triangle;
    let mut rng = Rng::new(45);
    for name in ["armadillo.off", "teapot_open.obj", "cube.off"] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        let b = m.bounds().padded(0.3 * m.bounds().diagonal());
        let mut pts: Vec<Vec3> = (0..3001).map(|_| rng.in_box(b.min, b.max)).collect();
        pts.extend(m.positions.iter().step_by(97).copied());
        pts.push(Vec3::new(0.0, f32::INFINITY, 0.0));
        let mut out = vec![ClosestHit::NONE; pts.len()];
        md.closest_points(&pts, &mut out);
        for (p, got) in pts.iter().zip(&out) {
            if !p.is_finite() {
                assert!(got.distance.is_nan() && got.point.is_nan(), "{name}: a non-finite point gets NaN");
                continue;
            }
            let one = md.closest(*p);
            assert_eq!(got.distance.to_bits(), one.distance.to_bits(), "{name} at {p}");
            let [a, bb, c] = m.corners(got.triangle as usize).map(glam::Vec3A::from);
            let (q, f) = closest_on_triangle((*p).into(), a, bb, c);
            assert_eq!((Vec3::from(q), f), (got.point, got.feature), "{name} at {p}: the named triangle's point");
            assert!((got.point.distance(*p) - got.distance).abs() <= 1e-6 * m.bounds().diagonal(), "{name} at {p}");
        }
    }
}

/// Points marching along a row of the box (as a bake's samples do), restarting every 100.
fn p_row(b: &geometry::Bounds, i: usize) -> Vec3 {
    let t = (i % 100) as f32 / 100.0;
    let row = (i / 100) as f32 * 0.031;
    b.min + b.size() * Vec3::new(0.5 + 0.4 * (row * 7.0).sin(), 0.5 + 0.4 * (row * 3.0).cos(), t) * 0.99
}

#[test]
fn parity_and_winding_agree_at_every_sample_of_closed_meshes() {
    for name in CLOSED {
        let m = load(name);
        let parity = MeshDistance::new(&m, SignMethod::Parity);
        let winding = MeshDistance::new(&m, SignMethod::Winding);
        let spec = GridSpec::for_bounds(&m.bounds(), 24, None).unwrap();
        let gp = bake(&parity, spec, false, &no_progress);
        let gw = bake(&winding, spec, false, &no_progress);
        let mut inside = 0;
        for (a, b) in gp.values.iter().zip(&gw.values) {
            assert_eq!(a.to_bits(), b.to_bits(), "{name}: parity {a} vs winding {b}");
            inside += (*a < 0.0) as usize;
        }
        assert!(inside > 0, "{name}: no inside sample at all");
    }
}

#[test]
fn sign_propagation_equals_per_sample_rays() {
    // The bake copies signs along rows far from the surface; per-sample queries decide each alone.
    for name in ["armadillo.off", "spot.ply", "knot.off"] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Parity);
        let spec = GridSpec::for_bounds(&m.bounds(), 20, None).unwrap();
        let g = bake(&md, spec, false, &no_progress);
        for i in 0..spec.dims.x {
            for j in 0..spec.dims.y {
                for k in 0..spec.dims.z {
                    let p = spec.point(i, j, k);
                    assert_eq!(g.values[spec.index(i, j, k)], md.signed(p).distance, "{name} at {p}");
                }
            }
        }
    }
}

#[test]
fn grid_aligned_cube_has_exact_signs() {
    // Cube [0,1]^3, padding 0.25, h = 0.125: its vertices, edges and faces fall on grid samples.
    let m = box_mesh(Vec3::ZERO, Vec3::ONE);
    let md = MeshDistance::new(&m, SignMethod::Parity);
    let spec = GridSpec::for_bounds(&m.bounds(), 13, Some(0.25)).unwrap();
    assert_eq!(spec.spacing, 0.125);
    let g = bake(&md, spec, false, &no_progress);
    for i in 0..spec.dims.x {
        for j in 0..spec.dims.y {
            for k in 0..spec.dims.z {
                let p = spec.point(i, j, k);
                let exact = box_sdf(p, Vec3::ZERO, Vec3::ONE);
                let got = g.values[spec.index(i, j, k)];
                assert!((got - exact).abs() < 1e-6, "{p}: {got} vs {exact}");
                if exact != 0.0 {
                    assert_eq!(got < 0.0, exact < 0.0, "{p}");
                }
            }
        }
    }
    // Rays along the grid axes, the worst case: through face diagonals (shared edges), edges and
    // corners. From inside each crosses exactly once; grazing rays from outside cross an even number.
    let bvh = MeshBvh::new(&m);
    for i in 0..=8 {
        for j in 0..=8 {
            let (u, v) = (i as f32 / 8.0, j as f32 / 8.0);
            for (o, d) in
                [(Vec3::new(-1.0, u, v), Vec3::X), (Vec3::new(u, -1.0, v), Vec3::Y), (Vec3::new(u, v, 2.0), -Vec3::Z)]
            {
                let c = count_crossings(&bvh, &WatertightRay::new(o, d));
                let interior = (0.0 < u && u < 1.0) && (0.0 < v && v < 1.0);
                if interior {
                    assert_eq!(c, 2, "through the cube from {o} along {d}");
                } else {
                    assert_eq!(c % 2, 0, "grazing from {o} along {d}: {c}");
                }
            }
        }
    }
    let centre = Vec3::splat(0.5);
    for d in [
        Vec3::X,
        -Vec3::Y,
        Vec3::Z,
        Vec3::ONE,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(0.0, 1.0, 1.0),
    ] {
        assert_eq!(count_crossings(&bvh, &WatertightRay::new(centre, d)), 1, "from the centre along {d}");
    }
}

#[test]
fn winding_puts_deep_points_of_open_meshes_inside() {
    for (name, inside, outside) in [
        (
            "teapot_open.obj",
            vec![Vec3::new(0.2, 1.3, 0.0), Vec3::new(-0.3, 1.3, 0.33), Vec3::new(0.0, 0.9, 0.0)],
            vec![Vec3::new(0.0, 5.0, 0.0), Vec3::new(3.0, 0.5, 1.8)],
        ),
        (
            "bunny_scan_res4_open.ply",
            vec![Vec3::new(-0.005, 0.083, 0.010), Vec3::new(0.0077, 0.071, 0.010)],
            vec![Vec3::new(0.0, 0.3, 0.0)],
        ),
    ] {
        let m = load(name);
        assert!(!Topology::of(&m).closed);
        let md = MeshDistance::new(&m, SignMethod::Auto);
        assert_eq!(md.sign, SignMethod::Winding, "{name}: auto picks winding on open meshes");
        for p in inside {
            let exact = winding_number_brute(&m, p);
            let fast = md.winding_number(p).unwrap();
            assert!(exact > 0.9, "{name} {p}: exact winding {exact}");
            assert!((fast as f64 - exact).abs() < 0.02, "{name} {p}: fast {fast} vs exact {exact}");
            assert!(md.signed(p).distance < 0.0, "{name} {p} should be inside");
        }
        for p in outside {
            assert!(md.signed(p).distance > 0.0, "{name} {p} should be outside");
        }
    }
}

#[test]
fn the_winding_numbers_bound_holds_and_decides_most_points() {
    let mut rng = Rng::new(3);
    for name in ["spot.ply", "teapot_open.obj", "bunny_scan_res4_open.ply", "suzanne.obj"] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Winding);
        let tree = md.winding_tree().unwrap();
        let b = m.bounds().padded(0.1 * m.bounds().diagonal());
        let (mut worst, mut undecided) = (0.0f64, 0);
        for i in 0..600 {
            // Random points in the box, and points just off the surface near random vertices.
            let p = if i % 2 == 0 {
                rng.in_box(b.min, b.max)
            } else {
                let v = m.positions[(rng.next_u64() % m.vertex_count() as u64) as usize];
                v + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 1e-3 * b.diagonal()
            };
            let exact = winding_number_brute(&m, p);
            let w = tree.bounded(&md.bvh, p);
            assert!((w.w - exact).abs() <= w.err, "{name} {p}: {} ± {} vs exact {exact}", w.w, w.err);
            worst = worst.max((w.w - exact).abs());
            undecided += w.decides().is_none() as usize;
            let c = tree.certified(&md.bvh, p);
            assert!((c.w - exact).abs() <= c.err, "{name} {p}: certified {} ± {} vs {exact}", c.w, c.err);
            if (exact - 0.5).abs() > 1e-9 {
                assert_eq!(c.inside(), exact > 0.5, "{name} {p}: certified {} ± {} vs {exact}", c.w, c.err);
            }
        }
        println!("{name}: largest |fast - exact| {worst:.2e}, {undecided} of 600 undecided at the first β");
        assert!(undecided < 120, "{name}: the first evaluation decides most points ({undecided} of 600 do not)");
    }
}

#[test]
fn winding_signs_of_many_points_equal_the_exact_sum() {
    // Uniform points in the padded box and points a hair off the surface, through the batched
    // queries that carry w from point to point: every sign is the exact sum's.
    use rayon::prelude::*;
    let mut rng = Rng::new(17);
    for (name, morton) in [
        ("teapot_open.obj", false),
        ("bunny_scan_res4_open.ply", false),
        ("suzanne.obj", false),
        ("spot.ply", false),
        ("teapot_open.obj", true),
        ("bunny_scan_res4_open.ply", true),
    ] {
        let m = load(name);
        // The dipole tree and the walk over the Morton builder's tree too (the large meshes').
        let bvh = if morton { MeshBvh::morton(&m) } else { MeshBvh::ploc(&m) };
        let md = MeshDistance::with_bvh(&m, SignMethod::Winding, &geometry::EdgeCounts::of(&m), bvh);
        let b = m.bounds().padded(0.05 * m.bounds().size().max_element());
        let pts: Vec<Vec3> = (0..20_000)
            .map(|i| {
                if i % 4 == 0 {
                    let v = m.positions[(rng.next_u64() % m.vertex_count() as u64) as usize];
                    v + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 2e-3 * b.diagonal()
                } else {
                    rng.in_box(b.min, b.max)
                }
            })
            .collect();
        let mut phi = vec![0.0f32; pts.len()];
        md.signed_distances(&pts, &mut phi);
        let wrong: Vec<_> = (0..pts.len())
            .into_par_iter()
            .filter(|&i| {
                let w = winding_number_brute(&m, pts[i]);
                phi[i] != 0.0 && (w - 0.5).abs() > 1e-9 && (phi[i] < 0.0) != (w > 0.5)
            })
            .collect();
        assert!(wrong.is_empty(), "{name}: {} wrong signs, e.g. point {}", wrong.len(), wrong[0]);
    }
}

#[test]
fn winding_signs_of_point_batches_large_enough_for_the_cap_lattice_are_exact() {
    // Batches of at least LATTICE_FROM_POINTS points on a mesh with a large cap offer the walk
    // w_C from lattices over their box: every sign must still be the per-point certified
    // winding number's.
    use geometry::distance::{LATTICE_FROM_CAP_TRIANGLES, LATTICE_FROM_POINTS};
    use rayon::prelude::*;
    let mut rng = Rng::new(23);
    let name = "teapot_open.obj";
    let m = load(name);
    let md = MeshDistance::new(&m, SignMethod::Winding);
    assert!(md.cap().is_some_and(|c| c.triangle_count() >= LATTICE_FROM_CAP_TRIANGLES), "{name}: a large cap");
    let b = m.bounds().padded(0.1 * m.bounds().diagonal());
    // Uniform points, then a quarter of them a hair off the surface.
    for near_surface in [false, true] {
        let pts: Vec<Vec3> = (0..LATTICE_FROM_POINTS + 4000)
            .map(|i| {
                if near_surface && i % 4 == 0 {
                    let v = m.positions[(rng.next_u64() % m.vertex_count() as u64) as usize];
                    v + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 2e-3 * b.diagonal()
                } else {
                    rng.in_box(b.min, b.max)
                }
            })
            .collect();
        let mut phi = vec![0.0f32; pts.len()];
        md.signed_distances(&pts, &mut phi);
        let wrong = (0..pts.len()).into_par_iter().filter(|&i| phi[i] != 0.0 && (phi[i] < 0.0) != md.inside(pts[i]));
        assert_eq!(wrong.count(), 0, "{name}, near the surface: {near_surface}");
        let inside = phi.iter().filter(|&&f| f < 0.0).count();
        assert!(inside > pts.len() / 50, "{name}: {inside} points inside");
    }
}

#[test]
fn winding_bakes_keep_every_sign() {
    // The bake carries w along rows and from row to row: every sample's sign must be the
    // per-sample certified answer.
    use rayon::prelude::*;
    for name in ["teapot_open.obj", "suzanne.obj", "bunny_scan_res4_open.ply", "spot.ply"] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Winding);
        let spec = GridSpec::for_bounds(&m.bounds(), 96, None).unwrap();
        for search in [Search::Descent, Search::Packets(8), Search::OneByOne] {
            let g = bake_with(&md, spec, false, &no_progress, search);
            let wrong = (0..spec.len().unwrap()).into_par_iter().step_by(5).filter(|&n| {
                let (nz, ny) = (spec.dims.z as usize, spec.dims.y as usize);
                let (i, j, k) = (n / (ny * nz), (n / nz) % ny, n % nz);
                let p = spec.point(i as u32, j as u32, k as u32);
                g.values[n] != 0.0 && (g.values[n] < 0.0) != md.inside(p)
            });
            assert_eq!(wrong.count(), 0, "{name} {search:?}");
        }
    }
}

/// Checks a cap lattice's w_C at one place, from `at(decides)`, against `want` evaluated there,
/// on the finest lattice (nothing decides) and on the coarsest (anything does): counts the
/// values checked, and those the finest lattice serves (a bound under 0.02).
fn check_lattice(
    what: &str,
    want: Winding,
    mut at: impl FnMut(&dyn Fn(Winding) -> bool) -> Option<Winding>,
    checked: &mut usize,
    served: &mut usize,
) {
    for (level, decides) in [("finest", &|_| false), ("coarsest", &|_| true)] as [(&str, &dyn Fn(_) -> bool); 2] {
        let Some(got) = at(decides) else { continue };
        *checked += 1;
        assert!(
            (got.w - want.w).abs() <= got.err + want.err,
            "{what} {level}: {} ± {} against {} ± {}",
            got.w,
            got.err,
            want.w,
            want.err
        );
        if level == "finest" && got.err < 0.02 {
            *served += 1;
        }
    }
}

#[test]
fn the_cap_lattice_interpolates_w_c_within_its_bound() {
    // Between its corners the lattice's w_C is interpolated with a certified bound: it must hold
    // against w_C evaluated at the sample itself, on the finest lattice and on the coarsest one
    // that serves, and the bound must be tight enough to serve most samples away from the caps.
    use geometry::sign::cap_lattice::CapLattice;
    use geometry::sign::winding::Goal;
    // (mesh, samples along x, the fraction of samples the finest lattice must serve: the
    // teapot's large holes reach much of its box)
    for (name, n, part) in [("teapot_open.obj", 64, 4), ("suzanne.obj", 36, 3)] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Winding);
        let cap = md.cap().expect("an open mesh has a cap");
        let spec = GridSpec::for_bounds(&m.bounds(), n, None).unwrap();
        let lattice = CapLattice::new(cap, spec);
        // One thread's cache through every sample, as a slab's walk keeps it.
        let mut near = LatticeCache::default();
        let (mut checked, mut served) = (0, 0);
        for i in 0..spec.dims.x {
            for j in 0..spec.dims.y {
                for k in 0..spec.dims.z {
                    let want = cap.winding(spec.point(i, j, k).into(), Goal::within(1e-6));
                    let at = |decides: &dyn Fn(Winding) -> bool| lattice.at(i, j, k, &mut near, decides);
                    check_lattice(&format!("{name} ({i}, {j}, {k})"), want, at, &mut checked, &mut served);
                }
            }
        }
        let samples = spec.len().unwrap();
        assert!(served * part > samples, "{name}: the finest lattice serves {served} of {samples} samples");
        assert!(checked > served, "{name}");
        assert!(lattice.at(spec.dims.x, 0, 0, &mut near, &|_| true).is_none(), "{name}: a sample past the grid");
    }
}

#[test]
fn the_cap_lattice_over_points_interpolates_w_c_within_its_bound() {
    // Arbitrary points take their cells' interpolation at their fractional place: the bound must
    // hold against w_C evaluated at the point, through one cache over Morton-sorted points as the
    // per-point queries use it, and serve most points away from the caps.
    use geometry::mesh::morton::morton_order;
    use geometry::sign::cap_lattice::CapLattice;
    use geometry::sign::winding::Goal;
    let mut rng = Rng::new(29);
    for name in ["teapot_open.obj", "suzanne.obj", "bunny_scan_res4_open.ply"] {
        let m = load(name);
        let md = MeshDistance::new(&m, SignMethod::Winding);
        let cap = md.cap().expect("an open mesh has a cap");
        let b = m.bounds().padded(0.1 * m.bounds().diagonal());
        let pts: Vec<Vec3> = (0..6000).map(|_| rng.in_box(b.min, b.max)).collect();
        // The lattices of a query of 10^6 points (the fewer checked here are a sample of them).
        let lattice = CapLattice::over_points(cap, &b, 1_000_000).expect("a finite box");
        let mut near = LatticeCache::default();
        let (mut checked, mut served) = (0, 0);
        for &i in &morton_order(&pts) {
            let p = pts[i as usize];
            let want = cap.winding(p.into(), Goal::within(1e-6));
            let at = |decides: &dyn Fn(Winding) -> bool| lattice.at_point(p.into(), &mut near, decides);
            check_lattice(&format!("{name} {p}"), want, at, &mut checked, &mut served);
        }
        assert!(served * 3 > pts.len(), "{name}: the finest lattice serves {served} of {} points", pts.len());
        assert!(checked > served, "{name}");
        let outside = b.max + Vec3::splat(0.01 * b.diagonal());
        assert!(lattice.at_point(outside.into(), &mut near, &|_| true).is_none(), "{name}: a point past the box");
        // A cache handed to another lattice starts afresh: points in the same cells of a lattice
        // over a shifted box (where w_C differs) get that lattice's values.
        let shift = 0.3 * b.size();
        let moved = geometry::mesh::Bounds { min: b.min + shift, max: b.max + shift };
        let other = CapLattice::over_points(cap, &moved, 1_000_000).expect("a finite box");
        for p in pts.iter().take(200) {
            let mut near = LatticeCache::default();
            let q = *p + shift;
            if lattice.at_point((*p).into(), &mut near, &|_| false).is_none() {
                continue;
            }
            let Some(got) = other.at_point(q.into(), &mut near, &|_| false) else { continue };
            let want = cap.winding(q.into(), Goal::within(1e-6));
            assert!(
                (got.w - want.w).abs() <= got.err + want.err,
                "{name} {q}: {} ± {} against {}",
                got.w,
                got.err,
                want.w
            );
        }
    }
}
