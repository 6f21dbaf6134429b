//! OFF reader (Geomview's Object File Format, ASCII): `OFF`, counts `V F E`, V lines of
//! `x y z [extras]`, F lines of `n i_1 … i_n [colour]`. Polygons are fan-triangulated.

use super::error::{IoResult, MeshIoError};
use super::text::{Item, Tokens, bounded_capacity, parse_f32, parse_usize};
use crate::mesh::{Mesh, triangulate_fan};
use glam::Vec3;

/// Parses OFF text. Vertex lines may carry extra values (colours) after x y z; they are ignored.
pub fn parse_off(bytes: &[u8]) -> IoResult<Mesh> {
    let mut t = Tokens::new(bytes);
    let head = t.next_tok("the OFF header")?;
    // "OFF", or variants like "COFF"/"NOFF" whose extra columns we skip; the counts may follow on
    // the same line as the keyword ("OFF 8 6 0").
    let head_str = String::from_utf8_lossy(head);
    if !head_str.ends_with("OFF") || head_str.len() > 6 {
        return Err(MeshIoError::line(
            t.line,
            format!("expected the keyword OFF, found '{}'", super::text::clip(&head_str)),
        ));
    }
    let nv = parse_usize(t.next_tok("the vertex count")?, t.line, "vertex count")?;
    let nf = parse_usize(t.next_tok("the face count")?, t.line, "face count")?;
    let _ne = parse_usize(t.next_tok("the edge count")?, t.line, "edge count")?;
    let cap = |n| bounded_capacity(n, bytes.len(), 6);
    let mut positions = Vec::with_capacity(cap(nv));
    for i in 0..nv {
        let what = Item("vertex", i);
        let x = parse_f32(t.next_tok(what)?, t.line, what)?;
        let line = t.line;
        let y = parse_f32(t.next_tok(what)?, t.line, what)?;
        let z = parse_f32(t.next_tok(what)?, t.line, what)?;
        if t.line != line {
            return Err(MeshIoError::line(line, format!("{what}: fewer than 3 coordinates")));
        }
        positions.push(Vec3::new(x, y, z));
        t.rest_of_line();
    }
    let mut triangles = Vec::with_capacity(cap(nf));
    let mut poly = Vec::new();
    for f in 0..nf {
        let what = Item("face", f);
        let n = parse_usize(t.next_tok(what)?, t.line, what)?;
        let line = t.line;
        if n < 3 {
            return Err(MeshIoError::line(line, format!("{what} has {n} corners; a face needs at least 3")));
        }
        poly.clear();
        for _ in 0..n {
            let tok = t.next_tok(what)?;
            if t.line != line {
                return Err(MeshIoError::line(line, format!("{what}: fewer than the {n} indices it announces")));
            }
            let i = parse_usize(tok, line, what)?;
            if i >= nv {
                return Err(MeshIoError::line(line, format!("{what}: index {i} out of range (only {nv} vertices)")));
            }
            poly.push(i as u32);
        }
        t.rest_of_line();
        triangulate_fan(&poly, &mut triangles);
    }
    Mesh::new(positions, triangles).map_err(|e| MeshIoError::whole(e.to_string()))
}
