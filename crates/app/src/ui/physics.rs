//! The physics mode: B as a rigid body pushed by the penalty force and torque from A's SDF,
//! with optional gravity and damping, integrated by semi-implicit Euler.

use glam::{EulerRot, Quat, Vec3};

/// B's state as a rigid body about its box centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody {
    /// Translation of B's centre from where it started (as `Placement::translation`).
    pub position: Vec3,
    /// Orientation about the centre.
    pub rotation: Quat,
    /// Linear velocity, units per second.
    pub velocity: Vec3,
    /// Angular velocity, radians per second (world axes).
    pub angular: Vec3,
    /// Mass (B's volume times a unit density, at least a small positive floor).
    pub mass: f32,
    /// Moment of inertia, taken as a solid ball's, 2/5·m·r², about any axis.
    pub inertia: f32,
    /// Velocities fall by this fraction per second (0: none).
    pub damping: f32,
    /// Acceleration of gravity.
    pub gravity: Vec3,
}

impl RigidBody {
    /// A body at rest of `volume` and bounding radius `radius`.
    pub fn new(volume: f64, radius: f32) -> RigidBody {
        let mass = (volume.abs() as f32).max(1e-9);
        RigidBody {
            position: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            velocity: Vec3::ZERO,
            angular: Vec3::ZERO,
            mass,
            inertia: 0.4 * mass * radius.max(1e-6) * radius.max(1e-6),
            damping: 0.5,
            gravity: Vec3::ZERO,
        }
    }

    /// One step of `dt` seconds under `force` and `torque` (about the centre).
    pub fn step(&mut self, force: Vec3, torque: Vec3, dt: f32) {
        if !(dt > 0.0 && force.is_finite() && torque.is_finite()) {
            return;
        }
        let keep = (-self.damping * dt).exp();
        self.velocity = (self.velocity + (force / self.mass + self.gravity) * dt) * keep;
        self.angular = (self.angular + torque / self.inertia * dt) * keep;
        self.position += self.velocity * dt;
        let turn = self.angular * dt;
        if turn.length_squared() > 0.0 {
            self.rotation = (Quat::from_scaled_axis(turn) * self.rotation).normalize();
        }
    }

    /// Kinetic energy plus the potential of gravity (zero at the start height).
    pub fn energy(&self) -> f32 {
        0.5 * self.mass * self.velocity.length_squared() + 0.5 * self.inertia * self.angular.length_squared()
            - self.mass * self.gravity.dot(self.position)
    }

    /// The rotation as `Placement`'s angles: degrees about X, then Y, then Z (R = Rz·Ry·Rx).
    pub fn rotation_deg(&self) -> Vec3 {
        let (z, y, x) = self.rotation.to_euler(EulerRot::ZYX);
        Vec3::new(x, y, z) * (180.0 / std::f32::consts::PI)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::Placement;

    #[test]
    fn damping_takes_the_energy_away() {
        let mut b = RigidBody::new(1.0, 1.0);
        b.velocity = Vec3::new(3.0, -1.0, 2.0);
        b.angular = Vec3::new(0.0, 2.0, 1.0);
        let mut e = b.energy();
        for _ in 0..600 {
            b.step(Vec3::ZERO, Vec3::ZERO, 1.0 / 60.0);
            let now = b.energy();
            assert!(now <= e, "{now} > {e}");
            e = now;
        }
        assert!(e < 0.01 * RigidBody { velocity: Vec3::new(3.0, -1.0, 2.0), ..RigidBody::new(1.0, 1.0) }.energy());
    }

    #[test]
    fn a_box_dropped_on_a_plane_comes_to_rest_on_it() {
        // A is the half space y < 0 (φ = y, VFF = +y inside); B a unit cube's corners.
        let corners: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) - Vec3::splat(0.5))
            .collect();
        let mut b = RigidBody::new(1.0, 0.87);
        b.gravity = Vec3::new(0.0, -9.8, 0.0);
        b.damping = 2.0;
        b.position = Vec3::new(0.0, 2.0, 0.0);
        let k = 2000.0;
        let dt = 1.0 / 240.0;
        for _ in 0..240 * 8 {
            let (mut f, mut t) = (Vec3::ZERO, Vec3::ZERO);
            for c in &corners {
                let arm = b.rotation * *c;
                let p = b.position + arm;
                let phi = p.y;
                if phi < 0.0 {
                    let force = -k * phi * Vec3::Y;
                    f += force;
                    t += arm.cross(force);
                }
            }
            b.step(f, t, dt);
        }
        assert!(b.velocity.length() < 1e-2 && b.angular.length() < 1e-2, "at rest: {} {}", b.velocity, b.angular);
        let lowest = corners.iter().map(|c| (b.position + b.rotation * *c).y).fold(f32::INFINITY, f32::min);
        // Resting on the plane: the weight held by the penalty of a small depth.
        let depth = b.mass * 9.8 / (4.0 * k);
        assert!(lowest > -2.0 * depth && lowest < 0.0, "lowest corner at {lowest}");
    }

    #[test]
    fn rotation_angles_match_placement() {
        let mut b = RigidBody::new(1.0, 1.0);
        b.rotation = Quat::from_euler(EulerRot::ZYX, 0.3, -0.5, 1.1);
        let p = Placement { rotation_deg: b.rotation_deg(), ..Placement::default() };
        let m = glam::Mat3::from_quat(b.rotation);
        let r = p.rotation();
        for (a, c) in [(m.x_axis, r.x_axis), (m.y_axis, r.y_axis), (m.z_axis, r.z_axis)] {
            assert!((a - Vec3::from(c)).length() < 1e-5);
        }
    }
}
