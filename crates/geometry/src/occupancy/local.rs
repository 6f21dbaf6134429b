//! Answers inside the cells the surface passes through, from that cell alone: the segment from
//! the query point to the cell's centre stays in the (convex) cell, so only the cell's own
//! triangles can cross it, and the answer is the centre's, corrected by those crossings.
//!
//! - Parity: inside(p) = inside(centre) XOR (the number of crossings is odd). The watertight
//!   test's tie rules make a segment through an edge or a vertex count as a ray would, so this
//!   equals a ray's parity from p.
//! - Winding numbers: w(p) = w(centre) + (crossings from the back of a triangle to its front −
//!   those the other way) + the smooth change along the segment, at most |p − centre| times the
//!   Biot–Savart bound on |∇w| from the boundary edges. Decided when that interval misses ½ by
//!   more than the hierarchical evaluation's error.
//!
//! A cell whose centre lies (nearly) on one of its triangles has no reference: its points go to
//! the whole mesh.

use super::{Occupancy, winding_slope};
use crate::bvh::MeshBvh;
use crate::closest_point::closest_on_triangle;
use crate::sign::parity::{WatertightRay, inside_by_parity};
use crate::sign::winding::{AMBIGUOUS, WindingTree};
use glam::Vec3A;
use rayon::prelude::*;

/// The surface cells' triangle lists and reference answers, by surface-cell rank.
#[derive(Debug, Clone, Default)]
pub(super) struct Local {
    /// One bit per cell: the surface passes through it.
    bits: Vec<u64>,
    /// Surface cells before each 64-cell block (rank of its first cell).
    block_rank: Vec<u32>,
    /// `tris[start[s]..start[s + 1]]`: leaf-order triangles of surface cell `s`.
    start: Vec<u32>,
    tris: Vec<u32>,
    /// Parity: 1.0 inside, 0.0 outside; winding numbers: w at the centre; NaN: no reference.
    reference: Vec<f32>,
    /// Winding numbers only: the bound on |∇w| over the cell (+∞: none).
    slope: Vec<f32>,
}

impl Local {
    /// Lists and centre answers by parity (three-ray vote at each centre).
    pub(super) fn for_parity(occ: &Occupancy, bvh: &MeshBvh, pairs: Vec<(u32, u32)>) -> Local {
        let mut local = Self::lists(occ, pairs);
        let cells = local.cell_ids();
        let clear = occ.radius() * 2e-4;
        local.reference = cells
            .par_iter()
            .enumerate()
            .map(|(s, &c)| {
                let centre = occ.centre(c);
                if local.touches(bvh, s, centre, clear) {
                    f32::NAN
                } else if inside_by_parity(bvh, centre.into()) {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        local
    }

    /// Lists, centre winding numbers and slope bounds.
    pub(super) fn for_winding(
        occ: &Occupancy,
        bvh: &MeshBvh,
        tree: &WindingTree,
        edges: &[(Vec3A, Vec3A, f32)],
        pairs: Vec<(u32, u32)>,
    ) -> Local {
        let mut local = Self::lists(occ, pairs);
        let cells = local.cell_ids();
        let (clear, radius) = (occ.radius() * 2e-4, occ.radius());
        let both: Vec<(f32, f32)> = cells
            .par_iter()
            .enumerate()
            .map(|(s, &c)| {
                let centre = occ.centre(c);
                let slope = winding_slope(edges, centre, radius);
                // Nothing to decide with: skip the evaluation.
                if !slope.is_finite() || radius * slope + AMBIGUOUS >= 0.5 || local.touches(bvh, s, centre, clear) {
                    (f32::NAN, slope)
                } else {
                    (tree.winding_number(bvh, centre.into()), slope)
                }
            })
            .collect();
        (local.reference, local.slope) = both.into_iter().unzip();
        local
    }

    /// The per-cell lists from the marking's (cell, triangle) pairs. (Cells without triangles
    /// may be undecided too, on winding-number grids; they have no list.)
    fn lists(occ: &Occupancy, mut pairs: Vec<(u32, u32)>) -> Local {
        let n = occ.cells.len();
        let mut bits = vec![0u64; n.div_ceil(64)];
        for &(c, _) in &pairs {
            bits[c as usize / 64] |= 1 << (c % 64);
        }
        let mut block_rank = Vec::with_capacity(bits.len());
        let mut total = 0u32;
        for b in &bits {
            block_rank.push(total);
            total += b.count_ones();
        }
        pairs.sort_unstable();
        let mut local = Local { bits, block_rank, start: Vec::with_capacity(total as usize + 1), ..Local::default() };
        local.tris = pairs.iter().map(|p| p.1).collect();
        // Every surface cell was marked by at least one pair, in ascending cell order.
        let mut last = u32::MAX;
        for (i, &(c, _)) in pairs.iter().enumerate() {
            if c != last {
                local.start.push(i as u32);
                last = c;
            }
        }
        local.start.push(pairs.len() as u32);
        local
    }

    /// The cell index of every surface cell, by rank.
    fn cell_ids(&self) -> Vec<usize> {
        let mut ids = Vec::with_capacity(self.start.len().saturating_sub(1));
        for (w, &b) in self.bits.iter().enumerate() {
            let mut b = b;
            while b != 0 {
                ids.push(w * 64 + b.trailing_zeros() as usize);
                b &= b - 1;
            }
        }
        ids
    }

    /// Rank of cell `c` among the cells with triangles, `None` when it has none.
    #[inline(always)]
    fn rank(&self, c: usize) -> Option<usize> {
        let word = *self.bits.get(c / 64)?;
        if word & (1u64 << (c % 64)) == 0 {
            return None;
        }
        let below = word & ((1u64 << (c % 64)) - 1);
        Some(self.block_rank[c / 64] as usize + below.count_ones() as usize)
    }

    fn triangles(&self, s: usize) -> &[u32] {
        &self.tris[self.start[s] as usize..self.start[s + 1] as usize]
    }

    /// Whether `p` is within `clear` of one of surface cell `s`'s triangles.
    fn touches(&self, bvh: &MeshBvh, s: usize, p: Vec3A, clear: f32) -> bool {
        self.triangles(s).iter().any(|&t| {
            let t = &bvh.triangles[t as usize];
            (closest_on_triangle(p, t.a, t.b, t.c).0 - p).length_squared() <= clear * clear
        })
    }

    /// The answer at `p` in surface cell `c` (whose centre is `centre`), or `None` (see the
    /// module's comment).
    pub(super) fn decide(&self, bvh: &MeshBvh, c: usize, centre: Vec3A, p: Vec3A) -> Option<bool> {
        let s = self.rank(c)?;
        let reference = *self.reference.get(s)?;
        if reference.is_nan() {
            return None;
        }
        let d = centre - p;
        if d == Vec3A::ZERO {
            return Some(reference > 0.5);
        }
        let ray = WatertightRay::new(p.into(), d.into());
        // Four of the cell's triangles a step (the last step repeats its last triangle; those
        // lanes are dropped).
        let hits = self.triangles(s).chunks(4).flat_map(|c| {
            let r = ray.segment_crossings4(std::array::from_fn(|l| &bvh.triangles[c[l.min(c.len() - 1)] as usize]));
            c.iter().zip(r).map(|(&t, hit)| (&bvh.triangles[t as usize], hit))
        });
        if self.slope.is_empty() {
            let odd = hits.fold(0, |n, (_, hit)| n + hit.abs()) & 1 == 1;
            return Some((reference > 0.5) != odd);
        }
        // Crossing a triangle from its back (inside) to its front lowers w by one, so w(p) is
        // the centre's plus one for each such crossing on the way from p to the centre.
        let jumps: i32 = hits
            .map(|(t, hit)| {
                if hit == 0 {
                    0
                } else if (t.b - t.a).cross(t.c - t.a).dot(d) > 0.0 {
                    1
                } else {
                    -1
                }
            })
            .sum();
        let w = reference + jumps as f32;
        let spread = d.length() * self.slope[s] + AMBIGUOUS;
        if w - spread > 0.5 {
            Some(true)
        } else if w + spread < 0.5 {
            Some(false)
        } else {
            None
        }
    }
}
