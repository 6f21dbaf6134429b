//! `levelsets.MeshDistance` (exact signed distance, closest points, containment at many points)
//! and `levelsets.sdf_grid` (the exact bake on the mesh's padded box).

use crate::arrays::{rows3, shaped, vector};
use crate::mesh::PyMesh;
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::query::point_mesh::ClosestHit;
use geometry::query::point_triangle::Feature;
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance, SdfGrid};
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// `sign` as the CLI's `--sign` takes it.
pub fn sign_method(sign: &str) -> PyResult<SignMethod> {
    sign.parse::<SignMethod>().map_err(|e| PyValueError::new_err(format!("sign: {e}")))
}

/// A feature as one small integer: 0 the face, 1–3 edges ab, bc, ca, 4–6 corners a, b, c.
fn feature_code(f: Feature) -> u8 {
    match f {
        Feature::Face => 0,
        Feature::Edge(k) => 1 + k,
        Feature::Vertex(k) => 4 + k,
    }
}

/// A mesh prepared for exact queries: its BVH and how signs are decided.
///
/// ``sign`` is ``"auto"`` (ray parity on a closed, consistently oriented mesh that does not
/// intersect itself, else the generalised winding number), ``"parity"`` or ``"winding"``.
/// Distances are in the mesh's units, negative inside.
#[pyclass(name = "MeshDistance", module = "levelsets")]
pub struct PyMeshDistance {
    inner: MeshDistance,
    /// The mesh it was built from (its triangles, for a refit).
    mesh: std::sync::Arc<geometry::Mesh>,
}

#[pymethods]
impl PyMeshDistance {
    #[new]
    #[pyo3(signature = (mesh, sign = "auto"))]
    fn new(py: Python<'_>, mesh: &PyMesh, sign: &str) -> PyResult<Self> {
        let sign = sign_method(sign)?;
        let m = mesh.mesh();
        let inner = py.detach(|| MeshDistance::new(m, sign));
        Ok(PyMeshDistance { inner, mesh: mesh.inner.clone() })
    }

    /// The sign method in use: ``"parity"`` or ``"winding"``.
    #[getter]
    fn sign(&self) -> String {
        self.inner.sign.to_string()
    }

    /// Why ``auto`` chose what it did (closed, oriented, self-intersecting).
    #[getter]
    fn reason(&self) -> &'static str {
        self.inner.facts.reason()
    }

    /// float32 (n,): the exact signed distance at each point of a float32/float64 (n, 3) array,
    /// negative inside; equal bit for bit to ``levelsets sdf MESH --points``.
    fn signed_distance<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let pts = crate::arrays::points(points, "points")?;
        let p = pts.as_slice();
        let md = &self.inner;
        let out = py.detach(|| {
            let mut out = vec![0.0f32; p.len()];
            md.signed_distances(p, &mut out);
            out
        });
        Ok(vector(py, out))
    }

    /// ``(closest, triangle, feature)``: for each point the nearest surface point (float32
    /// (n, 3)), its triangle (int64 (n,)) and the part of that triangle it lies on (uint8 (n,):
    /// 0 the face, 1–3 the edges ab, bc, ca, 4–6 the corners a, b, c).
    #[allow(clippy::type_complexity)]
    fn closest_points<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<u8>>)> {
        let pts = crate::arrays::points(points, "points")?;
        let p = pts.as_slice();
        let md = &self.inner;
        let hits = py.detach(|| {
            let mut out = vec![ClosestHit::NONE; p.len()];
            md.closest_points(p, &mut out);
            out
        });
        let closest: Vec<_> = hits.iter().map(|h| h.point).collect();
        let tri: Vec<i64> = hits.iter().map(|h| h.triangle as i64).collect();
        let feat: Vec<u8> = hits.iter().map(|h| feature_code(h.feature)).collect();
        Ok((rows3(py, &closest)?, PyArray1::from_vec(py, tri), PyArray1::from_vec(py, feat)))
    }

    /// Per-point records, a dict of arrays as ``levelsets query`` writes them: ``distance``
    /// float32 (n,) (``signed_distance``'s bits), ``closest`` float32 (n, 3), ``triangle`` int32
    /// (n,), ``barycentric`` float32 (n, 3) of the closest point in that triangle, ``normal``
    /// float32 (n, 3) the triangle's unit normal, ``mesh`` int32 (n,) (0). ``fields`` picks some
    /// (default all).
    #[pyo3(signature = (points, fields = None))]
    fn query<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        fields: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let md = &self.inner;
        crate::query::query_dict(py, points, fields, |p, out| md.records(p, out))
    }

    /// Moves the structure to new positions of the same mesh's vertices (float32/float64 (n, 3),
    /// n the mesh's vertex count): the tree refit in O(n), rebuilt when its cost has grown past
    /// twice a fresh build's. Returns ``{"cost", "fresh_cost", "rebuilt"}``.
    fn refit<'py>(&mut self, py: Python<'py>, vertices: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let positions = crate::arrays::points(vertices, "vertices")?.as_slice().to_vec();
        if positions.len() != self.mesh.vertex_count() {
            return Err(PyValueError::new_err(format!(
                "vertices: the mesh has {} vertices, got {}",
                self.mesh.vertex_count(),
                positions.len()
            )));
        }
        let moved = geometry::Mesh { positions, triangles: self.mesh.triangles.clone() };
        let md = &mut self.inner;
        let report = py.detach(|| md.refit(&moved)).map_err(crate::mesh::value_error)?;
        self.mesh = std::sync::Arc::new(moved);
        crate::arrays::record_to_py(py, &report)
    }

    /// bool (n,): whether each point is inside the mesh (by the sign method in use).
    fn contains<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let pts = crate::arrays::points(points, "points")?;
        let p = pts.as_slice();
        let md = &self.inner;
        let inside: Vec<bool> = py.detach(|| p.par_iter().map(|q| md.inside(*q)).collect());
        Ok(PyArray1::from_vec(py, inside))
    }
}

/// A signed distance grid on a mesh's padded box: ``values`` float32 (nx, ny, nz), sample
/// (i, j, k) at ``origin + spacing·(i, j, k)``; ``vff`` float32 (nx, ny, nz, 3), the unit vector
/// to the nearest surface point, when asked for. Unpacks as ``values, origin, spacing``.
#[pyclass(name = "SdfGrid", module = "levelsets", frozen)]
pub struct PySdfGrid {
    pub grid: SdfGrid,
    values: Py<PyArrayDyn<f32>>,
    vff: Option<Py<PyArrayDyn<f32>>>,
    sign: String,
}

impl PySdfGrid {
    /// Wraps a baked grid; the numpy arrays are made once and shared by every access.
    pub fn new(py: Python<'_>, grid: SdfGrid, sign: String) -> PyResult<Self> {
        let d = grid.spec.dims;
        let dims = [d.x as usize, d.y as usize, d.z as usize];
        let values = shaped(py, grid.values.clone(), &dims)?.unbind();
        let vff = match &grid.vff {
            Some(v) => Some(shaped(py, bytemuck::cast_slice(v).to_vec(), &[dims[0], dims[1], dims[2], 3])?.unbind()),
            None => None,
        };
        Ok(PySdfGrid { grid, values, vff, sign })
    }
}

#[pymethods]
impl PySdfGrid {
    /// float32 (nx, ny, nz): φ at the samples, negative inside.
    #[getter]
    fn values(&self, py: Python<'_>) -> Py<PyArrayDyn<f32>> {
        self.values.clone_ref(py)
    }

    /// float32 (nx, ny, nz, 3) or None: the vector force field.
    #[getter]
    fn vff(&self, py: Python<'_>) -> Option<Py<PyArrayDyn<f32>>> {
        self.vff.as_ref().map(|v| v.clone_ref(py))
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

    /// (nx, ny, nz).
    #[getter]
    fn dims(&self) -> (u32, u32, u32) {
        let d = self.grid.spec.dims;
        (d.x, d.y, d.z)
    }

    /// The sign method the bake used.
    #[getter]
    fn sign(&self) -> &str {
        &self.sign
    }

    /// float32 (n,): φ interpolated at points (``"trilinear"`` or the study's ``"idw"``); NaN
    /// outside the grid.
    #[pyo3(signature = (points, interp = "trilinear"))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        interp: &str,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let interp: Interp = interp.parse().map_err(|e| PyValueError::new_err(format!("interp: {e}")))?;
        let pts = crate::arrays::points(points, "points")?;
        let p = pts.as_slice();
        let g = &self.grid;
        let out: Vec<f32> = py.detach(|| p.par_iter().map(|q| g.sample(*q, interp).unwrap_or(f32::NAN)).collect());
        Ok(vector(py, out))
    }

    fn __iter__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let me = slf.get();
        let t = (me.values.clone_ref(py), me.origin(py), me.spacing()).into_pyobject(py)?;
        t.call_method0("__iter__")
    }

    fn __repr__(&self) -> String {
        let d = self.grid.spec.dims;
        format!("SdfGrid({}x{}x{}, spacing {}, sign {})", d.x, d.y, d.z, self.grid.spec.spacing, self.sign)
    }
}

/// Refuses work needing more than `max_memory` bytes (default a quarter of physical memory)
/// before anything is allocated, as the CLI's `--max-memory` does.
pub fn check_memory(need: u128, max_memory: Option<u64>, what: &str) -> PyResult<()> {
    geometry::grid::spec::check_memory(need, max_memory).map_err(|e| {
        pyo3::exceptions::PyMemoryError::new_err(format!(
            "{what} {e} (max_memory; default a quarter of physical memory)"
        ))
    })
}

/// SPEC's grid on `m`'s padded box, the errors naming the argument at fault.
pub fn grid_spec(m: &geometry::Mesh, samples_x: u32, padding: Option<f32>) -> PyResult<GridSpec> {
    GridSpec::for_bounds(&m.bounds(), samples_x, padding).map_err(|e| {
        use geometry::grid::GridError;
        match e {
            GridError::TooFewSamples(_) | GridError::Overflow => PyValueError::new_err(format!("samples_x: {e}")),
            GridError::BadPadding(_) => PyValueError::new_err(format!("padding: {e}")),
            GridError::Flat => PyValueError::new_err(format!("{e}; give a padding")),
        }
    })
}

/// Bakes the exact signed distance grid of ``mesh`` on its box padded by ``padding`` mesh units on
/// every side (default 5 % of the largest side), ``samples_x`` samples along x and y, z in
/// proportion: the grid of ``levelsets sdf MESH --samples-x N``, bit for bit (CPU). A grid
/// needing more than ``max_memory`` bytes (default a quarter of physical memory) raises
/// ``MemoryError`` before anything is allocated.
#[pyfunction]
#[pyo3(signature = (mesh, samples_x = 64, padding = None, vff = false, sign = "auto", max_memory = None))]
pub fn sdf_grid(
    py: Python<'_>,
    mesh: &PyMesh,
    samples_x: u32,
    padding: Option<f32>,
    vff: bool,
    sign: &str,
    max_memory: Option<u64>,
) -> PyResult<PySdfGrid> {
    let sign = sign_method(sign)?;
    let m = mesh.mesh();
    let spec = grid_spec(m, samples_x, padding)?;
    check_memory(spec.bytes_needed(vff), max_memory, "the grid")?;
    let (grid, sign) = py.detach(|| {
        // As the CLI builds it: the tree for the grid's sample count (which of two equally
        // near points the VFF gives depends on the tree).
        let (topo, boundary) = geometry::EdgeCounts::with_boundary(m);
        let md = MeshDistance::for_queries(m, sign, &topo, boundary, spec.len().unwrap_or(usize::MAX));
        (bake(&md, spec, vff, &|_| {}), md.sign.to_string())
    });
    PySdfGrid::new(py, grid, sign)
}
