//! How fast the winding number can change near an open mesh: w's gradient is the Biot–Savart
//! field of the mesh's boundary curve (interior edges, traversed both ways, cancel), so
//! |∇w(p)| ≤ Σₑ |eₑ| / (4π dₑ(p)²) over the boundary edges e at distance dₑ. On a closed mesh
//! there are no such edges and w is constant off the surface. The occupancy grids and the walk
//! that carries w from point to point ([`super::walk`]) use the bound to decide without
//! evaluating w; [`BoundaryTree`] sums it hierarchically.

use crate::mesh::Mesh;
use crate::mesh::buckets::Buckets;
use glam::Vec3A;
use rayon::prelude::*;

/// The edges whose traversals by the triangles do not cancel (boundary, non-manifold or
/// inconsistently oriented ones), matched by position, as (from, to, net number of traversals
/// from → to): the mesh's boundary as a chain of directed edges, which is a cycle (each
/// vertex has as many traversals in as out). Vertices at bit-identical positions count as one
/// (an unwelded seam is no boundary), so the chain is that of the surface the triangles make.
/// Sorted by position, so the same mesh gives the same list; O(V log V + F log F), all threads.
pub fn boundary_edges(mesh: &Mesh) -> Vec<(Vec3A, Vec3A, f32)> {
    let key = |i: u32| {
        let [x, y, z] = mesh.positions[i as usize].to_array().map(f32::to_bits);
        (x as u128) << 64 | (y as u128) << 32 | z as u128
    };
    // Weld: every vertex to the first of those at its position.
    let mut order: Vec<(u128, u32)> = (0..mesh.positions.len() as u32).into_par_iter().map(|i| (key(i), i)).collect();
    order.par_sort_unstable();
    let mut weld = vec![0u32; order.len()];
    let mut rep = 0;
    for (k, &(bits, i)) in order.iter().enumerate() {
        if k == 0 || bits != order[k - 1].0 {
            rep = i;
        }
        weld[i as usize] = rep;
    }
    // Directed edges grouped by their lower vertex (the upper one above a direction bit),
    // traversals summed per edge.
    let half = Buckets::build(mesh.positions.len(), |emit| {
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| weld[i as usize]);
            for (u, v) in [(a, b), (b, c), (c, a)] {
                if u != v {
                    emit(u.min(v), (u.max(v) as u64) << 1 | (u < v) as u64);
                }
            }
        }
    });
    let mut edges: Vec<(Vec3A, Vec3A, f32)> = (0..half.keys())
        .into_par_iter()
        .with_min_len(4096)
        .flat_map_iter(|lo| {
            half.group(lo).chunk_by(|x, y| x >> 1 == y >> 1).filter_map(move |run| {
                let n: i32 = run.iter().map(|&h| if h & 1 == 1 { 1 } else { -1 }).sum();
                let hi = (run[0] >> 1) as usize;
                let (p, q) = (Vec3A::from(mesh.positions[lo]), Vec3A::from(mesh.positions[hi]));
                (n != 0).then(|| if n > 0 { (p, q, n as f32) } else { (q, p, -n as f32) })
            })
        })
        .collect();
    // By position, so that welding's choice of representative does not change the order.
    edges.par_sort_unstable_by(|x, y| {
        let k = |e: &(Vec3A, Vec3A, f32)| (e.0.to_array().map(f32::to_bits), e.1.to_array().map(f32::to_bits));
        k(x).cmp(&k(y))
    });
    edges
}

/// `Some(w > ½)` when every value within `spread` of `w` is on the same side of ½.
#[inline]
pub fn clears_half(w: f32, spread: f32) -> Option<bool> {
    if w - spread > 0.5 {
        Some(true)
    } else if w + spread < 0.5 {
        Some(false)
    } else {
        None
    }
}

/// The bound on |∇w| anywhere within `radius` of `centre` from the boundary edges (+∞ when
/// one of them comes that close), edge by edge: O(edges).
pub fn winding_slope(edges: &[(Vec3A, Vec3A, f32)], centre: Vec3A, radius: f32) -> f32 {
    let mut slope = 0.0;
    for &(a, b, weight) in edges {
        slope += edge_slope(a, b, weight, centre, radius);
        if slope == f32::INFINITY {
            break;
        }
    }
    slope
}

/// One edge's share of [`winding_slope`]: weight·|e| / (4π d²), with d the distance from the
/// ball to the edge, and no more than the field of the whole line through it, weight·2/(4π d).
#[inline]
fn edge_slope(a: Vec3A, b: Vec3A, weight: f32, centre: Vec3A, radius: f32) -> f32 {
    let d = segment_distance(centre, a, b) - radius;
    if d <= 0.0 {
        return f32::INFINITY;
    }
    // A margin for the rounding of d and of the sum.
    let d = d * (1.0 - 1e-5);
    weight * ((b - a).length() / d).min(2.0) / (4.0 * std::f32::consts::PI * d)
}

/// Distance from `p` to the segment [a, b].
fn segment_distance(p: Vec3A, a: Vec3A, b: Vec3A) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

/// Edges a leaf of the boundary tree holds.
const LEAF: usize = 8;

/// The boundary edges in a tree of boxes, for [`winding_slope`]'s bound in about O(log E): a
/// subtree far from the ball (its box's diagonal below half the distance) contributes its total
/// weighted length over 4π times the squared distance to its box, a bound on each of its edges'
/// terms.
#[derive(Debug, Clone, Default)]
pub struct BoundaryTree {
    /// The edges, sorted along a Morton curve of their midpoints (from, to, weight).
    edges: Vec<(Vec3A, Vec3A, f32)>,
    /// Nodes of a complete binary tree over the leaves, the root first (node n has children
    /// 2n + 1 and 2n + 2); `leaves` of them at the bottom, in edge order.
    nodes: Vec<BoundaryNode>,
    /// The number of leaf slots (a power of two).
    leaves: usize,
}

#[derive(Debug, Clone, Copy)]
struct BoundaryNode {
    min: Vec3A,
    max: Vec3A,
    /// Σ weight·|e| of the edges below.
    length: f32,
}

impl BoundaryNode {
    const EMPTY: BoundaryNode = BoundaryNode { min: Vec3A::INFINITY, max: Vec3A::NEG_INFINITY, length: 0.0 };
}

impl BoundaryTree {
    /// The tree over the boundary edges of `mesh` ([`boundary_edges`]).
    pub fn new(mesh: &Mesh) -> BoundaryTree {
        Self::from_edges(boundary_edges(mesh))
    }

    /// The tree over `edges` (from, to, weight).
    pub fn from_edges(mut edges: Vec<(Vec3A, Vec3A, f32)>) -> BoundaryTree {
        if edges.is_empty() {
            return BoundaryTree::default();
        }
        let mids: Vec<glam::Vec3> = edges.iter().map(|e| ((e.0 + e.1) * 0.5).into()).collect();
        let order = crate::mesh::morton::morton_order(&mids);
        edges = order.iter().map(|&i| edges[i as usize]).collect();
        let leaves = edges.len().div_ceil(LEAF).next_power_of_two();
        let mut nodes = vec![BoundaryNode::EMPTY; 2 * leaves - 1];
        for (l, chunk) in edges.chunks(LEAF).enumerate() {
            let n = &mut nodes[leaves - 1 + l];
            for &(a, b, w) in chunk {
                n.min = n.min.min(a.min(b));
                n.max = n.max.max(a.max(b));
                n.length += w * (b - a).length();
            }
        }
        for n in (0..leaves - 1).rev() {
            let (l, r) = (nodes[2 * n + 1], nodes[2 * n + 2]);
            nodes[n] = BoundaryNode { min: l.min.min(r.min), max: l.max.max(r.max), length: l.length + r.length };
        }
        BoundaryTree { edges, nodes, leaves }
    }

    /// Whether the mesh has no boundary edge (w is then constant off the surface).
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Number of boundary edges.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// A bound on |∇w| anywhere within `radius` of `centre` (+∞ when an edge comes that close),
    /// no smaller than the edge-by-edge [`winding_slope`]'s. Stops early once the bound reaches
    /// `limit`, returning a value of at least `limit` that bounds nothing (pass +∞ for the whole
    /// sum), and gives up (+∞) after visiting `budget` nodes.
    pub fn slope(&self, centre: Vec3A, radius: f32, limit: f32, budget: usize) -> f32 {
        if self.edges.is_empty() {
            return 0.0;
        }
        let mut sum = 0.0f32;
        let mut stack = crate::bvh::NodeStack::new();
        stack.push(0);
        let mut visits = 0;
        while let Some(n) = stack.pop() {
            visits += 1;
            if visits > budget {
                return f32::INFINITY;
            }
            let n = n as usize;
            let node = &self.nodes[n];
            if node.length == 0.0 {
                continue;
            }
            let gap = Vec3A::ZERO.max(node.min - centre).max(centre - node.max).length() - radius;
            if gap > 0.0 && (node.max - node.min).length() <= 0.5 * gap {
                let g = gap * (1.0 - 1e-5);
                sum += node.length / (4.0 * std::f32::consts::PI * g * g);
            } else if n >= self.leaves - 1 {
                let l = n - (self.leaves - 1);
                for &(a, b, w) in &self.edges[l * LEAF..((l + 1) * LEAF).min(self.edges.len())] {
                    sum += edge_slope(a, b, w, centre, radius);
                }
            } else {
                stack.push(2 * n as u32 + 2);
                stack.push(2 * n as u32 + 1);
            }
            if sum >= limit {
                return sum;
            }
        }
        sum * (1.0 + 1e-5)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tree_bounds_the_edge_by_edge_sum() {
        let mut rng = crate::mesh::sample::SplitMix64(5);
        let mut r = || rng.next_f64() as f32 * 2.0 - 1.0;
        let edges: Vec<_> = (0..500)
            .map(|_| {
                let a = Vec3A::new(r(), r(), r());
                (a, a + Vec3A::new(r(), r(), r()) * 0.05, 1.0 + (r() > 0.8) as u32 as f32)
            })
            .collect();
        let tree = BoundaryTree::from_edges(edges.clone());
        for _ in 0..500 {
            let c = Vec3A::new(r(), r(), r()) * 2.0;
            let radius = r().abs() * 0.1;
            let exact = winding_slope(&edges, c, radius);
            let tree_bound = tree.slope(c, radius, f32::INFINITY, usize::MAX);
            if exact.is_infinite() {
                assert!(tree_bound.is_infinite());
            } else {
                assert!(tree_bound >= exact * (1.0 - 1e-5), "{tree_bound} < {exact}");
                // Far subtrees are within (1 + ½)² of their edges' terms.
                assert!(tree_bound <= exact * 2.5 + 1e-6, "{tree_bound} vs {exact}");
            }
            assert!(tree.slope(c, radius, 0.01, usize::MAX) >= tree_bound.min(0.01));
            assert_eq!(tree.slope(c, radius, f32::INFINITY, 0), f32::INFINITY);
        }
        assert_eq!(BoundaryTree::from_edges(Vec::new()).slope(Vec3A::ZERO, 1.0, f32::INFINITY, usize::MAX), 0.0);
    }
}
