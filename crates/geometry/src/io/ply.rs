//! PLY (Stanford polygon format), ASCII and binary of either byte order. Reads the `vertex`
//! element's x y z (and nx ny nz when present) and the `face` element's index list; any other
//! element or property is skipped. Writes binary little-endian, optionally with per-vertex RGB.

use super::error::{IoResult, MeshIoError};
use super::text::{Item, Tokens, bounded_capacity, clip, parse_usize};
use crate::mesh::{Mesh, triangulate_fan};
use glam::Vec3;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug)]
pub(super) enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: usize,
    pub(super) props: Vec<Property>,
}

impl Element {
    /// The fewest bytes one record can take in a binary file (lists may be empty).
    fn min_record_bytes(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p {
                Property::Scalar(_, s) => s.size(),
                Property::List(_, c, _) => c.size(),
            })
            .sum()
    }
    fn scalar_index(&self, name: &str) -> Option<usize> {
        self.props.iter().position(|p| matches!(p, Property::Scalar(n, _) if n == name))
    }
}

/// What the PLY readers take from a file: positions, optional normals, polygons.
#[derive(Debug, Default)]
pub struct PlyData {
    /// Vertex x y z.
    pub positions: Vec<Vec3>,
    /// Vertex nx ny nz, when the file has all three.
    pub normals: Option<Vec<Vec3>>,
    /// Faces fan-triangulated, indices checked against the vertex count.
    pub triangles: Vec<[u32; 3]>,
}

/// Parses a PLY mesh (it must have faces).
pub fn parse_ply(bytes: &[u8]) -> IoResult<Mesh> {
    let d = parse_ply_data(bytes)?;
    Mesh::new(d.positions, d.triangles).map_err(|e| MeshIoError::whole(e.to_string()))
}

/// Parses a PLY file's vertices, normals and faces (faces may be absent: a point cloud).
pub fn parse_ply_data(bytes: &[u8]) -> IoResult<PlyData> {
    let (encoding, elements, data_start, header_lines) = parse_header(bytes)?;
    let data = &bytes[data_start..];
    let mut out = PlyData::default();
    match encoding {
        Encoding::Ascii => match super::ply_lines::read(data, &elements) {
            Some(d) => out = d,
            None => read_ascii(data, header_lines, &elements, &mut out)?,
        },
        Encoding::Little | Encoding::Big => read_binary(data, data_start as u64, encoding, &elements, &mut out)?,
    }
    Ok(out)
}

fn parse_header(bytes: &[u8]) -> IoResult<(Encoding, Vec<Element>, usize, usize)> {
    let mut pos = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut ln = 0;
    loop {
        ln += 1;
        let Some(rel) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(MeshIoError::line(ln, "the header has no end_header line"));
        };
        let raw = &bytes[pos..pos + rel];
        pos += rel + 1;
        let line = std::str::from_utf8(raw).map_err(|_| MeshIoError::line(ln, "header line is not text"))?;
        let words: Vec<&str> = line.split_whitespace().collect();
        if ln == 1 {
            if words != ["ply"] {
                return Err(MeshIoError::line(1, format!("not a PLY file: expected 'ply', found '{}'", clip(line))));
            }
            continue;
        }
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => {
                        return Err(MeshIoError::line(ln, format!("unknown format '{}'", clip(other))));
                    }
                });
            }
            ["element", name, count] => {
                let count = parse_usize(count.as_bytes(), ln, "element count")?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            ["property", "list", c, i, name] => {
                let el = elements.last_mut().ok_or_else(|| MeshIoError::line(ln, "property before any element"))?;
                let (Some(c), Some(i)) = (Scalar::parse(c), Scalar::parse(i)) else {
                    return Err(MeshIoError::line(ln, "unknown list property type"));
                };
                el.props.push(Property::List(name.to_string(), c, i));
            }
            ["property", t, name] => {
                let el = elements.last_mut().ok_or_else(|| MeshIoError::line(ln, "property before any element"))?;
                let s = Scalar::parse(t)
                    .ok_or_else(|| MeshIoError::line(ln, format!("unknown property type '{}'", clip(t))))?;
                el.props.push(Property::Scalar(name.to_string(), s));
            }
            ["end_header"] => break,
            _ => {
                return Err(MeshIoError::line(ln, format!("unexpected header line '{}'", clip(line))));
            }
        }
    }
    let encoding = encoding.ok_or_else(|| MeshIoError::line(ln, "the header has no format line"))?;
    Ok((encoding, elements, pos, ln))
}

/// Indices of x y z (required) and nx ny nz (optional) in the vertex element.
pub(super) fn vertex_fields(el: &Element) -> Result<([usize; 3], Option<[usize; 3]>), String> {
    let xyz = ["x", "y", "z"].map(|n| el.scalar_index(n));
    let [Some(x), Some(y), Some(z)] = xyz else {
        return Err("the vertex element lacks an x, y or z property".into());
    };
    let n = ["nx", "ny", "nz"].map(|n| el.scalar_index(n));
    let normals = if let [Some(a), Some(b), Some(c)] = n { Some([a, b, c]) } else { None };
    Ok(([x, y, z], normals))
}

/// Index of the face element's index list: `vertex_indices`, `vertex_index`, or the first list.
pub(super) fn face_list(el: &Element) -> Option<usize> {
    let named = el
        .props
        .iter()
        .position(|p| matches!(p, Property::List(n, ..) if n == "vertex_indices" || n == "vertex_index"));
    named.or_else(|| el.props.iter().position(|p| matches!(p, Property::List(..))))
}

/// Collects one vertex record's values into the output, checking finiteness.
pub(super) fn push_vertex(
    vals: &[f64],
    xyz: [usize; 3],
    nrm: Option<[usize; 3]>,
    out: &mut PlyData,
) -> Result<(), String> {
    let p = Vec3::new(vals[xyz[0]] as f32, vals[xyz[1]] as f32, vals[xyz[2]] as f32);
    if !p.is_finite() {
        return Err(format!("vertex {} has a coordinate that is not finite", out.positions.len()));
    }
    out.positions.push(p);
    if let (Some(n), Some(normals)) = (nrm, out.normals.as_mut()) {
        normals.push(Vec3::new(vals[n[0]] as f32, vals[n[1]] as f32, vals[n[2]] as f32));
    }
    Ok(())
}

pub(super) fn push_face(list: &[f64], nv: usize, poly: &mut Vec<u32>, out: &mut PlyData) -> Result<(), String> {
    let f = out.triangles.len();
    if list.len() < 3 {
        return Err(format!("a face has {} corners; a face needs at least 3", list.len()));
    }
    poly.clear();
    for &i in list {
        if !(i >= 0.0 && i < nv as f64 && i.fract() == 0.0) {
            return Err(format!("face index {i} out of range (only {nv} vertices) near triangle {f}"));
        }
        poly.push(i as u32);
    }
    triangulate_fan(poly, &mut out.triangles);
    Ok(())
}

fn read_ascii(data: &[u8], header_lines: usize, elements: &[Element], out: &mut PlyData) -> IoResult<()> {
    let mut t = Tokens::with_offset(data, header_lines);
    let nv = elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    let mut vals = Vec::new();
    let mut list = Vec::new();
    let mut poly = Vec::new();
    for el in elements {
        let is_vertex = el.name == "vertex";
        let is_face = el.name == "face";
        let fields =
            if is_vertex { Some(vertex_fields(el).map_err(|m| MeshIoError::line(header_lines, m))?) } else { None };
        let flist = if is_face { face_list(el) } else { None };
        if is_vertex {
            out.positions.reserve(bounded_capacity(el.count, data.len(), 6));
            if fields.is_some_and(|f| f.1.is_some()) {
                out.normals = Some(Vec::with_capacity(bounded_capacity(el.count, data.len(), 6)));
            }
        }
        if el.props.is_empty() {
            // Records without properties hold nothing: skip them however many the header claims
            // (looping over 2^64 empty records would never end).
            continue;
        }
        for r in 0..el.count {
            vals.clear();
            for (pi, p) in el.props.iter().enumerate() {
                let what = Item(&el.name, r);
                match p {
                    Property::Scalar(..) => vals.push(ascii_number(t.next_tok(what)?, t.line, what)?),
                    Property::List(..) => {
                        let n = parse_usize(t.next_tok(what)?, t.line, what)?;
                        let line = t.line;
                        let keep = flist == Some(pi);
                        if keep {
                            list.clear();
                        }
                        for _ in 0..n {
                            let v = ascii_number(t.next_tok(what)?, t.line, what)?;
                            if t.line != line {
                                return Err(MeshIoError::line(
                                    line,
                                    format!("{what}: fewer than the {n} values it announces"),
                                ));
                            }
                            if keep {
                                list.push(v);
                            }
                        }
                        vals.push(0.0);
                    }
                }
            }
            let line = t.line;
            if let Some((xyz, nrm)) = fields {
                push_vertex(&vals, xyz, nrm, out).map_err(|m| MeshIoError::line(line, m))?;
            }
            if flist.is_some() {
                push_face(&list, nv, &mut poly, out).map_err(|m| MeshIoError::line(line, m))?;
            }
        }
    }
    Ok(())
}

fn ascii_number(tok: &[u8], line: usize, what: Item) -> IoResult<f64> {
    let s = std::str::from_utf8(tok).map_err(|_| MeshIoError::line(line, format!("{what}: not text")))?;
    s.parse::<f64>().map_err(|_| MeshIoError::line(line, format!("{what}: '{}' is not a number", clip(s))))
}

/// A cursor over binary data that names the absolute byte offset when it runs out.
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    base: u64,
    big: bool,
}

impl Cursor<'_> {
    fn read(&mut self, s: Scalar) -> IoResult<f64> {
        let n = s.size();
        let Some(b) = self.data.get(self.pos..self.pos + n) else {
            return Err(MeshIoError::byte(self.base + self.pos as u64, "the file ends inside the data (truncated)"));
        };
        self.pos += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.big {
            a[..n].reverse();
        }
        Ok(match s {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}

fn read_binary(data: &[u8], base: u64, enc: Encoding, elements: &[Element], out: &mut PlyData) -> IoResult<()> {
    let mut c = Cursor { data, pos: 0, base, big: enc == Encoding::Big };
    let nv = elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    let mut vals = Vec::new();
    let mut list = Vec::new();
    let mut poly = Vec::new();
    for el in elements {
        let remaining = data.len() - c.pos;
        let need = el.count.saturating_mul(el.min_record_bytes());
        if need > remaining {
            return Err(MeshIoError::byte(
                base + c.pos as u64,
                format!(
                    "the header claims {} {} records (at least {need} bytes) but only {remaining} bytes follow",
                    el.count, el.name
                ),
            ));
        }
        let is_vertex = el.name == "vertex";
        let fields = if is_vertex { Some(vertex_fields(el).map_err(|m| MeshIoError::byte(base, m))?) } else { None };
        let flist = if el.name == "face" { face_list(el) } else { None };
        if is_vertex {
            out.positions.reserve(el.count);
            if fields.is_some_and(|f| f.1.is_some()) {
                out.normals = Some(Vec::with_capacity(el.count));
            }
        }
        if el.props.is_empty() {
            // As in the ASCII reader: nothing to read, whatever the count.
            continue;
        }
        for _ in 0..el.count {
            let start = base + c.pos as u64;
            vals.clear();
            for (pi, p) in el.props.iter().enumerate() {
                match p {
                    Property::Scalar(_, s) => vals.push(c.read(*s)?),
                    Property::List(_, cs, is) => {
                        let n = c.read(*cs)?;
                        if n < 0.0 {
                            return Err(MeshIoError::byte(start, "negative list length"));
                        }
                        let n = n as usize;
                        if n.saturating_mul(is.size()) > data.len() - c.pos {
                            return Err(MeshIoError::byte(
                                start,
                                format!("a list of {n} values runs past the end of the file"),
                            ));
                        }
                        let keep = flist == Some(pi);
                        if keep {
                            list.clear();
                        }
                        for _ in 0..n {
                            let v = c.read(*is)?;
                            if keep {
                                list.push(v);
                            }
                        }
                        vals.push(0.0);
                    }
                }
            }
            if let Some((xyz, nrm)) = fields {
                push_vertex(&vals, xyz, nrm, out).map_err(|m| MeshIoError::byte(start, m))?;
            }
            if flist.is_some() {
                push_face(&list, nv, &mut poly, out).map_err(|m| MeshIoError::byte(start, m))?;
            }
        }
    }
    Ok(())
}

/// Binary little-endian PLY bytes of a mesh, with per-vertex `red green blue` when `colors` is
/// given (one per vertex).
pub fn ply_bytes(mesh: &Mesh, colors: Option<&[[u8; 3]]>) -> Vec<u8> {
    let mut h = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by levelsets\nelement vertex {}\n",
        mesh.positions.len()
    );
    h.push_str("property float x\nproperty float y\nproperty float z\n");
    if colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    h.push_str(&format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", mesh.triangles.len()));
    let mut b = h.into_bytes();
    b.reserve(mesh.positions.len() * 15 + mesh.triangles.len() * 13);
    for (i, p) in mesh.positions.iter().enumerate() {
        for v in p.to_array() {
            b.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(c) = colors {
            b.extend_from_slice(&c[i]);
        }
    }
    for t in &mesh.triangles {
        b.push(3);
        for i in t {
            b.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
    b
}
