//! The bounding volume hierarchy over a mesh's triangles: the binary tree obvhs' PLOC builds,
//! or for large meshes the one [`morton_build`] builds ([`build`] chooses), the triangles in
//! leaf order, and the wide views the closest-point searches walk
//! ([`wide4`], [`wide16`]), with the oriented boxes that tighten them ([`oriented_box`]). The
//! point tree over a mesh's vertices ([`point_tree`]) serves the mesh collision method.
//!
//! Node `0` is the root. An inner node (`prim_count == 0`) has children `first_index` and
//! `first_index + 1`; a leaf holds triangles `first_index .. first_index + prim_count` of
//! [`MeshBvh::triangles`].

pub mod build;
pub mod morton_build;
pub mod oriented_box;
pub mod point_tree;
pub mod refit;
pub(crate) mod stack;
pub mod wide16;
pub mod wide4;

pub use oriented_box::OrientedBox;
pub(crate) use stack::{NodeStack, Stack};

use glam::Vec3A;
use obvhs::bvh2::Bvh2;
use wide4::Bvh4;
use wide16::Bvh16;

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
    /// The binary tree, in obvhs' layout (its `primitive_indices` give the same mapping as
    /// `triangle_ids`).
    pub bvh: Bvh2,
    /// Triangles in leaf order.
    pub triangles: Vec<LeafTriangle>,
    /// Mesh triangle index of each leaf-order triangle.
    pub triangle_ids: Vec<u32>,
    /// A traversal stack this deep never overflows.
    pub max_depth: usize,
    /// The four-wide view the closest-point search walks, with oriented boxes (aligned with the
    /// triangles' mean normal) around every subtree of at most 1,024 triangles.
    pub wide: Bvh4,
    /// Its sixteen-wide view, present only where the CPU has AVX-512F and the mesh has fewer
    /// than [`build::WIDE16_BELOW`] triangles (single-point searches then walk it). Private:
    /// the search runs AVX-512 instructions on it, so it must never exist on a CPU without them.
    wide16: Option<Bvh16>,
    /// The largest |coordinate| of any triangle corner: the scale of the rounding in the
    /// closest-point search's distances (see [`crate::query::slack::Slack`]).
    pub extent: f32,
    /// The tree's surface-area cost ([`refit::sah_cost`]) when it was last built from scratch:
    /// what a refit's cost is compared with.
    pub fresh_cost: f32,
}

impl MeshBvh {
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.bvh.nodes.len()
    }

    /// The sixteen-wide view, where this CPU has AVX-512F, the mesh has fewer than
    /// [`build::WIDE16_BELOW`] triangles and the tree has more than one leaf.
    pub fn wide16(&self) -> Option<&Bvh16> {
        self.wide16.as_ref()
    }

    /// The same tree without its sixteen-wide view: searches then walk the four-wide one (for
    /// tests and benchmarks that compare the two).
    pub fn without_wide16(mut self) -> MeshBvh {
        self.wide16 = None;
        self
    }
}
