//! Per-point records for Python: `MeshDistance.query` and `levelsets.Scene` (meshes placed as
//! instances, the same records), each field an array as `levelsets query` writes it.

use crate::mesh::{PyMesh, value_error};
use geometry::MeshDistance;
use geometry::distance::record::PointRecord;
use geometry::scene::Scene;
use geometry::scene::file::SceneFile;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// The record fields, in the CLI's order.
pub const FIELDS: [&str; 6] = ["distance", "closest", "triangle", "barycentric", "normal", "mesh"];

/// The fields asked for (all when `None`), checked.
pub fn fields(asked: Option<Vec<String>>) -> PyResult<Vec<String>> {
    let asked = asked.unwrap_or_else(|| FIELDS.map(String::from).to_vec());
    if asked.is_empty() {
        return Err(PyValueError::new_err(format!("fields: name at least one of {}", FIELDS.join(", "))));
    }
    if let Some(bad) = asked.iter().find(|f| !FIELDS.contains(&f.as_str())) {
        return Err(PyValueError::new_err(format!("fields: unknown field '{bad}' (one of {})", FIELDS.join(", "))));
    }
    Ok(asked)
}

/// `fields` of the records `fill(points, out)` makes, as [`records_to_dict`] gives them; the
/// points are checked as every query's, the work done without the GIL.
pub fn query_dict<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    fields: Option<Vec<String>>,
    fill: impl Fn(&[glam::Vec3], &mut [PointRecord]) + Send + Sync,
) -> PyResult<Bound<'py, PyDict>> {
    let fields = self::fields(fields)?;
    let pts = crate::arrays::points(points, "points")?;
    let p = pts.as_slice();
    let recs = py.detach(|| {
        let mut out = vec![PointRecord::NONE; p.len()];
        fill(p, &mut out);
        out
    });
    records_to_dict(py, &recs, &fields)
}

/// One field of the records, flattened (made in parallel, without the GIL).
enum Column {
    F32(Vec<f32>, usize),
    I32(Vec<i32>),
}

/// The records as a dict of arrays: `distance` float32 (n,), `closest`, `barycentric`,
/// `normal` float32 (n, 3), `triangle`, `mesh` int32 (n,), as `levelsets query` writes them.
/// The arrays take over buffers filled on all threads.
pub fn records_to_dict<'py>(py: Python<'py>, recs: &[PointRecord], fields: &[String]) -> PyResult<Bound<'py, PyDict>> {
    use rayon::prelude::*;
    let columns: Vec<Column> = py.detach(|| {
        fields
            .iter()
            .map(|f| {
                let v3 = |get: fn(&PointRecord) -> glam::Vec3| {
                    let mut out = vec![0.0f32; 3 * recs.len()];
                    out.par_chunks_mut(3).zip(recs).for_each(|(o, r)| o.copy_from_slice(&get(r).to_array()));
                    Column::F32(out, 3)
                };
                match f.as_str() {
                    "distance" => Column::F32(recs.par_iter().map(|r| r.distance).collect(), 1),
                    "closest" => v3(|r| r.point),
                    "barycentric" => v3(|r| r.barycentric),
                    "normal" => v3(|r| r.normal),
                    "triangle" => Column::I32(recs.par_iter().map(|r| r.triangle as i32).collect()),
                    _ => Column::I32(recs.par_iter().map(|r| r.mesh as i32).collect()),
                }
            })
            .collect()
    });
    let d = PyDict::new(py);
    for (f, c) in fields.iter().zip(columns) {
        match c {
            Column::F32(v, 1) => d.set_item(f, PyArray1::from_vec(py, v))?,
            Column::F32(v, w) => d.set_item(f, PyArray1::from_vec(py, v).reshape([recs.len(), w])?)?,
            Column::I32(v) => d.set_item(f, PyArray1::from_vec(py, v))?,
        }
    }
    Ok(d)
}

/// Several meshes placed as instances, queried together: each point's record is the nearest
/// instance's (``mesh`` its index), its distance negative inside any instance.
///
/// ``Scene()`` starts empty; ``add(mesh, translate=, rotate=, scale=)`` places a mesh (scaled
/// and rotated, degrees X then Y then Z, about its box centre, then translated: ``collide``'s
/// placement) and returns the instance's index; a mesh added again shares its prepared tree.
/// ``Scene.load(path)`` reads a scene file as ``levelsets query`` does.
#[pyclass(name = "Scene", module = "levelsets")]
pub struct PyScene {
    inner: Scene,
    /// The meshes added, by identity, with their index in the scene.
    meshes: Vec<(Arc<geometry::Mesh>, u32)>,
    sign: Vec<String>,
}

#[pymethods]
impl PyScene {
    #[new]
    fn new() -> Self {
        PyScene { inner: Scene::new(), meshes: Vec::new(), sign: Vec::new() }
    }

    /// Reads a scene file (JSON: ``{"instances": [{"mesh": PATH, "translate": [..], "rotate":
    /// [..], "scale": s}, ...]}``, paths relative to the file).
    #[staticmethod]
    #[pyo3(signature = (path, sign = "auto"))]
    fn load(py: Python<'_>, path: std::path::PathBuf, sign: &str) -> PyResult<Self> {
        let method = crate::distance::sign_method(sign)?;
        let bytes = geometry::io::read_file(&path).map_err(value_error)?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|_| PyValueError::new_err(format!("{}: not UTF-8 text", path.display())))?;
        let dir = path.parent().unwrap_or(std::path::Path::new("."));
        let file =
            SceneFile::parse(text, dir).map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
        let mut s = PyScene::new();
        py.detach(|| -> PyResult<()> {
            for m in &file.meshes {
                let mesh = geometry::io::read_mesh(m).map_err(value_error)?;
                let md = MeshDistance::new(&mesh, method);
                s.sign.push(md.sign.to_string());
                s.meshes.push((Arc::new(mesh), s.inner.add_mesh(md)));
            }
            for &(m, placement) in &file.instances {
                s.inner.add_instance(s.meshes[m as usize].1, placement);
            }
            Ok(())
        })?;
        Ok(s)
    }

    /// Places ``mesh``; returns the instance's index. ``transform``, a 4×4 matrix (column
    /// vectors: a uniform scale times a rotation, then a translation), places it instead of
    /// ``translate``/``rotate``/``scale``. ``sign`` applies when the mesh is new to the scene.
    #[pyo3(signature = (mesh, transform = None, translate = [0.0; 3], rotate = [0.0; 3], scale = 1.0, sign = "auto"))]
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        py: Python<'_>,
        mesh: &PyMesh,
        transform: Option<[[f32; 4]; 4]>,
        translate: [f32; 3],
        rotate: [f32; 3],
        scale: f32,
        sign: &str,
    ) -> PyResult<u32> {
        let placement = match transform {
            Some(rows) => {
                let m = glam::Mat4::from_cols_array_2d(&rows).transpose();
                geometry::Placement::from_matrix(m, mesh.inner.bounds().centre())
                    .map_err(|e| PyValueError::new_err(e.to_string()))?
            }
            None => crate::collide::placement(scale, rotate, translate)?,
        };
        let method = crate::distance::sign_method(sign)?;
        let id = match self.meshes.iter().find(|(m, _)| Arc::ptr_eq(m, &mesh.inner)) {
            Some(&(_, id)) => id,
            None => {
                let m = mesh.inner.clone();
                let md = py.detach(|| MeshDistance::new(&m, method));
                self.sign.push(md.sign.to_string());
                let id = self.inner.add_mesh(md);
                self.meshes.push((m, id));
                id
            }
        };
        Ok(self.inner.add_instance(id, placement))
    }

    /// Moves instance ``index`` (its mesh's tree untouched: only the scene's top level).
    #[pyo3(signature = (index, translate = [0.0; 3], rotate = [0.0; 3], scale = 1.0))]
    fn set_placement(&mut self, index: usize, translate: [f32; 3], rotate: [f32; 3], scale: f32) -> PyResult<()> {
        let placement = crate::collide::placement(scale, rotate, translate)?;
        if index >= self.inner.instances().len() {
            return Err(PyValueError::new_err(format!(
                "index: no instance {index} (the scene has {})",
                self.inner.instances().len()
            )));
        }
        self.inner.set_placement(index as u32, placement);
        Ok(())
    }

    /// Number of instances.
    fn __len__(&self) -> usize {
        self.inner.instances().len()
    }

    /// The sign method of each mesh, in the order they were added.
    #[getter]
    fn sign(&self) -> Vec<String> {
        self.sign.clone()
    }

    /// Per-point records against the nearest instance, a dict of arrays (``fields``: any of
    /// distance, closest, triangle, barycentric, normal, mesh; default all).
    #[pyo3(signature = (points, fields = None))]
    fn query<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        fields: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if self.inner.instances().is_empty() {
            return Err(PyValueError::new_err("Scene.query: the scene has no instances (add a mesh first)"));
        }
        let scene = &self.inner;
        query_dict(py, points, fields, |p, out| scene.records(p, out))
    }

    fn __repr__(&self) -> String {
        format!("Scene({} meshes, {} instances)", self.inner.meshes().len(), self.inner.instances().len())
    }
}
