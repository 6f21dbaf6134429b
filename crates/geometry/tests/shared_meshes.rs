//! `info` facts and Taubin's volume behaviour on the shared meshes and an icosphere.

mod common;
use common::*;
use geometry::smooth::taubin::{Mode, Schedule, Smoother};
use geometry::{Adjacency, Topology};

#[test]
fn closed_meshes_and_genus() {
    for (name, genus) in [("armadillo.off", 0), ("bunny.off", 0), ("spot.ply", 0), ("knot.off", 1), ("eight.off", 2)] {
        let t = Topology::of(&load(name));
        assert!(t.closed, "{name} should be closed");
        assert_eq!(t.genus, Some(genus), "{name}");
        assert_eq!(t.components, 1, "{name}");
    }
}

#[test]
fn open_meshes() {
    for name in ["teapot_open.obj", "bunny_scan_res4_open.ply"] {
        let t = Topology::of(&load(name));
        assert!(!t.closed && t.boundary_edges > 0, "{name}");
        assert_eq!(t.genus, None);
    }
    // The scan has non-manifold edges as its source says.
    assert!(Topology::of(&load("bunny_scan_res4_open.ply")).nonmanifold_edges > 0);
}

#[test]
fn counts_match_the_sources() {
    for (name, v, f) in [
        ("armadillo.off", 26002, 52000),
        ("bunny.off", 37706, 75408),
        ("spot.ply", 2930, 5856),
        ("suzanne.obj", 507, 968),
        ("teapot_open.obj", 3644, 6320),
    ] {
        let m = load(name);
        assert_eq!((m.vertex_count(), m.triangle_count()), (v, f), "{name}");
    }
}

#[test]
fn icosphere_volume_under_each_mode() {
    let m = icosphere(1.0, 5);
    let adj = Adjacency::from_mesh(&m);
    // Shrink strictly reduces the volume every iteration.
    let mut s = Smoother::new(&m.positions, adj.clone());
    let mut last = m.signed_volume();
    for _ in 0..20 {
        s.step(Mode::Shrink, 0.5, 0.0);
        let v = geometry::mesh::signed_volume(s.positions(), &m.triangles);
        assert!(v < last, "shrink must reduce the volume: {v} !< {last}");
        last = v;
    }
    // Inflate with the study's (λ, μ) = (0.25, 0.30) grows it.
    let mut s = Smoother::new(&m.positions, adj.clone());
    s.run(Mode::Inflate, &Schedule::constant(0.25), 0.30, 10);
    assert!(geometry::mesh::signed_volume(s.positions(), &m.triangles) > m.signed_volume());
    // Taubin λ|μ keeps the volume within 1 % over 50 iterations of a noisy sphere, while |δ| falls.
    let mut rng = Rng::new(7);
    let noisy: Vec<_> = m.positions.iter().map(|p| *p * (1.0 + 0.004 * (rng.f32() - 0.5))).collect();
    let v0 = geometry::mesh::signed_volume(&noisy, &m.triangles);
    let norm = |p: &[glam::Vec3]| {
        geometry::smooth::laplacian::differential_coordinates(p, &adj).iter().map(|d| d.length() as f64).sum::<f64>()
    };
    let n0 = norm(&noisy);
    let mut s = Smoother::new(&noisy, adj.clone());
    s.run(Mode::Taubin, &Schedule::constant(0.6307), 0.6732, 50);
    let v1 = geometry::mesh::signed_volume(s.positions(), &m.triangles);
    assert!(((v1 - v0) / v0).abs() < 0.01, "taubin volume {v0} -> {v1}");
    let n1 = norm(s.positions());
    assert!(n1 < 0.8 * n0, "taubin must smooth the noise: sum |δ| {n0} -> {n1}");
}

#[test]
fn adjacency_is_symmetric_sorted_and_unique_on_bunny() {
    let m = load("bunny.off");
    let a = Adjacency::from_mesh(&m);
    for i in 0..a.len() {
        let r = a.neighbors(i);
        assert!(r.windows(2).all(|w| w[0] < w[1]), "row {i} sorted and unique");
        for &j in r {
            assert!(a.neighbors(j as usize).binary_search(&(i as u32)).is_ok(), "{i} <-> {j}");
        }
    }
    // Closed manifold: 2E neighbour entries.
    assert_eq!(a.neighbors.len(), 2 * Topology::of(&m).edges);
}

#[test]
fn smoother_equals_the_csr_reference_pass() {
    // The Smoother renumbers, splits vertices by degree and pads rings; the plain CSR pass in the
    // input order is the reference. Bunny has degrees 3 to 10+; the fan's hub has degree 16.
    let mut fan_p = vec![glam::Vec3::ZERO];
    let mut fan_t = Vec::new();
    for k in 0..16u32 {
        let a = k as f32 / 16.0 * std::f32::consts::TAU;
        fan_p.push(glam::Vec3::new(a.cos(), a.sin(), 0.1 * (k % 3) as f32));
        fan_t.push([0, 1 + k, 1 + (k + 1) % 16]);
    }
    let fan = geometry::Mesh::new(fan_p, fan_t).unwrap();
    for m in [load("bunny.off"), fan] {
        let adj = Adjacency::from_mesh(&m);
        assert!((0..adj.len()).any(|i| adj.neighbors(i).len() > 8), "a vertex beyond eight slots");
        let mut s = Smoother::new(&m.positions, adj.clone());
        s.run(Mode::Taubin, &Schedule::constant(0.5), 0.53, 3);
        let (mut a, mut b) = (m.positions.clone(), m.positions.clone());
        for _ in 0..3 {
            geometry::smooth::laplacian::laplacian_pass(&a, &mut b, &adj, 0.5);
            geometry::smooth::laplacian::laplacian_pass(&b, &mut a, &adj, -0.53);
        }
        let scale = m.bounds().diagonal();
        for (i, (p, q)) in s.positions().iter().zip(&a).enumerate() {
            assert!((*p - *q).length() <= 1e-6 * scale, "vertex {i}: {p} vs {q}");
        }
    }
}
