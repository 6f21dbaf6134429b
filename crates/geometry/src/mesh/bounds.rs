//! Axis-aligned boxes.

use glam::Vec3;

/// An axis-aligned box, `min <= max` on every axis for a non-empty box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Bounds {
    /// The empty box (min = +inf, max = -inf): growing it by a point gives that point.
    pub const EMPTY: Bounds = Bounds { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    /// The smallest box holding every point (EMPTY for none).
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Bounds {
        points.into_iter().fold(Bounds::EMPTY, |b, p| b.grow(*p))
    }
    /// This box grown to hold `p`.
    pub fn grow(self, p: Vec3) -> Bounds {
        Bounds { min: self.min.min(p), max: self.max.max(p) }
    }
    /// Side lengths.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
    /// Centre point.
    pub fn centre(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    /// Length of the diagonal.
    pub fn diagonal(&self) -> f32 {
        self.size().length()
    }
    /// Whether the boxes share at least one point (touching counts).
    pub fn overlaps(&self, o: &Bounds) -> bool {
        self.min.cmple(o.max).all() && o.min.cmple(self.max).all()
    }
    /// Whether `p` lies in the closed box.
    pub fn contains(&self, p: Vec3) -> bool {
        self.min.cmple(p).all() && p.cmple(self.max).all()
    }
    /// The side of cubic cells of which about `target` cover the box, an axis thinner than a
    /// cell taking one (a flat box is covered in two dimensions, a segment in one). Positive for
    /// any box, empty or degenerate.
    pub fn cell_side(&self, target: usize) -> f32 {
        let mut s = self.size().max(Vec3::ZERO).to_array();
        s.sort_by(|a, b| b.total_cmp(a));
        let target = target.max(1) as f32;
        for k in (1..=3).rev() {
            // k dimensions count when the thinnest of them still holds a cell.
            let side = (s[..k].iter().product::<f32>() / target).powf(1.0 / k as f32);
            if side > 0.0 && side.is_finite() && s[k - 1] >= side {
                return side;
            }
        }
        1.0
    }

    /// The box grown by `d` on every side.
    pub fn padded(&self, d: f32) -> Bounds {
        Bounds { min: self.min - Vec3::splat(d), max: self.max + Vec3::splat(d) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_sides_of_solid_flat_and_thin_boxes() {
        let b = |x: f32, y: f32, z: f32| Bounds { min: Vec3::ZERO, max: Vec3::new(x, y, z) };
        assert!((b(1.0, 1.0, 1.0).cell_side(1000) - 0.1).abs() < 1e-6);
        assert!((b(1.0, 1.0, 0.0).cell_side(100) - 0.1).abs() < 1e-6, "flat: a 10 x 10 sheet");
        assert!((b(2.0, 0.0, 0.0).cell_side(10) - 0.2).abs() < 1e-6, "a segment");
        assert!((b(1.0, 1.0, 0.001).cell_side(100) - 0.1).abs() < 1e-6, "thinner than a cell");
        assert_eq!(b(0.0, 0.0, 0.0).cell_side(10), 1.0);
    }
}
