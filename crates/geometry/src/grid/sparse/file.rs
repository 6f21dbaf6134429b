//! The sparse grid's `.npz` (SPEC, "Sparse grid"): `origin` float64 (3,), `spacing` float64,
//! `dims` int64 (3,), `brick` int64, `coords` int32 (k, 3), `values` float32 (k, b, b, b),
//! `band` float64, `tile_sign` int8 (bricks along x, y, z).

use super::SparseGrid;
use crate::grid::GridSpec;
use crate::io::{IoResult, MeshIoError, NpyArray, NpzWriter, read_npz};
use glam::{UVec3, Vec3};
use std::path::Path;

impl SparseGrid {
    /// Writes the grid's `.npz` at `path` (the arrays straight from memory).
    pub fn write_npz(&self, path: &Path) -> IoResult<()> {
        let mut w = NpzWriter::create(path)?;
        let o = self.spec.origin;
        w.array("origin", "<f8", &[3], &[o.x as f64, o.y as f64, o.z as f64])?;
        w.array("spacing", "<f8", &[], &[self.spec.spacing as f64])?;
        let d = self.spec.dims;
        w.array("dims", "<i8", &[3], &[d.x as i64, d.y as i64, d.z as i64])?;
        w.array("brick", "<i8", &[], &[self.brick as i64])?;
        let coords: Vec<i32> = self.coords.iter().flat_map(|c| c.to_array().map(|v| v as i32)).collect();
        w.array("coords", "<i4", &[self.coords.len(), 3], &coords)?;
        let b = self.brick as usize;
        w.array("values", "<f4", &[self.coords.len(), b, b, b], &self.values)?;
        w.array("band", "<f8", &[], &[self.band as f64])?;
        let t = self.tiles;
        w.array(
            "tile_sign",
            "|i1",
            &[t.x as usize, t.y as usize, t.z as usize],
            bytemuck::cast_slice::<i8, u8>(&self.tile_sign),
        )?;
        w.finish()
    }

    /// Reads a sparse grid's `.npz`, checking every array's dtype and shape and that they agree
    /// (errors name the file and the array).
    pub fn read_npz(path: &Path) -> IoResult<SparseGrid> {
        let mut arrays = read_npz(path)?;
        let bad = |m: String| MeshIoError::whole(m).in_file(path);
        let mut take = |name: &str| -> IoResult<NpyArray> {
            let k = arrays
                .iter()
                .position(|(n, _)| n == name)
                .ok_or_else(|| bad(format!("no '{name}' array (not a sparse grid?)")))?;
            Ok(arrays.swap_remove(k).1)
        };
        let shaped = |a: &NpyArray, name: &str, shape: &[usize]| {
            if a.shape == shape {
                Ok(())
            } else {
                Err(bad(format!("'{name}' has shape {:?}, expected {shape:?}", a.shape)))
            }
        };
        let origin = take("origin")?;
        shaped(&origin, "origin", &[3])?;
        let spacing = take("spacing")?;
        shaped(&spacing, "spacing", &[])?;
        let dims = take("dims")?;
        shaped(&dims, "dims", &[3])?;
        let brick = take("brick")?;
        shaped(&brick, "brick", &[])?;
        let band = take("band")?;
        shaped(&band, "band", &[])?;
        let o = origin.to_f64();
        let h = spacing.to_f64()[0];
        let d = dims.to_i64();
        let b = brick.to_i64()[0];
        let band = band.to_f64()[0];
        if !(o.iter().all(|v| v.is_finite()) && h.is_finite() && h > 0.0) {
            return Err(bad(format!("origin {o:?} and spacing {h} must be finite, the spacing > 0")));
        }
        if d.iter().any(|&n| !(2..=u32::MAX as i64).contains(&n)) {
            return Err(bad(format!("dims {d:?} must each be at least 2")));
        }
        if !(1..=64).contains(&b) {
            return Err(bad(format!("brick {b} must be between 1 and 64")));
        }
        let spec = GridSpec {
            origin: Vec3::new(o[0] as f32, o[1] as f32, o[2] as f32),
            spacing: h as f32,
            dims: UVec3::new(d[0] as u32, d[1] as u32, d[2] as u32),
        };
        let b = b as usize;
        let coords = take("coords")?;
        if coords.shape.len() != 2 || coords.shape[1] != 3 {
            return Err(bad(format!("'coords' has shape {:?}, expected (k, 3)", coords.shape)));
        }
        let k = coords.shape[0];
        let values = take("values")?;
        shaped(&values, "values", &[k, b, b, b])?;
        if values.descr != "<f4" {
            return Err(bad(format!("'values' is {}, expected float32 (<f4)", values.descr)));
        }
        let tiles = super::tiles_for(spec.dims, b as u32);
        let tile_sign = take("tile_sign")?;
        shaped(&tile_sign, "tile_sign", &[tiles.x as usize, tiles.y as usize, tiles.z as usize])?;
        let signs: Vec<i8> = tile_sign.to_i64().into_iter().map(|v| v.clamp(-2, 2) as i8).collect();
        let c = coords.to_i64();
        if let Some(v) = c.iter().find(|&&v| v < 0 || v > u32::MAX as i64) {
            return Err(bad(format!("'coords' holds {v}, not a brick index")));
        }
        let coords = c.chunks_exact(3).map(|c| UVec3::new(c[0] as u32, c[1] as u32, c[2] as u32)).collect();
        let values = values.data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        SparseGrid::from_parts(spec, b as u32, band as f32, signs, coords, values).map_err(|e| bad(e.to_string()))
    }
}
