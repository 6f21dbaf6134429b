//! Mesh–mesh distance, depth and contacts: against brute force over every triangle pair,
//! analytic boxes and spheres, and the symmetry of A and B.

mod common;

use common::*;
use geometry::Placement;
use geometry::collide::pair::{MeshPair, Side};
use geometry::query::mesh_mesh::{PairScratch, mesh_distance, mesh_distance_brute};
use geometry::sign::SignMethod;
use glam::Vec3;

fn placement(t: Vec3, r: Vec3, s: f32) -> Placement {
    Placement::from_degrees(s, r, t)
}

#[test]
fn tree_search_equals_brute_force() {
    let mut rng = Rng::new(5);
    let pairs =
        [("icosahedron.off", "sphere_162.off"), ("cube.off", "suzanne.obj"), ("sphere_162.off", "teapot_open.obj")];
    for (na, nb) in pairs {
        let (a, b) = (load(na), load(nb));
        let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
        let mut scratch = PairScratch::default();
        let d = a.bounds().diagonal();
        let placements = if a.triangle_count() * b.triangle_count() > 100_000 { 12 } else { 40 };
        for k in 0..placements {
            // Apart, grazing and crossing placements alike.
            let reach = if k % 2 == 0 { 1.2 } else { 0.4 };
            let t = (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 2.0 * reach * d + a.bounds().centre()
                - b.bounds().centre();
            let mut p = placement(t, Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 360.0, 0.5 + rng.f32());
            if k % 4 == 3 {
                // Grazing: B slid along its offset until the surfaces are a thousandth of A's
                // diagonal apart, where box bounds prune closest to the answer.
                let (centre, dir) =
                    (a.bounds().centre() - b.bounds().centre(), t - (a.bounds().centre() - b.bounds().centre()));
                let (mut lo, mut hi) = (0.0f32, 4.0f32);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    let q = Placement { translation: centre + dir * mid, ..p };
                    if pair.distance(&q).distance < 1e-3 * d as f64 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                p.translation = centre + dir * hi;
            }
            let xf = pair.transform(&p);
            let fast = mesh_distance(&pair.a().bvh, &pair.b().bvh, &xf, &mut scratch).unwrap();
            let slow = mesh_distance_brute(&a, &b, &xf);
            assert!(
                (fast.distance - slow.distance).abs() <= 1e-9 * d as f64,
                "{na}/{nb} #{k}: {} vs {}",
                fast.distance,
                slow.distance
            );
            // The witnesses lie on their triangles and are the distance apart.
            assert!(((fast.a - fast.b).length() as f64 - fast.distance).abs() <= 1e-5 * d as f64);
            let on_a = geometry::query::point_mesh::closest_point_brute(&a, fast.a);
            assert!(on_a.distance <= 1e-5 * d);
            let r = pair.query(&p);
            assert_eq!(r.closest.distance, fast.distance);
            assert_eq!(r.intersecting, fast.distance == 0.0 || r.depth > 0.0);
        }
    }
}

#[test]
fn boxes_apart_and_overlapping() {
    let a = box_mesh(Vec3::splat(-1.0), Vec3::splat(1.0));
    let b = box_mesh(Vec3::splat(-1.0), Vec3::splat(1.0));
    let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
    // Apart along x by 0.5: faces 0.5 apart.
    let r = pair.query(&placement(Vec3::new(2.5, 0.3, -0.2), Vec3::ZERO, 1.0));
    assert!((r.closest.distance - 0.5).abs() < 1e-6, "{}", r.closest.distance);
    assert!(!r.intersecting && r.depth == 0.0 && r.contacts.is_empty());
    // Overlapping by 0.3 along x: depth 0.3, normal ±x.
    let r = pair.query(&placement(Vec3::new(1.7, 0.0, 0.0), Vec3::ZERO, 1.0));
    assert_eq!(r.closest.distance, 0.0);
    assert!(r.intersecting);
    assert!((r.depth - 0.3).abs() <= r.tolerance + 1e-5, "depth {} (tolerance {})", r.depth, r.tolerance);
    let deepest = r.deepest.unwrap();
    let want = if deepest.on == Side::B { Vec3::X } else { -Vec3::X };
    assert!(deepest.normal.dot(want) > 0.999, "{:?}", deepest);
    assert!(!r.contacts.is_empty() && r.contacts.len() <= geometry::collide::pair::MAX_CONTACTS);
    for c in &r.contacts {
        assert!(c.depth > 0.0 && c.depth <= r.depth + 1e-6);
        assert!((c.normal.length() - 1.0).abs() < 1e-4);
    }
    // A small box wholly inside a big one: the surfaces are apart, the solids overlap.
    let small = box_mesh(Vec3::splat(-0.2), Vec3::splat(0.2));
    let mut pair = MeshPair::new(&a, &small, SignMethod::Auto);
    let r = pair.query(&Placement::default());
    assert!((r.closest.distance - 0.8).abs() < 1e-6);
    assert!(r.intersecting);
    // The small box's farthest point from A's faces: its corners at 0.8, its face centres at
    // 0.8 too (every point of it is within 0.8 + ... of a face): the deepest is 0.8.
    assert!((r.depth - 0.8).abs() <= r.tolerance + 1e-5, "{}", r.depth);
}

#[test]
fn spheres_match_the_analytic_answers() {
    let (radius, subdiv) = (1.0f32, 4);
    let a = icosphere(radius, subdiv);
    let b = icosphere(radius, subdiv);
    // The polyhedra lie between the inscribed radius and 1.
    let inner = a.positions.iter().map(|p| p.length()).fold(f32::INFINITY, f32::min) * 0.995;
    let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
    for gap in [0.5f32, 0.1] {
        let r = pair.query(&placement(Vec3::new(2.0 + gap, 0.0, 0.0), Vec3::new(10.0, 20.0, 30.0), 1.0));
        let d = r.closest.distance as f32;
        assert!(d >= gap - 1e-5 && d <= gap + 2.0 * (radius - inner) + 1e-5, "gap {gap}: {d}");
    }
    for overlap in [0.2f32, 0.6] {
        let r = pair.query(&placement(Vec3::new(2.0 - overlap, 0.0, 0.0), Vec3::ZERO, 1.0));
        assert!(r.intersecting && r.closest.distance == 0.0);
        // 2R − D between the polyhedra's bounds.
        assert!((r.depth - overlap).abs() <= 2.0 * (radius - inner) + r.tolerance, "overlap {overlap}: {}", r.depth);
        let n = r.deepest.unwrap().normal;
        assert!(n.x.abs() > 0.99, "normal along the centres' line: {n}");
    }
}

#[test]
fn swapping_a_and_b_gives_the_same_distance() {
    let (a, b) = (load("suzanne.obj"), load("sphere_162.off"));
    let mut ab = MeshPair::new(&a, &b, SignMethod::Auto);
    let mut rng = Rng::new(9);
    for _ in 0..20 {
        let t = (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 3.0;
        let p = placement(t, Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 90.0, 1.0);
        let xf = ab.transform(&p);
        let r = ab.query(&p);
        // A moved by the inverse map, B fixed: the same surfaces relative to each other.
        let a_moved: Vec<Vec3> = a.positions.iter().map(|&q| xf.unapply(q)).collect();
        let a2 = geometry::Mesh::new(a_moved, a.triangles.clone()).unwrap();
        let identity = geometry::collide::placement::Placement::default().transform(a2.bounds().centre());
        let brute = mesh_distance_brute(&b, &a2, &identity);
        assert!(
            (r.closest.distance - brute.distance).abs() <= 1e-5 * (1.0 + brute.distance),
            "{} vs {}",
            r.closest.distance,
            brute.distance
        );
    }
}

#[test]
fn time_of_impact_by_conservative_advancement() {
    let a = box_mesh(Vec3::splat(-1.0), Vec3::splat(1.0));
    let b = icosphere(0.5, 3);
    let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
    // The sphere's nearest point starts 1.5 from the face x = 1 and moves by 3 along −x.
    let start = placement(Vec3::new(3.0, 0.2, 0.1), Vec3::ZERO, 1.0);
    let (t, hit) = pair.time_of_impact(&start, Vec3::new(-3.0, 0.0, 0.0)).unwrap();
    let inner = b.positions.iter().map(|p| p.x).fold(f32::INFINITY, f32::min).abs();
    let want = (3.0 - inner - 1.0) / 3.0;
    assert!((t - want).abs() < 1e-5, "t {t} want {want}");
    assert!(hit.distance < 1e-5);
    // Never there: moving away, or not far enough.
    assert!(pair.time_of_impact(&start, Vec3::new(3.0, 0.0, 0.0)).is_none());
    assert!(pair.time_of_impact(&start, Vec3::new(-1.0, 0.0, 0.0)).is_none());
    // Already touching: t = 0.
    let (t0, _) = pair.time_of_impact(&placement(Vec3::new(1.2, 0.0, 0.0), Vec3::ZERO, 1.0), Vec3::X).unwrap();
    assert_eq!(t0, 0.0);
}

/// B a fifth of A's diagonal across, turned, its box centre on A's vertex `v` moved `out` along
/// the ray from A's box centre (0: crossing A's surface).
fn on_vertex(a: &geometry::Mesh, b: &geometry::Mesh, v: usize, out: f32) -> Placement {
    let scale = 0.2 * a.bounds().diagonal() / b.bounds().diagonal();
    let dir = (a.positions[v] - a.bounds().centre()).normalize();
    placement(a.positions[v] + dir * out - b.bounds().centre(), Vec3::new(20.0, 30.0, 40.0), scale)
}

#[test]
fn occupancy_cells_change_no_answer() {
    // Closed and open meshes crossing armadillo's surface: the depth, its point and the
    // contacts are the same with the cells skipping outside triangles as without.
    let a = load("armadillo.off");
    for nb in ["sphere_162.off", "suzanne.obj"] {
        let b = load(nb);
        let mut plain = MeshPair::new(&a, &b, SignMethod::Auto);
        let mut cells = MeshPair::new(&a, &b, SignMethod::Auto).with_occupancy();
        for v in [100, 1000, 10_000] {
            let p = on_vertex(&a, &b, v, 0.0);
            let (x, y) = (plain.query(&p), cells.query(&p));
            assert!(x.depth > 0.0, "{nb} at vertex {v}: crossing");
            assert_eq!(x, y, "{nb} at vertex {v}");
        }
    }
}

#[test]
fn a_reused_report_answers_as_a_fresh_query() {
    // One report refilled through crossing, apart, far and crossing placements (the window's
    // use): each answer equals a fresh pair's `query`, nothing left over from the last.
    let a = load("armadillo.off");
    for nb in ["sphere_162.off", "suzanne.obj"] {
        let b = load(nb);
        let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
        let at = |v: usize, out: f32| on_vertex(&a, &b, v, out);
        let far = Placement { translation: Vec3::splat(1e4), ..Default::default() };
        let mut report = geometry::collide::pair::PairReport::default();
        let (mut crossing, mut apart) = (0, 0);
        for p in [at(1000, 0.0), at(1000, 0.5 * a.bounds().diagonal()), far, at(10_000, 0.0), at(100, 0.0), far] {
            // Cold, as a fresh pair (warm, of two equally near triangles either may be named).
            pair.forget_witnesses();
            pair.query_into(&p, &mut report);
            let fresh = MeshPair::new(&a, &b, SignMethod::Auto).query(&p);
            assert_eq!(report, fresh, "{nb} at {p:?}");
            if report.depth > 0.0 {
                crossing += 1;
            } else if !report.intersecting {
                assert!(report.contacts.is_empty() && report.deepest.is_none(), "{nb}: apart, nothing left over");
                apart += 1;
            }
        }
        assert!(crossing >= 2 && apart >= 2, "{nb}: {crossing} crossing, {apart} apart placements");
    }
}

#[test]
fn time_of_impact_of_a_turning_body() {
    // A rod turning a quarter turn about z sweeps its tip through a block that it never reaches
    // without turning: the turning advancement stops it within the gap, no later than the first
    // instant of the turn (sampled finely, brute force) within half the gap (each step leaves at
    // least that), and no sooner than the first within the gap.
    use glam::Quat;
    let a = box_mesh(Vec3::new(-0.1, 0.8, -0.1), Vec3::new(0.1, 1.2, 0.1));
    let b = box_mesh(Vec3::new(-1.0, -0.02, -0.02), Vec3::new(1.0, 0.02, 0.02));
    let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
    let start = Placement::default();
    let gap = 1e-3;
    for turn in [Vec3::new(0.0, 0.0, std::f32::consts::FRAC_PI_2), Vec3::new(0.0, 0.0, 3.0)] {
        assert!(pair.time_to_gap(&start, Vec3::ZERO, gap as f64).is_none());
        let (t, hit) =
            pair.time_to_gap_turning(&start, Vec3::ZERO, turn, gap as f64).expect("the tip reaches the block");
        assert!(hit.distance <= gap as f64 && hit.distance > 0.0, "{}", hit.distance);
        let at = |u: f32| Placement { rotation: Quat::from_scaled_axis(turn * u), ..start };
        let mut first = |within: f32| {
            (0..=8000)
                .map(|k| k as f32 / 8000.0)
                .find(|&u| pair.distance(&at(u)).distance <= within as f64)
                .expect("the turn reaches the block")
        };
        let (first, half) = (first(gap), first(0.5 * gap));
        assert!(
            t <= half + 1e-6 && t > first - 2e-4,
            "turn {turn}: t {t}, first sampled within the gap {first}, half {half}"
        );
        // Spinning about its own axis the rod never reaches the block.
        let spin = Vec3::new(turn.length(), 0.0, 0.0);
        assert!(pair.time_to_gap_turning(&start, Vec3::ZERO, spin, gap as f64).is_none());
    }
    // Turning and moving together: the moving tip's speed bound still holds.
    let (t, _) = pair
        .time_to_gap_turning(&start, Vec3::new(0.0, 0.3, 0.0), Vec3::new(0.0, 0.0, 1.5), gap as f64)
        .expect("the tip reaches the block");
    let at = |u: f32| Placement {
        rotation: Quat::from_scaled_axis(Vec3::new(0.0, 0.0, 1.5) * u),
        translation: Vec3::new(0.0, 0.3, 0.0) * u,
        ..start
    };
    let mut first = |within: f32| {
        (0..=8000).map(|k| k as f32 / 8000.0).find(|&u| pair.distance(&at(u)).distance <= within as f64).unwrap()
    };
    let (first, half) = (first(gap), first(0.5 * gap));
    assert!(t <= half + 1e-6 && t > first - 2e-4, "t {t}, first sampled within the gap {first}, half {half}");
}

#[test]
fn depth_and_contacts_hold_against_brute_force_on_crossing_meshes() {
    // spot crossed by a sphere (closed: parity signs) and by the open suzanne (winding
    // numbers, carried between the search's points) a fifth of its size centred on three of
    // its vertices. The independent answer: φ by brute force (the nearest of every triangle,
    // the sign by the exact winding number) at the reported points, and at every vertex of
    // either surface, every centroid and random points on every triangle, none of which may
    // lie deeper than the certified depth.
    for nb in ["sphere_162.off", "suzanne.obj"] {
        crossing_depth_against_brute_force(nb);
    }
}

fn crossing_depth_against_brute_force(nb: &str) {
    let (a, b) = (load("spot.ply"), load(nb));
    let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
    let scale = 0.2 * a.bounds().diagonal() / b.bounds().diagonal();
    let phi = |m: &geometry::Mesh, p: Vec3| {
        let d = geometry::query::point_mesh::closest_point_brute(m, p).distance;
        if geometry::sign::winding::winding_number_brute(m, p) > 0.5 { -d } else { d }
    };
    // Vertices, centroids and random points inside every triangle: the certified depth
    // bounds the depth everywhere on the surfaces, not only where the search looked.
    let mut rng = Rng::new(17);
    let mut samples = |m: &geometry::Mesh| -> Vec<Vec3> {
        let mut s = m.positions.clone();
        for t in 0..m.triangle_count() {
            let [x, y, z] = m.corners(t);
            s.push((x + y + z) / 3.0);
            for _ in 0..3 {
                let (u, v) = (rng.f32(), rng.f32());
                let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
                s.push(x + (y - x) * u + (z - x) * v);
            }
        }
        s
    };
    for v in [10, 1000, 2500] {
        let pl = placement(a.positions[v] - b.bounds().centre(), Vec3::new(20.0, 30.0, 40.0), scale);
        let r = pair.query(&pl);
        let xf = pair.transform(&pl);
        assert!(r.intersecting && r.depth > 0.0, "{nb} at vertex {v}");
        // The depth of a point of `on`'s surface, in world units.
        let depth_of = |p: Vec3, on: Side| match on {
            Side::B => -phi(&a, p),
            Side::A => -phi(&b, xf.unapply(p)) * xf.scale,
        };
        let deepest = r.deepest.unwrap();
        assert!(
            (depth_of(deepest.point, deepest.on) - r.depth).abs() <= 1e-4 * r.depth,
            "{nb} at vertex {v}: {deepest:?}"
        );
        for c in &r.contacts {
            assert!(c.depth > 0.0 && c.depth <= r.depth);
            assert!((depth_of(c.point, c.on) - c.depth).abs() <= 1e-4 * r.depth, "{nb} at vertex {v}: {c:?}");
        }
        let b_world: Vec<Vec3> = samples(&b).into_iter().map(|p| xf.apply(p)).collect();
        let deepest_sampled = b_world
            .iter()
            .map(|&p| depth_of(p, Side::B))
            .chain(
                samples(&a)
                    .into_iter()
                    .filter(|p| (*p - a.positions[v]).length() < 0.2 * a.bounds().diagonal())
                    .map(|p| depth_of(p, Side::A)),
            )
            .fold(f32::MIN, f32::max);
        assert!(
            deepest_sampled <= r.depth + r.tolerance + 1e-5,
            "{nb} at vertex {v}: a sample at {deepest_sampled} > {}",
            r.depth
        );
        assert!(
            deepest_sampled > 0.5 * r.depth,
            "{nb} at vertex {v}: the samples reach {deepest_sampled} of {}",
            r.depth
        );
    }
}
