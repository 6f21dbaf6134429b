//! `levelsets info MESH [--json]`.

use crate::output::{emit_json, load_mesh, ms_since};
use anyhow::Result;
use geometry::mesh::info::MeshInfo;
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
    let info = MeshInfo::of(&mesh);
    let ms = ms_since(t0);
    let mut v = serde_json::to_value(&info)?;
    // The file and the time are the CLI's (SPEC, Info), around the mesh's own record.
    v["mesh"] = json!(a.mesh.display().to_string());
    v["ms"] = json!({"total": ms});
    if a.common.json {
        emit_json(true, &v);
    } else {
        println!("{}", a.mesh.display());
        println!("  vertices {}  faces {}  edges {}", info.vertices, info.faces, info.edges);
        println!(
            "  {}  boundary edges {}  non-manifold edges {}  non-manifold vertices {}",
            if info.closed { "closed" } else { "open" },
            info.boundary_edges,
            info.nonmanifold_edges,
            info.nonmanifold_vertices
        );
        println!(
            "  components {}  degenerate faces {}  duplicate faces {}  isolated vertices {}  inconsistently oriented edges {}",
            info.components,
            info.degenerate_faces,
            info.duplicate_faces,
            info.isolated_vertices,
            info.inconsistent_edges
        );
        println!("  self-intersecting face pairs {}", info.self_intersections);
        let genus = info.genus.map_or("n/a (open)".to_string(), |g| g.to_string());
        println!("  volume {:.6}  area {:.6}  euler {}  genus {genus}", info.volume, info.area, info.euler);
        println!("  bbox min {:?} max {:?}", info.bbox.min, info.bbox.max);
    }
    Ok(())
}
