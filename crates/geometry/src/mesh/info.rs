//! What `levelsets info` reports of a mesh, as one record the CLI's `--json` and the Python
//! module's `Mesh.info()` both serialise: counts, closedness, boundary and non-manifold edges,
//! components, degenerate and duplicate faces, self-intersecting face pairs, volume, area,
//! Euler characteristic, genus and box.

use super::Mesh;
use super::topology::Topology;
use serde::Serialize;

/// The box as `{"min": [x, y, z], "max": [x, y, z]}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoxRecord {
    /// The least corner.
    pub min: [f32; 3],
    /// The greatest corner.
    pub max: [f32; 3],
}

/// A mesh's report (SPEC, Info).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshInfo {
    /// Vertices.
    pub vertices: usize,
    /// Triangles.
    pub faces: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// No boundary and no non-manifold edges.
    pub closed: bool,
    /// Edges of one face.
    pub boundary_edges: usize,
    /// Edges of three or more faces.
    pub nonmanifold_edges: usize,
    /// Used vertices whose faces form more than one fan.
    pub nonmanifold_vertices: usize,
    /// Manifold edges whose two faces traverse them the same way.
    pub inconsistent_edges: usize,
    /// Vertices of no face.
    pub isolated_vertices: usize,
    /// Connected components of faces (sharing a vertex joins them).
    pub components: usize,
    /// Faces with a repeated index or zero area.
    pub degenerate_faces: usize,
    /// Faces over the same three vertices as an earlier one.
    pub duplicate_faces: usize,
    /// Pairs of faces that cross (not sharing a vertex).
    pub self_intersections: usize,
    /// No inconsistent edge.
    pub consistently_oriented: bool,
    /// Signed volume (positive for outward faces), cubic mesh units.
    pub volume: f64,
    /// Surface area, square mesh units.
    pub area: f64,
    /// V − E + F over used vertices.
    pub euler: i64,
    /// The components' genera summed, when closed and consistently oriented; else `None`.
    pub genus: Option<i64>,
    /// The vertices' box.
    pub bbox: BoxRecord,
}

impl MeshInfo {
    /// The report of `mesh`.
    pub fn of(mesh: &Mesh) -> MeshInfo {
        let topo = Topology::of(mesh);
        let bvh = crate::bvh::MeshBvh::new(mesh);
        let self_intersections = crate::query::self_intersection::count_self_intersections(&bvh, usize::MAX);
        let b = mesh.bounds();
        MeshInfo {
            vertices: mesh.vertex_count(),
            faces: mesh.triangle_count(),
            edges: topo.edges,
            closed: topo.closed,
            boundary_edges: topo.boundary_edges,
            nonmanifold_edges: topo.nonmanifold_edges,
            nonmanifold_vertices: topo.nonmanifold_vertices,
            inconsistent_edges: topo.inconsistent_edges,
            isolated_vertices: topo.isolated_vertices,
            components: topo.components,
            degenerate_faces: topo.degenerate_faces,
            duplicate_faces: topo.duplicate_faces,
            self_intersections,
            consistently_oriented: topo.inconsistent_edges == 0,
            volume: mesh.signed_volume(),
            area: mesh.area(),
            euler: topo.euler,
            genus: topo.genus,
            bbox: BoxRecord { min: b.min.to_array(), max: b.max.to_array() },
        }
    }
}
