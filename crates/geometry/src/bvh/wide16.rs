//! A sixteen-wide view of the four-wide tree for CPUs with AVX-512: each node holds the boxes of
//! a four-wide node's grandchildren (its leaf children kept as they are), so one visit bounds up
//! to sixteen subtrees in one register per quantity and a search takes half the levels. The boxes
//! are the four-wide tree's, copied lane for lane, and the lane arithmetic is the same in the same
//! order, so the distances are the same bits and the searches give the same answers.
//!
//! The bake of armadillo's grid runs 1.13–1.16× faster on it than on the four-wide SSE search
//! (alternated binaries, one and two threads), every distance equal. It costs about twice the
//! four-wide tree's memory again (1.5 KB a node, about 115 bytes a triangle).

use crate::bvh::wide4::{Bvh4, LEAF};

/// Sixteen f32 lanes, aligned for one AVX-512 load.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct Lanes16(pub [f32; 16]);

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
    /// Children: an inner node of [`Bvh16::nodes`], or a leaf ([`LEAF`] bit, first triangle).
    pub child: [u32; 16],
    /// Triangles of a leaf child (0 for inner ones).
    pub count: [u32; 16],
    /// One bit per lane in use.
    pub used: u32,
}

/// The sixteen-wide tree; node 0 is the root (absent when the four-wide root is a leaf).
#[derive(Debug, Clone, Default)]
pub struct Bvh16 {
    /// Inner nodes.
    pub nodes: Vec<Node16>,
}

impl Bvh16 {
    /// The view of `wide` (`None` when its root is a leaf or it is empty: the four-wide search
    /// serves those).
    pub fn from_bvh4(wide: &Bvh4) -> Option<Bvh16> {
        if wide.root & LEAF != 0 || wide.nodes.is_empty() {
            return None;
        }
        let mut out = Bvh16::default();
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
        let mut lanes = Vec::with_capacity(16);
        for (l, &c) in node.child.iter().enumerate() {
            if c == u32::MAX {
                continue;
            }
            if c & LEAF != 0 {
                lanes.push((n4, l));
            } else {
                let g = &wide.nodes[c as usize];
                lanes.extend((0..4).filter(|&gl| g.child[gl] != u32::MAX).map(|gl| (c, gl)));
            }
        }
        for (k, &(src, l)) in lanes.iter().enumerate() {
            let s = &wide.nodes[src as usize];
            let child = if s.child[l] & LEAF != 0 { s.child[l] } else { self.collapse(wide, s.child[l]) };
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
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub unsafe fn distances_squared(&self, p: glam::Vec3A) -> std::arch::x86_64::__m512 {
        use std::arch::x86_64::*;
        // SAFETY: `Lanes16` is 64-byte aligned and holds sixteen floats.
        let ld = |l: &Lanes16| unsafe { _mm512_load_ps(l.0.as_ptr()) };
        let (px, py, pz) = (_mm512_set1_ps(p.x), _mm512_set1_ps(p.y), _mm512_set1_ps(p.z));
        let zero = _mm512_setzero_ps();
        let gap = |lo: &Lanes16, hi: &Lanes16, c: __m512| {
            _mm512_max_ps(_mm512_max_ps(_mm512_sub_ps(ld(lo), c), _mm512_sub_ps(c, ld(hi))), zero)
        };
        let (ax, ay, az) = (
            gap(&self.min[0], &self.max[0], px),
            gap(&self.min[1], &self.max[1], py),
            gap(&self.min[2], &self.max[2], pz),
        );
        let aabb = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(ax, ax), _mm512_mul_ps(ay, ay)), _mm512_mul_ps(az, az));
        let d = [
            _mm512_sub_ps(px, ld(&self.centre[0])),
            _mm512_sub_ps(py, ld(&self.centre[1])),
            _mm512_sub_ps(pz, ld(&self.centre[2])),
        ];
        let mut obb = zero;
        for (row, half) in self.axes.iter().zip(&self.half) {
            let q = _mm512_add_ps(
                _mm512_add_ps(_mm512_mul_ps(ld(&row[0]), d[0]), _mm512_mul_ps(ld(&row[1]), d[1])),
                _mm512_mul_ps(ld(&row[2]), d[2]),
            );
            let q = _mm512_max_ps(_mm512_sub_ps(_mm512_abs_ps(q), ld(half)), zero);
            obb = _mm512_add_ps(obb, _mm512_mul_ps(q, q));
        }
        _mm512_max_ps(aabb, obb)
    }
}
