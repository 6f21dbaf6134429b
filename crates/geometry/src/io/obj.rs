//! Wavefront OBJ: `v x y z [w]` and `f a b c …` records (indices 1-based, negative counts back,
//! `a/t/n` forms allowed); every other record is ignored. Written as `v` and `f` lines.
//!
//! Why not tobj: it re-indexes each object's vertices in first-use order, drops unused vertices
//! and reports no line numbers, while SPEC keeps the input's vertices in the input's order and
//! names the line of every parse error.

use super::error::{IoResult, MeshIoError};
use super::text::{Item, bounded_capacity, clip, lines, parse_f32, tokens};
use crate::mesh::{Mesh, triangulate_fan};
use glam::Vec3;
use std::fmt::Write as _;

/// Parses OBJ text into one mesh (all objects and groups together), polygons fan-triangulated.
pub fn parse_obj(bytes: &[u8]) -> IoResult<Mesh> {
    let mut positions = Vec::with_capacity(bounded_capacity(bytes.len() / 32, bytes.len(), 32));
    let mut triangles = Vec::new();
    let mut poly = Vec::new();
    for (ln, line) in lines(bytes) {
        let mut tok = tokens(line);
        match tok.next() {
            Some(b"v") => {
                let mut c = [0.0f32; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let t = tok.next().ok_or_else(|| {
                        MeshIoError::line(ln, format!("vertex {}: {k} coordinates, 3 needed", positions.len()))
                    })?;
                    *slot = parse_f32(t, ln, Item("vertex", positions.len()))?;
                }
                positions.push(Vec3::from_array(c));
            }
            Some(b"f") => {
                poly.clear();
                for t in tok {
                    // `a`, `a/t`, `a//n`, `a/t/n`: the position index is the first field.
                    let first = t.split(|&b| b == b'/').next().unwrap_or(t);
                    let s = std::str::from_utf8(first).unwrap_or("");
                    let i: i64 = s.parse().map_err(|_| {
                        MeshIoError::line(
                            ln,
                            format!("face: '{}' is not a vertex index", clip(&String::from_utf8_lossy(t))),
                        )
                    })?;
                    let n = positions.len() as i64;
                    // 1-based; negative indices count back from the last vertex read so far.
                    let idx = if i > 0 { i - 1 } else { n + i };
                    if i == 0 || idx < 0 || idx >= n {
                        return Err(MeshIoError::line(
                            ln,
                            format!("face: index {i} out of range ({n} vertices defined so far)"),
                        ));
                    }
                    poly.push(idx as u32);
                }
                if poly.len() < 3 {
                    return Err(MeshIoError::line(
                        ln,
                        format!("face has {} corners; a face needs at least 3", poly.len()),
                    ));
                }
                triangulate_fan(&poly, &mut triangles);
            }
            Some(t) if t.iter().any(|b| !b.is_ascii_graphic()) => {
                return Err(MeshIoError::line(ln, "not OBJ text (binary data)"));
            }
            _ => {}
        }
    }
    Mesh::new(positions, triangles).map_err(|e| MeshIoError::whole(e.to_string()))
}

/// OBJ text of a mesh: `v` lines with shortest round-trip floats, then 1-based `f` lines.
pub fn obj_string(mesh: &Mesh) -> String {
    let mut s = String::with_capacity(mesh.positions.len() * 36 + mesh.triangles.len() * 24);
    s.push_str("# written by levelsets\n");
    for p in &mesh.positions {
        // `{}` on f32 prints the shortest text that parses back to the same bits.
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in &mesh.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}
