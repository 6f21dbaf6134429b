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
    let finite = || points.iter().filter(|p| p.is_finite());
    let lo = finite().fold(Vec3::INFINITY, |a, p| a.min(*p));
    let hi = finite().fold(Vec3::NEG_INFINITY, |a, p| a.max(*p));
    let scale = Vec3::splat(1023.0) / (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
    let mut keyed: Vec<(u32, u32)> = points
        .par_iter()
        .enumerate()
        .filter(|(_, p)| p.is_finite())
        .map(|(i, p)| {
            let q = ((*p - lo) * scale).clamp(Vec3::ZERO, Vec3::splat(1023.0)).as_uvec3();
            (spread(q.x) | spread(q.y) << 1 | spread(q.z) << 2, i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The inverse of a permutation: `rank[old] = new` for `order[new] = old`.
pub fn inverse(order: &[u32]) -> Vec<u32> {
    let mut rank = vec![0u32; order.len()];
    for (new, &old) in order.iter().enumerate() {
        rank[old as usize] = new as u32;
    }
    rank
}

/// The 10 low bits of `v` spread to every third bit.
fn spread(v: u32) -> u32 {
    let mut x = v & 0x3ff;
    x = (x | x << 16) & 0x0300_00ff;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    (x | x << 2) & 0x0924_9249
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_puts_bits_three_apart() {
        for v in [0u32, 1, 2, 3, 0x155, 0x2aa, 0x3ff] {
            let s = spread(v);
            for b in 0..10 {
                assert_eq!((s >> (3 * b)) & 1, (v >> b) & 1, "{v:#x} bit {b}");
            }
            assert_eq!(s & !0x0924_9249, 0, "{v:#x}: only every third bit");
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
