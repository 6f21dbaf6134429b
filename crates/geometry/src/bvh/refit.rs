//! Refitting the tree to moved vertices of the same mesh: the topology kept, every box
//! recomputed from the leaves up in O(F) (the leaves' triangles, obvhs' `refit_all` for the
//! binary tree, then the wide views and oriented boxes as a build makes them), and the tree's
//! surface-area cost measured so that a caller can tell when moved triangles have made it
//! worse than a fresh build would be ([`MeshBvh::refit_or_rebuild`]).

use super::{LeafTriangle, MeshBvh};
use crate::mesh::Mesh;
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use rayon::prelude::*;

/// A refit rebuilds instead when the refit tree's cost exceeds this many times the cost the
/// tree had when last built from scratch.
pub const REBUILD_FACTOR: f32 = 2.0;

/// What [`MeshBvh::refit_or_rebuild`] did.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RefitReport {
    /// The refit tree's cost ([`sah_cost`]).
    pub cost: f32,
    /// The cost of the tree when it was last built from scratch (after a rebuild: the new tree's).
    pub fresh_cost: f32,
    /// Whether the cost passed [`REBUILD_FACTOR`] × `fresh_cost`, so the tree was rebuilt.
    pub rebuilt: bool,
}

/// Why a refit was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RefitError {
    /// The mesh has another number of triangles than the tree was built over.
    #[error("the tree was built over {built} triangles; the new mesh has {given}")]
    TriangleCount {
        /// Triangles of the mesh the tree was built from.
        built: usize,
        /// Triangles of the mesh given.
        given: usize,
    },
    /// The mesh has another number of vertices than the structure was built over.
    #[error("the structure was built over {built} vertices; the new mesh has {given}")]
    VertexCount {
        /// Vertices of the mesh it was built from.
        built: usize,
        /// Vertices of the mesh given.
        given: usize,
    },
    /// A triangle refers to a vertex the mesh does not have.
    #[error("triangle {triangle} refers to vertex {vertex}, but the mesh has {vertices} vertices")]
    VertexIndex {
        /// The triangle.
        triangle: usize,
        /// The vertex index it names.
        vertex: u32,
        /// The mesh's vertex count.
        vertices: usize,
    },
}

impl RefitError {
    /// [`RefitError::VertexCount`] unless the counts agree.
    pub fn check_vertices(built: usize, given: usize) -> Result<(), RefitError> {
        if built == given { Ok(()) } else { Err(RefitError::VertexCount { built, given }) }
    }
}

/// The tree's surface-area heuristic cost relative to its root: Σ over inner nodes of
/// area(node) plus Σ over leaves of area(leaf) × triangles, over area(root) (one unit per node
/// visit and per triangle test; areas are half surface areas of the axis-aligned boxes). A
/// tree whose leaves have spread apart costs more; 0 for an empty tree.
pub fn sah_cost(bvh: &Bvh2) -> f32 {
    let area = |b: &Aabb| {
        let s = (b.max - b.min).max(Vec3A::ZERO);
        s.x * s.y + s.y * s.z + s.z * s.x
    };
    let Some(root) = bvh.nodes.first() else { return 0.0 };
    let total: f64 = bvh
        .nodes
        .par_iter()
        .map(|n| {
            let a = f64::from(area(n.aabb()));
            if n.prim_count > 0 { a * f64::from(n.prim_count) } else { a }
        })
        .sum();
    let root_area = f64::from(area(root.aabb()));
    if root_area > 0.0 { (total / root_area) as f32 } else { bvh.nodes.len() as f32 }
}

impl MeshBvh {
    /// Moves the tree to `mesh`'s vertex positions: the same mesh (the same triangles, in the
    /// same order, over the same vertex indices) with its vertices moved. Every box, the
    /// leaf-order triangles, the wide views, their oriented boxes and the extent are
    /// recomputed in O(F); the tree's shape is kept, so queries answer exactly as on a fresh
    /// tree (the same distances; of equally near triangles either may be named), only perhaps
    /// more slowly. Returns the refit tree's [`sah_cost`].
    pub fn refit(&mut self, mesh: &Mesh) -> Result<f32, RefitError> {
        check_same_mesh(self, mesh)?;
        let mut bvh = std::mem::take(&mut self.bvh);
        let ids = std::mem::take(&mut self.triangle_ids);
        let triangles: Vec<LeafTriangle> = ids
            .par_iter()
            .map(|&i| {
                let [a, b, c] = mesh.corners(i as usize).map(Vec3A::from);
                LeafTriangle { a, b, c }
            })
            .collect();
        // The leaves' boxes from their triangles, then the inner nodes from the leaves up.
        bvh.nodes.par_iter_mut().filter(|n| n.prim_count > 0).for_each(|n| {
            let (first, count) = (n.first_index as usize, n.prim_count as usize);
            let b = triangles[first..first + count]
                .iter()
                .fold(Aabb::empty(), |b, t| b.union(&Aabb::new(t.a.min(t.b).min(t.c), t.a.max(t.b).max(t.c))));
            n.set_aabb(b);
        });
        bvh.refit_all();
        let spans = subtree_spans(&bvh);
        let fresh = self.fresh_cost;
        *self = Self::finish(mesh, bvh, ids, &spans, self.max_depth);
        self.fresh_cost = fresh;
        Ok(sah_cost(&self.bvh))
    }

    /// [`MeshBvh::refit`], then a fresh build ([`MeshBvh::new`]) when the refit tree's cost is
    /// past [`REBUILD_FACTOR`] times the cost of the last fresh build.
    pub fn refit_or_rebuild(&mut self, mesh: &Mesh) -> Result<RefitReport, RefitError> {
        let cost = self.refit(mesh)?;
        let rebuilt = cost > REBUILD_FACTOR * self.fresh_cost;
        if rebuilt {
            *self = MeshBvh::new(mesh);
        }
        Ok(RefitReport { cost, fresh_cost: self.fresh_cost, rebuilt })
    }
}

/// The refit's precondition: the mesh has as many triangles as the tree and its indices are in
/// range (the triangles themselves are the caller's promise).
fn check_same_mesh(bvh: &MeshBvh, mesh: &Mesh) -> Result<(), RefitError> {
    let (built, given) = (bvh.triangle_ids.len(), mesh.triangle_count());
    if built != given {
        return Err(RefitError::TriangleCount { built, given });
    }
    let vertices = mesh.vertex_count();
    match mesh
        .triangles
        .iter()
        .enumerate()
        .find_map(|(t, f)| f.iter().find(|&&v| v as usize >= vertices).map(|&v| (t, v)))
    {
        Some((triangle, vertex)) => Err(RefitError::VertexIndex { triangle, vertex, vertices }),
        None => Ok(()),
    }
}

/// Each node's range `(first, count)` of the leaf order (every subtree is one range: the
/// builders number leaves depth first).
fn subtree_spans(bvh: &Bvh2) -> Vec<(u32, u32)> {
    let mut spans = vec![(0u32, 0u32); bvh.nodes.len()];
    if bvh.nodes.is_empty() {
        return spans;
    }
    let mut stack = vec![(0u32, false)];
    while let Some((i, done)) = stack.pop() {
        let node = bvh.nodes[i as usize];
        if node.prim_count > 0 {
            spans[i as usize] = (node.first_index, node.prim_count);
        } else if done {
            let (l, r) = (spans[node.first_index as usize], spans[node.first_index as usize + 1]);
            spans[i as usize] = (l.0.min(r.0), l.1 + r.1);
        } else {
            stack.push((i, true));
            stack.push((node.first_index + 1, false));
            stack.push((node.first_index, false));
        }
    }
    spans
}
