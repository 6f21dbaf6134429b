//! `levelsets.sample_points` and `levelsets.sample_sdf`: surface samples, and DeepSDF-style
//! training samples with exact signed distances.

use crate::arrays::{rows3, shaped, vector};
use crate::distance::check_memory;
use crate::mesh::PyMesh;
use geometry::distance::samples::{Normalize, SampleOptions, sample_sdf as sample};
use geometry::mesh::sample::sample_surface;
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Two float32 (n, 3) arrays.
type Rows3Pair<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>);

/// ``(points, normals)``, float32 (n, 3) each: ``n`` points uniform on the surface (triangles
/// chosen by area) with their triangles' unit normals; ``levelsets sample-points`` for a seed.
#[pyfunction]
#[pyo3(signature = (mesh, n, seed = 0))]
pub fn sample_points<'py>(py: Python<'py>, mesh: &PyMesh, n: usize, seed: u64) -> PyResult<Rows3Pair<'py>> {
    if n == 0 {
        return Err(PyValueError::new_err("n: must be at least 1"));
    }
    check_memory(n as u128 * 24, None, "the samples")?;
    let m = mesh.mesh();
    let pts = py.detach(|| sample_surface(m, n, seed));
    if pts.is_empty() {
        return Err(PyValueError::new_err("mesh: zero surface area"));
    }
    let (p, nr): (Vec<_>, Vec<_>) = pts.into_iter().unzip();
    Ok((rows3(py, &p)?, rows3(py, &nr)?))
}

/// DeepSDF-style samples with exact signed distances, in the normalised frame
/// (x_n = (x + offset)·scale): ⌊near·n⌋ surface points perturbed by Gaussian noise (half with
/// ``sigma[0]``, half ``sigma[1]``, normalised units), the rest uniform in [−1, 1]³. Returns the
/// dict of arrays ``levelsets sample-sdf`` writes: ``pos`` and ``neg`` float32 (k, 4) = x, y, z,
/// sdf; ``scale`` (float32 ()), ``offset`` (float32 (3,)); with ``closest``, ``pos_closest``,
/// ``pos_normals``, ``neg_closest``, ``neg_normals`` float32 (k, 3).
#[pyfunction]
#[pyo3(signature = (mesh, n = 250_000, near = 0.95, sigma = (0.05, 0.0158), normalize = "sphere", seed = 0, closest = false))]
#[allow(clippy::too_many_arguments)]
pub fn sample_sdf<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    n: usize,
    near: f32,
    sigma: (f32, f32),
    normalize: &str,
    seed: u64,
    closest: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let normalize: Normalize = normalize.parse().map_err(|e| PyValueError::new_err(format!("normalize: {e}")))?;
    let o = SampleOptions { n, near, sigmas: [sigma.0, sigma.1], normalize, seed, closest };
    o.check().map_err(|e| PyValueError::new_err(e.replacen(' ', ": ", 1)))?;
    check_memory(o.bytes_needed(), None, "the samples")?;
    let m = mesh.mesh();
    let (d, scale, offset) = py.detach(|| {
        let r = sample(m, &o);
        (r.split(), r.scale, r.offset)
    });
    let out = PyDict::new(py);
    let (kp, kn) = (d.pos.len() / 4, d.neg.len() / 4);
    out.set_item("pos", shaped(py, d.pos, &[kp, 4])?)?;
    out.set_item("neg", shaped(py, d.neg, &[kn, 4])?)?;
    out.set_item("scale", shaped(py, vec![scale], &[])?)?;
    out.set_item("offset", vector(py, offset.to_array().to_vec()))?;
    if closest {
        out.set_item("pos_closest", shaped(py, d.pos_closest, &[kp, 3])?)?;
        out.set_item("pos_normals", shaped(py, d.pos_normals, &[kp, 3])?)?;
        out.set_item("neg_closest", shaped(py, d.neg_closest, &[kn, 3])?)?;
        out.set_item("neg_normals", shaped(py, d.neg_normals, &[kn, 3])?)?;
    }
    Ok(out)
}
