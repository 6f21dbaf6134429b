//! A uniform grid of buckets over a point set (cells in CSR form: offsets + point indices), for
//! "which points lie in this box" without a pass over all of them.

use crate::mesh::Bounds;
use glam::{Vec3, Vec3A};

/// Points per cell the grid aims at.
const POINTS_PER_CELL: usize = 4;

/// Points bucketed by cell (their indices and a copy of their positions, so a box's points are
/// read in sequence); within a cell in ascending index order.
#[derive(Debug, Clone)]
pub struct PointGrid {
    bounds: Bounds,
    origin: Vec3A,
    inv_cell: Vec3A,
    dims: [usize; 3],
    /// `ids[starts[c]..starts[c + 1]]` are the points of cell `c`.
    starts: Vec<u32>,
    ids: Vec<u32>,
    /// `points[ids[n]]` at position n.
    points: Vec<Vec3>,
}

impl PointGrid {
    /// Buckets `points` (O(n), about four per cell, near-cubic cells over their box).
    pub fn new(points: &[Vec3]) -> PointGrid {
        let bounds = Bounds::of_points(points);
        let size = bounds.size().max(Vec3::splat(f32::MIN_POSITIVE));
        let target = (points.len() / POINTS_PER_CELL).max(1) as f32;
        let side = bounds.cell_side(target as usize).max(size.max_element() / 512.0);
        let d = (size / side).ceil().clamp(Vec3::ONE, Vec3::splat(512.0)).as_uvec3();
        let dims = [d.x as usize, d.y as usize, d.z as usize];
        let cell = size / Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32);
        let mut g = PointGrid {
            bounds,
            origin: bounds.min.into(),
            inv_cell: (Vec3::ONE / cell).into(),
            dims,
            starts: vec![0; dims[0] * dims[1] * dims[2] + 1],
            ids: vec![0; points.len()],
            points: Vec::new(),
        };
        // Counting sort by cell: stable, so each bucket stays in ascending index order.
        let cells: Vec<usize> = points.iter().map(|p| g.cell_of(*p)).collect();
        for &c in &cells {
            g.starts[c + 1] += 1;
        }
        for c in 0..g.starts.len() - 1 {
            g.starts[c + 1] += g.starts[c];
        }
        let mut next = g.starts.clone();
        for (i, &c) in cells.iter().enumerate() {
            g.ids[next[c] as usize] = i as u32;
            next[c] += 1;
        }
        g.points = g.ids.iter().map(|&i| points[i as usize]).collect();
        g
    }

    #[inline(always)]
    fn coords(&self, p: Vec3) -> [usize; 3] {
        let q = ((Vec3A::from(p) - self.origin) * self.inv_cell).max(Vec3A::ZERO);
        std::array::from_fn(|d| (q[d] as usize).min(self.dims[d] - 1))
    }

    fn cell_of(&self, p: Vec3) -> usize {
        let [i, j, k] = self.coords(p);
        (k * self.dims[1] + j) * self.dims[0] + i
    }

    /// Calls `f(index, position)` with every point whose cell meets `b`: a superset of the
    /// points in `b` (callers test the box themselves), cell by cell.
    #[inline]
    pub fn for_each_near(&self, b: &Bounds, mut f: impl FnMut(u32, Vec3)) {
        if !b.overlaps(&self.bounds) {
            return;
        }
        let (lo, hi) = (self.coords(b.min), self.coords(b.max));
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                let row = (k * self.dims[1] + j) * self.dims[0];
                let (s, e) = (self.starts[row + lo[0]] as usize, self.starts[row + hi[0] + 1] as usize);
                for (&i, &p) in self.ids[s..e].iter().zip(&self.points[s..e]) {
                    f(i, p);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_exactly_the_points_in_a_box() {
        let mut rng = crate::sample::SplitMix64(3);
        let mut r = || rng.next_f64() as f32;
        let pts: Vec<Vec3> = (0..5000).map(|_| Vec3::new(r(), 2.0 * r(), 0.5 * r())).collect();
        let g = PointGrid::new(&pts);
        for _ in 0..200 {
            let c = Vec3::new(r(), 2.0 * r(), 0.5 * r());
            let b = Bounds { min: c - Vec3::splat(0.2 * r()), max: c + Vec3::splat(0.2 * r()) };
            let mut got = Vec::new();
            g.for_each_near(&b, |i, p| {
                assert_eq!(p, pts[i as usize]);
                if b.contains(p) {
                    got.push(i)
                }
            });
            got.sort_unstable();
            let want: Vec<u32> = (0..pts.len() as u32).filter(|&i| b.contains(pts[i as usize])).collect();
            assert_eq!(got, want);
        }
    }
}
