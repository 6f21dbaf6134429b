//! `levelsets info MESH [--json]`.

use crate::output::{emit_json, load_mesh, ms_since};
use anyhow::Result;
use geometry::Topology;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The mesh (.obj, .off, .ply, .stl).
    mesh: PathBuf,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run(a: Args) -> Result<()> {
    let mesh = load_mesh(&a.mesh, a.input, a.common.quiet)?;
    let t0 = Instant::now();
    let topo = Topology::of(&mesh);
    let self_intersections =
        geometry::query::self_intersection::count_self_intersections(&geometry::bvh::MeshBvh::new(&mesh), usize::MAX);
    let volume = mesh.signed_volume();
    let area = mesh.area();
    let b = mesh.bounds();
    let ms = ms_since(t0);
    let v = json!({
        "mesh": a.mesh.display().to_string(),
        "vertices": mesh.vertex_count(),
        "faces": mesh.triangle_count(),
        "edges": topo.edges,
        "closed": topo.closed,
        "boundary_edges": topo.boundary_edges,
        "nonmanifold_edges": topo.nonmanifold_edges,
        "nonmanifold_vertices": topo.nonmanifold_vertices,
        "inconsistent_edges": topo.inconsistent_edges,
        "isolated_vertices": topo.isolated_vertices,
        "components": topo.components,
        "degenerate_faces": topo.degenerate_faces,
        "duplicate_faces": topo.duplicate_faces,
        "self_intersections": self_intersections,
        "consistently_oriented": topo.inconsistent_edges == 0,
        "volume": volume,
        "area": area,
        "euler": topo.euler,
        "genus": topo.genus,
        "bbox": {"min": b.min.to_array(), "max": b.max.to_array()},
        "ms": {"total": ms},
    });
    if a.common.json {
        emit_json(true, &v);
    } else {
        println!("{}", a.mesh.display());
        println!("  vertices {}  faces {}  edges {}", mesh.vertex_count(), mesh.triangle_count(), topo.edges);
        println!(
            "  {}  boundary edges {}  non-manifold edges {}  non-manifold vertices {}",
            if topo.closed { "closed" } else { "open" },
            topo.boundary_edges,
            topo.nonmanifold_edges,
            topo.nonmanifold_vertices
        );
        println!(
            "  components {}  degenerate faces {}  duplicate faces {}  isolated vertices {}  inconsistently oriented edges {}",
            topo.components,
            topo.degenerate_faces,
            topo.duplicate_faces,
            topo.isolated_vertices,
            topo.inconsistent_edges
        );
        println!("  self-intersecting face pairs {self_intersections}");
        let genus = topo.genus.map_or("n/a (open)".to_string(), |g| g.to_string());
        println!("  volume {volume:.6}  area {area:.6}  euler {}  genus {genus}", topo.euler);
        println!("  bbox min {:?} max {:?}", b.min.to_array(), b.max.to_array());
    }
    Ok(())
}
