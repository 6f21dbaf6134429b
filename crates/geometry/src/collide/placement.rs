//! B's rigid placement (SPEC): scaled about its own box centre, rotated in degrees about X, then
//! Y, then Z about the same centre, then translated: p′ = c + R·(s·(p − c)) + t, R = Rz·Ry·Rx.

use glam::{Affine3A, EulerRot, Mat3A, Quat, Vec3, Vec3A};

/// Scale, rotation and translation of the moving mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Uniform scale factor (> 0).
    pub scale: f32,
    /// The rotation about the box centre, a unit quaternion (what physics integrates and the
    /// renderer draws; [`Placement::from_degrees`] makes it from the command line's angles).
    pub rotation: Quat,
    /// Translation in mesh units.
    pub translation: Vec3,
}

impl Default for Placement {
    fn default() -> Self {
        Placement { scale: 1.0, rotation: Quat::IDENTITY, translation: Vec3::ZERO }
    }
}

/// A query argument that cannot be used: which one (`scale`, `rotate`, `translate`, `k`,
/// `sweep`) and what is wrong with it. Each front end prefixes the name as it spells it.
#[derive(Debug, Clone, PartialEq)]
pub struct ArgumentError {
    /// The argument's name.
    pub field: &'static str,
    /// What is wrong, e.g. "must be a positive number, got -1".
    pub problem: String,
}

impl std::fmt::Display for ArgumentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.field, self.problem)
    }
}

impl std::error::Error for ArgumentError {}

/// The penalty's elasticity `k` after checking it is finite.
pub fn checked_k(k: f32) -> Result<f32, ArgumentError> {
    if k.is_finite() { Ok(k) } else { Err(ArgumentError { field: "k", problem: format!("must be finite, got {k}") }) }
}

/// B's motion for a time of impact after checking it is finite.
pub fn checked_sweep(sweep: Vec3) -> Result<Vec3, ArgumentError> {
    if sweep.is_finite() {
        Ok(sweep)
    } else {
        Err(ArgumentError { field: "sweep", problem: format!("must be finite, got {sweep}") })
    }
}

/// A sweep's turn given in degrees (a rotation vector about B's pivot: axis times angle), checked
/// finite, in radians as [`crate::collide::pair::MeshPair::time_of_impact_turning`] takes it.
pub fn checked_sweep_turn(degrees: Vec3) -> Result<Vec3, ArgumentError> {
    if degrees.is_finite() {
        Ok(degrees * (std::f32::consts::PI / 180.0))
    } else {
        Err(ArgumentError { field: "sweep_turn", problem: format!("must be finite, got {degrees}") })
    }
}

impl Placement {
    /// The placement after checking it: a finite positive scale, finite angles and translation.
    pub fn checked(scale: f32, rotation_deg: Vec3, translation: Vec3) -> Result<Placement, ArgumentError> {
        let bad = |field, problem: String| Err(ArgumentError { field, problem });
        if !(scale.is_finite() && scale > 0.0) {
            return bad("scale", format!("must be a positive number, got {scale}"));
        }
        if !rotation_deg.is_finite() {
            return bad("rotate", format!("must be finite, got {rotation_deg}"));
        }
        if !translation.is_finite() {
            return bad("translate", format!("must be finite, got {translation}"));
        }
        Ok(Placement::from_degrees(scale, rotation_deg, translation))
    }

    /// The placement rotated by angles in degrees about X, then Y, then Z (R = Rz·Ry·Rx), as the
    /// command line's `--rotate RX,RY,RZ` says.
    pub fn from_degrees(scale: f32, rotation_deg: Vec3, translation: Vec3) -> Placement {
        Placement { scale, rotation: rotation_from_degrees(rotation_deg), translation }
    }

    /// The rotation's angles in degrees about X, Y, Z applied in that order (the inverse of
    /// [`Placement::from_degrees`]'s, for display; Y in [−90°, 90°]).
    pub fn rotation_degrees(&self) -> Vec3 {
        let (z, y, x) = self.rotation.to_euler(EulerRot::ZYX);
        Vec3::new(x, y, z) * (180.0 / std::f32::consts::PI)
    }

    /// The rotation as a matrix.
    pub fn rotation(&self) -> Mat3A {
        Mat3A::from_quat(self.rotation)
    }

    /// The placement whose map ([`Placement::transform`] for a mesh with box centre `centre`)
    /// is the 4×4 matrix `m` (column vectors, p′ = M·p): a uniform scale times a rotation, then
    /// a translation. Refused (naming `transform`) when `m` is not finite, its last row is not
    /// (0, 0, 0, 1), or its 3×3 part is not a positive scale times a rotation within 10⁻⁴
    /// (a shear, a non-uniform scale, a reflection).
    pub fn from_matrix(m: glam::Mat4, centre: Vec3) -> Result<Placement, ArgumentError> {
        let bad = |problem: &str| Err(ArgumentError { field: "transform", problem: problem.to_string() });
        if !m.is_finite() {
            return bad("must be finite");
        }
        if m.row(3) != glam::Vec4::W {
            return bad("must have (0, 0, 0, 1) as its last row");
        }
        let l = glam::Mat3::from_mat4(m);
        let det = l.determinant();
        if det <= 0.0 {
            return bad("must not reflect or collapse (its 3x3 part has a determinant <= 0)");
        }
        let scale = det.cbrt();
        let r = l * (1.0 / scale);
        if !(r.transpose() * r).abs_diff_eq(glam::Mat3::IDENTITY, 1e-4) {
            return bad("must be a uniform scale times a rotation (no shear, no non-uniform scale)");
        }
        let rotation = Quat::from_mat3(&r).normalize();
        // M·p + m_t = c + R·s·(p − c) + t  ⇒  t = m_t − c + s·R·c.
        let translation = m.w_axis.truncate() - centre + l * centre;
        Ok(Placement { scale, rotation, translation })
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

/// The unit quaternion of R = Rz·Ry·Rx for angles in degrees about X, Y, Z.
pub fn rotation_from_degrees(deg: Vec3) -> Quat {
    let r = deg * (std::f32::consts::PI / 180.0);
    (Quat::from_rotation_z(r.z) * Quat::from_rotation_y(r.y) * Quat::from_rotation_x(r.x)).normalize()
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
    fn a_matrix_gives_the_placement_back() {
        let c = Vec3::new(0.3, -1.0, 2.0);
        let p = Placement::from_degrees(1.7, Vec3::new(20.0, -35.0, 110.0), Vec3::new(4.0, 5.0, -6.0));
        let m = glam::Mat4::from(p.transform(c).forward);
        let back = Placement::from_matrix(m, c).unwrap();
        assert!((back.scale - p.scale).abs() < 1e-5 && back.rotation.angle_between(p.rotation) < 1e-4);
        assert!((back.translation - p.translation).length() < 1e-4, "{}", back.translation);
        let sheared = m * glam::Mat4::from_cols_array(&[
            1.0, 0.0, 0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ]);
        assert!(Placement::from_matrix(sheared, c).unwrap_err().problem.contains("shear"));
        let mirror = glam::Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        assert!(Placement::from_matrix(mirror, c).unwrap_err().problem.contains("reflect"));
        let mut projective = glam::Mat4::IDENTITY;
        projective.x_axis.w = 0.5;
        assert!(Placement::from_matrix(projective, c).unwrap_err().problem.contains("last row"));
    }

    #[test]
    fn order_of_operations_by_hand() {
        let p = Placement::from_degrees(2.0, Vec3::new(0.0, 0.0, 90.0), Vec3::new(1.0, 0.0, 0.0));
        let t = p.transform(Vec3::new(1.0, 1.0, 1.0));
        // (2,1,1): minus centre (1,0,0), scaled (2,0,0), rotated 90° about Z (0,2,0), plus centre and t.
        let q = t.apply(Vec3::new(2.0, 1.0, 1.0));
        assert!((q - Vec3::new(2.0, 3.0, 1.0)).length() < 1e-5, "{q}");
        assert!((t.unapply(q) - Vec3::new(2.0, 1.0, 1.0)).length() < 1e-5);
        // X first, then Y: (0,1,0) → X 90° → (0,0,1) → Y 90° → (1,0,0).
        let r = Placement::from_degrees(1.0, Vec3::new(90.0, 90.0, 0.0), Vec3::ZERO).rotation();
        assert!((r * Vec3A::Y - Vec3A::X).length() < 1e-6);
    }

    #[test]
    fn degrees_are_the_product_of_the_axis_rotations_and_come_back() {
        for deg in [Vec3::new(17.0, 41.0, 63.0), Vec3::new(-120.0, 80.0, 5.0), Vec3::new(0.0, -30.0, 170.0)] {
            let r = deg * (std::f32::consts::PI / 180.0);
            let by_hand = Mat3A::from_rotation_z(r.z) * Mat3A::from_rotation_y(r.y) * Mat3A::from_rotation_x(r.x);
            let p = Placement::from_degrees(1.0, deg, Vec3::ZERO);
            for v in [Vec3A::X, Vec3A::Y, Vec3A::Z] {
                assert!((p.rotation() * v - by_hand * v).length() < 1e-6, "{deg}");
            }
            assert!((p.rotation_degrees() - deg).abs().max_element() < 1e-3, "{deg} -> {}", p.rotation_degrees());
        }
    }
}
