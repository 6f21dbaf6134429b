//! A BVH over a mesh's triangles, built with obvhs' PLOC builder (parallel), and the flat arrays
//! the queries and the GPU traverse: nodes as obvhs' `Bvh2Node`s and triangles stored in leaf
//! order so a leaf's triangles are contiguous.

use crate::mesh::Mesh;
use glam::{Vec3, Vec3A};
use obvhs::bvh2::Bvh2;
use obvhs::triangle::Triangle;
use obvhs::{BvhBuildParams, bvh2::builder::build_bvh2};

/// Most triangles in one leaf: small leaves prune closest-point searches well.
const MAX_LEAF: u32 = 4;

/// A triangle in leaf order: corner `a` and edges `ab`, `ac`, plus its index in the mesh.
#[derive(Debug, Clone, Copy)]
pub struct LeafTriangle {
    /// First corner.
    pub a: Vec3A,
    /// Second corner.
    pub b: Vec3A,
    /// Third corner.
    pub c: Vec3A,
}

/// BVH over a mesh's triangles.
///
/// Node `0` is the root. An inner node (`prim_count == 0`) has children `first_index` and
/// `first_index + 1`; a leaf holds triangles `first_index .. first_index + prim_count` of
/// [`MeshBvh::triangles`] (leaf order), whose mesh indices are in [`MeshBvh::triangle_ids`].
pub struct MeshBvh {
    /// The obvhs tree (its `primitive_indices` give the same mapping as `triangle_ids`).
    pub bvh: Bvh2,
    /// Triangles in leaf order.
    pub triangles: Vec<LeafTriangle>,
    /// Mesh triangle index of each leaf-order triangle.
    pub triangle_ids: Vec<u32>,
    /// A traversal stack this deep never overflows.
    pub max_depth: usize,
}

impl MeshBvh {
    /// Builds the tree (O(F log F), all threads). Degenerate triangles are kept: they bound a point
    /// or a segment and queries handle them.
    pub fn new(mesh: &Mesh) -> MeshBvh {
        let tris: Vec<Triangle> = (0..mesh.triangle_count())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                Triangle { v0: a.into(), v1: b.into(), v2: c.into() }
            })
            .collect();
        let params = BvhBuildParams { max_prims_per_leaf: MAX_LEAF, ..BvhBuildParams::fast_build() };
        let mut build_time = std::time::Duration::ZERO;
        let bvh = build_bvh2(&tris, params, &mut build_time);
        let triangle_ids = bvh.primitive_indices.clone();
        let triangles = triangle_ids
            .iter()
            .map(|&i| {
                let t = &tris[i as usize];
                LeafTriangle { a: t.v0, b: t.v1, c: t.v2 }
            })
            .collect();
        let max_depth = tree_depth(&bvh) + 1;
        MeshBvh { bvh, triangles, triangle_ids, max_depth }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.bvh.nodes.len()
    }
}

/// The deepest level of the tree (root = 1), found by walking it.
fn tree_depth(bvh: &Bvh2) -> usize {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut stack = vec![(0u32, 1usize)];
    let mut deepest = 1;
    while let Some((n, d)) = stack.pop() {
        deepest = deepest.max(d);
        let node = &bvh.nodes[n as usize];
        if node.prim_count == 0 {
            stack.push((node.first_index, d + 1));
            stack.push((node.first_index + 1, d + 1));
        }
    }
    deepest
}

/// Squared distance from `p` to the closed box [min, max] (0 inside).
#[inline(always)]
pub fn box_distance_squared(p: Vec3A, min: Vec3A, max: Vec3A) -> f32 {
    let d = (min - p).max(p - max).max(Vec3A::ZERO);
    d.dot(d)
}

/// A fixed-capacity stack that falls back to the heap only for very deep trees.
pub(crate) struct Stack<T: Copy + Default> {
    inline: [T; 64],
    len: usize,
    spill: Vec<T>,
}

impl<T: Copy + Default> Stack<T> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Stack { inline: [T::default(); 64], len: 0, spill: Vec::new() }
    }
    #[inline(always)]
    pub(crate) fn push(&mut self, v: T) {
        if self.len < 64 {
            self.inline[self.len] = v;
            self.len += 1;
        } else {
            self.spill.push(v);
        }
    }
    #[inline(always)]
    pub(crate) fn pop(&mut self) -> Option<T> {
        if let Some(v) = self.spill.pop() {
            return Some(v);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.inline[self.len])
    }
}

/// A stack of node indices.
pub(crate) type NodeStack = Stack<u32>;

/// Converts glam's `Vec3` to the SIMD-friendly `Vec3A` the traversals use.
#[inline(always)]
pub fn a(v: Vec3) -> Vec3A {
    v.into()
}
