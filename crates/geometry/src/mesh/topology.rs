//! The edge map of a mesh and what it tells: boundary and non-manifold edges, non-manifold
//! vertices, connected components, degenerate faces, closedness, Euler characteristic and genus.

use super::components::Components;
use super::union_find::UnionFind;
use crate::mesh::Mesh;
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

impl Topology {
    /// Builds the edge map once (sorted directed half-edge keys, O(F log F)) and derives all counts.
    pub fn of(mesh: &Mesh) -> Topology {
        let n = mesh.positions.len();
        let tris = &mesh.triangles;
        // Directed half-edges as (min, max, face, forward?) sorted by the undirected key.
        let mut half: Vec<(u64, u32, bool)> = Vec::with_capacity(tris.len() * 3);
        let mut degenerate_faces = 0;
        for (f, t) in tris.iter().enumerate() {
            let [a, b, c] = *t;
            if a == b || b == c || a == c {
                degenerate_faces += 1;
            } else {
                let [p, q, r] = mesh.corners(f).map(|v| v.as_dvec3());
                if (q - p).cross(r - p).length_squared() == 0.0 {
                    degenerate_faces += 1;
                }
            }
            for (u, v) in [(a, b), (b, c), (c, a)] {
                if u == v {
                    continue;
                }
                let key = ((u.min(v) as u64) << 32) | u.max(v) as u64;
                half.push((key, f as u32, u < v));
            }
        }
        half.par_sort_unstable();
        let duplicate_faces = {
            let mut keys: Vec<[u32; 3]> = tris
                .iter()
                .map(|t| {
                    let mut k = *t;
                    k.sort_unstable();
                    k
                })
                .collect();
            keys.par_sort_unstable();
            keys.windows(2).filter(|w| w[0] == w[1]).count()
        };

        let mut used = vec![false; n];
        for t in tris {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let used_vertices = used.iter().filter(|&&u| u).count();

        // Corners (face, slot) of the same vertex are joined when their faces share an edge at that
        // vertex; a vertex with more than one resulting class is a non-manifold vertex.
        let mut fans = UnionFind::new(tris.len() * 3);
        let corner = |f: u32, v: u32| -> u32 {
            let t = tris[f as usize];
            let slot = t.iter().position(|&x| x == v).unwrap_or(0);
            f * 3 + slot as u32
        };
        let (mut edges, mut boundary_edges, mut nonmanifold_edges, mut inconsistent_edges) = (0, 0, 0, 0);
        let mut i = 0;
        while i < half.len() {
            let key = half[i].0;
            let mut j = i;
            while j < half.len() && half[j].0 == key {
                j += 1;
            }
            let (u, v) = ((key >> 32) as u32, key as u32);
            edges += 1;
            match j - i {
                1 => boundary_edges += 1,
                2 => {
                    if half[i].2 == half[i + 1].2 {
                        inconsistent_edges += 1;
                    }
                }
                _ => nonmanifold_edges += 1,
            }
            for k in i + 1..j {
                let (f0, f1) = (half[i].1, half[k].1);
                fans.union(corner(f0, u), corner(f1, u));
                fans.union(corner(f0, v), corner(f1, v));
            }
            i = j;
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
        let components = Components::of(mesh).count() - (n - used_vertices);
        let closed = boundary_edges == 0 && nonmanifold_edges == 0;
        let euler = used_vertices as i64 - edges as i64 + tris.len() as i64;
        let genus = (closed && inconsistent_edges == 0).then(|| components as i64 - euler / 2);
        Topology {
            used_vertices,
            isolated_vertices: n - used_vertices,
            edges,
            boundary_edges,
            nonmanifold_edges,
            nonmanifold_vertices,
            inconsistent_edges,
            components,
            degenerate_faces,
            duplicate_faces,
            closed,
            euler,
            genus,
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
}
