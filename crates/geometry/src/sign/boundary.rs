//! How fast the winding number can change near an open mesh: w's gradient is the Biot–Savart
//! field of the mesh's boundary curve (interior edges, traversed both ways, cancel), so
//! |∇w(p)| ≤ Σₑ |eₑ| / (4π dₑ(p)²) over the boundary edges e at distance dₑ. On a closed mesh
//! there are no such edges and w is constant off the surface. The occupancy grids and the walk
//! that carries w from point to point ([`super::walk`]) use the bound to decide without
//! evaluating w; [`BoundaryTree`] sums it hierarchically.

use crate::mesh::Mesh;
use glam::{DVec3, Vec3A};
use rayon::prelude::*;

/// The edges whose traversals by the triangles do not cancel (boundary, non-manifold or
/// inconsistently oriented ones), matched by position, as (from, to, net number of traversals
/// from → to): the mesh's boundary as a chain of directed edges, which is a cycle (each
/// vertex has as many traversals in as out). Vertices at bit-identical positions count as one
/// (an unwelded seam is no boundary), so the chain is that of the surface the triangles make.
/// Sorted by position, so the same mesh gives the same list; O(F log F), all threads.
pub fn boundary_edges(mesh: &Mesh) -> Vec<(Vec3A, Vec3A, f32)> {
    chain(mesh, crate::mesh::topology::uncancelled_edges(mesh))
}

/// [`boundary_edges`] from the edges whose traversals do not cancel by vertex index, (lower,
/// upper, net traversals lower → upper). Welding vertices at one position maps edges onto
/// edges, and an edge's net traversals are the sum of those mapped onto it, so only these
/// (few, on most meshes) need matching by position: edges that cancel add nothing.
pub(crate) fn chain(mesh: &Mesh, nets: Vec<(u32, u32, i32)>) -> Vec<(Vec3A, Vec3A, f32)> {
    let bits = |i: u32| mesh.positions[i as usize].to_array().map(f32::to_bits);
    // Each edge by its endpoints' positions, the smaller first (its net turned with it); edges
    // whose endpoints share a position vanish in the weld.
    let mut keyed: Vec<([u32; 3], [u32; 3], i32)> = nets
        .into_par_iter()
        .filter_map(|(a, b, net)| {
            let (p, q) = (bits(a), bits(b));
            match p.cmp(&q) {
                std::cmp::Ordering::Less => Some((p, q, net)),
                std::cmp::Ordering::Greater => Some((q, p, -net)),
                std::cmp::Ordering::Equal => None,
            }
        })
        .collect();
    keyed.par_sort_unstable_by_key(|e| (e.0, e.1));
    let point = |b: [u32; 3]| Vec3A::from_array(b.map(f32::from_bits));
    let mut edges: Vec<(Vec3A, Vec3A, f32)> = keyed
        .chunk_by(|x, y| (x.0, x.1) == (y.0, y.1))
        .filter_map(|run| {
            let net: i32 = run.iter().map(|e| e.2).sum();
            let (p, q) = (point(run[0].0), point(run[0].1));
            (net != 0).then(|| if net > 0 { (p, q, net as f32) } else { (q, p, -net as f32) })
        })
        .collect();
    // By position (from, then to): the order does not depend on the vertices' numbering.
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

    /// Bounds on |∇w| and on |∂²w/∂u²| along any unit direction u anywhere within `radius` of
    /// `centre`, from the boundary alone (+∞ when an edge comes that close). Off the surfaces
    /// ∇w is the Biot–Savart field of the boundary, (1/4π) ∮ dl × y / |y|³ with y from the
    /// point to the curve; its derivative along u is (1/4π) ∮ dl × M u with
    /// M = (I − 3 ŷŷᵀ) / |y|³, whose norm is 2 / |y|³. An edge at distance d adds
    /// weight·|e| / (4π d²) to the first and weight·2|e| / (4π d³) to the second, each no more
    /// than the whole line's (2 / (4π d) and 4 / (4π d²)); a subtree far from the ball adds its
    /// total length at the distance to its box.
    pub fn bends(&self, centre: DVec3, radius: f64) -> (f64, f64) {
        let (mut slope, mut bend) = (0.0f64, 0.0f64);
        let four_pi = 4.0 * std::f64::consts::PI;
        let Some(root) = self.nodes.first() else { return (0.0, 0.0) };
        // The distances' rounding, absolute: a few units in the last place of the largest
        // coordinate involved.
        let mag = root.min.abs().max(root.max.abs()).max_element() as f64;
        let slack = 1e-13 * (centre.abs().max_element() + radius + mag);
        let mut stack = crate::bvh::NodeStack::new();
        stack.push(0);
        while let Some(n) = stack.pop() {
            let n = n as usize;
            let node = &self.nodes[n];
            if node.length == 0.0 {
                continue;
            }
            let (lo, hi) = (node.min.as_dvec3(), node.max.as_dvec3());
            let gap = DVec3::ZERO.max(lo - centre).max(centre - hi).length() - radius - slack;
            // Nearer subtrees are opened only for a tighter bound: any distance to the box is one.
            if gap > 0.0 && (hi - lo).length() <= 2.0 * gap {
                let g = gap;
                let l = node.length as f64 * (1.0 + 1e-5);
                slope += l / (four_pi * g * g);
                bend += 2.0 * l / (four_pi * g * g * g);
            } else if n >= self.leaves - 1 {
                let l = n - (self.leaves - 1);
                for &(a, b, w) in &self.edges[l * LEAF..((l + 1) * LEAF).min(self.edges.len())] {
                    let (a, b) = (a.as_dvec3(), b.as_dvec3());
                    let ab = b - a;
                    let t = ((centre - a).dot(ab) / ab.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
                    let d = (a + ab * t - centre).length() - radius - slack;
                    if d <= 0.0 {
                        return (f64::INFINITY, f64::INFINITY);
                    }
                    let (len, w) = (ab.length(), w as f64);
                    slope += w * (len / d).min(2.0) / (four_pi * d);
                    bend += w * (2.0 * len / d).min(4.0) / (four_pi * d * d);
                }
            } else {
                stack.push(2 * n as u32 + 2);
                stack.push(2 * n as u32 + 1);
            }
        }
        (slope * (1.0 + 1e-9), bend * (1.0 + 1e-9))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::topology::EdgeCounts;
    use glam::Vec3;
    use std::collections::HashMap;

    /// The chain welded first: every vertex replaced by the first at its position, then each
    /// welded edge's traversals summed.
    fn welded_first(mesh: &Mesh) -> Vec<(Vec3A, Vec3A, f32)> {
        let mut first: HashMap<[u32; 3], u32> = HashMap::new();
        let rep: Vec<u32> = (0..mesh.positions.len() as u32)
            .map(|i| *first.entry(mesh.positions[i as usize].to_array().map(f32::to_bits)).or_insert(i))
            .collect();
        let mut net: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| rep[i as usize]);
            for (u, v) in [(a, b), (b, c), (c, a)] {
                if u != v {
                    *net.entry((u.min(v), u.max(v))).or_default() += if u < v { 1 } else { -1 };
                }
            }
        }
        let at = |i: u32| Vec3A::from(mesh.positions[i as usize]);
        let mut edges: Vec<_> = net
            .into_iter()
            .filter(|&(_, n)| n != 0)
            .map(|((u, v), n)| if n > 0 { (at(u), at(v), n as f32) } else { (at(v), at(u), -n as f32) })
            .collect();
        let key = |e: &(Vec3A, Vec3A, f32)| (e.0.to_array().map(f32::to_bits), e.1.to_array().map(f32::to_bits));
        edges.sort_by_key(key);
        edges
    }

    #[test]
    fn the_chain_from_the_edge_counts_is_the_chain_welded_first() {
        // A grid of quads cut into triangles, then made awkward: the top rows duplicated at
        // the same positions (an unwelded seam), some triangles flipped, one repeated, one
        // with two corners at one position, and a few loose triangles.
        let mut rng = crate::mesh::sample::SplitMix64(11);
        let n = 12u32;
        let mut positions: Vec<Vec3> = Vec::new();
        for i in 0..n {
            for j in 0..n {
                positions.push(Vec3::new(i as f32, j as f32, ((i * j) % 5) as f32 * 0.1));
            }
        }
        let seam = positions.len() as u32;
        positions.extend_from_within(((n - 3) * n) as usize..);
        let id =
            |i: u32, j: u32| if i >= n - 3 && j.is_multiple_of(2) { seam + (i - (n - 3)) * n + j } else { i * n + j };
        let mut triangles = Vec::new();
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                let flip = rng.next_f64() < 0.1;
                triangles.push(if flip { [a, c, b] } else { [a, b, c] });
                triangles.push([a, c, d]);
            }
        }
        triangles.push(triangles[7]);
        triangles.push([(n - 3) * n + 4, seam + 4, id(3, 3)]);
        let loose = positions.len() as u32;
        for k in 0..9 {
            positions.push(Vec3::new(rng.next_f64() as f32, rng.next_f64() as f32, 3.0 + rng.next_f64() as f32));
            if k % 3 == 2 {
                triangles.push([loose + k - 2, loose + k - 1, loose + k]);
            }
        }
        let mesh = Mesh::new(positions, triangles).unwrap();
        let want = welded_first(&mesh);
        assert!(want.len() > 40, "the mesh has a long chain: {}", want.len());
        assert_eq!(boundary_edges(&mesh), want);
        assert_eq!(EdgeCounts::with_boundary(&mesh).1, want);
        for path in ["../../assets/teapot_open.obj", "../../assets/bunny_scan_res4_open.ply"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
            let mesh = crate::io::read_mesh(&path).unwrap();
            assert_eq!(EdgeCounts::with_boundary(&mesh).1, welded_first(&mesh), "{}", path.display());
        }
    }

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

    #[test]
    fn bends_bound_the_winding_numbers_derivatives_and_are_tight_by_an_edge() {
        // An open square in z = 0 and its exact w in f64 (two triangles' solid angles); the
        // first and second differences of w over balls off the square stay within the bounds,
        // and beside the middle of an edge (where it looks like a whole line) the bounds are
        // near the line's own field: 1× the gradient, 2× the largest bend.
        let corners = [
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
        ];
        let mesh = Mesh::new(corners.iter().map(|c| c.as_vec3()).collect(), vec![[0, 1, 2], [0, 2, 3]]).unwrap();
        let tree = BoundaryTree::new(&mesh);
        let w = |p: DVec3| {
            let tri = |a: DVec3, b: DVec3, c: DVec3| {
                let (a, b, c) = (a - p, b - p, c - p);
                let (la, lb, lc) = (a.length(), b.length(), c.length());
                let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
                2.0 * a.dot(b.cross(c)).atan2(den)
            };
            (tri(corners[0], corners[1], corners[2]) + tri(corners[0], corners[2], corners[3]))
                / (4.0 * std::f64::consts::PI)
        };
        let grad = |p: DVec3, h: f64| {
            DVec3::new(
                w(p + DVec3::X * h) - w(p - DVec3::X * h),
                w(p + DVec3::Y * h) - w(p - DVec3::Y * h),
                w(p + DVec3::Z * h) - w(p - DVec3::Z * h),
            ) / (2.0 * h)
        };
        let bend = |p: DVec3, u: DVec3, h: f64| (w(p + u * h) - 2.0 * w(p) + w(p - u * h)) / (h * h);
        let mut rng = crate::mesh::sample::SplitMix64(11);
        let mut r = || rng.next_f64() * 2.0 - 1.0;
        let mut checked = 0;
        for _ in 0..400 {
            let centre = DVec3::new(r(), r(), r()) * 1.6;
            let radius = r().abs() * 0.2;
            if centre.z.abs() <= radius * 1.01 + 1e-3
                && centre.x.abs().max(centre.y.abs()) <= 1.0 + radius * 1.01 + 1e-3
            {
                continue; // the ball reaches the square, where w jumps
            }
            let (s, b) = tree.bends(centre, radius);
            assert!(s.is_finite() == b.is_finite());
            if !s.is_finite() {
                continue;
            }
            for _ in 0..8 {
                let off = DVec3::new(r(), r(), r());
                let p = centre + off.normalize_or_zero() * radius * r().abs();
                let u = DVec3::new(r(), r(), r()).normalize();
                let h = 1e-4 * (1.0 + radius);
                let g = grad(p, h).length();
                assert!(g <= s * (1.0 + 1e-4) + 1e-9, "gradient {g} over its bound {s} at {p}");
                let k = bend(p, u, h).abs();
                assert!(k <= b * (1.0 + 1e-3) + 1e-5, "bend {k} over its bound {b} at {p}");
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked} points checked");
        for d in [0.003, 0.01, 0.03] {
            // Beside the middle of the edge y = −1, out of the square's plane.
            let p = DVec3::new(0.0, -1.0 - d * 0.6, d * 0.8);
            let (s, b) = tree.bends(p, 0.0);
            // Around a line w is the angle over 2π, whose Hessian is largest (1 / (2π d²))
            // halfway between the radial and the tangential directions.
            let radial = (p - DVec3::new(0.0, -1.0, 0.0)).normalize();
            let u = (radial + DVec3::X.cross(radial)).normalize();
            let (g, k) = (grad(p, 1e-3 * d).length(), bend(p, u, 1e-3 * d).abs());
            assert!(s >= g && s <= 1.3 * g, "slope bound {s} against the gradient {g} at {d}");
            assert!(b >= k && b <= 2.6 * k, "bend bound {b} against the largest bend {k} at {d}");
        }
        assert_eq!(tree.bends(DVec3::new(0.0, -1.0, 0.0), 0.1).0, f64::INFINITY, "a ball holding an edge");
        assert_eq!(BoundaryTree::default().bends(DVec3::ZERO, 1.0), (0.0, 0.0));
    }
}
