//! Building the tree: obvhs' PLOC builder (parallel) with small leaves, the triangles copied
//! into leaf order, oriented boxes around small subtrees, and the four- and sixteen-wide views.

use super::wide4::Bvh4;
use super::wide16::Bvh16;
use super::{LeafTriangle, MeshBvh, OrientedBox};
use crate::mesh::Mesh;
use glam::Vec3A;
use obvhs::bvh2::Bvh2;
use obvhs::triangle::Triangle;
use obvhs::{BvhBuildParams, bvh2::builder::build_bvh2};

/// Most triangles in one leaf: small leaves prune closest-point searches well.
const MAX_LEAF: u32 = 4;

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
        let wide16 = Bvh16::from_bvh4(&wide);
        let extent = triangles.iter().fold(0.0f32, |m, t| m.max(t.a.abs().max(t.b.abs()).max(t.c.abs()).max_element()));
        MeshBvh { bvh, triangles, triangle_ids, max_depth, wide, wide16, extent }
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
