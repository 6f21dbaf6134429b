//! Marching cubes against analytic surfaces (sphere, torus: vertex count, watertightness, genus,
//! orientation, distance to the true surface) and on an exact mesh SDF.

mod common;
use common::*;
use geometry::grid::bake::bake;
use geometry::grid::marching_cubes;
use geometry::sign::SignMethod;
use geometry::{Bounds, GridSpec, MeshDistance, Topology};
use glam::Vec3;

fn sample(spec: &GridSpec, f: impl Fn(Vec3) -> f32) -> Vec<f32> {
    let mut v = Vec::with_capacity(spec.len().unwrap());
    for i in 0..spec.dims.x {
        for j in 0..spec.dims.y {
            for k in 0..spec.dims.z {
                v.push(f(spec.point(i, j, k)));
            }
        }
    }
    v
}

/// Grid edges whose two samples lie on opposite sides, counted by brute force.
fn crossing_edges(spec: &GridSpec, v: &[f32]) -> usize {
    let d = spec.dims;
    let mut n = 0;
    for i in 0..d.x {
        for j in 0..d.y {
            for k in 0..d.z {
                let a = v[spec.index(i, j, k)] < 0.0;
                for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                    if i + di < d.x
                        && j + dj < d.y
                        && k + dk < d.z
                        && a != (v[spec.index(i + di, j + dj, k + dk)] < 0.0)
                    {
                        n += 1;
                    }
                }
            }
        }
    }
    n
}

fn check_closed(topo: &Topology, genus: i64) {
    assert!(topo.closed, "{topo:?}");
    assert_eq!(topo.boundary_edges, 0);
    assert_eq!(topo.nonmanifold_edges, 0);
    assert_eq!(topo.inconsistent_edges, 0);
    assert_eq!(topo.components, 1);
    assert_eq!(topo.genus, Some(genus), "{topo:?}");
}

#[test]
fn sphere_is_watertight_genus_zero_outward_and_on_the_surface() {
    let (c, r) = (Vec3::new(0.1, -0.2, 0.05), 0.8);
    let b = Bounds { min: c - Vec3::splat(r), max: c + Vec3::splat(r) };
    for n in [7, 16, 41] {
        let spec = GridSpec::for_bounds(&b, n, Some(0.13)).unwrap();
        let v = sample(&spec, |p| (p - c).length() - r);
        let m = marching_cubes(&spec, &v, 0.0);
        assert_eq!(m.positions.len(), crossing_edges(&spec, &v));
        check_closed(&Topology::of(&m), 0);
        // Linear interpolation of a convex distance puts vertices just inside, within h²/(2r).
        let h = spec.spacing;
        for p in &m.positions {
            let e = (*p - c).length() - r;
            assert!(e <= 1e-5 && e >= -h * h / (2.0 * r) - 1e-5, "n {n}: {e}");
        }
        let exact = 4.0 / 3.0 * std::f64::consts::PI * (r as f64).powi(3);
        let vol = m.signed_volume();
        assert!(vol > 0.0 && (vol - exact).abs() / exact < 3.0 * h as f64 / r as f64, "n {n}: {vol} vs {exact}");
    }
}

#[test]
fn torus_has_genus_one() {
    let (big, small) = (0.7f32, 0.25f32);
    let torus = |p: Vec3| Vec3::new((p.x * p.x + p.y * p.y).sqrt() - big, p.z, 0.0).length() - small;
    let b = Bounds { min: Vec3::new(-1.0, -1.0, -0.3), max: Vec3::new(1.0, 1.0, 0.3) };
    for n in [24, 60] {
        let spec = GridSpec::for_bounds(&b, n, Some(0.1)).unwrap();
        let v = sample(&spec, torus);
        let m = marching_cubes(&spec, &v, 0.0);
        assert_eq!(m.positions.len(), crossing_edges(&spec, &v));
        check_closed(&Topology::of(&m), 1);
        let h = spec.spacing;
        for p in &m.positions {
            assert!(torus(*p).abs() < 0.5 * h, "n {n}: {}", torus(*p));
        }
        let exact = 2.0 * std::f64::consts::PI.powi(2) * big as f64 * (small as f64).powi(2);
        assert!((m.signed_volume() - exact).abs() / exact < 0.05);
    }
}

#[test]
fn a_field_cut_by_the_grid_is_open_only_at_the_grid_boundary() {
    // A plane z = 0.3 through the whole box: one open sheet, oriented towards +z.
    let b = Bounds { min: Vec3::ZERO, max: Vec3::ONE };
    let spec = GridSpec::for_bounds(&b, 9, Some(0.0)).unwrap();
    let v = sample(&spec, |p| p.z - 0.3);
    let m = marching_cubes(&spec, &v, 0.0);
    let topo = Topology::of(&m);
    assert_eq!(topo.components, 1);
    assert_eq!(topo.boundary_edges, 4 * 8);
    assert_eq!(topo.inconsistent_edges, 0);
    for t in 0..m.triangles.len() {
        let [a, b, c] = m.corners(t);
        assert!((b - a).cross(c - a).z > 0.0);
    }
    // Nothing crosses: nothing drawn.
    let none = marching_cubes(&spec, &vec![1.0; v.len()], 0.0);
    assert!(none.triangles.is_empty() && none.positions.is_empty());
}

#[test]
fn the_exact_grid_of_a_mesh_reconstructs_it() {
    let mesh = load("bunny.off");
    let md = MeshDistance::new(&mesh, SignMethod::Auto);
    let spec = GridSpec::for_bounds(&mesh.bounds(), 64, None).unwrap();
    let grid = bake(&md, spec, false, &|_| {});
    let m = marching_cubes(&spec, &grid.values, 0.0);
    let topo = Topology::of(&m);
    assert!(topo.closed && topo.inconsistent_edges == 0, "{topo:?}");
    // Vertices lie on the interpolated zero set: within a cell of the true surface.
    let h = spec.spacing;
    for p in m.positions.iter().step_by(7) {
        assert!(md.signed(*p).distance.abs() < 0.5 * h);
    }
    let (v0, v1) = (mesh.signed_volume(), m.signed_volume());
    assert!((v1 - v0).abs() / v0 < 0.03, "{v1} vs {v0}");
}
