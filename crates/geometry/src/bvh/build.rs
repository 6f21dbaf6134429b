//! Building the tree: obvhs' PLOC builder (parallel) with small leaves, or for large meshes the
//! Morton-code builder of [`super::morton_build`]; the triangles copied into leaf order (every
//! subtree one range), the four- and sixteen-wide views, and oriented boxes around the small
//! subtrees the wide view keeps (in parallel over those ranges).

use super::wide4::Bvh4;
use super::wide16::Bvh16;
use super::{LeafTriangle, MeshBvh, OrientedBox};
use crate::mesh::Mesh;
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::triangle::Triangle;
use obvhs::{BvhBuildParams, bvh2::builder::build_bvh2};
use rayon::prelude::*;

/// Most triangles in one leaf: small leaves prune closest-point searches well.
const MAX_LEAF: u32 = 4;

/// Most triangles in one leaf of the Morton-code tree: the large meshes it is built for get half
/// the nodes of [`MAX_LEAF`]'s tree (the binary and four-wide trees and the winding numbers'
/// expansions are per node), for packet searches that cost about the same.
const MORTON_LEAF: u32 = 8;

/// From this many triangles on the tree is built from Morton codes: a looser tree, but one
/// built in a fraction of PLOC's time, which on such meshes is most of a bake's or a query
/// batch's cost (`benches/open.rs`).
pub const MORTON_FROM: usize = 200_000;

/// Meshes of fewer triangles get the sixteen-wide view (where the CPU has AVX-512F). It serves
/// single-point searches only (packets walk the four-wide tree) and costs about 115 bytes a
/// triangle, more than the four-wide tree and the triangles together: on larger meshes, whose
/// bulk work goes through packets, its memory outweighs its gain.
pub const WIDE16_BELOW: usize = MORTON_FROM;

/// Below this many closest-point searches a triangle, [`MeshBvh::for_queries`] builds the tree
/// from Morton codes at any size: PLOC's tighter tree saves each search a few percent, which
/// repays its longer build only over many searches (`benches/RESULTS.md`, "Which tree").
pub const PLOC_FROM_QUERIES_PER_TRIANGLE: usize = 10;

impl MeshBvh {
    /// Builds the tree (O(F log F), all threads): PLOC below [`MORTON_FROM`] triangles, Morton
    /// codes from there on. Degenerate triangles are kept: they bound a point or a segment and
    /// queries handle them.
    pub fn new(mesh: &Mesh) -> MeshBvh {
        Self::for_queries(mesh, usize::MAX)
    }

    /// [`MeshBvh::new`] for about `queries` closest-point searches: the Morton-code tree also
    /// below [`MORTON_FROM`] triangles where there are fewer than
    /// [`PLOC_FROM_QUERIES_PER_TRIANGLE`] searches a triangle (a coarse grid over a fine mesh).
    /// Either tree gives the same answers.
    pub fn for_queries(mesh: &Mesh, queries: usize) -> MeshBvh {
        let t = mesh.triangle_count();
        if t >= MORTON_FROM || queries < t.saturating_mul(PLOC_FROM_QUERIES_PER_TRIANGLE) {
            Self::morton(mesh)
        } else {
            Self::ploc(mesh)
        }
    }

    /// Builds the tree with obvhs' PLOC (its `fast_build` preset, leaves of at most
    /// [`MAX_LEAF`]): the tighter tree.
    pub fn ploc(mesh: &Mesh) -> MeshBvh {
        let tris: Vec<Triangle> = (0..mesh.triangle_count())
            .into_par_iter()
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                Triangle { v0: a.into(), v1: b.into(), v2: c.into() }
            })
            .collect();
        let params = BvhBuildParams { max_prims_per_leaf: MAX_LEAF, ..BvhBuildParams::fast_build() };
        let mut build_time = std::time::Duration::ZERO;
        let mut bvh = build_bvh2(&tris, params, &mut build_time);
        let (triangle_ids, spans, max_depth) = depth_first_leaves(&mut bvh);
        Self::finish(mesh, bvh, triangle_ids, &spans, max_depth)
    }

    /// Builds the tree from the triangles' Morton codes ([`super::morton_build`], leaves of at
    /// most [`MORTON_LEAF`]): the faster build.
    pub fn morton(mesh: &Mesh) -> MeshBvh {
        let boxes: Vec<Aabb> = (0..mesh.triangle_count())
            .into_par_iter()
            .map(|t| {
                let [a, b, c] = mesh.corners(t).map(Vec3A::from);
                Aabb::new(a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        let (bvh, spans, depth) = super::morton_build::build(&boxes, MORTON_LEAF);
        let triangle_ids = bvh.primitive_indices.clone();
        Self::finish(mesh, bvh, triangle_ids, &spans, depth + 1)
    }

    /// The leaf-order triangles, the wide views and the extent of a built binary tree.
    pub(super) fn finish(
        mesh: &Mesh,
        bvh: Bvh2,
        triangle_ids: Vec<u32>,
        spans: &[(u32, u32)],
        max_depth: usize,
    ) -> MeshBvh {
        let triangles: Vec<LeafTriangle> = triangle_ids
            .par_iter()
            .map(|&i| {
                let [a, b, c] = mesh.corners(i as usize).map(Vec3A::from);
                LeafTriangle { a, b, c }
            })
            .collect();
        let wide = Bvh4::from_bvh2(&bvh, |k| oriented_box(spans[k as usize], &triangles));
        let wide16 = (triangles.len() < WIDE16_BELOW).then(|| Bvh16::from_bvh4(&wide)).flatten();
        let extent = triangles
            .par_iter()
            .map(|t| t.a.abs().max(t.b.abs()).max(t.c.abs()).max_element())
            .reduce(|| 0.0, f32::max);
        let fresh_cost = super::refit::sah_cost(&bvh);
        MeshBvh { bvh, triangles, triangle_ids, max_depth, wide, wide16, extent, fresh_cost }
    }
}

/// Renumbers the leaves' triangles in depth-first order, so that every subtree's triangles are
/// one contiguous range of the leaf order: returns the mesh index of each leaf-order triangle,
/// each node's range `(first, count)` and the tree's depth (root = 1) plus one.
fn depth_first_leaves(bvh: &mut Bvh2) -> (Vec<u32>, Vec<(u32, u32)>, usize) {
    let n = bvh.nodes.len();
    let mut ids = Vec::with_capacity(bvh.primitive_indices.len());
    let mut spans = vec![(0u32, 0u32); n];
    if n == 0 {
        return (ids, spans, 1);
    }
    // Depth-first, left child first; a node's range closes when its subtree is done.
    let mut stack = vec![(0u32, 1usize, false)];
    let mut deepest = 1;
    while let Some((i, depth, done)) = stack.pop() {
        deepest = deepest.max(depth);
        let node = bvh.nodes[i as usize];
        if done {
            let (l, r) = (spans[node.first_index as usize], spans[node.first_index as usize + 1]);
            spans[i as usize] = (l.0, l.1 + r.1);
            continue;
        }
        if node.prim_count > 0 {
            let first = ids.len() as u32;
            let s = node.first_index as usize;
            ids.extend_from_slice(&bvh.primitive_indices[s..s + node.prim_count as usize]);
            bvh.nodes[i as usize].first_index = first;
            spans[i as usize] = (first, node.prim_count);
        } else {
            stack.push((i, depth, true));
            stack.push((node.first_index + 1, depth + 1, false));
            stack.push((node.first_index, depth + 1, false));
        }
    }
    bvh.primitive_indices.clone_from(&ids);
    (ids, spans, deepest + 1)
}

/// Subtrees of at most this many triangles get an oriented box.
const ORIENTED_MAX: u32 = 1024;

/// The oriented box of a subtree (the leaf-order triangles `first .. first + count`) of at most
/// [`ORIENTED_MAX`] triangles, [`OrientedBox::NONE`] for a larger one.
fn oriented_box((first, count): (u32, u32), triangles: &[LeafTriangle]) -> OrientedBox {
    if count == 0 || count > ORIENTED_MAX {
        return OrientedBox::NONE;
    }
    let tris = &triangles[first as usize..(first + count) as usize];
    let normal = tris.iter().map(|t| (t.b - t.a).cross(t.c - t.a)).sum::<Vec3A>();
    OrientedBox::around_triangles(tris, normal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The same tree: as many nodes, the triangles in the same leaf order.
    fn same(a: &MeshBvh, b: &MeshBvh) -> bool {
        a.bvh.nodes.len() == b.bvh.nodes.len()
            && a.triangles.iter().zip(&b.triangles).all(|(x, y)| x.a == y.a && x.b == y.b && x.c == y.c)
    }

    #[test]
    fn few_searches_a_triangle_get_the_morton_tree() {
        let n = 40;
        let positions = (0..=n)
            .flat_map(|i| (0..=n).map(move |j| Vec3::new(i as f32, j as f32, ((i * j) as f32 * 0.01).sin())))
            .collect();
        let v = |i: u32, j: u32| i * (n + 1) + j;
        let triangles = (0..n)
            .flat_map(|i| {
                (0..n).flat_map(move |j| {
                    [[v(i, j), v(i + 1, j), v(i + 1, j + 1)], [v(i, j), v(i + 1, j + 1), v(i, j + 1)]]
                })
            })
            .collect();
        let mesh = Mesh::new(positions, triangles).unwrap();
        let (ploc, morton) = (MeshBvh::ploc(&mesh), MeshBvh::morton(&mesh));
        assert!(!same(&ploc, &morton), "the two builders' trees differ");
        let many = mesh.triangle_count() * PLOC_FROM_QUERIES_PER_TRIANGLE;
        assert!(same(&MeshBvh::for_queries(&mesh, 0), &morton));
        assert!(same(&MeshBvh::for_queries(&mesh, many - 1), &morton));
        assert!(same(&MeshBvh::for_queries(&mesh, many), &ploc));
        assert!(same(&MeshBvh::new(&mesh), &ploc));
    }
}
