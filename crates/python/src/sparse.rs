//! `levelsets.sparse_sdf` (the narrow-band bake) and `levelsets.SparseSdf` (the sparse grid:
//! load, save, trilinear samples, dense regions, the zero level set).

use crate::arrays::{shaped, vector};
use crate::distance::{check_memory, grid_spec, sign_method};
use crate::mesh::PyMesh;
use geometry::MeshDistance;
use geometry::grid::sparse::SparseGrid;
use geometry::grid::sparse::bake::{fill, plan, plan_bytes, prepare};
use glam::UVec3;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Inclusive sample ranges: (lo, hi), each (i, j, k).
type Region = ((u32, u32, u32), (u32, u32, u32));

/// A narrow-band sparse signed distance grid (SPEC's layout): the dense grid's samples in cubic
/// bricks of ``brick`` samples, only the bricks near the surface stored. ``coords`` int32 (k, 3)
/// brick indices, ``values`` float32 (k, brick, brick, brick) (sample (i, j, l) of brick c is the
/// dense sample c·brick + (i, j, l), at ``origin + spacing·(…)``), ``tile_sign`` int8 per brick
/// (−1 inside, +1 outside, 0 stored). Stored samples within ``band`` (mesh units) of the surface
/// hold the exact signed distance, farther ones ±band.
#[pyclass(name = "SparseSdf", module = "levelsets", frozen)]
pub struct PySparseSdf {
    pub grid: Arc<SparseGrid>,
}

#[pymethods]
impl PySparseSdf {
    /// Reads a sparse grid's ``.npz`` (as ``levelsets sdf --narrow-band`` writes it).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PySparseSdf> {
        if !path.exists() {
            return Err(PyFileNotFoundError::new_err(format!("{}: no such file", path.display())));
        }
        let g = py.detach(|| SparseGrid::read_npz(&path)).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PySparseSdf { grid: Arc::new(g) })
    }

    /// Writes the grid's ``.npz`` (written beside and renamed into place).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let tmp = geometry::io::temp_path(&path);
        let r = py.detach(|| {
            self.grid.write_npz(&tmp).map_err(|e| e.to_string()).and_then(|_| {
                std::fs::rename(&tmp, &path).map_err(|e| format!("{}: cannot write: {e}", path.display()))
            })
        });
        if r.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        r.map_err(PyValueError::new_err)
    }

    /// float32 (n,): trilinear φ at points (float32/float64 (n, 3)), NaN outside the grid; in
    /// the band the dense grid's value bit for bit.
    fn sample<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let pts = crate::arrays::points(points, "points")?;
        let p = pts.as_slice();
        let g = &self.grid;
        let out: Vec<f32> = py.detach(|| p.par_iter().map(|q| g.sample(*q).unwrap_or(f32::NAN)).collect());
        Ok(vector(py, out))
    }

    /// float32 array of the samples ``lo ..= hi`` (inclusive sample indices; the whole grid by
    /// default), exact in the band and ±band elsewhere. Refuses (``MemoryError``) a region larger
    /// than ``max_memory`` bytes (default a quarter of physical memory).
    #[pyo3(signature = (region = None, max_memory = None))]
    fn to_dense<'py>(
        &self,
        py: Python<'py>,
        region: Option<Region>,
        max_memory: Option<u64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let d = self.grid.spec.dims;
        let (lo, hi) = match region {
            Some((a, b)) => (UVec3::new(a.0, a.1, a.2), UVec3::new(b.0, b.1, b.2)),
            None => (UVec3::ZERO, d - UVec3::ONE),
        };
        if lo.cmpgt(hi).any() || lo.cmpge(d).any() {
            return Err(PyValueError::new_err(format!(
                "region: {lo} ..= {hi} is empty or outside the grid's {d} samples"
            )));
        }
        let n = (hi.min(d - UVec3::ONE) - lo + UVec3::ONE).as_u64vec3();
        check_memory(n.x as u128 * n.y as u128 * n.z as u128 * 4, max_memory, "the dense region")?;
        let (dims, v) = py.detach(|| self.grid.to_dense(lo, hi));
        shaped(py, v, &[dims.x as usize, dims.y as usize, dims.z as usize])
    }

    /// The zero level set (marching cubes over the stored bricks, welded): the mesh the dense
    /// grid's ``--mesh-out`` gives.
    fn zero_level_set(&self, py: Python<'_>) -> PyMesh {
        let m = py.detach(|| self.grid.zero_level_set(0.0));
        PyMesh { inner: Arc::new(m) }
    }

    /// float32 (3,): the position of sample (0, 0, 0).
    #[getter]
    fn origin<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        vector(py, self.grid.spec.origin.to_array().to_vec())
    }

    /// The distance between neighbouring samples, mesh units.
    #[getter]
    fn spacing(&self) -> f32 {
        self.grid.spec.spacing
    }

    /// (nx, ny, nz) of the full grid.
    #[getter]
    fn dims(&self) -> (u32, u32, u32) {
        let d = self.grid.spec.dims;
        (d.x, d.y, d.z)
    }

    /// A brick's edge in samples.
    #[getter]
    fn brick(&self) -> u32 {
        self.grid.brick
    }

    /// The band's half-width, mesh units.
    #[getter]
    fn band(&self) -> f32 {
        self.grid.band
    }

    /// int32 (k, 3): the stored bricks' indices.
    #[getter]
    fn coords<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<i32>>> {
        let flat: Vec<i32> = self.grid.coords.iter().flat_map(|c| c.to_array().map(|v| v as i32)).collect();
        PyArray1::from_vec(py, flat).reshape(vec![self.grid.coords.len(), 3])
    }

    /// float32 (k, brick, brick, brick): the stored bricks' values.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let b = self.grid.brick as usize;
        shaped(py, self.grid.values.clone(), &[self.grid.coords.len(), b, b, b])
    }

    /// int8 (bricks along x, y, z): −1 inside, +1 outside, 0 stored.
    #[getter]
    fn tile_sign<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<i8>>> {
        let t = self.grid.tiles;
        PyArray1::from_vec(py, self.grid.tile_sign.clone()).reshape(vec![t.x as usize, t.y as usize, t.z as usize])
    }

    fn __repr__(&self) -> String {
        let d = self.grid.spec.dims;
        format!(
            "SparseSdf({}x{}x{}, spacing {}, band {}, {} of {} bricks of {}^3 stored)",
            d.x,
            d.y,
            d.z,
            self.grid.spec.spacing,
            self.grid.band,
            self.grid.stored(),
            self.grid.tile_sign.len(),
            self.grid.brick
        )
    }
}

/// Bakes the narrow-band sparse grid of ``mesh``: the grid of ``levelsets sdf MESH --samples-x N
/// --narrow-band K``, bit for bit: exact within ``narrow_band`` samples of the surface, every
/// other brick of ``brick`` samples one sign. Raises ``MemoryError`` before allocating when the
/// stored bricks would need more than ``max_memory`` bytes (default a quarter of physical memory).
#[pyfunction]
#[pyo3(signature = (mesh, samples_x = 256, narrow_band = 3.0, padding = None, sign = "auto", brick = 8, max_memory = None))]
#[allow(clippy::too_many_arguments)]
pub fn sparse_sdf(
    py: Python<'_>,
    mesh: &PyMesh,
    samples_x: u32,
    narrow_band: f32,
    padding: Option<f32>,
    sign: &str,
    brick: u32,
    max_memory: Option<u64>,
) -> PyResult<PySparseSdf> {
    let sign = sign_method(sign)?;
    if !(narrow_band.is_finite() && narrow_band >= 1.0) {
        return Err(PyValueError::new_err(format!("narrow_band: at least 1 sample, got {narrow_band}")));
    }
    if !(2..=32).contains(&brick) {
        return Err(PyValueError::new_err(format!("brick: 2 to 32 samples, got {brick}")));
    }
    let m = mesh.mesh();
    let spec = grid_spec(m, samples_x, padding)?;
    check_memory(plan_bytes(&spec, brick), max_memory, "the brick signs")?;
    let (md, p) = py.detach(|| {
        let md = MeshDistance::new(m, sign);
        let p = plan(&md, spec, brick, narrow_band * spec.spacing);
        (prepare(md, &p), p)
    });
    check_memory(p.bytes_needed(), max_memory, "the stored bricks")?;
    let g = py.detach(|| fill(&md, p, &|_| {}));
    Ok(PySparseSdf { grid: Arc::new(g) })
}
