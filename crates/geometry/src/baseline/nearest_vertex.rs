//! The study's approximation, kept to measure against: the distance to the nearest *vertex* (not
//! the nearest surface point), signed by the normals of the faces around that vertex. It
//! overestimates distances near faces and can flip signs on flat regions.

use crate::bvh::MeshBvh;
use crate::grid::SdfGrid;
use crate::grid::bake::{Progress, for_each_row};
use crate::grid::spec::GridSpec;
use crate::mesh::Mesh;
use crate::query::point_mesh::closest_point;
use glam::Vec3;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Nearest-vertex queries: a BVH over the vertices and each vertex's summed face normal.
pub struct NearestVertex {
    tree: MeshBvh,
    normals: Vec<Vec3>,
    positions: Vec<Vec3>,
}

impl NearestVertex {
    /// Builds the vertex tree (points as degenerate triangles) and the area-weighted vertex normals.
    pub fn new(mesh: &Mesh) -> NearestVertex {
        let tris = (0..mesh.vertex_count() as u32).map(|i| [i, i, i]).collect();
        let points = Mesh { positions: mesh.positions.clone(), triangles: tris };
        let tree = MeshBvh::new(&points);
        let mut normals = vec![Vec3::ZERO; mesh.vertex_count()];
        for t in 0..mesh.triangle_count() {
            let [a, b, c] = mesh.corners(t);
            let n = (b - a).cross(c - a);
            for &i in &mesh.triangles[t] {
                normals[i as usize] += n;
            }
        }
        NearestVertex { tree, normals, positions: mesh.positions.clone() }
    }

    /// (signed distance to the nearest vertex, that vertex): negative when p − v points against
    /// the vertex normal.
    pub fn signed(&self, p: Vec3) -> (f32, u32) {
        // Non-empty tree: the unbounded search always finds a vertex.
        let hit = closest_point(&self.tree, p, f32::INFINITY).expect("a mesh has vertices");
        let v = hit.triangle;
        let s = if (p - self.positions[v as usize]).dot(self.normals[v as usize]) < 0.0 { -1.0 } else { 1.0 };
        (s * hit.distance, v)
    }

    /// The nearest vertex's position.
    pub fn position(&self, v: u32) -> Vec3 {
        self.positions[v as usize]
    }
}

/// The study's nearest-vertex φ and VFF over `spec` (unit vector toward the nearest vertex at inside samples).
pub fn bake_nearest_vertex(nv: &NearestVertex, spec: GridSpec, with_vff: bool, progress: Progress) -> SdfGrid {
    let nz = spec.dims.z as usize;
    let ny = spec.dims.y as usize;
    let done = AtomicUsize::new(0);
    let row = |r: usize, vals: &mut [f32], mut dirs: Option<&mut [Vec3]>| {
        let (i, j) = ((r / ny) as u32, (r % ny) as u32);
        for k in 0..nz {
            let p = spec.point(i, j, k as u32);
            let (d, v) = nv.signed(p);
            vals[k] = d;
            if let Some(dv) = dirs.as_deref_mut() {
                dv[k] = if d < 0.0 { (nv.position(v) - p).normalize_or_zero() } else { Vec3::ZERO };
            }
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
    };
    for_each_row(spec, with_vff, row)
}
