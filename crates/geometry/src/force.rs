//! Penalty forces (SPEC): on a vertex p of B inside A, F(p) = −k·φ_A(p)·VFF_A(p), pushing it toward
//! A's nearest surface point; the total is their sum, applied at a point, with its torque.

use glam::{DVec3, Vec3};

/// −k·φ·v for φ < 0 (inside), zero otherwise. Units: k times mesh units.
#[inline(always)]
pub fn penalty(phi: f32, vff: Vec3, k: f32) -> Vec3 {
    if phi < 0.0 { -k * phi * vff } else { Vec3::ZERO }
}

/// The sum of the forces and their torque Σ (p_i − about) × F_i, accumulated in f64.
pub fn total_and_torque(points: impl Iterator<Item = Vec3>, forces: &[Vec3], about: Vec3) -> (Vec3, Vec3) {
    let (mut f, mut t) = (DVec3::ZERO, DVec3::ZERO);
    for (p, fi) in points.zip(forces) {
        let fi = fi.as_dvec3();
        f += fi;
        t += (p - about).as_dvec3().cross(fi);
    }
    (f.as_vec3(), t.as_vec3())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn penalty_and_torque_by_hand() {
        assert_eq!(penalty(-0.5, Vec3::X, 2.0), Vec3::X);
        assert_eq!(penalty(0.5, Vec3::X, 2.0), Vec3::ZERO);
        // Equal and opposite forces at ±Y about the origin: no net force, torque 2·(Y × X) = −2Z.
        let (f, t) = total_and_torque([Vec3::Y, -Vec3::Y].into_iter(), &[Vec3::X, -Vec3::X], Vec3::ZERO);
        assert_eq!(f, Vec3::ZERO);
        assert!((t - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-6);
    }
}
