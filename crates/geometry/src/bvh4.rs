//! A four-wide view of the binary BVH for closest-point searches: each node holds up to four
//! children's boxes as structure-of-arrays, so one visit measures all four with SIMD lanes and
//! the search makes half as many visits. Leaves stay the binary tree's leaves (by node index).

use glam::{Vec3A, Vec4};
use obvhs::bvh2::Bvh2;

/// A child reference: an inner node of [`Bvh4::nodes`], or (with this bit) a leaf of the binary
/// tree by its node index.
pub const LEAF: u32 = 1 << 31;

/// Up to four children: their boxes by axis in lanes, unused lanes empty (min +∞, max −∞).
#[derive(Debug, Clone, Copy)]
pub struct Node4 {
    /// Box minima along x, y, z, one lane per child.
    pub min: [Vec4; 3],
    /// Box maxima along x, y, z.
    pub max: [Vec4; 3],
    /// Children (see [`LEAF`]); `u32::MAX` in unused lanes.
    pub child: [u32; 4],
    /// Each child's node index in the binary tree (for per-node data kept there).
    pub source: [u32; 4],
}

impl Node4 {
    /// Squared distance from `p` to each child's box (+∞ for unused lanes).
    #[inline(always)]
    pub fn distances_squared(&self, p: Vec3A) -> Vec4 {
        let axis = |k: usize, c: f32| {
            let c = Vec4::splat(c);
            (self.min[k] - c).max(c - self.max[k]).max(Vec4::ZERO)
        };
        let (dx, dy, dz) = (axis(0, p.x), axis(1, p.y), axis(2, p.z));
        dx * dx + dy * dy + dz * dz
    }
}

/// The four-wide tree: node 0 is the root unless the binary root is itself a leaf.
#[derive(Debug, Clone, Default)]
pub struct Bvh4 {
    /// Inner nodes.
    pub nodes: Vec<Node4>,
    /// The root as a child reference.
    pub root: u32,
}

impl Bvh4 {
    /// Collapses `bvh`: every inner node takes up to four descendants, opening the child with the
    /// largest box (by surface area) until four or all leaves.
    pub fn from_bvh2(bvh: &Bvh2) -> Bvh4 {
        let mut out = Bvh4::default();
        if bvh.nodes.is_empty() {
            out.root = u32::MAX;
            return out;
        }
        out.root = out.collapse(bvh, 0);
        out
    }

    fn collapse(&mut self, bvh: &Bvh2, n: u32) -> u32 {
        let node = &bvh.nodes[n as usize];
        if node.prim_count > 0 {
            return LEAF | n;
        }
        let area = |i: u32| {
            let b = &bvh.nodes[i as usize].aabb;
            let s = b.max - b.min;
            s.x * s.y + s.y * s.z + s.z * s.x
        };
        let mut kids = vec![node.first_index, node.first_index + 1];
        while kids.len() < 4 {
            let open = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| bvh.nodes[**k as usize].prim_count == 0)
                .max_by(|a, b| area(*a.1).total_cmp(&area(*b.1)));
            let Some((at, &k)) = open else { break };
            let first = bvh.nodes[k as usize].first_index;
            kids[at] = first;
            kids.push(first + 1);
        }
        let slot = self.nodes.len();
        self.nodes.push(Node4 {
            min: [Vec4::INFINITY; 3],
            max: [Vec4::NEG_INFINITY; 3],
            child: [u32::MAX; 4],
            source: [u32::MAX; 4],
        });
        for (lane, &k) in kids.iter().enumerate() {
            let b = &bvh.nodes[k as usize].aabb;
            let child = self.collapse(bvh, k);
            let node = &mut self.nodes[slot];
            for axis in 0..3 {
                node.min[axis][lane] = b.min[axis];
                node.max[axis][lane] = b.max[axis];
            }
            node.child[lane] = child;
            node.source[lane] = k;
        }
        slot as u32
    }
}
