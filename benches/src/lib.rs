//! Shared inputs for the criterion benchmarks: the assets and a large procedural mesh.

use geometry::Mesh;
use geometry::io::read_mesh;
use glam::Vec3;
use std::path::PathBuf;

/// Reads a mesh from the top-level `assets/` folder.
pub fn asset(name: &str) -> Mesh {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets").join(name);
    read_mesh(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// A closed torus of `n × n` vertices (radii 1 and 0.35): a large mesh of known size for the
/// 1M-vertex GPU targets.
pub fn torus(n: u32) -> Mesh {
    let mut p = Vec::with_capacity((n * n) as usize);
    for i in 0..n {
        for j in 0..n {
            let (u, v) = (i as f32 / n as f32 * std::f32::consts::TAU, j as f32 / n as f32 * std::f32::consts::TAU);
            p.push(Vec3::new((1.0 + 0.35 * v.cos()) * u.cos(), (1.0 + 0.35 * v.cos()) * u.sin(), 0.35 * v.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % n) * n + (j % n);
    let mut t = Vec::with_capacity((2 * n * n) as usize);
    for i in 0..n {
        for j in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh::new(p, t).expect("the torus is a valid mesh")
}

/// 10,242 points in and around `a` (sphere_642's vertices at 0.3–0.4 of its box about its
/// centre): the containment benches' points, ours and the peers' (`benches/report.py` makes the
/// same ones).
pub fn containment_points(a: &Mesh) -> Vec<Vec3> {
    let probe = asset("sphere_642.obj");
    (0..10242)
        .map(|i| {
            let p = probe.positions[i % probe.vertex_count()];
            a.bounds().centre() + p * (0.3 + 0.1 * (i as f32 / 10242.0)) * a.bounds().size()
        })
        .collect()
}

/// The criterion settings every bench uses: `samples` samples, a short warm-up, `seconds` of
/// measurement (the 2-core CI class machine cannot afford criterion's defaults on the big grids).
pub fn config(samples: usize, seconds: u64) -> criterion::Criterion {
    criterion::Criterion::default()
        .sample_size(samples)
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_secs(seconds))
}
