//! The physics mode: B as a rigid body pushed by the penalty force and torque from A's SDF, or
//! by the exact contacts of the two meshes with the time of impact keeping it from passing
//! through A ([`contact_step`]), with optional gravity and damping, integrated by semi-implicit
//! Euler.

use geometry::Placement;
use geometry::collide::pair::{MeshPair, PairReport, Side};
use glam::{EulerRot, Quat, Vec3};

/// What pushes B in the physics mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Push {
    /// The per-vertex penalty −k·φ·VFF of A's grid (the study's).
    Penalty,
    /// The two meshes' exact contacts, with the time of impact in free flight.
    Contacts,
}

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

/// One step of `h` seconds of `body` (B placed at `start + body.position`, turned by the body,
/// scaled as `placement` says) against A by the pair's exact distance, writing B's new
/// placement into `placement`; returns the pair's report at the start of the step.
///
/// Apart, B keeps a skin of `skin` world units from A: the step's sweep v·h is cut at the time
/// the surfaces come within half the skin (conservative advancement on the exact distance, so
/// no speed or frame rate carries B through A), and there the velocity's part into A (along
/// the witnesses' direction) is taken away, a fraction `restitution` of it given back.
/// Crossing (after a turn, or when the mode starts in contact), each contact pushes B out along
/// its normal by a spring of period 0.2 s for the whole body, k·depth, with its torque.
pub fn contact_step(
    body: &mut RigidBody,
    pair: &mut MeshPair,
    placement: &mut Placement,
    start: Vec3,
    h: f32,
    skin: f32,
    restitution: f32,
) -> PairReport {
    let report = pair.query(placement);
    let centre = pair.transform(placement).apply(pair.b_centre());
    if report.intersecting && !report.contacts.is_empty() {
        let omega = std::f32::consts::TAU / 0.2;
        let k = body.mass * omega * omega / report.contacts.len() as f32;
        let (mut force, mut torque) = (Vec3::ZERO, Vec3::ZERO);
        for c in &report.contacts {
            // The normal takes the contact's point out of the other solid: B's points out of
            // A along it, A's points out of B against it (so B moves the other way).
            let push = match c.on {
                Side::B => c.normal,
                Side::A => -c.normal,
            } * (k * c.depth);
            force += push;
            torque += (c.point - centre).cross(push);
        }
        body.step(force, torque, h);
    } else {
        let gap = report.closest.distance as f32;
        let away = |hit: &geometry::query::mesh_mesh::MeshPairHit| (hit.b - hit.a).normalize_or_zero();
        if gap < skin && gap > 0.0 {
            // Back to the skin, along the witnesses.
            body.position += away(&report.closest) * (skin - gap);
        }
        let keep = (-body.damping * h).exp();
        let mut v = (body.velocity + body.gravity * h) * keep;
        let at = Placement { translation: start + body.position, ..*placement };
        let mut moved = v * h;
        if let Some((t, hit)) = pair.time_to_gap(&at, moved, 0.5 * skin as f64) {
            moved *= t;
            let n = away(&hit);
            let into = v.dot(n);
            if into < 0.0 {
                v -= (1.0 + restitution) * into * n;
            }
        }
        body.position += moved;
        body.velocity = v;
        body.angular *= keep;
        let turn = body.angular * h;
        if turn.length_squared() > 0.0 {
            body.rotation = (Quat::from_scaled_axis(turn) * body.rotation).normalize();
        }
    }
    placement.translation = start + body.position;
    placement.rotation_deg = body.rotation_deg();
    report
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
