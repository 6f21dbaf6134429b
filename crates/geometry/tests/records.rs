//! Per-point records, scenes of placed instances and refit, against brute force over every
//! triangle, analytic spheres and fresh builds.

mod common;

use common::*;
use geometry::bvh::MeshBvh;
use geometry::bvh::refit::{REBUILD_FACTOR, RefitError};
use geometry::distance::record::{BLOCK, PointRecord};
use geometry::query::point_mesh::closest_point;
use geometry::query::point_triangle::closest_on_triangle;
use geometry::scene::Scene;
use geometry::sign::SignMethod;
use geometry::{Mesh, MeshDistance, Placement};
use glam::{DVec3, Vec3, Vec3A};

/// The nearest triangle's distance by trying every triangle (f64 for the comparison).
fn brute_distance(mesh: &Mesh, p: Vec3) -> f64 {
    (0..mesh.triangle_count())
        .map(|t| {
            let [a, b, c] = mesh.corners(t).map(Vec3A::from);
            let (q, _) = closest_on_triangle(p.into(), a, b, c);
            DVec3::from(Vec3::from(q)).distance(p.as_dvec3())
        })
        .fold(f64::INFINITY, f64::min)
}

fn triangle_distance(mesh: &Mesh, t: u32, p: Vec3) -> f64 {
    let [a, b, c] = mesh.corners(t as usize).map(Vec3A::from);
    let (q, _) = closest_on_triangle(p.into(), a, b, c);
    Vec3::from(q).as_dvec3().distance(p.as_dvec3())
}

/// Every field of `r` checked against `mesh` (in the frame of the record) by brute force.
fn check_record(mesh: &Mesh, p: Vec3, r: &PointRecord, inside: bool, tol: f64) {
    let want = brute_distance(mesh, p);
    assert!((f64::from(r.distance.abs()) - want).abs() <= tol, "{p}: |{}| vs {want}", r.distance);
    assert_eq!(r.distance < 0.0, inside && want > 0.0, "{p}: sign of {}", r.distance);
    assert!(
        (triangle_distance(mesh, r.triangle, p) - want).abs() <= tol,
        "{p}: triangle {} is not nearest",
        r.triangle
    );
    assert!((f64::from(r.point.distance(p)) - want).abs() <= tol, "{p}: closest point {}", r.point);
    let [a, b, c] = mesh.corners(r.triangle as usize);
    let w = r.barycentric;
    assert!(w.min_element() >= 0.0 && (w.element_sum() - 1.0).abs() < 1e-5, "{p}: barycentric {w}");
    assert!((a * w.x + b * w.y + c * w.z - r.point).length() < 1e-4, "{p}: barycentric {w} misses {}", r.point);
    let n = (b - a).cross(c - a).normalize();
    assert!((r.normal - n).length() < 1e-5, "{p}: normal {} vs {n}", r.normal);
}

/// An icosphere with its cap above z = 0.5 r cut away: open, signed by winding numbers.
fn bowl() -> Mesh {
    let s = icosphere(1.0, 3);
    let keep: Vec<[u32; 3]> = s
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().map(|&v| s.positions[v as usize].z).sum::<f32>() / 3.0 < 0.5)
        .collect();
    Mesh::new(s.positions, keep).unwrap()
}

/// The winding number at `p` by every triangle's solid angle (Van Oosterom and Strackee), f64.
fn brute_winding(mesh: &Mesh, p: Vec3) -> f64 {
    let p = p.as_dvec3();
    let sum: f64 = (0..mesh.triangle_count())
        .map(|t| {
            let [a, b, c] = mesh.corners(t).map(|v| v.as_dvec3() - p);
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            let num = a.dot(b.cross(c));
            let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
            2.0 * num.atan2(den)
        })
        .sum();
    sum / (4.0 * std::f64::consts::PI)
}

fn points(n: usize, lo: f32, hi: f32, seed: u64) -> Vec<Vec3> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| rng.in_box(Vec3::splat(lo), Vec3::splat(hi))).collect()
}

#[test]
fn records_match_brute_force_on_a_closed_and_an_open_mesh() {
    for (mesh, sign) in [(icosphere(1.0, 2), SignMethod::Parity), (bowl(), SignMethod::Winding)] {
        let md = MeshDistance::new(&mesh, SignMethod::Auto);
        assert_eq!(md.sign, sign);
        let pts = points(3000, -1.5, 1.5, 7);
        let mut recs = vec![PointRecord::NONE; pts.len()];
        md.records(&pts, &mut recs);
        let mut phi = vec![0.0; pts.len()];
        md.signed_distances(&pts, &mut phi);
        for ((p, r), d) in pts.iter().zip(&recs).zip(&phi) {
            assert_eq!(r.distance.to_bits(), d.to_bits(), "{p}: the record's distance is signed_distances' bits");
            assert_eq!(r.mesh, 0);
            // Signs against the exact winding number (parity agrees with it on a closed mesh),
            // away from w = 1/2 where the sign is a coin toss.
            let w = brute_winding(&mesh, *p);
            if (w - 0.5).abs() < 1e-3 {
                continue;
            }
            let inside = w > 0.5;
            check_record(&mesh, *p, r, inside, 1e-5);
            assert_eq!(md.record(*p).distance.to_bits(), d.to_bits(), "{p}: the scalar record");
        }
    }
}

#[test]
fn analytic_sphere_fields() {
    // A fine icosphere: distances to within its faceting, normals along the radius.
    let mesh = icosphere(1.0, 5);
    let md = MeshDistance::new(&mesh, SignMethod::Auto);
    let pts = points(2000, -2.0, 2.0, 3);
    let mut recs = vec![PointRecord::NONE; pts.len()];
    md.records(&pts, &mut recs);
    for (p, r) in pts.iter().zip(&recs) {
        let want = p.length() - 1.0;
        assert!((r.distance - want).abs() < 2e-3, "{p}: {} vs {want}", r.distance);
        if p.length() > 0.2 {
            assert!(r.normal.dot(p.normalize()) > 0.99, "{p}: normal {}", r.normal);
        }
    }
}

#[test]
fn records_are_the_same_whatever_the_input_is_cut_into_whole_blocks() {
    let mesh = bowl();
    let md = MeshDistance::new(&mesh, SignMethod::Auto);
    let pts = points(BLOCK + 1234, -1.5, 1.5, 11);
    let mut whole = vec![PointRecord::NONE; pts.len()];
    md.records(&pts, &mut whole);
    let mut cut = vec![PointRecord::NONE; pts.len()];
    for (o, p) in cut.chunks_mut(BLOCK).zip(pts.chunks(BLOCK)) {
        md.records(p, o);
    }
    for (k, (a, b)) in whole.iter().zip(&cut).enumerate() {
        assert!(a == b, "point {k}: {a:?} vs {b:?}");
    }
    // And on one thread.
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut single = vec![PointRecord::NONE; pts.len()];
    one.install(|| md.records(&pts, &mut single));
    assert!(whole == single);
}

#[test]
fn a_scene_answers_the_nearest_instance_signed_inside_any() {
    let (ball, bowl) = (icosphere(1.0, 2), bowl());
    let placements = [
        (0u32, Placement::default()),
        (0, Placement::from_degrees(0.5, Vec3::new(10.0, 20.0, 30.0), Vec3::new(1.8, 0.0, 0.0))),
        (1, Placement::from_degrees(1.2, Vec3::new(90.0, 0.0, 0.0), Vec3::new(-1.0, 1.5, 0.3))),
        // Overlapping the first: points in both are inside.
        (0, Placement::from_degrees(0.7, Vec3::ZERO, Vec3::new(0.0, -0.9, 0.0))),
    ];
    let mut scene = Scene::new();
    scene.add_mesh(MeshDistance::new(&ball, SignMethod::Auto));
    scene.add_mesh(MeshDistance::new(&bowl, SignMethod::Auto));
    for &(m, p) in &placements {
        scene.add_instance(m, p);
    }
    let meshes = [ball.clone(), bowl.clone()];
    // Each instance's triangles placed in the world, and the solid tests of the closed ones.
    let placed: Vec<Mesh> = placements.iter().map(|&(m, p)| Scene::flatten(&meshes, &[(m, p)])).collect();
    let pts = points(4000, -2.5, 3.0, 5);
    let mut recs = vec![PointRecord::NONE; pts.len()];
    scene.records(&pts, &mut recs);
    let solids: Vec<MeshDistance> = placed.iter().map(|m| MeshDistance::new(m, SignMethod::Auto)).collect();
    for (p, r) in pts.iter().zip(&recs) {
        let per: Vec<f64> = placed.iter().map(|m| brute_distance(m, *p)).collect();
        let nearest = per.iter().copied().fold(f64::INFINITY, f64::min);
        let i = r.mesh as usize;
        // Distances scale by the placement: allow its rounding.
        assert!((per[i] - nearest).abs() < 1e-5, "{p}: instance {i} at {} is not nearest ({nearest})", per[i]);
        let inside = solids.iter().any(|s| s.signed(*p).distance < 0.0);
        check_record(&placed[i], *p, r, inside, 1e-5);
    }
    // Moving an instance: as a scene built with it there.
    let moved = Placement::from_degrees(0.9, Vec3::new(0.0, 45.0, 0.0), Vec3::new(0.5, 2.0, -0.5));
    scene.set_placement(2, moved);
    let mut fresh = Scene::new();
    fresh.add_mesh(MeshDistance::new(&ball, SignMethod::Auto));
    fresh.add_mesh(MeshDistance::new(&bowl, SignMethod::Auto));
    for (k, &(m, p)) in placements.iter().enumerate() {
        fresh.add_instance(m, if k == 2 { moved } else { p });
    }
    let (mut a, mut b) = (vec![PointRecord::NONE; pts.len()], vec![PointRecord::NONE; pts.len()]);
    scene.records(&pts, &mut a);
    fresh.records(&pts, &mut b);
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!((x.distance.to_bits(), x.mesh), (y.distance.to_bits(), y.mesh), "point {k}");
    }
}

#[test]
fn one_unmoved_instance_is_the_mesh_itself() {
    let mesh = bowl();
    let md = MeshDistance::new(&mesh, SignMethod::Auto);
    let pts = points(5000, -1.5, 1.5, 9);
    let mut want = vec![PointRecord::NONE; pts.len()];
    md.records(&pts, &mut want);
    let mut scene = Scene::new();
    let m = scene.add_mesh(md);
    scene.add_instance(m, Placement::default());
    let mut got = vec![PointRecord::NONE; pts.len()];
    scene.records(&pts, &mut got);
    assert!(got == want);
    // Two unmoved copies of one mesh: the same distances, the first instance named.
    scene.add_instance(m, Placement::default());
    scene.records(&pts, &mut got);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.distance.to_bits(), g.mesh), (w.distance.to_bits(), 0));
    }
}

fn moved(mesh: &Mesh) -> Mesh {
    let mut m = mesh.clone();
    for (k, p) in m.positions.iter_mut().enumerate() {
        // A bump that moves every vertex differently, and a shift.
        *p *= 1.0 + 0.2 * ((k as f32) * 0.37).sin();
        *p += Vec3::new(0.3, -0.1, 0.05);
    }
    m
}

#[test]
fn a_refit_tree_answers_as_a_fresh_one() {
    let mesh = icosphere(1.0, 3);
    let mut bvh = MeshBvh::new(&mesh);
    let m = moved(&mesh);
    let cost = bvh.refit(&m).unwrap();
    let fresh = MeshBvh::new(&m);
    assert!(cost.is_finite() && cost > 0.0);
    for p in points(2000, -1.8, 1.8, 13) {
        let (a, b) = (closest_point(&bvh, p, f32::INFINITY).unwrap(), closest_point(&fresh, p, f32::INFINITY).unwrap());
        assert_eq!(a.distance, b.distance, "at {p}");
    }
    assert_eq!(bvh.extent, fresh.extent);
}

#[test]
fn a_refit_mesh_distance_answers_as_a_rebuilt_one() {
    for mesh in [icosphere(1.0, 3), bowl()] {
        let mut md = MeshDistance::new(&mesh, SignMethod::Auto).with_occupancy();
        let m = moved(&mesh);
        let report = md.refit(&m).unwrap();
        assert!(!report.rebuilt, "{report:?}");
        let fresh = MeshDistance::new(&m, md.sign).with_occupancy();
        let pts = points(20_000, -1.8, 1.8, 17);
        let (mut a, mut b) = (vec![PointRecord::NONE; pts.len()], vec![PointRecord::NONE; pts.len()]);
        md.records(&pts, &mut a);
        fresh.records(&pts, &mut b);
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x.distance.to_bits(), y.distance.to_bits(), "point {k} at {}", pts[k]);
        }
        for p in &pts[..2000] {
            assert_eq!(md.inside(*p), fresh.inside(*p), "{p}");
        }
    }
}

#[test]
fn scrambled_vertices_degrade_the_tree_and_rebuild_it() {
    let mesh = icosphere(1.0, 3);
    let mut bvh = MeshBvh::new(&mesh);
    let built_cost = bvh.fresh_cost;
    let mut m = mesh.clone();
    // Every vertex swapped with one far along the array: triangles stretch across the box.
    let n = m.positions.len();
    for k in 0..n / 2 {
        m.positions.swap(k, n - 1 - k);
    }
    let r = bvh.refit_or_rebuild(&m).unwrap();
    assert!(r.rebuilt && r.cost > REBUILD_FACTOR * built_cost, "{r:?}");
    assert_eq!(r.fresh_cost, MeshBvh::new(&m).fresh_cost);
    // A small move of the rebuilt tree does not rebuild it.
    let mut nudged = m.clone();
    for p in &mut nudged.positions {
        *p *= 1.001;
    }
    assert!(!bvh.refit_or_rebuild(&nudged).unwrap().rebuilt);
}

#[test]
fn another_mesh_is_refused() {
    let mesh = icosphere(1.0, 2);
    let mut bvh = MeshBvh::new(&mesh);
    let mut fewer = mesh.clone();
    fewer.triangles.pop();
    assert!(matches!(bvh.refit(&fewer), Err(RefitError::TriangleCount { .. })));
    let mut bad = mesh.clone();
    bad.triangles[3][1] = 1 << 30;
    assert!(matches!(bvh.refit(&bad), Err(RefitError::VertexIndex { triangle: 3, .. })));
}
