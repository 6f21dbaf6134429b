//! `levelsets.Mesh`: a triangle mesh, from a file or from numpy arrays.

use crate::arrays::{record_to_py, rows3, triangles};
use geometry::Mesh;
use geometry::io::{Format, parse_mesh, read_mesh, write_mesh};
use geometry::mesh::info::MeshInfo;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// A triangle mesh: float32 vertex positions and counter-clockwise (seen from outside) triangles.
///
/// ``Mesh(vertices, faces)`` takes a float32 or float64 array of shape (n, 3) and an integer
/// array of shape (m, 3); ``Mesh.load(path)`` reads OBJ, OFF, PLY or STL as the CLI does.
#[pyclass(name = "Mesh", module = "levelsets", frozen)]
pub struct PyMesh {
    pub inner: Arc<Mesh>,
}

impl PyMesh {
    pub fn mesh(&self) -> &Mesh {
        &self.inner
    }
}

/// `m` with bit-identical vertices merged and the orientation mended, as asked.
fn mended(mut m: Mesh, merge: bool, orient: bool) -> Mesh {
    if merge {
        m = m.merged_duplicates().0;
    }
    if orient {
        m = geometry::mesh::orient::orient_consistently(&m).0;
    }
    m
}

/// A geometry error as a Python `ValueError`.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

#[pymethods]
impl PyMesh {
    #[new]
    fn new(vertices: &Bound<'_, PyAny>, faces: &Bound<'_, PyAny>) -> PyResult<Self> {
        let positions = crate::arrays::points(vertices, "vertices")?.as_slice().to_vec();
        let tris = triangles(faces, "faces", positions.len())?;
        let mesh = Mesh::new(positions, tris).map_err(|e| PyValueError::new_err(format!("Mesh: {e}")))?;
        Ok(PyMesh { inner: Arc::new(mesh) })
    }

    /// Reads a mesh file (.obj, .off, .ply, .stl). ``merge`` joins vertices with bit-identical
    /// positions (STL files need it to be closed); ``orient`` turns triangles to a consistent,
    /// outward orientation: the CLI's ``--merge`` and ``--orient``.
    #[staticmethod]
    #[pyo3(signature = (path, merge = false, orient = false))]
    fn load(py: Python<'_>, path: PathBuf, merge: bool, orient: bool) -> PyResult<Self> {
        if !path.exists() {
            return Err(PyFileNotFoundError::new_err(format!("{}: no such file", path.display())));
        }
        let mesh = py.detach(|| read_mesh(&path).map(|m| mended(m, merge, orient)));
        Ok(PyMesh { inner: Arc::new(mesh.map_err(value_error)?) })
    }

    /// Parses the bytes of a mesh file; ``name`` (a file name such as ``"bunny.obj"``) gives the
    /// format by its extension and names the file in errors. ``merge`` and ``orient`` as in
    /// :meth:`load`.
    #[staticmethod]
    #[pyo3(signature = (data, name, merge = false, orient = false))]
    fn from_bytes(py: Python<'_>, data: &[u8], name: PathBuf, merge: bool, orient: bool) -> PyResult<Self> {
        let mesh = py.detach(|| {
            let format = Format::from_path(&name)?;
            parse_mesh(data, format).map_err(|e| e.in_file(&name)).map(|m| mended(m, merge, orient))
        });
        Ok(PyMesh { inner: Arc::new(mesh.map_err(value_error)?) })
    }

    /// Writes the mesh (.obj, .ply or .stl by the extension).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| write_mesh(&path, &self.inner, None)).map_err(value_error)
    }

    /// float32 (n, 3): the vertex positions (a copy).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        rows3(py, &self.inner.positions)
    }

    /// uint32 (m, 3): the triangles' vertex indices (a copy).
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        let flat: Vec<u32> = self.inner.triangles.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.triangles.len(), 3])
    }

    /// Number of vertices.
    #[getter]
    fn vertex_count(&self) -> usize {
        self.inner.vertex_count()
    }

    /// Number of triangles.
    #[getter]
    fn face_count(&self) -> usize {
        self.inner.triangle_count()
    }

    /// What ``levelsets info --json`` reports, as a dict: counts, closedness, boundary and
    /// non-manifold edges, components, degenerate and duplicate faces, self-intersecting pairs,
    /// volume, area, Euler characteristic, genus (None when open), bbox.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mesh = &self.inner;
        let v = py.detach(|| MeshInfo::of(mesh));
        record_to_py(py, &v)
    }

    fn __repr__(&self) -> String {
        format!("Mesh({} vertices, {} faces)", self.inner.vertex_count(), self.inner.triangle_count())
    }
}
