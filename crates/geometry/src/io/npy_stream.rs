//! `.npy` arrays too large to hold: query points read a chunk at a time from the file, and
//! per-point outputs written a chunk at a time, so memory stays bounded by the chunk whatever
//! the number of points.

use super::error::{IoResult, MeshIoError};
use glam::Vec3;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The header of a `.npy` array with `descr` (`<f4`, `<i4`, …) and `shape`, C order, padded so
/// the data starts at a multiple of 64 bytes (format 1.0, or 2.0 when the header needs it).
pub fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_txt = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_txt}, }}");
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut b = Vec::with_capacity(10 + header.len());
    b.extend_from_slice(b"\x93NUMPY\x01\x00");
    b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    b.extend_from_slice(header.as_bytes());
    b
}

/// A float32 or float64 (n, 3) `.npy` of points, open for reading in chunks.
pub struct NpyPoints {
    file: File,
    path: PathBuf,
    /// Number of points.
    len: usize,
    /// Bytes per coordinate: 4 (`<f4`) or 8 (`<f8`).
    width: usize,
    data_at: u64,
    buf: Vec<u8>,
}

impl NpyPoints {
    /// Opens `path` and reads its header: a little-endian float32 or float64 C-order array of
    /// shape (n, 3), as long as the header says. Errors name the file.
    pub fn open(path: &Path) -> IoResult<NpyPoints> {
        let fail = |e: MeshIoError| e.in_file(path);
        let mut file = File::open(path).map_err(|e| fail(MeshIoError::whole(format!("cannot read: {e}"))))?;
        let mut head = [0u8; 12];
        let got =
            read_up_to(&mut file, &mut head).map_err(|e| fail(MeshIoError::whole(format!("cannot read: {e}"))))?;
        if got < 10 || &head[..6] != b"\x93NUMPY" {
            return Err(fail(MeshIoError::byte(0, "not a .npy file (no \\x93NUMPY magic)")));
        }
        let (hlen, start) = match head[6] {
            1 => (u16::from_le_bytes([head[8], head[9]]) as usize, 10u64),
            2 | 3 if got >= 12 => (u32::from_le_bytes([head[8], head[9], head[10], head[11]]) as usize, 12),
            v => return Err(fail(MeshIoError::byte(6, format!("unsupported .npy version {v}")))),
        };
        let mut text = vec![0u8; hlen.min(1 << 20)];
        file.seek(SeekFrom::Start(start))
            .and_then(|_| file.read_exact(&mut text))
            .map_err(|_| fail(MeshIoError::byte(start, "truncated header")))?;
        let text = String::from_utf8_lossy(&text);
        let width = if text.contains("'descr': '<f4'") {
            4
        } else if text.contains("'descr': '<f8'") {
            8
        } else {
            return Err(fail(MeshIoError::byte(start, "points must be a little-endian float32 or float64 array")));
        };
        if text.contains("'fortran_order': True") {
            return Err(fail(MeshIoError::byte(start, "points must be a C-order array (numpy's default)")));
        }
        let shape: Vec<usize> = text
            .split("'shape':")
            .nth(1)
            .and_then(|s| s.split(')').next())
            .unwrap_or("")
            .trim_start_matches([' ', '('])
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().map_err(|_| fail(MeshIoError::byte(start, format!("bad shape entry '{s}'")))))
            .collect::<IoResult<_>>()?;
        if shape.len() != 2 || shape[1] != 3 {
            return Err(fail(MeshIoError::whole(format!("expected points of shape (n, 3), found {shape:?}"))));
        }
        let data_at = start + hlen as u64;
        let size = file.metadata().map_err(|e| fail(MeshIoError::whole(format!("cannot read: {e}"))))?.len();
        let values = (shape[0] as u64).saturating_mul(3);
        if size.saturating_sub(data_at) != values.saturating_mul(width as u64) {
            return Err(fail(MeshIoError::byte(
                data_at,
                format!("shape {shape:?} needs {values} values but {} bytes follow", size.saturating_sub(data_at)),
            )));
        }
        Ok(NpyPoints { file, path: path.to_path_buf(), len: shape[0], width, data_at, buf: Vec::new() })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether the file holds float64 coordinates (read as the nearest float32).
    pub fn is_f64(&self) -> bool {
        self.width == 8
    }

    /// Points `first .. first + out.len()` into `out`. A non-finite point is an error naming
    /// its index.
    pub fn read(&mut self, first: usize, out: &mut [Vec3]) -> IoResult<()> {
        let w = self.width;
        self.buf.resize(out.len() * 3 * w, 0);
        let at = self.data_at + (first * 3 * w) as u64;
        self.file
            .seek(SeekFrom::Start(at))
            .and_then(|_| self.file.read_exact(&mut self.buf))
            .map_err(|e| MeshIoError::byte(at, format!("cannot read points: {e}")).in_file(&self.path))?;
        let coord = |c: &[u8]| match w {
            4 => f32::from_le_bytes([c[0], c[1], c[2], c[3]]),
            _ => f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) as f32,
        };
        for (k, (o, c)) in out.iter_mut().zip(self.buf.chunks_exact(3 * w)).enumerate() {
            *o = Vec3::new(coord(&c[..w]), coord(&c[w..2 * w]), coord(&c[2 * w..]));
            if !o.is_finite() {
                return Err(
                    MeshIoError::whole(format!("point {} is not finite ({})", first + k, *o)).in_file(&self.path)
                );
            }
        }
        Ok(())
    }
}

fn read_up_to(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match file.read(&mut buf[got..])? {
            0 => break,
            n => got += n,
        }
    }
    Ok(got)
}

/// A `.npy` array written a chunk at a time: the header (shape known up front), then values
/// appended in C order. [`NpyWriter::finish`] checks that exactly the promised count came.
pub struct NpyWriter {
    out: BufWriter<File>,
    left: usize,
    path: PathBuf,
}

impl NpyWriter {
    /// Creates `path` holding an array of `descr` (`<f4` or `<i4`) and `shape`.
    pub fn create(path: &Path, descr: &str, shape: &[usize]) -> IoResult<NpyWriter> {
        let fail = |e: std::io::Error| MeshIoError::whole(format!("cannot write: {e}")).in_file(path);
        let mut out = BufWriter::with_capacity(1 << 20, File::create(path).map_err(fail)?);
        out.write_all(&npy_header(descr, shape)).map_err(fail)?;
        Ok(NpyWriter { out, left: shape.iter().product(), path: path.to_path_buf() })
    }

    /// Appends 4-byte values (float32 or int32, little-endian).
    pub fn write<T: bytemuck::Pod>(&mut self, values: &[T]) -> IoResult<()> {
        debug_assert_eq!(std::mem::size_of::<T>(), 4);
        self.left = self
            .left
            .checked_sub(values.len())
            .ok_or_else(|| MeshIoError::whole("more values than the array's shape holds").in_file(&self.path))?;
        // Little-endian targets only write the bytes as they are (x86-64, aarch64).
        #[cfg(target_endian = "little")]
        let r = self.out.write_all(bytemuck::cast_slice(values));
        #[cfg(target_endian = "big")]
        let r = values.iter().try_for_each(|v| {
            let mut b = bytemuck::bytes_of(v).to_vec();
            b.reverse();
            self.out.write_all(&b)
        });
        r.map_err(|e| MeshIoError::whole(format!("cannot write: {e}")).in_file(&self.path))
    }

    /// Flushes and closes the file, checking every promised value was written.
    pub fn finish(self) -> IoResult<()> {
        if self.left != 0 {
            return Err(
                MeshIoError::whole(format!("{} values short of the array's shape", self.left)).in_file(&self.path)
            );
        }
        let file =
            self.out.into_inner().map_err(|e| MeshIoError::whole(format!("cannot write: {e}")).in_file(&self.path))?;
        file.sync_data().map_err(|e| MeshIoError::whole(format!("cannot write: {e}")).in_file(&self.path))
    }
}

/// Writes an `.npz` (stored, as `np.savez`) at `path` from whole `.npy` files, entry `NAME.npy`
/// for each (name, file), copying them through a buffer (never the whole array in memory).
pub fn npz_from_files(path: &Path, arrays: &[(&str, &Path)]) -> IoResult<()> {
    let fail = |e: &dyn std::fmt::Display| MeshIoError::whole(format!("cannot write: {e}")).in_file(path);
    let file = File::create(path).map_err(|e| fail(&e))?;
    let mut zip = zip::ZipWriter::new(BufWriter::with_capacity(1 << 20, file));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored).large_file(true);
    for (name, src) in arrays {
        zip.start_file(format!("{name}.npy"), opts).map_err(|e| fail(&e))?;
        let mut f = File::open(src).map_err(|e| fail(&e))?;
        std::io::copy(&mut f, &mut zip).map_err(|e| fail(&e))?;
    }
    let out = zip.finish().map_err(|e| fail(&e))?;
    let file = out.into_inner().map_err(|e| fail(&e))?;
    file.sync_data().map_err(|e| fail(&e))
}
