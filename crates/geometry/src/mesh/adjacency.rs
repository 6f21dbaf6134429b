//! One-ring adjacency as compressed sparse rows: the neighbours of vertex `i` are
//! `neighbors[offsets[i]..offsets[i + 1]]`, ascending, without duplicates.

use super::morton::inverse;
use crate::mesh::Mesh;

/// The one-ring N(i) of every vertex, in CSR form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Adjacency {
    /// `offsets[i]..offsets[i+1]` indexes `neighbors` for vertex i; `offsets.len() == V + 1`.
    pub offsets: Vec<u32>,
    /// Neighbour indices, sorted ascending within each vertex.
    pub neighbors: Vec<u32>,
}

impl Adjacency {
    /// Builds the one-ring from the triangles in O(V + F): degrees are counted with duplicates, rows
    /// filled, then each short row is sorted and deduplicated and the rows compacted in place.
    pub fn from_mesh(mesh: &Mesh) -> Adjacency {
        Self::from_triangles(mesh.positions.len(), &mesh.triangles)
    }

    /// As [`Adjacency::from_mesh`], for `n` vertices and any triangles over them.
    pub fn from_triangles(n: usize, triangles: &[[u32; 3]]) -> Adjacency {
        let mut counts = vec![0u32; n + 1];
        for t in triangles {
            for &v in t {
                counts[v as usize + 1] += 2;
            }
        }
        for i in 0..n {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut raw = vec![0u32; counts[n] as usize];
        for t in triangles {
            for k in 0..3 {
                let v = t[k] as usize;
                for w in [t[(k + 1) % 3], t[(k + 2) % 3]] {
                    raw[fill[v] as usize] = w;
                    fill[v] += 1;
                }
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut write = 0usize;
        for v in 0..n {
            let (start, end) = (counts[v] as usize, counts[v + 1] as usize);
            raw[start..end].sort_unstable();
            let mut last = u32::MAX;
            for k in start..end {
                let w = raw[k];
                // A degenerate triangle can name v itself: a vertex is not its own neighbour.
                // `write <= k`, so compacting in place never overwrites an unread entry.
                if w != last && w as usize != v {
                    raw[write] = w;
                    last = w;
                    write += 1;
                }
            }
            offsets.push(write as u32);
        }
        raw.truncate(write);
        raw.shrink_to_fit();
        Adjacency { offsets, neighbors: raw }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of vertex `i`.
    #[inline]
    pub fn neighbors(&self, i: usize) -> &[u32] {
        &self.neighbors[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Degree d_i = |N(i)|.
    #[inline]
    pub fn degree(&self, i: usize) -> usize {
        (self.offsets[i + 1] - self.offsets[i]) as usize
    }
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
    use glam::Vec3;

    #[test]
    fn tetrahedron_rings_by_hand() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let m = Mesh::new(p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]).unwrap();
        let a = Adjacency::from_mesh(&m);
        assert_eq!(a.offsets, vec![0, 3, 6, 9, 12]);
        assert_eq!(a.neighbors(0), &[1, 2, 3]);
        assert_eq!(a.neighbors(3), &[0, 1, 2]);
    }

    #[test]
    fn isolated_vertex_has_no_ring_and_degenerate_triangle_no_self_loop() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let m = Mesh::new(p, vec![[0, 1, 2], [0, 0, 1]]).unwrap();
        let a = Adjacency::from_mesh(&m);
        assert_eq!(a.neighbors(0), &[1, 2]);
        assert_eq!(a.degree(3), 0);
    }
    #[test]
    fn permuted_rings_follow_the_renumbering() {
        let adj = Adjacency::from_triangles(4, &[[0, 1, 2], [0, 2, 3]]);
        let order = [1u32, 3, 0, 2];
        let rank = inverse(&order);
        let q = adj.permuted(&order);
        for (new, &old) in order.iter().enumerate() {
            let mut mapped: Vec<u32> = adj.neighbors(old as usize).iter().map(|&j| rank[j as usize]).collect();
            mapped.sort_unstable();
            assert_eq!(q.neighbors(new), &mapped[..]);
        }
    }
}
