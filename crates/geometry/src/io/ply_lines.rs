//! The common ASCII PLY body, one record per line, parsed on all threads: the body is cut at
//! line ends into pieces, each piece's records are numbered from the line counts of those
//! before it, and each is parsed on its own. Anything unusual (a record over several lines, a
//! comment, a lone `\r`, a bad value) gives `None`, and the sequential reader then parses the
//! file and names the line at fault, so the answers and the errors are the sequential reader's.

use super::ply::{Element, PlyData, Property, face_list, push_vertex, vertex_fields};
use crate::mesh::triangulate_fan;
use glam::Vec3;
use rayon::prelude::*;

/// Below this many bytes the body is parsed in one piece.
const PIECE_BYTES: usize = 1 << 20;

/// What one piece of the body holds.
#[derive(Default)]
struct Part {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

/// Parses `data` (the body after the header) when every record is one line; `None` when the
/// sequential reader must decide.
pub(super) fn read(data: &[u8], elements: &[Element]) -> Option<PlyData> {
    // Records of elements without properties take no line (the sequential reader skips them).
    let elements: Vec<&Element> = elements.iter().filter(|e| !e.props.is_empty()).collect();
    let total: usize = elements.iter().try_fold(0usize, |s, e| s.checked_add(e.count))?;
    let vertex = elements.iter().find(|e| e.name == "vertex");
    let nv = vertex.map_or(0, |e| e.count);
    let fields = match vertex {
        Some(v) => Some(vertex_fields(v).ok()?),
        None => None,
    };
    let pieces = cut(data);
    let counts: Vec<usize> = pieces.par_iter().map(|p| lines(p).filter(|l| !blank(l)).count()).collect();
    if counts.iter().sum::<usize>() < total {
        return None;
    }
    let mut starts = Vec::with_capacity(pieces.len());
    let mut at = 0;
    for c in &counts {
        starts.push(at);
        at += c;
    }
    let parts: Vec<Part> = pieces
        .par_iter()
        .zip(&starts)
        .map(|(piece, &first)| parse_piece(piece, first, total, &elements, nv, fields))
        .collect::<Option<_>>()?;
    let mut out = PlyData {
        positions: Vec::with_capacity(nv),
        normals: fields.and_then(|f| f.1).map(|_| Vec::with_capacity(nv)),
        triangles: Vec::with_capacity(parts.iter().map(|p| p.triangles.len()).sum()),
    };
    for p in parts {
        out.positions.extend_from_slice(&p.positions);
        if let Some(n) = out.normals.as_mut() {
            n.extend_from_slice(&p.normals);
        }
        out.triangles.extend_from_slice(&p.triangles);
    }
    Some(out)
}

/// The records `first ..` of the file that lie in `piece`, those from `total` on ignored.
fn parse_piece(
    piece: &[u8],
    first: usize,
    total: usize,
    elements: &[&Element],
    nv: usize,
    fields: Option<([usize; 3], Option<[usize; 3]>)>,
) -> Option<Part> {
    let mut part = Part::default();
    let mut out = PlyData::default();
    let (mut el, mut el_start) = (0, 0);
    let mut vals = Vec::new();
    let mut list = Vec::new();
    let mut r = first;
    // Whether the current element holds vertices, and its face list.
    let kind_of = |e: &Element| (e.name == "vertex", if e.name == "face" { face_list(e) } else { None });
    let mut kind = elements.first().map_or((false, None), |e| kind_of(e));
    for line in lines(piece) {
        let mut toks = Tokens { line, at: 0 };
        if toks.peek_end()? {
            continue;
        }
        if r >= total {
            break;
        }
        if r >= el_start + elements[el].count {
            while r >= el_start + elements[el].count {
                el_start += elements[el].count;
                el += 1;
            }
            kind = kind_of(elements[el]);
        }
        let (e, (is_vertex, flist)) = (elements[el], kind);
        vals.clear();
        for (pi, p) in e.props.iter().enumerate() {
            match p {
                Property::Scalar(..) => vals.push(number(toks.next()??)?),
                Property::List(..) => {
                    let n = integer(toks.next()??)? as usize;
                    let keep = flist == Some(pi);
                    if keep {
                        list.clear();
                    }
                    for _ in 0..n {
                        let t = toks.next()??;
                        if keep {
                            // Plain integers here; anything else the sequential reader judges.
                            list.push(integer(t)?);
                        } else {
                            number(t)?;
                        }
                    }
                    vals.push(0.0);
                }
            }
        }
        if !toks.peek_end()? {
            return None;
        }
        if is_vertex {
            let (xyz, nrm) = fields?;
            if nrm.is_some() && out.normals.is_none() {
                out.normals = Some(Vec::new());
            }
            push_vertex(&vals, xyz, nrm, &mut out).ok()?;
        }
        if flist.is_some() {
            // A short or out-of-range face: the sequential reader names it.
            if list.len() < 3 || list.iter().any(|&i| i as usize >= nv) {
                return None;
            }
            triangulate_fan(&list, &mut out.triangles);
        }
        r += 1;
    }
    part.positions = out.positions;
    part.normals = out.normals.unwrap_or_default();
    part.triangles = out.triangles;
    Some(part)
}

fn number(tok: &[u8]) -> Option<f64> {
    // Tokens are short; ASCII is the only case that parses, and the cheaper check.
    if !tok.is_ascii() {
        return None;
    }
    // SAFETY: ASCII bytes are valid UTF-8.
    unsafe { std::str::from_utf8_unchecked(tok) }.parse().ok()
}

/// A token of decimal digits as a `u32` (`None` for anything else, or on overflow).
fn integer(tok: &[u8]) -> Option<u32> {
    if tok.is_empty() || tok.len() > 10 {
        return None;
    }
    let mut v = 0u64;
    for &b in tok {
        if !b.is_ascii_digit() {
            return None;
        }
        v = v * 10 + (b - b'0') as u64;
    }
    u32::try_from(v).ok()
}

fn blank(line: &[u8]) -> bool {
    line.iter().all(u8::is_ascii_whitespace)
}

/// The whitespace-separated tokens of one line. A `#` (a comment) or a `\r` inside the line (a
/// line end to the sequential reader) gives `None`: the sequential reader decides those.
struct Tokens<'a> {
    line: &'a [u8],
    at: usize,
}

impl<'a> Tokens<'a> {
    /// Skips whitespace: `Some(true)` at the end of the line.
    fn peek_end(&mut self) -> Option<bool> {
        while let Some(&b) = self.line.get(self.at) {
            match b {
                b'#' | b'\r' => return None,
                b if b.is_ascii_whitespace() => self.at += 1,
                _ => return Some(false),
            }
        }
        Some(true)
    }

    /// The next token (`Some(None)` at the end of the line).
    fn next(&mut self) -> Option<Option<&'a [u8]>> {
        if self.peek_end()? {
            return Some(None);
        }
        let start = self.at;
        while let Some(&b) = self.line.get(self.at) {
            if b.is_ascii_whitespace() || b == b'#' {
                break;
            }
            self.at += 1;
        }
        Some(Some(&self.line[start..self.at]))
    }
}

/// The lines of a piece (`\n`-terminated; a final `\r` of `\r\n` dropped).
fn lines(piece: &[u8]) -> impl Iterator<Item = &[u8]> {
    // Line ends found by memchr's vector search, not byte by byte.
    let mut from = 0;
    let ends = memchr::memchr_iter(b'\n', piece).chain(std::iter::once(piece.len()));
    ends.map(move |to| {
        let l = &piece[from..to];
        from = to + 1;
        l.strip_suffix(b"\r").unwrap_or(l)
    })
}

/// `data` cut just after line ends into about as many pieces as there are threads times four
/// (one piece for a small body).
fn cut(data: &[u8]) -> Vec<&[u8]> {
    let want = (rayon::current_num_threads() * 4).min(data.len() / PIECE_BYTES).max(1);
    let step = data.len() / want;
    let mut pieces = Vec::with_capacity(want);
    let mut from = 0;
    for k in 1..want {
        let guess = (k * step).max(from);
        let Some(nl) = data[guess..].iter().position(|&b| b == b'\n') else { break };
        let to = guess + nl + 1;
        pieces.push(&data[from..to]);
        from = to;
    }
    pieces.push(&data[from..]);
    pieces
}
