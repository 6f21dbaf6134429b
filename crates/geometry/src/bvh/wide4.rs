//! A four-wide view of the binary BVH for closest-point searches: each node holds its up to
//! four children's axis-aligned and oriented boxes as structure-of-arrays, so one visit bounds
//! all four with SIMD lanes from one contiguous block, and the search makes half as many visits
//! as on the binary tree. A leaf child is stored as its triangle range.
//!
//! The oriented box of a small subtree is thin along its triangles' mean normal, so from off to
//! the side it bounds the distance far more tightly than the axis-aligned one (far from the
//! surface most of the leaves near the closest point are rejected by it alone).

use super::oriented_box::OrientedBox;
use crate::query::point_box::box_distance_squared;
use glam::{Vec3A, Vec4};
use obvhs::bvh2::Bvh2;
use rayon::prelude::*;

/// A child reference: an inner node of [`Bvh4::nodes`], or (with this bit) a leaf whose
/// triangles start at the low bits (leaf-order index) and number [`Node4::count`].
pub const LEAF_BIT: u32 = 1 << 31;

/// Up to four children: their boxes in lanes; unused lanes are empty (AABB min +∞, max −∞).
#[derive(Debug, Clone, Copy)]
pub struct Node4 {
    /// Axis-aligned box minima along x, y, z, one lane per child.
    pub min: [Vec4; 3],
    /// Axis-aligned box maxima along x, y, z.
    pub max: [Vec4; 3],
    /// Oriented box centres along x, y, z.
    pub centre: [Vec4; 3],
    /// Oriented box axes: `axes[r][c]` is component c of axis r.
    pub axes: [[Vec4; 3]; 3],
    /// Oriented box half sizes along its axes (+∞ where a child has none: no bound).
    pub half: [Vec4; 3],
    /// Children (see [`LEAF_BIT`]); `u32::MAX` in unused lanes.
    pub child: [u32; 4],
    /// Number of triangles of a leaf child (0 for inner ones).
    pub count: [u32; 4],
}

impl Node4 {
    /// Squared distance from `p` to each child, the larger of its two boxes' (+∞ for unused
    /// lanes).
    #[inline(always)]
    pub fn distances_squared(&self, p: Vec3A) -> Vec4 {
        let s = Vec4::splat;
        box_distance_squared(&[s(p.x), s(p.y), s(p.z)], &self.min, &self.max, &self.centre, &self.axes, &self.half)
    }
}

/// The four-wide tree: node 0 is the root unless the binary root is itself a leaf.
#[derive(Debug, Clone, Default)]
pub struct Bvh4 {
    /// Inner nodes.
    pub nodes: Vec<Node4>,
    /// The root as a child reference.
    pub root: u32,
    /// The root's triangle count when it is a leaf.
    pub root_count: u32,
}

impl Bvh4 {
    /// Collapses `bvh`: every inner node takes up to four descendants, opening the child with the
    /// largest box (by surface area) until four or all leaves. `oriented(n)` is binary node n's
    /// oriented box ([`OrientedBox::NONE`] for none), asked for only of the nodes the wide tree
    /// keeps, on all threads.
    pub fn from_bvh2(bvh: &Bvh2, oriented: impl Fn(u32) -> OrientedBox + Sync) -> Bvh4 {
        let mut out = Bvh4 { nodes: Vec::with_capacity(bvh.nodes.len() / 2 + 1), ..Bvh4::default() };
        let Some(root) = bvh.nodes.first() else {
            out.root = u32::MAX;
            return out;
        };
        let mut kept = Vec::with_capacity(bvh.nodes.len() / 2 + 1);
        (out.root, out.root_count) = (out.collapse(bvh, &mut kept, 0), root.prim_count);
        out.nodes.par_iter_mut().zip(&kept).with_min_len(64).for_each(|(node, kids)| {
            for (lane, &k) in kids.iter().enumerate() {
                if k == u32::MAX {
                    continue;
                }
                let o = oriented(k);
                for axis in 0..3 {
                    node.centre[axis][lane] = o.centre[axis];
                    node.half[axis][lane] = o.half[axis];
                    let row = o.axes.row(axis);
                    for c in 0..3 {
                        node.axes[axis][c][lane] = row[c];
                    }
                }
            }
        });
        out
    }

    /// The wide node over binary node `n` and its descendants (its binary children in `kept`,
    /// slot for slot); returns its child reference.
    fn collapse(&mut self, bvh: &Bvh2, kept: &mut Vec<[u32; 4]>, n: u32) -> u32 {
        let node = &bvh.nodes[n as usize];
        if node.prim_count > 0 {
            return LEAF_BIT | node.first_index;
        }
        let area = |i: u32| {
            let b = &bvh.nodes[i as usize].aabb;
            let s = b.max - b.min;
            s.x * s.y + s.y * s.z + s.z * s.x
        };
        let mut kids = [node.first_index, node.first_index + 1, u32::MAX, u32::MAX];
        let mut len = 2;
        while len < 4 {
            let open = kids[..len]
                .iter()
                .enumerate()
                .filter(|(_, k)| bvh.nodes[**k as usize].prim_count == 0)
                .max_by(|a, b| area(*a.1).total_cmp(&area(*b.1)));
            let Some((at, &k)) = open else { break };
            let first = bvh.nodes[k as usize].first_index;
            kids[at] = first;
            kids[len] = first + 1;
            len += 1;
        }
        let slot = self.nodes.len();
        self.nodes.push(Node4 {
            min: [Vec4::INFINITY; 3],
            max: [Vec4::NEG_INFINITY; 3],
            centre: [Vec4::ZERO; 3],
            axes: [[Vec4::ZERO; 3]; 3],
            half: [Vec4::INFINITY; 3],
            child: [u32::MAX; 4],
            count: [0; 4],
        });
        kept.push(kids);
        for (lane, &k) in kids[..len].iter().enumerate() {
            let b = &bvh.nodes[k as usize].aabb;
            let child = self.collapse(bvh, kept, k);
            let node = &mut self.nodes[slot];
            for axis in 0..3 {
                node.min[axis][lane] = b.min[axis];
                node.max[axis][lane] = b.max[axis];
            }
            node.child[lane] = child;
            node.count[lane] = bvh.nodes[k as usize].prim_count;
        }
        slot as u32
    }
}
