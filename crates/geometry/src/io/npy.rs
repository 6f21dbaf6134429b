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
    let a = parse_npy(bytes)?;
    if a.descr != "<f4" {
        return Err(MeshIoError::byte(0, "only little-endian float32 C-order arrays are read"));
    }
    let values = a.data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    Ok((a.shape, values))
}

/// A `.npy` array as stored: its dtype string (`<f4`, `<i8`, `|i1`, …), shape and raw bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// numpy's dtype string.
    pub descr: String,
    /// The shape, C order.
    pub shape: Vec<usize>,
    /// The values' bytes.
    pub data: Vec<u8>,
}

/// Bytes per value of the numeric dtypes read (`None` for any other).
fn item_size(descr: &str) -> Option<usize> {
    match descr {
        "|i1" | "|u1" | "|b1" => Some(1),
        "<i2" | "<u2" => Some(2),
        "<i4" | "<u4" | "<f4" => Some(4),
        "<i8" | "<u8" | "<f8" => Some(8),
        _ => None,
    }
}

/// Parses a C-order `.npy` of a little-endian numeric dtype, checking that the data fill the
/// shape.
pub fn parse_npy(bytes: &[u8]) -> IoResult<NpyArray> {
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
    if header.contains("'fortran_order': True") {
        return Err(MeshIoError::byte(start as u64, "only C-order arrays are read (fortran_order is True)"));
    }
    let descr = header
        .split("'descr':")
        .nth(1)
        .and_then(|s| s.split('\'').nth(1))
        .ok_or_else(|| MeshIoError::byte(start as u64, "the header has no 'descr'"))?
        .to_string();
    let size = item_size(&descr).ok_or_else(|| {
        MeshIoError::byte(start as u64, format!("dtype '{descr}' is not read (little-endian numbers only)"))
    })?;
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
    if n.saturating_mul(size) != data.len() {
        return Err(MeshIoError::byte(
            (start + hlen) as u64,
            format!("shape {shape:?} needs {n} values but {} bytes follow", data.len()),
        ));
    }
    Ok(NpyArray { descr, shape, data: data.to_vec() })
}

impl NpyArray {
    /// The values as f64 (any float or integer dtype).
    pub fn to_f64(&self) -> Vec<f64> {
        let d = &self.data;
        match self.descr.as_str() {
            "<f4" => d.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
            "<f8" => d.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect(),
            _ => self.to_i64().into_iter().map(|v| v as f64).collect(),
        }
    }

    /// The values as i64 (integer dtypes; floats are truncated).
    pub fn to_i64(&self) -> Vec<i64> {
        let d = &self.data;
        match self.descr.as_str() {
            "|i1" => d.iter().map(|&b| b as i8 as i64).collect(),
            "|u1" | "|b1" => d.iter().map(|&b| b as i64).collect(),
            "<i2" => d.chunks_exact(2).map(|c| i16::from_le_bytes([c[0], c[1]]) as i64).collect(),
            "<u2" => d.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]]) as i64).collect(),
            "<i4" => d.chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap()) as i64).collect(),
            "<u4" => d.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap()) as i64).collect(),
            "<i8" => d.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect(),
            "<u8" => d.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap()) as i64).collect(),
            _ => self.to_f64().into_iter().map(|v| v as i64).collect(),
        }
    }
}
