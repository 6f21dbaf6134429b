//! Answers inside the cells the surface passes through, from that cell alone: the segment from
//! the query point to the cell's centre stays in the (convex) cell, so only the cell's own
//! triangles can cross it, and the answer is the centre's, corrected by those crossings.
//!
//! - Parity: inside(p) = inside(centre) XOR (the number of crossings is odd). The watertight
//!   test's tie rules make a segment through an edge or a vertex count as a ray would, so this
//!   equals a ray's parity from p.
//! - Winding numbers: w(p) = w(centre) + (crossings from the back of a triangle to its front −
//!   those the other way) + the smooth change along the segment, at most |p − centre| times the
//!   Biot–Savart bound on |∇w| from the boundary edges. Decided when that interval, widened by
//!   the centre's certified error, misses ½.
//!
//! A cell whose centre lies (nearly) on one of its triangles has no reference: its points go to
//! the whole mesh.

use super::cells::Cells;
use super::clip::clip_to_box;
use crate::bvh::MeshBvh;
use crate::query::point_triangle::closest_on_triangle;
use crate::query::ray_triangle::WatertightRay;
use crate::sign::boundary::BoundaryTree;
use crate::sign::parity::inside_by_parity;
use crate::sign::winding::{Goal, Winding, WindingTree};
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
    /// Winding numbers only: the certified bound on the reference's error (with its rounding
    /// to f32).
    error: Vec<f32>,
    /// Winding numbers only: the bound on |∇w| over the cell (+∞: none).
    slope: Vec<f32>,
    /// Parity only: each surface cell's slab and the answers on either side of it.
    slabs: Vec<Slab>,
}

/// The slab lo ≤ n·x ≤ hi (rounding margin included) that holds all of a surface cell's
/// triangles, and the answers at points of the cell above and below it. Every segment between
/// two points of the cell on the same side misses the slab, so it crosses none of the cell's
/// triangles and none of the others reach the cell: such points share their answer. Most points
/// near a nearly flat patch lie off its slab and are answered by one dot product.
#[derive(Debug, Clone, Copy, Default)]
struct Slab {
    n: [f32; 3],
    lo: f32,
    hi: f32,
    /// [`ABOVE`] (and [`ABOVE_IN`]), [`BELOW`] (and [`BELOW_IN`]): which sides have an answer.
    sides: u8,
}

const ABOVE: u8 = 1;
const ABOVE_IN: u8 = 2;
const BELOW: u8 = 4;
const BELOW_IN: u8 = 8;

impl Local {
    /// Lists and centre answers by parity: from a surface-free face neighbour where the cell
    /// has one, else by the three-ray vote at the centre.
    pub(super) fn for_parity(occ: &Cells, bvh: &MeshBvh, pairs: Vec<(u32, u32)>) -> Local {
        let mut local = Self::lists(occ, pairs);
        let cells = local.cell_ids();
        let clear = occ.radius() * 2e-4;
        local.reference = cells
            .par_iter()
            .enumerate()
            .map(|(s, &c)| {
                let centre = occ.centre(c);
                if local.touches(bvh, s, centre, clear) {
                    return f32::NAN;
                }
                let inside = local
                    .via_free_neighbour(occ, bvh, s, c, centre)
                    .unwrap_or_else(|| inside_by_parity(bvh, centre.into()));
                if inside { 1.0 } else { 0.0 }
            })
            .collect();
        local.slabs = cells.par_iter().enumerate().map(|(s, &c)| local.slab(occ, bvh, s, c)).collect();
        local
    }

    /// Surface cell `s`'s [`Slab`] (no sides when it has no reference or no mean normal). The
    /// answer on each side is taken at the cell point farthest out along ±n (a corner pulled
    /// in by a hundredth), from the centre's by the local test.
    fn slab(&self, occ: &Cells, bvh: &MeshBvh, s: usize, c: usize) -> Slab {
        let tris = || self.triangles(s).iter().map(|&t| &bvh.triangles[t as usize]);
        let n = tris().map(|t| (t.b - t.a).cross(t.c - t.a)).sum::<Vec3A>().normalize_or_zero();
        if n == Vec3A::ZERO || self.reference[s].is_nan() {
            return Slab::default();
        }
        // Only the triangles' parts in the cell matter (the segments stay in it): clipped to the
        // cell grown by the marking's padding, which holds every point located in it.
        let centre = occ.centre(c);
        let half = occ.cell * 0.501;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for t in tris() {
            let (poly, len) = clip_to_box([t.a, t.b, t.c], centre - half, centre + half);
            for v in &poly[..len] {
                let d = n.dot(*v);
                (lo, hi) = (lo.min(d), hi.max(d));
            }
        }
        if lo > hi {
            return Slab::default();
        }
        // Dot products of coordinates up to the extent round by a few 1e-7 of it.
        let m = (bvh.extent + occ.cell.length()) / (1 << 18) as f32;
        let (lo, hi) = (lo - m, hi + m);
        let out = occ.cell * 0.495 * n.signum();
        let mut slab = Slab { n: n.to_array(), lo, hi, sides: 0 };
        for (q, known, inside) in [(centre + out, ABOVE, ABOVE_IN), (centre - out, BELOW, BELOW_IN)] {
            let t = n.dot(q);
            let off = if known == ABOVE { t > hi } else { t < lo };
            if off && let Some(a) = self.decide(bvh, c, centre, q) {
                slab.sides |= known | if a { inside } else { 0 };
            }
        }
        slab
    }

    /// The answer at surface cell `s`'s centre from a face neighbour the surface does not reach:
    /// the segment to a point of that neighbour stays in the two cells (their union is a box),
    /// and only this cell's triangles can cross it, so the answer is the neighbour's, flipped by
    /// an odd number of crossings. The point is the neighbour's centre nudged by a generic
    /// offset, so the segment lies along no axis (nor in the plane of an axis-aligned face).
    fn via_free_neighbour(&self, occ: &Cells, bvh: &MeshBvh, s: usize, c: usize, centre: Vec3A) -> Option<bool> {
        let [nx, ny, nz] = occ.dims;
        let (i, j, k) = super::cells::cell_ijk(occ.dims, c);
        let nudge = occ.cell * Vec3A::new(0.1183, 0.0727, 0.0531);
        let neighbours = [
            (i > 0).then(|| c - 1),
            (i + 1 < nx).then(|| c + 1),
            (j > 0).then(|| c - nx),
            (j + 1 < ny).then(|| c + nx),
            (k > 0).then(|| c - nx * ny),
            (k + 1 < nz).then(|| c + nx * ny),
        ];
        let (n, inside) = neighbours.into_iter().flatten().find_map(|n| Cells::answer(occ.cells[n]).map(|a| (n, a)))?;
        let target = occ.centre(n) + nudge;
        let ray = WatertightRay::new(centre.into(), (target - centre).into());
        let crossings: i32 = self
            .triangles(s)
            .iter()
            .map(|&t| {
                let t = &bvh.triangles[t as usize];
                ray.segment_crossing(t.a, t.b, t.c).abs()
            })
            .sum();
        Some(inside != (crossings & 1 == 1))
    }

    /// Lists, centre winding numbers (with their certified errors) and slope bounds.
    pub(super) fn for_winding(
        occ: &Cells,
        bvh: &MeshBvh,
        tree: &WindingTree,
        boundary: &BoundaryTree,
        pairs: Vec<(u32, u32)>,
    ) -> Local {
        let mut local = Self::lists(occ, pairs);
        let cells = local.cell_ids();
        let (clear, radius) = (occ.radius() * 2e-4, occ.radius());
        let all: Vec<(f32, f32, f32)> = cells
            .par_iter()
            .enumerate()
            .map(|(s, &c)| {
                let centre = occ.centre(c);
                let slope = boundary.slope(centre, radius, f32::INFINITY, usize::MAX);
                // Nothing to decide with: skip the evaluation.
                if !slope.is_finite() || radius * slope >= 0.5 || local.touches(bvh, s, centre, clear) {
                    return (f32::NAN, f32::INFINITY, slope);
                }
                let w = tree.certified_at(bvh, centre.into(), Goal::decide(0.5).with_margin((radius * slope) as f64));
                // Rounding the value to f32 moves it by at most half an ulp of |w| + 1.
                let err = w.err as f32 + (w.w.abs() as f32 + 1.0) * f32::EPSILON;
                (w.w as f32, err, slope)
            })
            .collect();
        local.reference = all.iter().map(|a| a.0).collect();
        local.error = all.iter().map(|a| a.1).collect();
        local.slope = all.iter().map(|a| a.2).collect();
        local
    }

    /// The per-cell lists from the marking's (cell, triangle) pairs. (Cells without triangles
    /// may be undecided too, on winding-number grids; they have no list.)
    fn lists(occ: &Cells, mut pairs: Vec<(u32, u32)>) -> Local {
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
    #[inline]
    pub(super) fn decide(&self, bvh: &MeshBvh, c: usize, centre: Vec3A, p: Vec3A) -> Option<bool> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("popcnt") {
            // SAFETY: the CPU has POPCNT (detected just now).
            return unsafe { self.decide_popcnt(bvh, c, centre, p) };
        }
        self.decide_body(bvh, c, centre, p)
    }

    /// [`Local::decide`] with the POPCNT instruction for the surface cell's rank (on the path
    /// to every load that follows; baseline x86-64 counts bits in a dozen instructions).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "popcnt")]
    fn decide_popcnt(&self, bvh: &MeshBvh, c: usize, centre: Vec3A, p: Vec3A) -> Option<bool> {
        self.decide_body(bvh, c, centre, p)
    }

    #[inline(always)]
    fn decide_body(&self, bvh: &MeshBvh, c: usize, centre: Vec3A, p: Vec3A) -> Option<bool> {
        let s = self.rank(c)?;
        let reference = *self.reference.get(s)?;
        if reference.is_nan() {
            return None;
        }
        if let Some(slab) = self.slabs.get(s)
            && slab.sides != 0
        {
            let t = Vec3A::from_array(slab.n).dot(p);
            if t > slab.hi && slab.sides & ABOVE != 0 {
                return Some(slab.sides & ABOVE_IN != 0);
            }
            if t < slab.lo && slab.sides & BELOW != 0 {
                return Some(slab.sides & BELOW_IN != 0);
            }
        }
        let d = centre - p;
        if d == Vec3A::ZERO {
            return Some(reference > 0.5);
        }
        let ray = WatertightRay::new(p.into(), d.into());
        let tris = self.triangles(s);
        if self.slope.is_empty() {
            // Parity: four triangles a step (the last step repeats its last triangle, whose
            // lanes are masked off).
            let mut odd = 0;
            for c in tris.chunks(4) {
                let t = std::array::from_fn(|l| &bvh.triangles[c[l.min(c.len() - 1)] as usize]);
                // The parity of all the lanes' crossings is that of the XOR of their masks.
                odd ^= ray.segment_crossed4(t) & ((1 << c.len()) - 1);
            }
            return Some((reference > 0.5) != (odd.count_ones() & 1 == 1));
        }
        // Four of the cell's triangles a step, as above.
        let hits = tris.chunks(4).flat_map(|c| {
            let r = ray.segment_crossings4(std::array::from_fn(|l| &bvh.triangles[c[l.min(c.len() - 1)] as usize]));
            c.iter().zip(r).map(|(&t, hit)| (&bvh.triangles[t as usize], hit))
        });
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
        let w = reference as f64 + jumps as f64;
        Winding { w, err: self.error[s] as f64 + (d.length() * self.slope[s]) as f64 * (1.0 + 1e-5) }.decides()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use glam::Vec3;

    /// A box's eight corners and six quads, the quads' indices offset by `base`.
    fn box_polygons(min: Vec3, max: Vec3, base: u32) -> (Vec<Vec3>, Vec<Vec<u32>>) {
        let p = (0..8)
            .map(|i| {
                let pick = |bit: i32, lo: f32, hi: f32| if i & bit == 0 { lo } else { hi };
                Vec3::new(pick(1, min.x, max.x), pick(2, min.y, max.y), pick(4, min.z, max.z))
            })
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        (p, quads.iter().map(|q| q.iter().map(|v| v + base).collect()).collect())
    }

    #[test]
    fn clipping_keeps_the_part_of_the_triangle_in_the_box() {
        let mut rng = crate::mesh::sample::SplitMix64(31);
        let mut r = || rng.next_f64() as f32 * 2.0 - 1.0;
        let (lo, hi) = (Vec3A::splat(-0.5), Vec3A::splat(0.5));
        for _ in 0..2000 {
            let t = [Vec3A::new(r(), r(), r()), Vec3A::new(r(), r(), r()), Vec3A::new(r(), r(), r())];
            let (poly, len) = clip_to_box(t, lo, hi);
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            for v in &poly[..len] {
                assert!(v.cmpge(lo - 1e-6).all() && v.cmple(hi + 1e-6).all(), "{v} outside the box");
                assert!(n.dot(*v - t[0]).abs() <= 1e-5 * n.length(), "{v} off the triangle's plane");
            }
            // Points of the triangle in the box lie within the clipped polygon's n·x range
            // along any direction (what the slab needs), here along the axes and n.
            for _ in 0..20 {
                let (u, w) = (r().abs(), r().abs());
                let (u, w) = if u + w > 1.0 { (1.0 - u, 1.0 - w) } else { (u, w) };
                let q = t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * w;
                if !(q.cmpge(lo).all() && q.cmple(hi).all()) {
                    continue;
                }
                assert!(len >= 3, "a triangle reaching into the box keeps a polygon");
                for dir in [Vec3A::X, Vec3A::Y, Vec3A::Z, Vec3A::new(0.3, -0.5, 0.8)] {
                    let (a, b) = poly[..len]
                        .iter()
                        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), v| (a.min(dir.dot(*v)), b.max(dir.dot(*v))));
                    let d = dir.dot(q);
                    assert!(d >= a - 1e-5 && d <= b + 1e-5, "{q} outside the clipped range along {dir}");
                }
            }
        }
        let inside = [Vec3A::new(0.1, 0.1, 0.1), Vec3A::new(0.2, -0.1, 0.0), Vec3A::new(-0.3, 0.2, 0.4)];
        let (poly, len) = clip_to_box(inside, lo, hi);
        assert_eq!(&poly[..len], &inside[..], "a triangle in the box stays whole");
        let far = inside.map(|v| v + Vec3A::splat(3.0));
        assert_eq!(clip_to_box(far, lo, hi).1, 0, "one outside is gone");
    }

    #[test]
    fn neighbour_references_equal_the_ray_vote_with_faces_on_the_grid() {
        // The unit cube with a box-shaped cavity whose faces lie on the cells' centre planes
        // (then on their boundaries). The grid depends only on the box and the triangle count's
        // clamp, so the outer cube alone shows where the cells are.
        let (p, polys) = box_polygons(Vec3::ZERO, Vec3::ONE, 0);
        let cube = Mesh::from_polygons(p, &polys).unwrap();
        let probe = super::super::Occupancy::new(&MeshBvh::new(&cube), &cube.bounds());
        for offset in [0.5f32, 0.0] {
            let at = |i: f32| probe.grid.origin.x + (i + offset) * probe.grid.cell.x;
            let (mut p, mut polys) = box_polygons(Vec3::ZERO, Vec3::ONE, 0);
            let (q, inner) =
                box_polygons(Vec3::new(at(8.0), at(10.0), at(6.0)), Vec3::new(at(20.0), at(19.0), at(25.0)), 8);
            p.extend(q);
            polys.extend(inner);
            let mesh = Mesh::from_polygons(p, &polys).unwrap();
            let bvh = MeshBvh::new(&mesh);
            let occ = super::super::Occupancy::new(&bvh, &mesh.bounds());
            assert_eq!((occ.grid.dims, occ.grid.cell), (probe.grid.dims, probe.grid.cell));
            let local = &occ.local;
            let (mut via, mut checked) = (0, 0);
            for (s, c) in local.cell_ids().into_iter().enumerate() {
                let r = local.reference[s];
                if r.is_nan() {
                    continue;
                }
                let centre = occ.grid.centre(c);
                let vote = inside_by_parity(&bvh, centre.into());
                assert_eq!(r > 0.5, vote, "cell {c} at {centre} (offset {offset})");
                if let Some(v) = local.via_free_neighbour(&occ.grid, &bvh, s, c, centre) {
                    assert_eq!(v, vote, "cell {c} at {centre} (offset {offset}), from its neighbour");
                    via += 1;
                }
                checked += 1;
            }
            assert!(via > 1000 && via * 2 > checked, "{via} of {checked} references from a neighbour");
        }
    }
}
