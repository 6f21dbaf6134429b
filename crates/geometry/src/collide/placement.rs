//! B's rigid placement (SPEC): scaled about its own box centre, rotated in degrees about X, then
//! Y, then Z about the same centre, then translated: p′ = c + R·(s·(p − c)) + t, R = Rz·Ry·Rx.

use glam::{Affine3A, Mat3A, Vec3, Vec3A};

/// Scale, rotation and translation of the moving mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Uniform scale factor (> 0).
    pub scale: f32,
    /// Rotation angles in degrees about X, Y, Z, applied in that order.
    pub rotation_deg: Vec3,
    /// Translation in mesh units.
    pub translation: Vec3,
}

impl Default for Placement {
    fn default() -> Self {
        Placement { scale: 1.0, rotation_deg: Vec3::ZERO, translation: Vec3::ZERO }
    }
}

/// A placement argument that cannot place a mesh: which one (`scale`, `rotate`, `translate`)
/// and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementError {
    /// The argument's name.
    pub field: &'static str,
    /// What is wrong, e.g. "must be a positive number, got -1".
    pub problem: String,
}

impl std::fmt::Display for PlacementError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.field, self.problem)
    }
}

impl std::error::Error for PlacementError {}

impl Placement {
    /// The placement after checking it: a finite positive scale, finite angles and translation.
    pub fn checked(scale: f32, rotation_deg: Vec3, translation: Vec3) -> Result<Placement, PlacementError> {
        let bad = |field, problem: String| Err(PlacementError { field, problem });
        if !(scale.is_finite() && scale > 0.0) {
            return bad("scale", format!("must be a positive number, got {scale}"));
        }
        if !rotation_deg.is_finite() {
            return bad("rotate", format!("must be finite, got {rotation_deg}"));
        }
        if !translation.is_finite() {
            return bad("translate", format!("must be finite, got {translation}"));
        }
        Ok(Placement { scale, rotation_deg, translation })
    }

    /// The rotation R = Rz·Ry·Rx.
    pub fn rotation(&self) -> Mat3A {
        let r = self.rotation_deg * (std::f32::consts::PI / 180.0);
        Mat3A::from_rotation_z(r.z) * Mat3A::from_rotation_y(r.y) * Mat3A::from_rotation_x(r.x)
    }

    /// The map and its inverse for a mesh whose box centre is `centre`.
    pub fn transform(&self, centre: Vec3) -> SimilarityTransform {
        let r = self.rotation();
        let c = Vec3A::from(centre);
        let lin = r * Mat3A::from_diagonal(Vec3::splat(self.scale));
        let forward = Affine3A { matrix3: lin, translation: c + Vec3A::from(self.translation) - lin * c };
        SimilarityTransform { forward, inverse: forward.inverse(), scale: self.scale }
    }
}

/// A similarity transform and its inverse (local ↔ world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimilarityTransform {
    /// Local → world.
    pub forward: Affine3A,
    /// World → local.
    pub inverse: Affine3A,
    /// The uniform scale (distances in local units times this are world units).
    pub scale: f32,
}

impl SimilarityTransform {
    /// Local → world.
    #[inline(always)]
    pub fn apply(&self, p: Vec3) -> Vec3 {
        self.forward.transform_point3(p)
    }
    /// World → local.
    #[inline(always)]
    pub fn unapply(&self, p: Vec3) -> Vec3 {
        self.inverse.transform_point3(p)
    }
    /// The world box of a local box (conservative: the box of its rotated corners).
    pub fn box_to_world(&self, min: Vec3A, max: Vec3A) -> (Vec3A, Vec3A) {
        let c = self.forward.transform_point3a((min + max) * 0.5);
        let h = (max - min) * 0.5;
        let m = self.forward.matrix3;
        let e = m.x_axis.abs() * h.x + m.y_axis.abs() * h.y + m.z_axis.abs() * h.z;
        (c - e, c + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_of_operations_by_hand() {
        let p =
            Placement { scale: 2.0, rotation_deg: Vec3::new(0.0, 0.0, 90.0), translation: Vec3::new(1.0, 0.0, 0.0) };
        let t = p.transform(Vec3::new(1.0, 1.0, 1.0));
        // (2,1,1): minus centre (1,0,0), scaled (2,0,0), rotated 90° about Z (0,2,0), plus centre and t.
        let q = t.apply(Vec3::new(2.0, 1.0, 1.0));
        assert!((q - Vec3::new(2.0, 3.0, 1.0)).length() < 1e-5, "{q}");
        assert!((t.unapply(q) - Vec3::new(2.0, 1.0, 1.0)).length() < 1e-5);
        // X first, then Y: (0,1,0) → X 90° → (0,0,1) → Y 90° → (1,0,0).
        let r = Placement { scale: 1.0, rotation_deg: Vec3::new(90.0, 90.0, 0.0), translation: Vec3::ZERO }.rotation();
        assert!((r * Vec3A::Y - Vec3A::X).length() < 1e-6);
    }
}
