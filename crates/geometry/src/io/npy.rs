//! NumPy `.npy` arrays (format 1.0, little-endian float32, C order): what `sdf`, `diffcoords`
//! and `siren query` write, and what scripts read with `numpy.load`.

use super::error::{IoResult, MeshIoError};

/// The bytes of a `.npy` file holding `data` (float32) with `shape` in C order.
///
/// Panics if the product of `shape` is not `data.len()` (a programming error, not bad input).
pub fn npy_f32_bytes(data: &[f32], shape: &[usize]) -> Vec<u8> {
    assert_eq!(shape.iter().product::<usize>(), data.len(), "npy shape does not match the data");
    let mut b = super::npy_stream::npy_header("<f4", shape);
    b.reserve(4 * data.len());
    for v in data {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b
}

/// Parses a `.npy` float32 little-endian C-order array: (shape, values).
pub fn parse_npy_f32(bytes: &[u8]) -> IoResult<(Vec<usize>, Vec<f32>)> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(MeshIoError::byte(0, "not a .npy file (no \\x93NUMPY magic)"));
    }
    let (hlen, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => {
            return Err(MeshIoError::byte(6, format!("unsupported .npy version {v}")));
        }
    };
    let header = bytes.get(start..start + hlen).ok_or_else(|| MeshIoError::byte(start as u64, "truncated header"))?;
    let header = String::from_utf8_lossy(header);
    if !header.contains("'descr': '<f4'") || header.contains("'fortran_order': True") {
        return Err(MeshIoError::byte(start as u64, "only little-endian float32 C-order arrays are read"));
    }
    let shape_txt = header.split("'shape':").nth(1).and_then(|s| s.split(')').next()).unwrap_or("");
    let shape: Vec<usize> = shape_txt
        .trim_start_matches([' ', '('])
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().map_err(|_| MeshIoError::byte(start as u64, format!("bad shape entry '{s}'"))))
        .collect::<IoResult<_>>()?;
    let data = &bytes[start + hlen..];
    let n = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).unwrap_or(usize::MAX);
    if n.saturating_mul(4) != data.len() {
        return Err(MeshIoError::byte(
            (start + hlen) as u64,
            format!("shape {shape:?} needs {n} values but {} bytes follow", data.len()),
        ));
    }
    let values = data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    Ok((shape, values))
}
