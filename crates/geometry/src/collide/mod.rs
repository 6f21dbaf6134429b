//! Contact between a central mesh A and a moving mesh B, two ways: the meshes themselves
//! ([`mesh`]) and A's sampled SDF ([`sdf`]); both start from the same broad phase.

pub mod force;
pub mod mesh;
pub mod pair;
pub mod placement;
pub mod record;
pub mod sdf;
pub mod sparse;

use crate::collide::placement::SimilarityTransform;
use crate::mesh::Bounds;
use glam::{Vec3, Vec3A};

/// The broad phase's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BroadPhase {
    /// Whether A's box and B's moved box overlap.
    pub overlap: bool,
    /// B's box after the placement, from its moved vertices.
    pub b_world: Bounds,
}

/// Moves B's vertices into `world` (reused buffer) and tests the boxes, in one pass.
pub fn broad_phase(b_local: &[Vec3], xf: &SimilarityTransform, a_bounds: &Bounds, world: &mut Vec<Vec3>) -> BroadPhase {
    // Resize (a no-op once warm), then write by index.
    world.resize(b_local.len(), Vec3::ZERO);
    broad_phase_with(b_local, xf, a_bounds, |i, q| world[i as usize] = q.into())
}

/// The broad phase calling `each(i, q)` with every moved vertex instead of storing them, so a
/// per-vertex test runs in the same pass over B (its answers count only when the boxes overlap).
#[inline(always)]
pub fn broad_phase_with<P: Copy + Into<Vec3A>>(
    b_local: &[P],
    xf: &SimilarityTransform,
    a_bounds: &Bounds,
    mut each: impl FnMut(u32, Vec3A),
) -> BroadPhase {
    let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
    let m = xf.forward;
    for (i, p) in b_local.iter().enumerate() {
        let q = m.transform_point3a((*p).into());
        lo = lo.min(q);
        hi = hi.max(q);
        each(i as u32, q);
    }
    let b_world = Bounds { min: lo.into(), max: hi.into() };
    BroadPhase { overlap: b_world.overlaps(a_bounds), b_world }
}
