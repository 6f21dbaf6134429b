//! `levelsets.diffcoords` and `levelsets.smooth`: differential coordinates and Taubin's filters
//! on the CPU, the CLI's `diffcoords` and `smooth --backend cpu`.

use crate::arrays::rows3;
use crate::mesh::PyMesh;
use geometry::smooth::laplacian::differential_coordinates;
use geometry::smooth::taubin::{Mode, Schedule, Smoother};
use geometry::{Adjacency, Mesh};
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;

/// float32 (n, 3): δ_i = v_i − the mean of v_i's one-ring neighbours (zero for an isolated
/// vertex), as ``levelsets diffcoords --values`` writes it.
#[pyfunction]
pub fn diffcoords<'py>(py: Python<'py>, mesh: &PyMesh) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let m = mesh.mesh();
    let d = py.detach(|| differential_coordinates(&m.positions, &Adjacency::from_mesh(m)));
    rows3(py, &d)
}

/// A new mesh after ``iterations`` of ``mode``: ``"shrink"`` (v − λδ), ``"inflate"`` (v + μδ,
/// then − λδ) or ``"taubin"`` (− λδ, then + μδ). ``lam`` and ``mu`` default as the CLI's
/// (shrink 0.5; inflate 0.25, 0.30; taubin 0.6307, 0.6732); ``schedule`` (e.g. ``"10x0.1,0.5"``:
/// λ per iteration) overrides ``lam``. Vertices keep their order; triangles are shared.
#[pyfunction]
#[pyo3(signature = (mesh, mode = "taubin", lam = None, mu = None, iterations = 10, schedule = None))]
pub fn smooth(
    py: Python<'_>,
    mesh: &PyMesh,
    mode: &str,
    lam: Option<f32>,
    mu: Option<f32>,
    iterations: usize,
    schedule: Option<&str>,
) -> PyResult<PyMesh> {
    let mode: Mode = mode.parse().map_err(|e| PyValueError::new_err(format!("mode: {e}")))?;
    let mu = mu.unwrap_or(mode.default_mu());
    let schedule = match schedule {
        Some(s) => s.parse::<Schedule>().map_err(|e| PyValueError::new_err(format!("schedule: {e}")))?,
        None => Schedule::constant(lam.unwrap_or(mode.default_lambda())),
    };
    for l in schedule.lambdas() {
        mode.check(l, mu).map_err(|e| PyValueError::new_err(format!("lam/mu: {e}")))?;
    }
    let m = mesh.mesh();
    let positions = py.detach(|| {
        let mut s = Smoother::new(&m.positions, Adjacency::from_mesh(m));
        s.run(mode, &schedule, mu, iterations);
        s.positions().to_vec()
    });
    Ok(PyMesh { inner: Arc::new(Mesh { positions, triangles: m.triangles.clone() }) })
}
