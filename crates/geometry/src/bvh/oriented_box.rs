//! Oriented boxes: thin along a patch's mean normal, they bound the distance to a small subtree
//! far more tightly from off to the side than its axis-aligned box does.

use glam::{Mat3A, Vec3A};

/// A box with centre `centre`, orthonormal axes (the rows of `axes`) and half sizes `half`.
#[derive(Debug, Clone, Copy, Default)]
pub struct OrientedBox {
    /// Centre.
    pub centre: Vec3A,
    /// The box's axes as rows: `axes * (p − centre)` gives box coordinates.
    pub axes: Mat3A,
    /// Half sizes along the axes.
    pub half: Vec3A,
}

impl OrientedBox {
    /// No box: distance 0 from everywhere (no pruning).
    pub const NONE: OrientedBox = OrientedBox { centre: Vec3A::ZERO, axes: Mat3A::IDENTITY, half: Vec3A::INFINITY };

    /// The box around `points` with `normal` as its first axis (any unit vector; zero gives the
    /// world axes).
    pub fn around(points: &[Vec3A], normal: Vec3A) -> OrientedBox {
        let axes = Self::frame(normal);
        let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for p in points {
            let q = axes * *p;
            lo = lo.min(q);
            hi = hi.max(q);
        }
        Self::from_extent(axes, lo, hi)
    }

    /// [`OrientedBox::around`] the corners of `triangles`, without gathering them.
    pub fn around_triangles(triangles: &[super::LeafTriangle], normal: Vec3A) -> OrientedBox {
        let axes = Self::frame(normal);
        let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for t in triangles {
            for p in [t.a, t.b, t.c] {
                let q = axes * p;
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
        Self::from_extent(axes, lo, hi)
    }

    /// The axes with `normal` (normalised) first; the world axes for a zero normal.
    fn frame(normal: Vec3A) -> Mat3A {
        match normal.try_normalize() {
            Some(n) => {
                let (t, b) = n.any_orthonormal_pair();
                Mat3A::from_cols(n, t, b).transpose()
            }
            None => Mat3A::IDENTITY,
        }
    }

    /// The box spanning `lo..hi` in the frame `axes`.
    fn from_extent(axes: Mat3A, lo: Vec3A, hi: Vec3A) -> OrientedBox {
        let mid = (lo + hi) * 0.5;
        // A relative pad so rounding in the distance never cuts into a triangle.
        let half = (hi - lo) * 0.5 + Vec3A::splat(1e-6 * (hi - lo).max_element().max(1e-30));
        OrientedBox { centre: axes.transpose() * mid, axes, half }
    }

    /// Squared distance from `p` to the box (0 inside).
    #[inline(always)]
    pub fn distance_squared(&self, p: Vec3A) -> f32 {
        let q = (self.axes * (p - self.centre)).abs() - self.half;
        let d = q.max(Vec3A::ZERO);
        d.dot(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oriented_box_bounds_the_distance_to_its_points() {
        let mut rng = crate::mesh::sample::SplitMix64(9);
        let mut r = || rng.next_f64() as f32 - 0.5;
        for _ in 0..50 {
            // A thin tilted patch, as a leaf's triangles are.
            let n = Vec3A::new(r(), r(), r()).normalize();
            let (t, b) = n.any_orthonormal_pair();
            let pts: Vec<Vec3A> = (0..12).map(|_| t * r() + b * r() + n * (0.01 * r())).collect();
            let obb = OrientedBox::around(&pts, n);
            for _ in 0..50 {
                let p = Vec3A::new(r(), r(), r()) * 3.0;
                let nearest = pts.iter().map(|q| (*q - p).length_squared()).fold(f32::INFINITY, f32::min);
                assert!(obb.distance_squared(p) <= nearest * (1.0 + 1e-5), "a lower bound");
                // Thin along n: from straight above, the bound is nearly the plane distance.
                let above = pts[0] + n * 0.5;
                assert!(obb.distance_squared(above) > 0.23, "{}", obb.distance_squared(above));
            }
            assert_eq!(obb.distance_squared(pts[3]), 0.0, "its own points are inside");
            assert_eq!(OrientedBox::NONE.distance_squared(Vec3A::splat(1e30)), 0.0);
        }
    }
}
