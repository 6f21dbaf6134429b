//! The Laplacian pass as the smoother runs it: neighbours padded to fixed-width rows (six or
//! eight) within blocks of vertices in Morton order, so the sweep runs without data-dependent
//! branches and its gathers stay in cache. [`super::laplacian::laplacian_pass`] is the plain
//! CSR pass it is tested against.

use crate::mesh::adjacency::Adjacency;
use glam::Vec3A;
use rayon::prelude::*;

/// Neighbours stored `W` to a vertex (ELLPACK style), padded with a sentinel index that reads a
/// zero position, plus any neighbours beyond `W` in a side list. The sweep then runs without
/// data-dependent branches: with CSR rows of varying length (5, 6, 7…) the loop exit
/// mispredicts on most vertices, which costs more than the gathers themselves.
struct Ell<const W: usize> {
    /// `W` neighbour indices per member; unused slots hold the sentinel's index.
    slots: Vec<[u32; W]>,
    /// 1 / d_i (0 for isolated vertices).
    inv_degree: Vec<f32>,
    /// `extra[r]..extra[r + 1]` indexes `extra_neighbors` for member r (empty for nearly all).
    extra: Vec<u32>,
    extra_neighbors: Vec<u32>,
}

impl<const W: usize> Ell<W> {
    fn new() -> Ell<W> {
        Ell { slots: Vec::new(), inv_degree: Vec::new(), extra: vec![0], extra_neighbors: Vec::new() }
    }

    fn push(&mut self, ring: &[u32], sentinel: u32) {
        let k = ring.len().min(W);
        let mut row = [sentinel; W];
        row[..k].copy_from_slice(&ring[..k]);
        self.slots.push(row);
        self.extra_neighbors.extend_from_slice(&ring[k..]);
        self.extra.push(self.extra_neighbors.len() as u32);
        self.inv_degree.push(if ring.is_empty() { 0.0 } else { 1.0 / ring.len() as f32 });
    }

    /// p − factor·δ for member `r` at position `p`; `src` ends with the zero sentinel.
    #[inline(always)]
    fn update(&self, r: usize, p: Vec3A, src: &[Vec3A], factor: f32) -> Vec3A {
        let s = &self.slots[r];
        // Two accumulators halve the dependent add chain.
        let (mut a, mut b) = (Vec3A::ZERO, Vec3A::ZERO);
        for k in (0..W).step_by(2) {
            a += src[s[k] as usize];
            b += src[s[k + 1] as usize];
        }
        // Six-wide rows hold every neighbour (degree ≤ 6): no side list to look at.
        if W > 6 {
            let (e0, e1) = (self.extra[r] as usize, self.extra[r + 1] as usize);
            if e0 != e1 {
                for &j in &self.extra_neighbors[e0..e1] {
                    a += src[j as usize];
                }
            }
        }
        let w = self.inv_degree[r];
        // Isolated vertices (w = 0) keep p: (1 − f·[w > 0])·p + f·w·Σ.
        let keep = if w > 0.0 { 1.0 - factor } else { 1.0 };
        p * keep + (a + b) * (factor * w)
    }
}

/// Vertices per block of the sweep: a parallel task's share (small blocks balance the threads).
const BLOCK: usize = 512;

/// The sweep: within each block of [`BLOCK`] vertices (Morton order) those of degree ≤ 6 come
/// first and gather six slots, the others eight — a quarter fewer loads for the usual valence-6
/// vertex than padding all to eight, with the block's neighbours still close in memory.
pub(super) struct Sweep {
    six: Ell<6>,
    eight: Ell<8>,
    /// Per block: its first member in `six` and in `eight` (and a final pair of totals).
    starts: Vec<[u32; 2]>,
}

impl Sweep {
    /// The sweep over `adj`, whose vertices must already be in block order (see
    /// [`Sweep::block_order`]).
    pub(super) fn new(adj: &Adjacency) -> Sweep {
        let sentinel = adj.len() as u32;
        let (mut six, mut eight) = (Ell::new(), Ell::new());
        let mut starts = Vec::with_capacity(adj.len().div_ceil(BLOCK) + 1);
        for i in 0..adj.len() {
            if i % BLOCK == 0 {
                starts.push([six.slots.len() as u32, eight.slots.len() as u32]);
            }
            let ring = adj.neighbors(i);
            if ring.len() <= 6 { six.push(ring, sentinel) } else { eight.push(ring, sentinel) }
        }
        starts.push([six.slots.len() as u32, eight.slots.len() as u32]);
        Sweep { six, eight, starts }
    }

    /// `order` (a Morton order) with, inside each block, the vertices of degree ≤ 6 first.
    pub(super) fn block_order(order: &mut [u32], adj: &Adjacency) {
        for block in order.chunks_mut(BLOCK) {
            block.sort_by_key(|&v| adj.neighbors(v as usize).len() > 6);
        }
    }

    /// dst_i = src_i − factor·δ_i over `src[..n]`; `src[n]` must be the zero sentinel.
    pub(super) fn pass(&self, src: &[Vec3A], dst: &mut [Vec3A], factor: f32) {
        let n = self.starts.len() - 1;
        dst[..src.len() - 1].par_chunks_mut(BLOCK).enumerate().for_each(|(b, out)| {
            debug_assert!(b < n);
            let ([s0, e0], [s1, e1]) = (self.starts[b], self.starts[b + 1]);
            let base = b * BLOCK;
            let lows = (s1 - s0) as usize;
            for (k, d) in out[..lows].iter_mut().enumerate() {
                *d = self.six.update(s0 as usize + k, src[base + k], src, factor);
            }
            for (k, d) in out[lows..].iter_mut().enumerate() {
                debug_assert!(e0 as usize + k < e1 as usize);
                *d = self.eight.update(e0 as usize + k, src[base + lows + k], src, factor);
            }
        });
    }
}
