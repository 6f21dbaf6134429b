//! Shared helpers for the integration tests: the assets and small analytic meshes.
#![allow(dead_code)]

use geometry::Mesh;
use geometry::io::read_mesh;
use glam::Vec3;
use std::path::PathBuf;

/// Path of a file in the top-level `assets/` folder.
pub fn asset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name)
}

/// Reads an asset mesh.
pub fn load(name: &str) -> Mesh {
    read_mesh(&asset(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// The closed shared meshes.
pub const CLOSED: [&str; 10] = [
    "armadillo.off",
    "bunny.off",
    "spot.ply",
    "knot.off",
    "eight.off",
    "fandisk.off",
    "triceratops.off",
    "cube_7526.off",
    "sphere_162.off",
    "sphere_642.obj",
];

/// An icosphere of radius `r` after `subdivisions` loop-free midpoint subdivisions, projected.
pub fn icosphere(r: f32, subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut p: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|v| Vec3::from_array(*v).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        let mut m = |a: u32, b: u32, p: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                p.len() as u32 - 1
            })
        };
        for [a, b, c] in f {
            let (ab, bc, ca) = (m(a, b, &mut p), m(b, c, &mut p), m(c, a, &mut p));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    Mesh::new(p.into_iter().map(|v| v * r).collect(), f).unwrap()
}

/// The axis-aligned box [min, max] as 12 outward triangles.
pub fn box_mesh(min: Vec3, max: Vec3) -> Mesh {
    let p = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        })
        .collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let polys: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
    Mesh::from_polygons(p, &polys).unwrap()
}

/// The library's documented generator, with helpers for test points.
pub struct Rng(geometry::mesh::sample::SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(geometry::mesh::sample::SplitMix64(seed))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        self.0.next_f64() as f32
    }
    /// Uniform in the box.
    pub fn in_box(&mut self, min: Vec3, max: Vec3) -> Vec3 {
        min + (max - min) * Vec3::new(self.f32(), self.f32(), self.f32())
    }
}
