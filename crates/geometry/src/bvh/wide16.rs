//! A sixteen-wide view of the four-wide tree for CPUs with AVX-512: each node holds the boxes of
//! a four-wide node's grandchildren (its leaf children kept as they are), so one visit bounds up
//! to sixteen subtrees in one register per quantity and a search takes half the levels. The boxes
//! are the four-wide tree's, copied lane for lane, and the lane arithmetic is the same in the same
//! order, so the distances are the same bits and the searches give the same answers.
//!
//! It costs about twice the four-wide tree's memory again (1.5 KB a node, about 115 bytes a
//! triangle); its speed-up over the four-wide search is in the benchmark report.

use super::wide4::{Bvh4, LEAF_BIT};
pub use crate::simd::lanes::Lanes16;

/// Up to sixteen children; unused lanes are empty (AABB min +∞, max −∞, no oriented box).
#[derive(Debug, Clone)]
pub struct Node16 {
    /// Axis-aligned box minima along x, y, z, one lane per child.
    pub min: [Lanes16; 3],
    /// Axis-aligned box maxima.
    pub max: [Lanes16; 3],
    /// Oriented box centres.
    pub centre: [Lanes16; 3],
    /// Oriented box axes: `axes[r][c]` is component c of axis r.
    pub axes: [[Lanes16; 3]; 3],
    /// Oriented box half sizes (+∞: no oriented box).
    pub half: [Lanes16; 3],
    /// Children: an inner node of [`Bvh16::nodes`], or a leaf ([`LEAF_BIT`], first triangle).
    pub child: [u32; 16],
    /// Triangles of a leaf child (0 for inner ones).
    pub count: [u32; 16],
    /// One bit per lane in use.
    pub used: u32,
}

/// The sixteen-wide tree; node 0 is the root. Built only where the CPU has AVX-512F, so that
/// owning one proves the closest-point search may run AVX-512 instructions on it.
#[derive(Debug, Clone)]
pub struct Bvh16 {
    /// Inner nodes.
    pub nodes: Vec<Node16>,
}

impl Bvh16 {
    /// The view of `wide`: `None` on a CPU without AVX-512F, and when `wide`'s root is a leaf
    /// or it is empty (the four-wide search serves those).
    pub(crate) fn from_bvh4(wide: &Bvh4) -> Option<Bvh16> {
        #[cfg(target_arch = "x86_64")]
        let detected = std::arch::is_x86_feature_detected!("avx512f");
        #[cfg(not(target_arch = "x86_64"))]
        let detected = false;
        if !detected || wide.root & LEAF_BIT != 0 || wide.nodes.is_empty() {
            return None;
        }
        // No more nodes than the four-wide tree has: reserve once (the nodes are large).
        let mut out = Bvh16 { nodes: Vec::with_capacity(wide.nodes.len()) };
        out.collapse(wide, wide.root);
        Some(out)
    }

    fn collapse(&mut self, wide: &Bvh4, n4: u32) -> u32 {
        let slot = self.nodes.len();
        let empty = |v: f32| Lanes16([v; 16]);
        self.nodes.push(Node16 {
            min: [empty(f32::INFINITY); 3],
            max: [empty(f32::NEG_INFINITY); 3],
            centre: [empty(0.0); 3],
            axes: [[empty(0.0); 3]; 3],
            half: [empty(f32::INFINITY); 3],
            child: [u32::MAX; 16],
            count: [0; 16],
            used: 0,
        });
        // The lanes: (four-wide node, lane) of each leaf child and of each grandchild.
        let node = &wide.nodes[n4 as usize];
        let mut lanes = [(0u32, 0usize); 16];
        let mut used = 0;
        for (l, &c) in node.child.iter().enumerate() {
            if c == u32::MAX {
                continue;
            }
            if c & LEAF_BIT != 0 {
                lanes[used] = (n4, l);
                used += 1;
            } else {
                let g = &wide.nodes[c as usize];
                for gl in (0..4).filter(|&gl| g.child[gl] != u32::MAX) {
                    lanes[used] = (c, gl);
                    used += 1;
                }
            }
        }
        for (k, &(src, l)) in lanes[..used].iter().enumerate() {
            let s = &wide.nodes[src as usize];
            let child = if s.child[l] & LEAF_BIT != 0 { s.child[l] } else { self.collapse(wide, s.child[l]) };
            let n = &mut self.nodes[slot];
            for a in 0..3 {
                n.min[a].0[k] = s.min[a][l];
                n.max[a].0[k] = s.max[a][l];
                n.centre[a].0[k] = s.centre[a][l];
                n.half[a].0[k] = s.half[a][l];
                for c in 0..3 {
                    n.axes[a][c].0[k] = s.axes[a][c][l];
                }
            }
            n.child[k] = child;
            n.count[k] = s.count[l];
            n.used |= 1 << k;
        }
        slot as u32
    }
}

#[cfg(target_arch = "x86_64")]
impl Node16 {
    /// Squared distance from `p` to each child, the larger of its two boxes' (the four-wide
    /// node's formula, lane for lane; +∞ in unused lanes).
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(crate) fn distances_squared(&self, p: glam::Vec3A) -> crate::simd::lanes::Avx512 {
        use crate::query::point_box::box_distance_squared;
        use crate::simd::lanes::{Arith, Avx512, Simd};
        // SAFETY: this function is compiled for AVX-512F and runs only where the CPU has it.
        let px = unsafe { Avx512::splat(p.x) };
        let ld = |l: &Lanes16| px.load_like(l);
        let ld3 = |v: &[Lanes16; 3]| [ld(&v[0]), ld(&v[1]), ld(&v[2])];
        let p = [px, px.splat_like(p.y), px.splat_like(p.z)];
        let axes = [ld3(&self.axes[0]), ld3(&self.axes[1]), ld3(&self.axes[2])];
        box_distance_squared(&p, &ld3(&self.min), &ld3(&self.max), &ld3(&self.centre), &axes, &ld3(&self.half))
    }
}
