//! Contact between a central mesh A and a moving mesh B, two ways: the meshes themselves
//! ([`mesh`]) and A's sampled SDF ([`sdf`]); both start from the same broad phase.

pub mod mesh;
pub mod sdf;
pub mod tri_tri;

use crate::mesh::Bounds;
use crate::placement::RigidTransform;
use glam::Vec3;

/// The broad phase's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BroadPhase {
    /// Whether A's box and B's moved box overlap.
    pub overlap: bool,
    /// B's box after the placement, from its moved vertices.
    pub b_world: Bounds,
}

/// Moves B's vertices into `world` (reused buffer) and tests the boxes.
pub fn broad_phase(b_local: &[Vec3], xf: &RigidTransform, a_bounds: &Bounds, world: &mut Vec<Vec3>) -> BroadPhase {
    world.clear();
    world.extend(b_local.iter().map(|p| xf.apply(*p)));
    let b_world = Bounds::of_points(world.iter());
    BroadPhase { overlap: b_world.overlaps(a_bounds), b_world }
}
