//! The zero level set of a sparse grid: marching cubes over the cells with a corner in a stored
//! brick, each cell taken by the brick of its first such corner. With a band of at least one
//! spacing no other cell changes sign (a sign change along an edge puts the surface within one
//! spacing of both ends, so both lie in stored bricks), and the vertices on crossing edges come
//! from values within the band, so the mesh is the one [`crate::grid::marching_cubes`] makes
//! from the dense bake, vertex for vertex.

use super::SparseGrid;
use crate::grid::marching_cubes::{EDGES, case_triangles, corner_offset, crossing};
use crate::mesh::Mesh;
use glam::{UVec3, Vec3};
use rayon::prelude::*;

/// One brick's crossing vertices (keyed by grid edge) and triangles (as edge keys).
type BrickSurface = (Vec<(u64, Vec3)>, Vec<[u64; 3]>);

impl SparseGrid {
    /// The surface `value = level` (|level| below the band) as a welded mesh, vertices in the
    /// order of their grid edges (sample index, then axis), as the dense marching cubes numbers
    /// them.
    pub fn zero_level_set(&self, level: f32) -> Mesh {
        let spec = self.spec;
        let d = spec.dims;
        let b = self.brick;
        let inside = |v: f32| v < level;
        let key = |s: UVec3, axis: usize| {
            ((s.x as u64 * d.y as u64 + s.y as u64) * d.z as u64 + s.z as u64) * 3 + axis as u64
        };
        let per_brick: Vec<BrickSurface> = self
            .coords
            .par_iter()
            .map(|&c| {
                let (mut verts, mut tris) = (Vec::new(), Vec::new());
                let lo = (c * b).saturating_sub(UVec3::ONE);
                let hi = (c * b + UVec3::splat(b)).min(d - UVec3::ONE);
                let stored = |s: UVec3| self.tile_sign[self.tile_index(s / b)] == 0;
                for i in lo.x..hi.x {
                    for j in lo.y..hi.y {
                        for k in lo.z..hi.z {
                            let owner = (0..8).map(|n| {
                                let [di, dj, dk] = corner_offset(n);
                                UVec3::new(i + di as u32, j + dj as u32, k + dk as u32)
                            });
                            if owner.into_iter().find(|&s| stored(s)).map(|s| s / b) != Some(c) {
                                continue;
                            }
                            let mut v = [0.0f32; 8];
                            let mut case = 0;
                            for (n, vn) in v.iter_mut().enumerate() {
                                let [di, dj, dk] = corner_offset(n);
                                *vn = self.value(i + di as u32, j + dj as u32, k + dk as u32);
                                if inside(*vn) {
                                    case |= 1 << n;
                                }
                            }
                            if case == 0 || case == 255 {
                                continue;
                            }
                            for tri in case_triangles(case) {
                                tris.push(tri.map(|e| {
                                    let (cn, axis) = EDGES[e as usize];
                                    let o = corner_offset(cn);
                                    let s = UVec3::new(i + o[0] as u32, j + o[1] as u32, k + o[2] as u32);
                                    let k = key(s, axis);
                                    let p = crossing(&spec, s.to_array(), axis, v[cn], v[cn | 1 << axis], level);
                                    verts.push((k, p));
                                    k
                                }));
                            }
                        }
                    }
                }
                (verts, tris)
            })
            .collect();
        let mut verts: Vec<(u64, Vec3)> = per_brick.iter().flat_map(|(v, _)| v.iter().copied()).collect();
        verts.par_sort_unstable_by_key(|v| v.0);
        verts.dedup_by_key(|v| v.0);
        let index = |k: u64| verts.binary_search_by_key(&k, |v| v.0).expect("every crossing edge has a vertex") as u32;
        let triangles = per_brick.iter().flat_map(|(_, t)| t.iter().map(|t| t.map(index))).collect();
        Mesh { positions: verts.iter().map(|v| v.1).collect(), triangles }
    }
}
