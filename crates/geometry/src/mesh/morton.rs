//! Vertex orders for cache locality: a Morton (Z-order) curve over the positions' box, so that
//! one-ring neighbours sit close in memory and a CSR sweep's gathers hit the cache.

use crate::mesh::Bounds;
use crate::mesh::adjacency::Adjacency;
use glam::Vec3;

/// `order[new] = old`: vertices sorted by the 30-bit Morton code of their position (ties by index).
pub fn morton_order(positions: &[Vec3]) -> Vec<u32> {
    let b = Bounds::of_points(positions);
    let scale = 1023.0 / b.size().max_element().max(f32::MIN_POSITIVE);
    let spread = |v: u32| -> u32 {
        // Spread 10 bits so two zero bits separate each.
        let mut x = v & 0x3ff;
        x = (x | (x << 16)) & 0x030000ff;
        x = (x | (x << 8)) & 0x0300f00f;
        x = (x | (x << 4)) & 0x030c30c3;
        (x | (x << 2)) & 0x09249249
    };
    let code = |p: &Vec3| {
        let q = ((*p - b.min) * scale).clamp(Vec3::ZERO, Vec3::splat(1023.0));
        (spread(q.x as u32) << 2) | (spread(q.y as u32) << 1) | spread(q.z as u32)
    };
    let mut keyed: Vec<(u32, u32)> = positions.iter().enumerate().map(|(i, p)| (code(p), i as u32)).collect();
    keyed.sort_unstable();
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

impl Adjacency {
    /// The same one-rings with vertices renumbered: new vertex `a` is old `order[a]`; rows stay
    /// sorted ascending in the new numbering.
    pub fn permuted(&self, order: &[u32]) -> Adjacency {
        let rank = inverse(order);
        let mut offsets = Vec::with_capacity(self.offsets.len());
        let mut neighbors = Vec::with_capacity(self.neighbors.len());
        offsets.push(0);
        for &old in order {
            let start = neighbors.len();
            neighbors.extend(self.neighbors(old as usize).iter().map(|&j| rank[j as usize]));
            neighbors[start..].sort_unstable();
            offsets.push(neighbors.len() as u32);
        }
        Adjacency { offsets, neighbors }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutation_round_trip_and_rings() {
        let p = vec![Vec3::new(1.0, 1.0, 1.0), Vec3::ZERO, Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 0.0, 0.0)];
        let order = morton_order(&p);
        assert_eq!(order[0], 1, "the corner at the box's minimum comes first");
        let rank = inverse(&order);
        for (new, &old) in order.iter().enumerate() {
            assert_eq!(rank[old as usize] as usize, new);
        }
        let adj = Adjacency::from_triangles(4, &[[0, 1, 2], [0, 2, 3]]);
        let q = adj.permuted(&order);
        for (new, &old) in order.iter().enumerate() {
            let old = old as usize;
            let mut mapped: Vec<u32> = adj.neighbors(old).iter().map(|&j| rank[j as usize]).collect();
            mapped.sort_unstable();
            assert_eq!(q.neighbors(new), &mapped[..]);
        }
    }
}
