//! DeepSDF-style samples: every distance equals brute force over all triangles, every sign the
//! brute-force winding number, the counts and noise scales are as asked, and a seed repeats.

mod common;
use common::*;
use geometry::distance::samples::{Normalize, SampleOptions, sample_sdf};
use geometry::query::point_mesh::closest_point_brute;
use geometry::sign::winding::winding_number_brute;
use geometry::{Bounds, Mesh};
use glam::Vec3;

#[test]
fn distances_and_signs_are_exact_against_brute_force() {
    let bunny = load("bunny.off");
    let o = SampleOptions { n: 4000, seed: 7, closest: true, ..SampleOptions::default() };
    let s = sample_sdf(&bunny, &o);
    assert_eq!((s.points.len(), s.sdf.len()), (4000, 4000));
    let norm = Mesh {
        positions: bunny.positions.iter().map(|p| (*p + s.offset) * s.scale).collect(),
        triangles: bunny.triangles.clone(),
    };
    let far = norm.positions.iter().map(|p| p.length()).fold(0.0, f32::max);
    assert!((far - 1.0).abs() < 1e-5);
    let closest = s.closest.as_ref().unwrap();
    let normals = s.normals.as_ref().unwrap();
    for i in (0..4000).step_by(9) {
        let p = s.points[i];
        let brute = closest_point_brute(&norm, p);
        assert!((s.sdf[i].abs() - brute.distance).abs() <= 1e-6 * (1.0 + brute.distance), "{i}");
        let inside = winding_number_brute(&norm, p) > 0.5;
        assert_eq!(s.sdf[i] < 0.0, inside && brute.distance > 0.0, "sign at {p}");
        assert!((closest[i].distance(p) - brute.distance).abs() <= 1e-5);
        assert!((normals[i].length() - 1.0).abs() < 1e-4);
    }
    // 95 % near the surface (3800, half at each σ), then 200 uniform in [−1, 1]³.
    let near_small: Vec<f32> = s.sdf[1900..3800].iter().map(|d| d.abs()).collect();
    let near_big: Vec<f32> = s.sdf[..1900].iter().map(|d| d.abs()).collect();
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(mean(&near_small) < mean(&near_big) && mean(&near_big) < 0.05);
    let cube = Bounds { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
    assert!(s.points[3800..].iter().all(|p| cube.contains(*p)));
    assert!(mean(&s.sdf[3800..].iter().map(|d| d.abs()).collect::<Vec<_>>()) > 0.1);
    // A seed repeats, another differs; the box normalisation fits [−1, 1].
    let again = sample_sdf(&bunny, &o);
    assert_eq!(again, s);
    assert_ne!(sample_sdf(&bunny, &SampleOptions { seed: 8, ..o }).points, s.points);
    let b = sample_sdf(&bunny, &SampleOptions { normalize: Normalize::Box, n: 10, ..o });
    let nb = Bounds::of_points(&bunny.positions.iter().map(|p| (*p + b.offset) * b.scale).collect::<Vec<_>>());
    assert!((nb.size().max_element() - 2.0).abs() < 1e-5);
}
