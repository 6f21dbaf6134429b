//! Collision: the mesh method against brute-force exact containment, the SDF method within a
//! voxel of the surface, crossing blades, and the penalty force's direction and linearity.

mod common;
use common::*;
use geometry::bvh::MeshBvh;
use geometry::collide::mesh::{MeshCollider, MeshContact, surfaces_intersect};
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::query::point_mesh::closest_point_brute;
use geometry::sign::SignMethod;
use geometry::sign::winding::winding_number_brute;
use geometry::{GridSpec, Mesh, MeshDistance, Placement, SdfGrid};
use glam::Vec3;
use rayon::prelude::*;

/// A placement that puts B (scaled to `rel` of A's diagonal) at a random point near A's surface.
fn random_placement(rng: &mut Rng, a: &Mesh, b: &Mesh, rel: f32) -> Placement {
    let scale = rel * a.bounds().diagonal() / b.bounds().diagonal();
    let v = a.positions[(rng.next_u64() % a.vertex_count() as u64) as usize];
    let jitter = (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 0.1 * a.bounds().diagonal();
    let rotation_deg = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 360.0;
    Placement::from_degrees(scale, rotation_deg, v + jitter - b.bounds().centre())
}

#[test]
fn mesh_method_equals_brute_force_containment() {
    let mut rng = Rng::new(11);
    for a_name in ["armadillo.off", "spot.ply"] {
        let a = load(a_name);
        for b_name in ["sphere_162.off", "cube_7526.off", "suzanne.obj"] {
            let b = load(b_name);
            let mut mc = MeshCollider::new(&a, &b, SignMethod::Auto);
            let mut c = MeshContact::default();
            let (ba, bb, mut stack) = (MeshBvh::new(&a), MeshBvh::new(&b), Vec::new());
            let mut hits = 0;
            for _ in 0..4 {
                let pl = random_placement(&mut rng, &a, &b, 0.3);
                mc.query(&pl, &mut c);
                let xf = pl.transform(b.bounds().centre());
                let world: Vec<Vec3> = b.positions.iter().map(|p| xf.apply(*p)).collect();
                // Outside a surface's box its winding number is below 0.5 (the box subtends less than
                // a half sphere), so the brute force may skip those points without assuming anything.
                let (a_box, b_box) = (a.bounds(), geometry::Bounds::of_points(&world));
                let brute_b_in_a: Vec<u32> = (0..world.len() as u32)
                    .into_par_iter()
                    .filter(|&i| a_box.contains(world[i as usize]) && winding_number_brute(&a, world[i as usize]) > 0.5)
                    .collect();
                let brute_a_in_b: Vec<u32> = (0..a.vertex_count() as u32)
                    .into_par_iter()
                    .filter(|&i| {
                        let p = a.positions[i as usize];
                        b_box.contains(p) && winding_number_brute(&b, xf.unapply(p)) > 0.5
                    })
                    .collect();
                assert_eq!(c.b_in_a, brute_b_in_a, "{b_name} in {a_name}");
                assert_eq!(c.a_in_b, brute_a_in_b, "{a_name} in {b_name}");
                hits += (!c.b_in_a.is_empty()) as usize;
                if !c.b_in_a.is_empty() || !c.a_in_b.is_empty() {
                    assert!(c.colliding);
                }
                // `touching` may be inferred from a component partly inside; it must still be
                // what the triangle–triangle descent alone says.
                assert_eq!(c.touching, surfaces_intersect(&ba, &bb, &xf, &mut stack), "{b_name} {a_name}");
            }
            assert!(hits > 0, "{b_name} around {a_name}: no placement made contact; the test would prove nothing");
        }
    }
}

#[test]
fn sdf_method_agrees_but_within_a_voxel_of_the_surface() {
    let mut rng = Rng::new(5);
    for a_name in ["armadillo.off", "spot.ply"] {
        let a = load(a_name);
        let md = MeshDistance::new(&a, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&a.bounds(), 48, None).unwrap();
        let grid = bake(&md, spec, true, &|_| {});
        let voxel_diag = spec.spacing * 3f32.sqrt();
        for b_name in ["sphere_162.off", "cube_7526.off", "suzanne.obj"] {
            let b = load(b_name);
            let mut sc = SdfCollider::new(grid.clone(), a.bounds(), &b);
            let mut c = SdfContact::default();
            for _ in 0..3 {
                let pl = random_placement(&mut rng, &a, &b, 0.3);
                sc.query(&pl, Interp::Trilinear, 1.0, &mut c);
                let world: Vec<Vec3> = sc.b_world().collect();
                let a_box = a.bounds();
                let truth: Vec<bool> =
                    world.par_iter().map(|p| a_box.contains(*p) && winding_number_brute(&a, *p) > 0.5).collect();
                for interp in [Interp::Trilinear, Interp::Idw] {
                    sc.query(&pl, interp, 1.0, &mut c);
                    for (i, p) in world.iter().enumerate() {
                        let got = c.b_in_a.binary_search(&(i as u32)).is_ok();
                        if truth[i] != got {
                            let d = closest_point_brute(&a, *p).distance;
                            assert!(d <= voxel_diag, "{b_name} vertex {i} at {d} from {a_name}'s surface ({interp:?})");
                        }
                    }
                }
            }
        }
    }
}

/// Armadillo and its grid (VFF included) at samples-x 40.
fn armadillo_grid_40() -> (Mesh, SdfGrid) {
    let a = load("armadillo.off");
    let md = MeshDistance::new(&a, SignMethod::Auto);
    let grid = bake(&md, GridSpec::for_bounds(&a.bounds(), 40, None).unwrap(), true, &|_| {});
    (a, grid)
}

#[test]
fn simd_pass_gives_the_portable_pass_bits() {
    // Random placements, partly outside the grid, and a mesh whose vertex count is not a
    // multiple of 8 (sphere_162): the padded lanes must not count.
    let mut rng = Rng::new(11);
    let (a, grid) = armadillo_grid_40();
    for b_name in ["sphere_162.off", "cube_7526.off", "suzanne.obj"] {
        let b = load(b_name);
        let mut fast = SdfCollider::new(grid.clone(), a.bounds(), &b);
        let mut reference = SdfCollider::new(grid.clone(), a.bounds(), &b).without_simd();
        #[cfg(target_arch = "x86_64")]
        assert_eq!(fast.uses_simd(), is_x86_feature_detected!("avx2"), "the SIMD pass runs where it can");
        assert!(!reference.uses_simd());
        let (mut cf, mut cr) = (SdfContact::default(), SdfContact::default());
        let mut inside = 0;
        for _ in 0..20 {
            let pl = random_placement(&mut rng, &a, &b, 0.6);
            fast.query(&pl, Interp::Trilinear, 2.0, &mut cf);
            reference.query(&pl, Interp::Trilinear, 2.0, &mut cr);
            assert_eq!(cf, cr, "{b_name} at {pl:?}");
            inside += cf.b_in_a.len();
        }
        assert!(inside > 0, "{b_name}: no placement reached inside A; the test would prove nothing");
    }
}

#[test]
fn sdf_method_finds_exactly_the_vertices_whose_lookup_is_negative() {
    // Every vertex with φ < 0 and no other, with its φ: against a plain lookup of every moved
    // vertex, for placements near, across and beyond A's grid.
    let mut rng = Rng::new(12);
    let (a, grid) = armadillo_grid_40();
    for b_name in ["sphere_162.off", "cube_7526.off", "suzanne.obj"] {
        let b = load(b_name);
        for simd in [true, false] {
            let mut sc = SdfCollider::new(grid.clone(), a.bounds(), &b);
            if !simd {
                sc = sc.without_simd();
            }
            let mut c = SdfContact::default();
            let mut found = 0;
            for spread in [0.3, 0.6, 1.5] {
                for _ in 0..8 {
                    let pl = random_placement(&mut rng, &a, &b, spread);
                    sc.query(&pl, Interp::Trilinear, 1.0, &mut c);
                    let world: Vec<Vec3> = sc.b_world().collect();
                    let want: Vec<(u32, f32)> = if c.aabb_overlap {
                        world
                            .iter()
                            .enumerate()
                            .filter_map(|(i, p)| grid.trilinear(*p).filter(|phi| *phi < 0.0).map(|phi| (i as u32, phi)))
                            .collect()
                    } else {
                        Vec::new()
                    };
                    let got: Vec<(u32, f32)> = c.b_in_a.iter().copied().zip(c.phi.iter().copied()).collect();
                    assert_eq!(got, want, "{b_name} at {pl:?} (simd {simd})");
                    found += got.len();
                }
            }
            assert!(found > 0, "{b_name}: no placement reached inside A; the test would prove nothing");
        }
    }
}

#[test]
fn crossing_blades_touch_with_no_vertex_inside() {
    let a = box_mesh(Vec3::new(-1.0, -0.01, -0.1), Vec3::new(1.0, 0.01, 0.1));
    let b = box_mesh(Vec3::new(-0.01, -1.0, -0.1), Vec3::new(0.01, 1.0, 0.1));
    let mut mc = MeshCollider::new(&a, &b, SignMethod::Auto);
    let mut c = MeshContact::default();
    mc.query(&Placement::default(), &mut c);
    assert!(c.b_in_a.is_empty() && c.a_in_b.is_empty(), "no vertex is inside the other blade");
    assert!(c.touching && c.colliding, "the blades cross");
    // Moved apart along z they no longer touch.
    mc.query(&Placement { translation: Vec3::new(0.0, 0.0, 0.3), ..Default::default() }, &mut c);
    assert!(!c.touching && !c.colliding);
    // Far away the broad phase says no.
    mc.query(&Placement { translation: Vec3::new(5.0, 0.0, 0.0), ..Default::default() }, &mut c);
    assert!(!c.aabb_overlap && !c.colliding);
}

#[test]
fn broad_phase_is_the_box_of_the_moved_vertices() {
    // B's moved box must be exact (the overlap is reported), though the query brackets it
    // cheaply first: a sphere of 642 vertices at a generic rotation, whose true extremes are
    // none of the 26 it keeps, slid across the face x = 0 of A's box in steps of 1e-3 of its
    // size, and across the edge at x = y = 0 diagonally.
    let a = box_mesh(Vec3::ZERO, Vec3::ONE);
    let b = load("sphere_642.obj");
    let mut mc = MeshCollider::new(&a, &b, SignMethod::Auto);
    let mut c = MeshContact::default();
    let (mut yes, mut no) = (0, 0);
    for (dir, s) in [(Vec3::X, 0.3f32), (Vec3::new(1.0, 1.0, 0.0), 0.5)] {
        let scale = s / b.bounds().diagonal();
        let radius = 0.5 * b.bounds().size().x * scale;
        for step in -40..=40 {
            let reach = radius * (1.0 + step as f32 * 1e-3);
            let centre =
                Vec3::new(0.0, 0.0, 0.5) + if dir.y == 0.0 { Vec3::new(-reach, 0.5, 0.0) } else { -dir * reach };
            let pl = Placement::from_degrees(scale, Vec3::new(17.0, 41.0, 63.0), centre - b.bounds().centre());
            mc.query(&pl, &mut c);
            let moved: Vec<Vec3> = mc.b_world().collect();
            let exact = geometry::Bounds::of_points(&moved).overlaps(&a.bounds());
            assert_eq!(c.aabb_overlap, exact, "step {step} along {dir}");
            (yes, no) = (yes + exact as usize, no + !exact as usize);
        }
    }
    assert!(yes > 10 && no > 10, "the sweep crosses the boundary ({yes} overlapping, {no} apart)");
}

fn cube_collider(b: &Mesh) -> (SdfCollider, f32) {
    let a = load("cube_7526.off");
    let md = MeshDistance::new(&a, SignMethod::Auto);
    let spec = GridSpec::for_bounds(&a.bounds(), 64, None).unwrap();
    (SdfCollider::new(bake(&md, spec, true, &|_| {}), a.bounds(), b), a.bounds().max.x)
}

#[test]
fn sphere_pushed_into_a_face_is_pushed_back_along_its_normal() {
    let b = load("sphere_642.obj"); // unit sphere at the origin
    let (mut sc, face_x) = cube_collider(&b);
    let r = 0.15;
    let mut c = SdfContact::default();
    for depth in [0.02, 0.05, 0.1] {
        // Centre outside the +x face so the sphere's far side is `depth` inside.
        let pl = Placement { scale: r, translation: Vec3::new(face_x + r - depth, 0.1, -0.05), ..Placement::default() };
        sc.query(&pl, Interp::Trilinear, 10.0, &mut c);
        assert!(!c.b_in_a.is_empty(), "depth {depth}: no contact");
        let cos = c.total.normalize().dot(Vec3::X);
        assert!(cos >= 0.99, "depth {depth}: force {} has cosine {cos} with the face normal", c.total);
    }
}

#[test]
fn trilinear_force_is_linear_in_depth() {
    // A probe much smaller than its depth: all four vertices sit at about the same depth, so the
    // total is 4·k·|φ| along the normal, and twice the depth gives twice the force.
    let s = 1e-3;
    let probe = Mesh::new(
        vec![Vec3::ZERO, Vec3::Y * s, Vec3::Z * s, Vec3::new(0.0, s, s) * 0.5],
        vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
    )
    .unwrap();
    let (mut sc, face_x) = cube_collider(&probe);
    // The remeshed cube's face is planar but not at its box's maximum: find it with one exact query.
    let a = load("cube_7526.off");
    let md = MeshDistance::new(&a, SignMethod::Auto);
    let x0 = Vec3::new(face_x - 0.2, 0.05, 0.02);
    let face = x0.x - md.signed(x0).distance;
    let k = 3.0;
    let force_at = |sc: &mut SdfCollider, depth: f32| {
        let mut c = SdfContact::default();
        let centre = probe.bounds().centre();
        sc.query(
            &Placement { translation: Vec3::new(face - depth, 0.05, 0.02) - centre, ..Default::default() },
            Interp::Trilinear,
            k,
            &mut c,
        );
        assert_eq!(c.b_in_a.len(), 4);
        c.total
    };
    let (f1, f2) = (force_at(&mut sc, 0.05), force_at(&mut sc, 0.1));
    let ratio = f2.length() / f1.length();
    assert!((ratio - 2.0).abs() < 0.02, "force ratio {ratio}");
    assert!((f1.length() - 4.0 * k * 0.05).abs() < 0.01 * 0.6, "|F| = {} vs 4·k·d = 0.6", f1.length());
    assert!(f1.normalize().dot(Vec3::X) > 0.999);
}

#[test]
fn a_rod_through_a_cups_opening_is_inside_but_not_touching() {
    // An open-top box (the cup; inside is w > 1/2, which also spans its opening) and a rod that
    // enters through the opening without meeting a wall: some of the rod's vertices are inside,
    // and no triangle meets another.
    let closed = box_mesh(Vec3::ZERO, Vec3::ONE);
    let top = |t: &[u32; 3]| t.iter().all(|&v| closed.positions[v as usize].z == 1.0);
    let cup =
        Mesh::new(closed.positions.clone(), closed.triangles.iter().filter(|t| !top(t)).copied().collect()).unwrap();
    let rod = box_mesh(Vec3::new(0.4, 0.4, 0.5), Vec3::new(0.6, 0.6, 1.5));
    let mut mc = MeshCollider::new(&cup, &rod, SignMethod::Auto);
    let mut c = MeshContact::default();
    mc.query(&Placement::default(), &mut c);
    assert_eq!(mc.a().sign, SignMethod::Winding, "the cup is open");
    assert!(!c.b_in_a.is_empty() && c.b_in_a.len() < rod.vertex_count(), "{:?}", c.b_in_a);
    assert!(!c.touching, "the rod touches no wall");
    assert!(c.colliding);
}
