//! `.npz` files as numpy writes them with `np.savez`: a zip archive of `.npy` arrays, stored
//! without compression, one entry `NAME.npy` per array.

use super::error::{IoResult, MeshIoError};
use super::npy::npy_f32_bytes;
use std::io::Write;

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
