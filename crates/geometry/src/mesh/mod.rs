//! The triangle mesh: positions and faces, its box, area and signed volume; and what is derived
//! from its connectivity alone (topology, components, one-ring adjacency, a vertex order for
//! locality) or from its surface (random samples).

pub mod adjacency;
pub mod bounds;
pub(crate) mod buckets;
pub mod components;
pub mod info;
pub mod morton;
pub mod orient;
pub mod sample;
pub mod topology;
pub(crate) mod union_find;

pub use bounds::Bounds;

use glam::{DVec3, Vec3};

/// A triangle mesh: f32 positions and counter-clockwise (outward-facing) triangles of indices.
///
/// Invariants kept by [`Mesh::new`]: every index is `< positions.len()`, every coordinate is
/// finite, and some triangle has a positive area. Degenerate and duplicate triangles are allowed
/// besides (the topology report counts them).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions, in the input's order.
    pub positions: Vec<Vec3>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Why a set of positions and triangles is not a mesh.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// No vertices or no triangles.
    #[error("the mesh is empty ({vertices} vertices, {triangles} triangles)")]
    Empty {
        /// Vertices given.
        vertices: usize,
        /// Triangles given.
        triangles: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {index}, but there are only {vertices} vertices")]
    IndexOutOfRange {
        /// The triangle (0-based).
        triangle: usize,
        /// The index it holds.
        index: u32,
        /// How many vertices there are.
        vertices: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a coordinate that is not finite")]
    NotFinite {
        /// The vertex (0-based).
        vertex: usize,
    },
    /// Every triangle has zero area: there is no surface to measure distances to.
    #[error("all {triangles} triangles have zero area: no surface")]
    ZeroArea {
        /// Triangles given.
        triangles: usize,
    },
    /// More vertices than a u32 index can address.
    #[error("{0} vertices: more than 2^32 - 1 cannot be indexed")]
    TooManyVertices(usize),
}

impl Mesh {
    /// Checks the invariants and builds the mesh.
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Mesh, MeshError> {
        if positions.is_empty() || triangles.is_empty() {
            return Err(MeshError::Empty { vertices: positions.len(), triangles: triangles.len() });
        }
        if positions.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices(positions.len()));
        }
        if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::NotFinite { vertex: v });
        }
        let n = positions.len();
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(MeshError::IndexOutOfRange { triangle: t, index: i, vertices: n });
            }
        }
        let mesh = Mesh { positions, triangles };
        // Usually settled by the first triangle.
        let area = |t: usize| {
            let [a, b, c] = mesh.corners(t).map(|p| p.as_dvec3());
            (b - a).cross(c - a).length_squared()
        };
        if !(0..mesh.triangles.len()).any(|t| area(t) > 0.0) {
            return Err(MeshError::ZeroArea { triangles: mesh.triangles.len() });
        }
        Ok(mesh)
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corners of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// The box of the vertices that triangles use and of those they do not.
    pub fn bounds(&self) -> Bounds {
        Bounds::of_points(&self.positions)
    }

    /// Signed volume enclosed (divergence theorem, in f64): positive for a closed mesh whose
    /// triangles face outward. For an open mesh it is the volume of the cone from the origin.
    pub fn signed_volume(&self) -> f64 {
        signed_volume(&self.positions, &self.triangles)
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t).map(|p| p.as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Centroid of the enclosed volume (for a closed, outward-facing mesh), in f64. Falls back to
    /// the box centre when the volume is zero.
    pub fn volume_centroid(&self) -> Vec3 {
        let mut vol = 0.0;
        let mut acc = DVec3::ZERO;
        for t in 0..self.triangles.len() {
            let [a, b, c] = self.corners(t).map(|p| p.as_dvec3());
            let v = a.dot(b.cross(c)) / 6.0;
            vol += v;
            acc += v * (a + b + c) / 4.0;
        }
        if vol.abs() < 1e-300 { self.bounds().centre() } else { (acc / vol).as_vec3() }
    }

    /// A copy with vertices of bit-identical positions merged into the first one, triangles remapped
    /// (used only when a flag asks: the readers never merge). Returns the mesh and how many vertices
    /// were removed.
    pub fn merged_duplicates(&self) -> (Mesh, usize) {
        let mut map = std::collections::HashMap::with_capacity(self.positions.len());
        let mut remap = Vec::with_capacity(self.positions.len());
        let mut positions = Vec::new();
        for p in &self.positions {
            let key = p.to_array().map(|c| if c == 0.0 { 0u32 } else { c.to_bits() });
            let next = positions.len() as u32;
            let id = *map.entry(key).or_insert_with(|| {
                positions.push(*p);
                next
            });
            remap.push(id);
        }
        let triangles = self.triangles.iter().map(|t| t.map(|i| remap[i as usize])).collect();
        let removed = self.positions.len() - positions.len();
        (Mesh { positions, triangles }, removed)
    }

    /// Builds a mesh from polygons by fan triangulation around each polygon's first corner.
    pub fn from_polygons(positions: Vec<Vec3>, polygons: &[Vec<u32>]) -> Result<Mesh, MeshError> {
        let mut triangles = Vec::with_capacity(polygons.len());
        for p in polygons {
            triangulate_fan(p, &mut triangles);
        }
        Mesh::new(positions, triangles)
    }
}

/// Appends the fan triangulation (0, i, i+1) of one polygon; fewer than 3 corners add nothing.
pub fn triangulate_fan(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..polygon.len().saturating_sub(1) {
        out.push([polygon[0], polygon[i], polygon[i + 1]]);
    }
}

/// Signed volume of triangles over positions (see [`Mesh::signed_volume`]); for buffers that are
/// not a `Mesh`, such as the smoothing's working copy.
pub fn signed_volume(positions: &[Vec3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3());
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube [0,1]^3 as 12 outward triangles.
    pub(crate) fn unit_cube() -> Mesh {
        let p = (0..8).map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32)).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let polys: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
        Mesh::from_polygons(p, &polys).unwrap()
    }

    #[test]
    fn cube_volume_area_centroid() {
        let m = unit_cube();
        assert!((m.signed_volume() - 1.0).abs() < 1e-12);
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert!((m.volume_centroid() - Vec3::splat(0.5)).length() < 1e-6);
    }

    #[test]
    fn rejects_bad_meshes() {
        assert!(matches!(Mesh::new(vec![], vec![]), Err(MeshError::Empty { .. })));
        let e = Mesh::new(vec![Vec3::ZERO; 3], vec![[0, 1, 3]]).unwrap_err();
        assert!(e.to_string().contains("vertex 3"), "{e}");
        let e = Mesh::new(vec![Vec3::ZERO, Vec3::NAN, Vec3::ONE], vec![[0, 1, 2]]).unwrap_err();
        assert_eq!(e, MeshError::NotFinite { vertex: 1 });
    }

    #[test]
    fn merge_duplicates() {
        let m = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X], vec![[0, 1, 2], [0, 3, 2]]).unwrap();
        let (mm, removed) = m.merged_duplicates();
        assert_eq!(removed, 1);
        assert_eq!(mm.triangles, vec![[0, 1, 2], [0, 1, 2]]);
    }
}
