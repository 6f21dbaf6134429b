//! The physics mode: B as a rigid body pushed by the penalty force and torque from A's SDF, or
//! by the exact contacts of the two meshes with the time of impact keeping it from passing
//! through A ([`contact_step`]), with optional gravity and damping, integrated by semi-implicit
//! Euler.

use super::scene::{Method, Scene};
use geometry::Placement;
use geometry::collide::pair::{MeshPair, PairReport, Side};
use glam::{Quat, Vec3};
use std::time::Instant;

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

    /// B's placement for this state: `start` plus the body's position, the body's orientation,
    /// `scale` (the one placement the queries and the renderer use).
    pub fn placement(&self, start: Vec3, scale: f32) -> Placement {
        Placement { scale, rotation: self.rotation, translation: start + self.position }
    }
}

/// How a contact step moves B: its length and what it keeps from A.
#[derive(Debug, Clone, Copy)]
pub struct StepRule {
    /// The step's length (s).
    pub h: f32,
    /// The gap kept from A while apart (world units).
    pub skin: f32,
    /// The fraction of the velocity into A given back at an impact.
    pub restitution: f32,
}

/// One step of `rule.h` seconds of `body` (B placed at `start + body.position`, turned by the
/// body, scaled as `placement` says) against A by the pair's exact distance, writing B's new
/// placement into `placement` and the pair's report at the start of the step into `report`.
///
/// Apart, B keeps a skin of `rule.skin` world units from A: the step's sweep v·h and turn ω·h are
/// cut at the time the surfaces come within half the skin (conservative advancement on the
/// exact distance, so no speed, spin or frame rate carries B through A), and there the
/// velocity's part into A (along the witnesses' direction) is taken away, a fraction
/// `rule.restitution` of it given back, and a spin driving the witness point into A turned back.
/// Crossing (after a turn, or when the mode starts in contact), each contact pushes B out along
/// its normal by a spring of period 0.2 s for the whole body, k·depth, with its torque.
pub fn contact_step(
    body: &mut RigidBody,
    pair: &mut MeshPair,
    placement: &mut Placement,
    start: Vec3,
    rule: StepRule,
    report: &mut PairReport,
) {
    let StepRule { h, skin, restitution } = rule;
    pair.query_into(placement, report);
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
        body.angular *= keep;
        let at = Placement { translation: start + body.position, rotation: body.rotation, ..*placement };
        let (mut moved, mut turn) = (v * h, body.angular * h);
        // The step's turn is swept with its translation: a spinning B stops at the skin too.
        if let Some((t, hit)) = pair.time_to_gap_turning(&at, moved, turn, 0.5 * skin as f64) {
            moved *= t;
            turn *= t;
            let n = away(&hit);
            let into = v.dot(n);
            if into < 0.0 {
                v -= (1.0 + restitution) * into * n;
            }
            // Where the spin alone drives B's witness point into A, it is turned back (scaled
            // by the restitution): the body has no inertia tensor to share the impulse with.
            // B's centre at the cut: the turn moves no point of the pivot.
            let arm = hit.b - (pair.transform(&at).apply(pair.b_centre()) + moved);
            if body.angular.cross(arm).dot(n) < 0.0 {
                body.angular *= -restitution;
            }
        }
        body.position += moved;
        body.velocity = v;
        if turn.length_squared() > 0.0 {
            body.rotation = (Quat::from_scaled_axis(turn) * body.rotation).normalize();
        }
    }
    *placement = body.placement(start, placement.scale);
}

/// The physics mode of the scene.
impl Scene {
    /// The physics steps of a frame of `dt` seconds when the mode is on: four substeps (the
    /// frame capped at 1/20 s), each with a fresh query of what pushes B, B's placement set
    /// from the body after each.
    pub(super) fn physics_steps(&mut self, dt: f32) {
        if self.physics.is_none() {
            return;
        }
        const SUBSTEPS: usize = 4;
        let h = dt.clamp(0.0, 1.0 / 20.0) / SUBSTEPS as f32;
        let diag = self.a_original.bounds().diagonal();
        let g = if self.gravity { Vec3::new(0.0, -0.5 * diag, 0.0) } else { Vec3::ZERO };
        for _ in 0..SUBSTEPS {
            if let Some(body) = &mut self.physics {
                body.gravity = g;
            }
            match self.push {
                Push::Penalty => {
                    self.query();
                    let (total, torque) = (self.sdf_contact.total, self.sdf_contact.torque);
                    let Some(body) = &mut self.physics else { break };
                    body.step(total, torque, h);
                    self.placement = body.placement(self.physics_start, self.placement.scale);
                }
                Push::Contacts => {
                    let (Some(body), Some(built)) = (&mut self.physics, &mut self.built) else { break };
                    let t = Instant::now();
                    let rule = StepRule { h, skin: 1e-3 * diag, restitution: 0.2 };
                    let report = self.pair.get_or_insert_with(PairReport::default);
                    contact_step(body, &mut built.pair, &mut self.placement, self.physics_start, rule, report);
                    self.timings.distance = t.elapsed().as_secs_f64() * 1e3;
                }
            }
        }
    }

    /// Starts or stops the physics mode (B at rest where it is). Starting sets k so that the
    /// penalty stops B within a fraction of a second: the body's mass times (2π / 0.2 s)² spread
    /// over a twentieth of B's vertices.
    pub fn set_physics(&mut self, on: bool) {
        if !on {
            self.physics = None;
            return;
        }
        let s = self.placement.scale;
        let mut body =
            RigidBody::new(self.b.signed_volume() * (s as f64).powi(3), 0.5 * s * self.b.bounds().diagonal());
        body.rotation = self.placement.rotation;
        let omega = std::f32::consts::TAU / 0.2;
        self.k = body.mass * omega * omega / (0.05 * self.b.vertex_count() as f32).max(1.0);
        self.physics_start = self.placement.translation;
        self.physics = Some(body);
        if self.push == Push::Penalty && self.method == Method::Mesh {
            self.method = Method::Sdf;
        }
    }

    /// In the physics mode, sends B toward A's centre at a speed that crosses A's box in about a
    /// second.
    pub fn throw_at_a(&mut self) {
        let target = self.a_original.bounds().centre();
        let from = self.b.bounds().centre() + self.placement.translation;
        let speed = self.a_original.bounds().diagonal();
        if let Some(body) = &mut self.physics {
            body.velocity = (target - from).normalize_or_zero() * speed;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn the_bodys_placement_turns_b_as_the_body() {
        let mut b = RigidBody::new(1.0, 1.0);
        b.rotation = Quat::from_rotation_z(0.3) * Quat::from_rotation_y(-0.5) * Quat::from_rotation_x(1.1);
        b.position = Vec3::new(0.5, 0.0, -1.0);
        let p = b.placement(Vec3::X, 2.0);
        let centre = Vec3::new(1.0, 2.0, 3.0);
        let xf = p.transform(centre);
        for v in [Vec3::X, Vec3::Y, Vec3::Z] {
            let want = centre + Vec3::X + b.position + b.rotation * (2.0 * v);
            assert!((xf.apply(centre + v) - want).length() < 1e-5, "{v}");
        }
    }
}
