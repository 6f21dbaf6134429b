//! `.npz` files as numpy writes them with `np.savez`: a zip archive of `.npy` arrays, stored
//! without compression, one entry `NAME.npy` per array.

use super::error::{IoResult, MeshIoError};
use super::npy::{NpyArray, npy_f32_bytes, parse_npy};
use super::npy_stream::npy_header;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// The bytes of an `.npz` holding float32 arrays, each (name, data, shape).
pub fn npz_f32_bytes(arrays: &[(&str, &[f32], &[usize])]) -> IoResult<Vec<u8>> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored).large_file(true);
    for (name, data, shape) in arrays {
        let fail = |e: &dyn std::fmt::Display| MeshIoError::whole(format!("writing {name}.npy into the archive: {e}"));
        zip.start_file(format!("{name}.npy"), opts).map_err(|e| fail(&e))?;
        zip.write_all(&npy_f32_bytes(data, shape)).map_err(|e| fail(&e))?;
    }
    let cursor = zip.finish().map_err(|e| MeshIoError::whole(format!("closing the archive: {e}")))?;
    Ok(cursor.into_inner())
}

/// One array of an `.npz`: its name without `.npy`, its shape, its values.
pub type NamedArray = (String, Vec<usize>, Vec<f32>);

/// The float32 arrays of an `.npz`, in archive order.
pub fn parse_npz_f32(bytes: &[u8]) -> IoResult<Vec<NamedArray>> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| MeshIoError::whole(format!("not a .npz (zip) file: {e}")))?;
    let mut out = Vec::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| MeshIoError::whole(format!("entry {i}: {e}")))?;
        let name =
            f.name().map_err(|e| MeshIoError::whole(format!("entry {i}: {e}")))?.trim_end_matches(".npy").to_string();
        let mut data = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut data).map_err(|e| MeshIoError::whole(format!("{name}: {e}")))?;
        let (shape, v) =
            super::npy::parse_npy_f32(&data).map_err(|e| MeshIoError::whole(format!("{name}.npy: {}", e.msg)))?;
        out.push((name, shape, v));
    }
    Ok(out)
}

/// An `.npz` written to a file an array at a time (stored, as `np.savez`), each array's bytes
/// straight from the caller's slice (never copied whole).
pub struct NpzWriter {
    zip: zip::ZipWriter<BufWriter<File>>,
    path: PathBuf,
}

impl NpzWriter {
    /// Creates `path`.
    pub fn create(path: &Path) -> IoResult<NpzWriter> {
        let file = File::create(path).map_err(|e| MeshIoError::whole(format!("cannot write: {e}")).in_file(path))?;
        Ok(NpzWriter { zip: zip::ZipWriter::new(BufWriter::with_capacity(1 << 20, file)), path: path.to_path_buf() })
    }

    /// Adds `NAME.npy` holding `data` as dtype `descr` (`<f4`, `<f8`, `<i4`, `<i8`, `|i1`: the
    /// size of `T`, little-endian) with `shape`.
    pub fn array<T: bytemuck::Pod>(&mut self, name: &str, descr: &str, shape: &[usize], data: &[T]) -> IoResult<()> {
        debug_assert_eq!(shape.iter().product::<usize>(), data.len());
        let path = self.path.clone();
        let fail = |e: &dyn std::fmt::Display| MeshIoError::whole(format!("cannot write {name}: {e}")).in_file(&path);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .large_file(true);
        self.zip.start_file(format!("{name}.npy"), opts).map_err(|e| fail(&e))?;
        self.zip.write_all(&npy_header(descr, shape)).map_err(|e| fail(&e))?;
        // Little-endian targets only (x86-64, aarch64): the bytes as they are.
        for chunk in bytemuck::cast_slice::<T, u8>(data).chunks(1 << 22) {
            self.zip.write_all(chunk).map_err(|e| fail(&e))?;
        }
        Ok(())
    }

    /// Closes the archive and flushes it to disk.
    pub fn finish(self) -> IoResult<()> {
        let path = self.path;
        let fail = |e: &dyn std::fmt::Display| MeshIoError::whole(format!("cannot write: {e}")).in_file(&path);
        let out = self.zip.finish().map_err(|e| fail(&e))?;
        let file = out.into_inner().map_err(|e| fail(&e))?;
        file.sync_data().map_err(|e| fail(&e))
    }
}

/// Every array of the `.npz` at `path` (stored entries, as `np.savez` writes them), by name
/// without `.npy`, in archive order. Errors name the file and the entry.
pub fn read_npz(path: &Path) -> IoResult<Vec<(String, NpyArray)>> {
    let file = File::open(path).map_err(|e| MeshIoError::whole(format!("cannot read: {e}")).in_file(path))?;
    let mut zip = zip::ZipArchive::new(std::io::BufReader::new(file))
        .map_err(|e| MeshIoError::whole(format!("not a .npz (zip) file: {e}")).in_file(path))?;
    let mut out = Vec::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| MeshIoError::whole(format!("entry {i}: {e}")).in_file(path))?;
        let name = f
            .name()
            .map_err(|e| MeshIoError::whole(format!("entry {i}: {e}")).in_file(path))?
            .trim_end_matches(".npy")
            .to_string();
        let mut data = Vec::with_capacity(f.size() as usize);
        f.read_to_end(&mut data).map_err(|e| MeshIoError::whole(format!("{name}: {e}")).in_file(path))?;
        let a = parse_npy(&data).map_err(|e| MeshIoError::whole(format!("{name}.npy: {}", e.msg)).in_file(path))?;
        out.push((name, a));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_round_trip() {
        let a = [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let bytes = npz_f32_bytes(&[("pos", &a, &[2, 4]), ("scale", &[0.5], &[])]).unwrap();
        let back = parse_npz_f32(&bytes).unwrap();
        assert_eq!(back[0], ("pos".to_string(), vec![2, 4], a.to_vec()));
        assert_eq!(back[1], ("scale".to_string(), vec![], vec![0.5]));
        assert!(parse_npz_f32(b"not a zip").is_err());
    }
}
