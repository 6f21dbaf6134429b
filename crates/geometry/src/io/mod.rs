//! Reading and writing meshes (OBJ, OFF, PLY, STL), `.npy` arrays, point clouds and sphere
//! trajectories, by extension.
//! Every error names the file and the line or byte; outputs are written to a temporary file in the
//! same folder and renamed into place, so no reader ever sees a partial file.

mod cloud;
mod error;
mod npy;
mod npy_stream;
mod npz;
mod obj;
mod off;
mod ply;
mod ply_lines;
mod stl;
mod text;
mod trajectory;

pub use cloud::{parse_points, parse_xyz, xyz_string};
pub use error::{IoResult, Location, MeshIoError};
pub use npy::{NpyArray, npy_f32_bytes, parse_npy, parse_npy_f32};
pub use npy_stream::{NpyPoints, NpyWriter, npy_header, npz_from_files};
pub use npz::{NpzWriter, npz_f32_bytes, parse_npz_f32, read_npz};
pub use obj::{obj_string, parse_obj};
pub use off::parse_off;
pub use ply::{PlyData, parse_ply, parse_ply_data, ply_bytes};
pub use stl::{parse_stl, stl_bytes};
pub use trajectory::{parse_trajectory, trajectory_string};

use crate::mesh::Mesh;
use std::path::Path;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Object File Format.
    Off,
    /// Stanford PLY.
    Ply,
    /// STL.
    Stl,
}

impl Format {
    /// The format named by a path's extension (case-insensitive).
    pub fn from_path(path: &Path) -> IoResult<Format> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        Ok(match ext.as_str() {
            "obj" => Format::Obj,
            "off" => Format::Off,
            "ply" => Format::Ply,
            "stl" => Format::Stl,
            _ => {
                return Err(MeshIoError::whole(format!(
                    "unknown mesh extension '.{ext}' (use .obj, .off, .ply or .stl)"
                ))
                .in_file(path));
            }
        })
    }
}

/// Parses mesh bytes in a given format.
pub fn parse_mesh(bytes: &[u8], format: Format) -> IoResult<Mesh> {
    match format {
        Format::Obj => parse_obj(bytes),
        Format::Off => parse_off(bytes),
        Format::Ply => parse_ply(bytes),
        Format::Stl => parse_stl(bytes),
    }
}

/// Reads a mesh file, the format chosen by its extension. Nothing is merged or reordered.
pub fn read_mesh(path: &Path) -> IoResult<Mesh> {
    let format = Format::from_path(path)?;
    let bytes = read_file(path)?;
    parse_mesh(&bytes, format).map_err(|e| e.in_file(path))
}

/// Reads a whole file, the error naming it.
pub fn read_file(path: &Path) -> IoResult<Vec<u8>> {
    std::fs::read(path).map_err(|e| MeshIoError::whole(format!("cannot read: {e}")).in_file(path))
}

/// Reads an oriented point cloud: `.xyz`, `.pwn` or `.ply` (with nx ny nz), by extension.
pub fn read_cloud(path: &Path) -> IoResult<Vec<(glam::Vec3, glam::Vec3)>> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let bytes = read_file(path)?;
    let r = match ext.as_str() {
        "xyz" => parse_xyz(&bytes, false),
        "pwn" => parse_xyz(&bytes, true),
        "ply" => parse_ply_data(&bytes).and_then(|d| match d.normals {
            Some(n) if !d.positions.is_empty() => Ok(d.positions.into_iter().zip(n).collect()),
            _ => Err(MeshIoError::whole("the PLY file has no points with nx ny nz")),
        }),
        _ => Err(MeshIoError::whole(format!("unknown point cloud extension '.{ext}' (use .xyz, .pwn or .ply)"))),
    };
    r.map_err(|e| e.in_file(path))
}

/// Reads query points: `.xyz` text (`x y z`, normals allowed and dropped) or a float32 (n, 3)
/// `.npy`, by extension.
pub fn read_points(path: &Path) -> IoResult<Vec<glam::Vec3>> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let bytes = read_file(path)?;
    let r = match ext.as_str() {
        "xyz" | "txt" => parse_points(&bytes),
        "npy" => parse_npy_f32(&bytes).and_then(|(shape, v)| {
            if shape.len() != 2 || shape[1] != 3 {
                return Err(MeshIoError::whole(format!("expected a float32 (n, 3) array, found shape {shape:?}")));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(MeshIoError::whole(format!("point {} is not finite", i / 3)));
            }
            Ok(v.chunks_exact(3).map(glam::Vec3::from_slice).collect())
        }),
        _ => Err(MeshIoError::whole(format!("unknown points extension '.{ext}' (use .xyz or .npy)"))),
    };
    r.map_err(|e| e.in_file(path))
}

/// Writes a mesh as OBJ or PLY (by extension; PLY carries `colors` when given, OBJ ignores them).
pub fn write_mesh(path: &Path, mesh: &Mesh, colors: Option<&[[u8; 3]]>) -> IoResult<()> {
    let bytes = match Format::from_path(path)? {
        Format::Obj => obj_string(mesh).into_bytes(),
        Format::Ply => ply_bytes(mesh, colors),
        Format::Stl => stl_bytes(mesh),
        Format::Off => {
            return Err(MeshIoError::whole("meshes are written as .obj, .ply or .stl").in_file(path));
        }
    };
    write_atomic(path, &bytes)
}

/// The temporary file [`write_atomic`] writes before renaming it to `path`: beside it, named
/// for it and for this process (so an interrupted writer can remove it).
pub fn temp_path(path: &Path) -> std::path::PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `bytes` to a temporary file beside `path` ([`temp_path`]), then renames it into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> IoResult<()> {
    let tmp = temp_path(path);
    let fail = |e: std::io::Error| MeshIoError::whole(format!("cannot write: {e}")).in_file(path);
    std::fs::write(&tmp, bytes).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e)
    })
}
