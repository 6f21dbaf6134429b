//! STL, binary and ASCII. Each facet brings three vertices of its own (STL has no shared
//! vertices); identical positions are merged only when the caller asks (`Mesh::merged_duplicates`).

use super::error::{IoResult, MeshIoError};
use super::text::{Tokens, parse_f32};
use crate::mesh::Mesh;
use glam::Vec3;

/// Parses STL: binary when the size is exactly 84 + 50·count, ASCII when it starts with `solid`.
pub fn parse_stl(bytes: &[u8]) -> IoResult<Mesh> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            return parse_binary(bytes, n as usize);
        }
    }
    let head = bytes.iter().skip_while(|b| b.is_ascii_whitespace()).take(5).copied().collect::<Vec<_>>();
    if head == b"solid" {
        return parse_ascii(bytes);
    }
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        return Err(MeshIoError::byte(
            80,
            format!(
                "binary STL header claims {n} triangles ({} bytes) but the file has {} bytes",
                84 + 50 * n,
                bytes.len()
            ),
        ));
    }
    Err(MeshIoError::whole(format!(
        "not an STL file: {} bytes, neither binary (84-byte header) nor 'solid' text",
        bytes.len()
    )))
}

fn parse_binary(bytes: &[u8], n: usize) -> IoResult<Mesh> {
    let mut positions = Vec::with_capacity(3 * n);
    for t in 0..n {
        let rec = &bytes[84 + 50 * t..84 + 50 * (t + 1)];
        for k in 0..3 {
            let o = 12 + 12 * k;
            let c: [f32; 3] = std::array::from_fn(|a| {
                let s = o + 4 * a;
                f32::from_le_bytes([rec[s], rec[s + 1], rec[s + 2], rec[s + 3]])
            });
            let p = Vec3::from_array(c);
            if !p.is_finite() {
                return Err(MeshIoError::byte(
                    (84 + 50 * t + o) as u64,
                    format!("triangle {t}: a coordinate is not finite"),
                ));
            }
            positions.push(p);
        }
    }
    let triangles = (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Mesh::new(positions, triangles).map_err(|e| MeshIoError::whole(e.to_string()))
}

fn parse_ascii(bytes: &[u8]) -> IoResult<Mesh> {
    let mut t = Tokens::new(bytes);
    let mut positions = Vec::new();
    let mut in_facet = 0usize;
    while !t.at_end() {
        let tok = t.next_tok("a keyword")?;
        match tok {
            b"vertex" => {
                let what = format!("vertex {}", positions.len());
                let line = t.line;
                let mut c = [0.0; 3];
                for v in &mut c {
                    *v = parse_f32(t.next_tok(&what)?, t.line, &what)?;
                    if t.line != line {
                        return Err(MeshIoError::line(line, format!("{what}: fewer than 3 coordinates")));
                    }
                }
                positions.push(Vec3::from_array(c));
                in_facet += 1;
            }
            b"endfacet" => {
                if in_facet != 3 {
                    return Err(MeshIoError::line(
                        t.line,
                        format!("a facet has {in_facet} vertices; STL facets have 3"),
                    ));
                }
                in_facet = 0;
            }
            b"solid" | b"endsolid" => {
                t.rest_of_line();
            }
            b"facet" | b"normal" | b"outer" | b"loop" | b"endloop" => {
                if tok == b"normal" {
                    for _ in 0..3 {
                        t.next_tok("a normal component")?;
                    }
                }
            }
            other => {
                return Err(MeshIoError::line(
                    t.line,
                    format!("unexpected '{}' in ASCII STL", super::text::clip(&String::from_utf8_lossy(other))),
                ));
            }
        }
    }
    if in_facet != 0 {
        return Err(MeshIoError::line(t.line, "the file ends inside a facet"));
    }
    let n = positions.len() as u32 / 3;
    let triangles = (0..n).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Mesh::new(positions, triangles).map_err(|e| MeshIoError::whole(e.to_string()))
}

/// Binary STL bytes of a mesh (facet normals from the corners).
pub fn stl_bytes(mesh: &Mesh) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b[..20].copy_from_slice(b"levelsets binary STL");
    b.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for t in 0..mesh.triangles.len() {
        let [p0, p1, p2] = mesh.corners(t);
        let n = (p1 - p0).cross(p2 - p0).normalize_or_zero();
        for v in [n, p0, p1, p2] {
            for c in v.to_array() {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}
