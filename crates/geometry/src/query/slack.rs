//! The rounding slack of the closest-point searches' pruning, shared by the single search, the
//! packet search and the GPU bake (whose shader reads these constants, see `levelsets-compute`).

use crate::bvh::MeshBvh;
use glam::Vec3A;

/// The rounding slack of the searches' pruning. A box's computed distance can exceed its true
/// one, and a triangle's fall short of its own, by a few units in the last place of the
/// coordinates involved (the query's, the mesh's, and the distance itself; far from a small box
/// this exceeds the boxes' padding). Subtrees are pruned only when farther than the best
/// distance plus this slack, so no triangle whose computed distance would win is ever skipped:
/// the answer is the exact minimum of the computed distances, whatever order a walk takes.
///
/// With s the best distance, r = [`Slack::REL`] and b = r·(|p|∞ + the mesh's extent), a
/// subtree stays open within (s(1 + r) + b)², bounded without a square root (2xy ≤ t·x² + y²/t)
/// by s²(1 + r)²(1 + t) + b²(1 + 1/t) with t = 2⁻¹²: a quarter of a thousandth wider.
#[derive(Debug, Clone, Copy)]
pub struct Slack {
    floor: f32,
}

impl Slack {
    /// 16 units in the last place, relative.
    pub const REL: f32 = 1.0 / (1u32 << 20) as f32;
    /// The weight t of the bound without a square root (see above).
    pub const T: f32 = 1.0 / 4096.0;
    /// The factor on the best squared distance.
    pub const GROW: f32 = (1.0 + Self::REL) * (1.0 + Self::REL) * (1.0 + Self::T);

    /// The slack for queries at `p` on `bvh`.
    #[inline(always)]
    pub fn new(bvh: &MeshBvh, p: Vec3A) -> Slack {
        Slack { floor: Self::floor(bvh, p.abs().max_element()) }
    }

    /// The term that does not depend on the distance, for a query whose largest |coordinate| is
    /// `p_max`.
    #[inline(always)]
    pub fn floor(bvh: &MeshBvh, p_max: f32) -> f32 {
        let b = Self::REL * (p_max + bvh.extent);
        b * b * (1.0 + 1.0 / Self::T)
    }

    /// The squared distance within which subtrees stay open, given the best so far.
    #[inline(always)]
    pub fn bound(self, best_d2: f32) -> f32 {
        best_d2 * Self::GROW + self.floor
    }
}
