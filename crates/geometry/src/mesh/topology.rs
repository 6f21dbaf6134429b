//! The edge map of a mesh and what it tells: boundary and non-manifold edges, non-manifold
//! vertices, connected components, degenerate faces, closedness, Euler characteristic and genus.

use super::buckets::Buckets;
use super::components::Components;
use super::union_find::UnionFind;
use crate::mesh::Mesh;
use glam::Vec3A;
use rayon::prelude::*;

/// Counts that describe a mesh's topology (see [`Topology::of`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Vertices used by at least one triangle.
    pub used_vertices: usize,
    /// Vertices no triangle uses.
    pub isolated_vertices: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges with exactly one incident triangle.
    pub boundary_edges: usize,
    /// Edges with three or more incident triangles.
    pub nonmanifold_edges: usize,
    /// Used vertices whose incident triangles form more than one fan (joined through edges), e.g. two
    /// cones touching at a tip.
    pub nonmanifold_vertices: usize,
    /// Manifold edges whose two triangles traverse them in the same direction (inconsistent
    /// orientation).
    pub inconsistent_edges: usize,
    /// Connected components of triangles (sharing a vertex joins them).
    pub components: usize,
    /// Triangles with a repeated index or zero area.
    pub degenerate_faces: usize,
    /// Triangles over the same three vertices as an earlier one (in any order).
    pub duplicate_faces: usize,
    /// No boundary and no non-manifold edges.
    pub closed: bool,
    /// V − E + F over used vertices.
    pub euler: i64,
    /// Sum of the components' genera, `components − euler / 2`, when the mesh is closed and
    /// consistently oriented; `None` otherwise.
    pub genus: Option<i64>,
}

/// What the edge map alone tells, without the connectivity passes of [`Topology::of`]: enough
/// to choose a sign method and to warn about a mesh, in one parallel sort.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeCounts {
    /// Vertices used by at least one triangle.
    pub used_vertices: usize,
    /// Vertices no triangle uses.
    pub isolated_vertices: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges with exactly one incident triangle.
    pub boundary_edges: usize,
    /// Edges with three or more incident triangles.
    pub nonmanifold_edges: usize,
    /// Manifold edges whose two triangles traverse them in the same direction (inconsistent
    /// orientation).
    pub inconsistent_edges: usize,
    /// Triangles with a repeated index or zero area.
    pub degenerate_faces: usize,
    /// Triangles over the same three vertices as an earlier one (in any order).
    pub duplicate_faces: usize,
    /// No boundary and no non-manifold edges.
    pub closed: bool,
}

/// A directed half-edge, grouped by its lower vertex: the upper vertex in the high 32 bits,
/// then its face, then whether it runs from lower to upper.
fn half_edge(upper: u32, face: u32, forward: bool) -> u64 {
    (upper as u64) << 32 | (face as u64) << 1 | forward as u64
}

/// The upper vertex, face and direction of a [`half_edge`].
fn unpack(h: u64) -> (u32, u32, bool) {
    ((h >> 32) as u32, (h as u32) >> 1, h & 1 == 1)
}

/// The directed half-edges of `mesh` grouped by their lower vertex ([`half_edge`]).
fn half_edges(mesh: &Mesh) -> Buckets {
    Buckets::build(mesh.positions.len(), |emit| {
        for (f, t) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = *t;
            for (u, v) in [(a, b), (b, c), (c, a)] {
                if u != v {
                    emit(u.min(v), half_edge(u.max(v), f as u32, u < v));
                }
            }
        }
    })
}

/// Every edge (by vertex index) whose traversals by the triangles do not cancel, as (lower,
/// upper, net traversals lower → upper), from the grouped half-edges.
fn uncancelled(half: &Buckets) -> Vec<(u32, u32, i32)> {
    (0..half.keys())
        .into_par_iter()
        .with_min_len(4096)
        .flat_map_iter(|lo| {
            half.group(lo).chunk_by(|x, y| x >> 32 == y >> 32).filter_map(move |run| {
                let net: i32 = run.iter().map(|&h| if unpack(h).2 { 1 } else { -1 }).sum();
                (net != 0).then(|| (lo as u32, unpack(run[0]).0, net))
            })
        })
        .collect()
}

/// [`uncancelled`] of `mesh`'s half-edges.
pub(crate) fn uncancelled_edges(mesh: &Mesh) -> Vec<(u32, u32, i32)> {
    uncancelled(&half_edges(mesh))
}

impl EdgeCounts {
    /// Groups the directed half-edges by vertex (O(F), all threads for the small sorts) and
    /// counts.
    pub fn of(mesh: &Mesh) -> EdgeCounts {
        Self::with_half_edges(mesh).0
    }

    /// The counts and, from the same grouped half-edges, the mesh's boundary chain as
    /// [`crate::sign::boundary::boundary_edges`] gives it (the same list): what the winding
    /// method needs besides the tree, without grouping the edges a second time.
    pub fn with_boundary(mesh: &Mesh) -> (EdgeCounts, Vec<(Vec3A, Vec3A, f32)>) {
        let (counts, half) = Self::with_half_edges(mesh);
        (counts, crate::sign::boundary::chain(mesh, uncancelled(&half)))
    }

    /// The counts and the half-edges they came from, grouped by lower vertex.
    fn with_half_edges(mesh: &Mesh) -> (EdgeCounts, Buckets) {
        let n = mesh.positions.len();
        let tris = &mesh.triangles;
        let degenerate_faces = (0..tris.len())
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&f| {
                let [a, b, c] = tris[f];
                if a == b || b == c || a == c {
                    return true;
                }
                let [p, q, r] = mesh.corners(f).map(|v| v.as_dvec3());
                (q - p).cross(r - p).length_squared() == 0.0
            })
            .count();
        let half = half_edges(mesh);
        let faces = Buckets::build(n, |emit| {
            for t in tris {
                let mut k = *t;
                k.sort_unstable();
                emit(k[0], (k[1] as u64) << 32 | k[2] as u64);
            }
        });
        // Per vertex: (used, edges, boundary, non-manifold, inconsistent, duplicate faces).
        type Tally = [usize; 6];
        let tally = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|u| {
                let mut t: Tally = [0; 6];
                let group = half.group(u);
                for run in group.chunk_by(|x, y| x >> 32 == y >> 32) {
                    t[1] += 1;
                    match run.len() {
                        1 => t[2] += 1,
                        2 => t[4] += usize::from(unpack(run[0]).2 == unpack(run[1]).2),
                        _ => t[3] += 1,
                    }
                }
                let f = faces.group(u);
                t[5] = f.windows(2).filter(|w| w[0] == w[1]).count();
                t
            })
            .reduce(|| [0; 6], |a, b| std::array::from_fn(|i| a[i] + b[i]));
        let mut used = vec![false; n];
        for t in tris {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let used_vertices = used.iter().filter(|&&u| u).count();
        let [_, edges, boundary_edges, nonmanifold_edges, inconsistent_edges, duplicate_faces] = tally;
        let counts = EdgeCounts {
            used_vertices,
            isolated_vertices: n - used_vertices,
            edges,
            boundary_edges,
            nonmanifold_edges,
            inconsistent_edges,
            degenerate_faces,
            duplicate_faces,
            closed: boundary_edges == 0 && nonmanifold_edges == 0,
        };
        (counts, half)
    }
}

impl Topology {
    /// Builds the edge map once (sorted directed half-edge keys, O(F log F)) and derives all counts.
    pub fn of(mesh: &Mesh) -> Topology {
        let n = mesh.positions.len();
        let tris = &mesh.triangles;
        let (counts, half) = EdgeCounts::with_half_edges(mesh);
        // Corners (face, slot) of the same vertex are joined when their faces share an edge at that
        // vertex; a vertex with more than one resulting class is a non-manifold vertex.
        let mut fans = UnionFind::new(tris.len() * 3);
        let corner = |f: u32, v: u32| -> u32 {
            let t = tris[f as usize];
            let slot = t.iter().position(|&x| x == v).unwrap_or(0);
            f * 3 + slot as u32
        };
        for u in 0..half.keys() {
            for run in half.group(u).chunk_by(|x, y| x >> 32 == y >> 32) {
                let (v, f0, _) = unpack(run[0]);
                for &h in &run[1..] {
                    let f1 = unpack(h).1;
                    fans.union(corner(f0, u as u32), corner(f1, u as u32));
                    fans.union(corner(f0, v), corner(f1, v));
                }
            }
        }
        // Count fan classes per vertex.
        let mut first_root: Vec<u32> = vec![u32::MAX; n];
        let mut nonmanifold = vec![false; n];
        for (f, t) in tris.iter().enumerate() {
            for (s, &v) in t.iter().enumerate() {
                if t[..s].contains(&v) {
                    continue;
                }
                let r = fans.find(f as u32 * 3 + s as u32);
                match first_root[v as usize] {
                    u32::MAX => first_root[v as usize] = r,
                    r0 if r0 != r => nonmanifold[v as usize] = true,
                    _ => {}
                }
            }
        }
        let nonmanifold_vertices = nonmanifold.iter().filter(|&&b| b).count();
        // Every unused vertex is a component of its own; the others' components are the mesh's.
        let components = Components::of(mesh).count() - counts.isolated_vertices;
        let euler = counts.used_vertices as i64 - counts.edges as i64 + tris.len() as i64;
        let genus = (counts.closed && counts.inconsistent_edges == 0).then(|| components as i64 - euler / 2);
        Topology {
            used_vertices: counts.used_vertices,
            isolated_vertices: counts.isolated_vertices,
            edges: counts.edges,
            boundary_edges: counts.boundary_edges,
            nonmanifold_edges: counts.nonmanifold_edges,
            nonmanifold_vertices,
            inconsistent_edges: counts.inconsistent_edges,
            components,
            degenerate_faces: counts.degenerate_faces,
            duplicate_faces: counts.duplicate_faces,
            closed: counts.closed,
            euler,
            genus,
        }
    }

    /// The counts of the edge map alone.
    pub fn edge_counts(&self) -> EdgeCounts {
        EdgeCounts {
            used_vertices: self.used_vertices,
            isolated_vertices: self.isolated_vertices,
            edges: self.edges,
            boundary_edges: self.boundary_edges,
            nonmanifold_edges: self.nonmanifold_edges,
            inconsistent_edges: self.inconsistent_edges,
            degenerate_faces: self.degenerate_faces,
            duplicate_faces: self.duplicate_faces,
            closed: self.closed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn tetra() -> Mesh {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        Mesh::new(p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]).unwrap()
    }

    #[test]
    fn tetrahedron_is_a_closed_sphere() {
        let t = Topology::of(&tetra());
        assert_eq!((t.edges, t.boundary_edges, t.components, t.euler, t.genus), (6, 0, 1, 2, Some(0)));
        assert!(t.closed);
        assert_eq!(t.nonmanifold_vertices, 0);
    }

    #[test]
    fn open_triangle_and_bowtie() {
        // Two triangles touching at vertex 0 only: a non-manifold vertex, six boundary edges.
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, -Vec3::X, -Vec3::Y];
        let m = Mesh::new(p, vec![[0, 1, 2], [0, 3, 4]]).unwrap();
        let t = Topology::of(&m);
        assert_eq!((t.boundary_edges, t.nonmanifold_vertices, t.components, t.genus), (6, 1, 1, None));
        assert!(!t.closed);
    }

    #[test]
    fn fin_is_nonmanifold_edge_and_degenerate_counted() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Y, Vec3::X * 2.0];
        let m = Mesh::new(p, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 1, 5]]).unwrap();
        let t = Topology::of(&m);
        assert_eq!(t.nonmanifold_edges, 1);
        assert_eq!(t.degenerate_faces, 1); // (0, 1, 5) is collinear
    }

    #[test]
    fn edge_counts_agree_with_the_full_pass() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Y, Vec3::X * 2.0, Vec3::ONE];
        let m = Mesh::new(p, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 1, 5], [2, 1, 0], [0, 0, 3]]).unwrap();
        for mesh in [tetra(), m] {
            assert_eq!(EdgeCounts::of(&mesh), Topology::of(&mesh).edge_counts());
        }
    }
}
