//! A BVH over a mesh's triangles, built with obvhs' PLOC builder (parallel), and the flat arrays
//! the queries and the GPU traverse: nodes as obvhs' `Bvh2Node`s and triangles stored in leaf
//! order so a leaf's triangles are contiguous.

pub mod point_tree;
pub mod wide16;
pub mod wide4;

use crate::bvh::wide4::Bvh4;
use crate::bvh::wide16::Bvh16;
use crate::mesh::Mesh;
use glam::{Mat3A, Vec3, Vec3A};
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
    /// The four-wide view the closest-point search walks, with oriented boxes (aligned with the
    /// triangles' mean normal) around every subtree of at most 1,024 triangles.
    pub wide: Bvh4,
    /// Its sixteen-wide view, built only where the CPU has AVX-512F (the search then walks it).
    pub wide16: Option<Bvh16>,
    /// The largest |coordinate| of any triangle corner: the scale of the rounding in the
    /// closest-point search's distances (see `closest_point::Slack`).
    pub extent: f32,
}

/// A box with centre `centre`, orthonormal axes (the rows of `axes`) and half sizes `half`.
#[derive(Debug, Clone, Copy, Default)]
pub struct OrientedBox {
    /// Centre.
    pub centre: Vec3A,
    /// The box's axes as rows: `axes * (p − centre)` gives box coordinates.
    pub axes: Mat3A,
    /// Half sizes along the axes.
    pub half: Vec3A,
}

impl OrientedBox {
    /// No box: distance 0 from everywhere (no pruning).
    pub const NONE: OrientedBox = OrientedBox { centre: Vec3A::ZERO, axes: Mat3A::IDENTITY, half: Vec3A::INFINITY };

    /// The box around `points` with `normal` as its first axis (any unit vector; zero gives the
    /// world axes).
    pub fn around(points: &[Vec3A], normal: Vec3A) -> OrientedBox {
        let axes = match normal.try_normalize() {
            Some(n) => {
                let (t, b) = n.any_orthonormal_pair();
                Mat3A::from_cols(n, t, b).transpose()
            }
            None => Mat3A::IDENTITY,
        };
        let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for p in points {
            let q = axes * *p;
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let mid = (lo + hi) * 0.5;
        // A relative pad so rounding in the distance never cuts into a triangle.
        let half = (hi - lo) * 0.5 + Vec3A::splat(1e-6 * (hi - lo).max_element().max(1e-30));
        OrientedBox { centre: axes.transpose() * mid, axes, half }
    }

    /// Squared distance from `p` to the box (0 inside).
    #[inline(always)]
    pub fn distance_squared(&self, p: Vec3A) -> f32 {
        let q = (self.axes * (p - self.centre)).abs() - self.half;
        let d = q.max(Vec3A::ZERO);
        d.dot(d)
    }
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
        let triangles: Vec<LeafTriangle> = triangle_ids
            .iter()
            .map(|&i| {
                let t = &tris[i as usize];
                LeafTriangle { a: t.v0, b: t.v1, c: t.v2 }
            })
            .collect();
        let max_depth = tree_depth(&bvh) + 1;
        let wide = Bvh4::from_bvh2(&bvh, &oriented_boxes(&bvh, &triangles));
        #[cfg(target_arch = "x86_64")]
        let wide16 = if std::arch::is_x86_feature_detected!("avx512f") { Bvh16::from_bvh4(&wide) } else { None };
        #[cfg(not(target_arch = "x86_64"))]
        let wide16 = None;
        let extent = triangles.iter().fold(0.0f32, |m, t| m.max(t.a.abs().max(t.b.abs()).max(t.c.abs()).max_element()));
        MeshBvh { bvh, triangles, triangle_ids, max_depth, wide, wide16, extent }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.bvh.nodes.len()
    }
}

/// Subtrees of at most this many triangles get an oriented box.
const ORIENTED_MAX: usize = 1024;

/// The oriented box of every node whose subtree holds at most [`ORIENTED_MAX`] triangles
/// ([`OrientedBox::NONE`] for the others).
fn oriented_boxes(bvh: &Bvh2, triangles: &[LeafTriangle]) -> Vec<OrientedBox> {
    let mut boxes = vec![OrientedBox::NONE; bvh.nodes.len()];
    if !bvh.nodes.is_empty() {
        gather(bvh, triangles, 0, &mut boxes);
    }
    boxes
}

/// The leaf-order triangles under `n` when there are at most [`ORIENTED_MAX`] of them, filling
/// `boxes` for every such subtree on the way.
fn gather(bvh: &Bvh2, triangles: &[LeafTriangle], n: u32, boxes: &mut [OrientedBox]) -> Option<Vec<u32>> {
    let node = &bvh.nodes[n as usize];
    let ids: Vec<u32> = if node.prim_count > 0 {
        (node.first_index..node.first_index + node.prim_count).collect()
    } else {
        let l = gather(bvh, triangles, node.first_index, boxes);
        let r = gather(bvh, triangles, node.first_index + 1, boxes);
        let (mut l, r) = (l?, r?);
        if l.len() + r.len() > ORIENTED_MAX {
            return None;
        }
        l.extend(r);
        l
    };
    let tris = ids.iter().map(|&i| &triangles[i as usize]);
    let normal = tris.clone().map(|t| (t.b - t.a).cross(t.c - t.a)).sum::<Vec3A>();
    let pts: Vec<Vec3A> = tris.flat_map(|t| [t.a, t.b, t.c]).collect();
    boxes[n as usize] = OrientedBox::around(&pts, normal);
    Some(ids)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oriented_box_bounds_the_distance_to_its_points() {
        let mut rng = crate::mesh::sample::SplitMix64(9);
        let mut r = || rng.next_f64() as f32 - 0.5;
        for _ in 0..50 {
            // A thin tilted patch, as a leaf's triangles are.
            let n = Vec3A::new(r(), r(), r()).normalize();
            let (t, b) = n.any_orthonormal_pair();
            let pts: Vec<Vec3A> = (0..12).map(|_| t * r() + b * r() + n * (0.01 * r())).collect();
            let obb = OrientedBox::around(&pts, n);
            for _ in 0..50 {
                let p = Vec3A::new(r(), r(), r()) * 3.0;
                let nearest = pts.iter().map(|q| (*q - p).length_squared()).fold(f32::INFINITY, f32::min);
                assert!(obb.distance_squared(p) <= nearest * (1.0 + 1e-5), "a lower bound");
                // Thin along n: from straight above, the bound is nearly the plane distance.
                let above = pts[0] + n * 0.5;
                assert!(obb.distance_squared(above) > 0.23, "{}", obb.distance_squared(above));
            }
            assert_eq!(obb.distance_squared(pts[3]), 0.0, "its own points are inside");
            assert_eq!(OrientedBox::NONE.distance_squared(Vec3A::splat(1e30)), 0.0);
        }
    }
}
