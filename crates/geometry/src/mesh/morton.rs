//! One order along a Morton (Z-order) curve for points and vertices: points near each other in
//! space come near each other in the order, so one-ring neighbours share cache lines in a CSR
//! sweep (Taubin), packets of queries share their tree walks (many signed distances), and blocks
//! of eight vertices share grid cells (the SDF collision pass).

use glam::Vec3;
use rayon::prelude::*;

/// `order[new] = old`: the indices of the finite points of `points` sorted by the 30-bit Morton
/// code of their position in the finite points' box (10 bits an axis, each axis scaled to its
/// own extent; x in the lowest bit of each triple), ties by index. Non-finite points are left
/// out, so the order is a permutation of all the points when every point is finite.
pub fn morton_order(points: &[Vec3]) -> Vec<u32> {
    let key = MortonKey::over(points.iter().copied());
    let mut keyed: Vec<(u32, u32)> =
        points.par_iter().enumerate().filter(|(_, p)| p.is_finite()).map(|(i, p)| (key.of(*p), i as u32)).collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The 30-bit Morton codes of [`morton_order`]: positions in a box of points, 10 bits an axis,
/// each axis scaled to its own extent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MortonKey {
    lo: Vec3,
    scale: Vec3,
}

impl MortonKey {
    /// Codes over the box of the finite points of `points`.
    pub(crate) fn over(points: impl Iterator<Item = Vec3> + Clone) -> MortonKey {
        let finite = || points.clone().filter(|p| p.is_finite());
        let lo = finite().fold(Vec3::INFINITY, |a, p| a.min(p));
        let hi = finite().fold(Vec3::NEG_INFINITY, |a, p| a.max(p));
        MortonKey { lo, scale: Vec3::splat(1023.0) / (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE)) }
    }

    /// The code of `p` (clamped into the box).
    pub(crate) fn of(&self, p: Vec3) -> u32 {
        let q = ((p - self.lo) * self.scale).clamp(Vec3::ZERO, Vec3::splat(1023.0)).as_uvec3();
        // Ten bits an axis: the code fits the low 30 bits.
        morton3(q.x, q.y, q.z) as u32
    }
}

/// The inverse of a permutation: `rank[old] = new` for `order[new] = old`.
pub fn inverse(order: &[u32]) -> Vec<u32> {
    let mut rank = vec![0u32; order.len()];
    for (new, &old) in order.iter().enumerate() {
        rank[old as usize] = new as u32;
    }
    rank
}

/// Bits per axis of [`morton3`]'s codes (three axes in one `u64`).
pub(crate) const BITS: u32 = 21;

/// The 63-bit Morton code of three 21-bit coordinates.
pub(crate) fn morton3(x: u32, y: u32, z: u32) -> u64 {
    spread(x) | spread(y) << 1 | spread(z) << 2
}

/// The low 21 bits of `v` spread to every third bit.
fn spread(v: u32) -> u64 {
    let mut x = v as u64 & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    (x | x << 2) & 0x1249249249249249
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_puts_bits_every_third_place() {
        for v in [0u32, 1, 2, 5, 0x1f_ffff, 0x12345] {
            let s = spread(v);
            for b in 0..BITS {
                assert_eq!(s >> (3 * b) & 1, (v >> b & 1) as u64, "v {v:#x} bit {b}");
            }
            assert_eq!(s & !0x1249249249249249, 0);
        }
    }

    #[test]
    fn order_is_a_permutation_of_the_finite_points_along_the_curve() {
        let p = vec![Vec3::new(1.0, 1.0, 1.0), Vec3::ZERO, Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 0.0, 0.0)];
        let order = morton_order(&p);
        assert_eq!(order, [1, 3, 2, 0], "min corner, +x, +y, then the far corner");
        let rank = inverse(&order);
        for (new, &old) in order.iter().enumerate() {
            assert_eq!(rank[old as usize] as usize, new);
        }
        let with_nan = vec![Vec3::ZERO, Vec3::NAN, Vec3::ONE];
        assert_eq!(morton_order(&with_nan), [0, 2], "non-finite points are left out");
    }
}
