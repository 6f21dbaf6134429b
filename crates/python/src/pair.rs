//! `levelsets.MeshPair` and `levelsets.mesh_distance`: the distance between two meshes'
//! surfaces, B placed as `collide` places it, with the depth, deepest point and contacts where
//! the solids overlap: the dict `distance --json` prints.

use crate::arrays::record_to_py;
use crate::collide::{ms_since, placement};
use crate::distance::sign_method;
use crate::mesh::PyMesh;
use geometry::Placement;
use geometry::collide::pair::MeshPair;
use geometry::collide::record::{PairMs, PairRecord};
use glam::Vec3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::time::Instant;

/// `sweep` and `sweep_turn` (degrees, returned in radians) checked: a ValueError naming the one
/// that is not finite.
fn check_sweep(sweep: Option<[f32; 3]>, turn: Option<[f32; 3]>) -> PyResult<(Option<Vec3>, Option<Vec3>)> {
    use geometry::collide::placement::{checked_sweep, checked_sweep_turn};
    let py_err =
        |e: geometry::collide::placement::ArgumentError| PyValueError::new_err(format!("{}: {}", e.field, e.problem));
    let sweep = sweep.map(|s| checked_sweep(Vec3::from(s))).transpose().map_err(py_err)?;
    let turn = turn.map(|t| checked_sweep_turn(Vec3::from(t))).transpose().map_err(py_err)?;
    Ok((sweep, turn))
}

/// The record of one query, with its `toi` when swept (moved by `sweep`, turned by `turn`, either
/// or both), `sign`, and `ms.query`.
fn query_record(pair: &mut MeshPair, p: &Placement, sweep: Option<Vec3>, turn: Option<Vec3>) -> PairRecord {
    let tq = Instant::now();
    let report = pair.query(p);
    let toi = pair.swept(p, sweep, turn);
    report.record(pair.a().sign, toi, PairMs { build: None, query: ms_since(tq), total: None })
}

/// Two meshes prepared once (both trees and sign structures) for many placements of B, as a
/// physics loop or a sweep over poses queries them: each query reuses the trees, and the
/// distance starts from the last query's witness triangles.
#[pyclass(name = "MeshPair", module = "levelsets")]
pub struct PyMeshPair {
    inner: MeshPair,
    build_ms: f64,
}

#[pymethods]
impl PyMeshPair {
    /// ``occupancy=True`` also builds both meshes' occupancy cells: a slower build, after which
    /// queries of crossing meshes are faster (the same answers).
    #[new]
    #[pyo3(signature = (a, b, sign = "auto", occupancy = false))]
    fn new(py: Python<'_>, a: &PyMesh, b: &PyMesh, sign: &str, occupancy: bool) -> PyResult<Self> {
        let sign = sign_method(sign)?;
        let (ma, mb) = (a.mesh(), b.mesh());
        let t = Instant::now();
        let inner = py.detach(|| {
            let pair = MeshPair::new(ma, mb, sign);
            if occupancy { pair.with_occupancy() } else { pair }
        });
        Ok(PyMeshPair { inner, build_ms: ms_since(t) })
    }

    /// Milliseconds the trees took to build.
    #[getter]
    fn build_ms(&self) -> f64 {
        self.build_ms
    }

    /// The dict of ``distance A B --json`` for B placed so (``ms`` holds ``query`` only).
    #[pyo3(signature = (scale = 1.0, rotate = [0.0; 3], translate = [0.0; 3], sweep = None, sweep_turn = None))]
    fn query<'py>(
        &mut self,
        py: Python<'py>,
        scale: f32,
        rotate: [f32; 3],
        translate: [f32; 3],
        sweep: Option<[f32; 3]>,
        sweep_turn: Option<[f32; 3]>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = placement(scale, rotate, translate)?;
        let (sweep, turn) = check_sweep(sweep, sweep_turn)?;
        let pair = &mut self.inner;
        let v = py.detach(|| query_record(pair, &p, sweep, turn));
        record_to_py(py, &v)
    }

    /// The surfaces' exact distance alone (no depth or contacts), B placed so: the float.
    /// ``warm=False`` searches without the last query's witnesses (as a first query does).
    #[pyo3(signature = (scale = 1.0, rotate = [0.0; 3], translate = [0.0; 3], warm = true))]
    fn distance(
        &mut self,
        py: Python<'_>,
        scale: f32,
        rotate: [f32; 3],
        translate: [f32; 3],
        warm: bool,
    ) -> PyResult<f64> {
        let p = placement(scale, rotate, translate)?;
        let pair = &mut self.inner;
        Ok(py.detach(|| {
            if !warm {
                pair.forget_witnesses();
            }
            pair.distance(&p).distance
        }))
    }
}

/// B scaled about its box centre, rotated (degrees about X, then Y, then Z, about that centre)
/// and translated; ``sweep`` (x, y, z) also gives the time of impact ``toi`` of B moving by it
/// (``None`` when it never touches), ``sweep_turn`` (a rotation vector in degrees: axis times
/// angle, in the world, about B's box centre) that of B turning so over the same sweep, with or
/// without ``sweep``. Returns the dict of ``distance A B --json``.
#[pyfunction]
#[pyo3(signature = (a, b, scale = 1.0, rotate = [0.0; 3], translate = [0.0; 3], sweep = None, sign = "auto", sweep_turn = None))]
#[allow(clippy::too_many_arguments)]
pub fn mesh_distance<'py>(
    py: Python<'py>,
    a: &PyMesh,
    b: &PyMesh,
    scale: f32,
    rotate: [f32; 3],
    translate: [f32; 3],
    sweep: Option<[f32; 3]>,
    sign: &str,
    sweep_turn: Option<[f32; 3]>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = placement(scale, rotate, translate)?;
    let sign = sign_method(sign)?;
    let (sweep, turn) = check_sweep(sweep, sweep_turn)?;
    let (ma, mb) = (a.mesh(), b.mesh());
    let v = py.detach(|| {
        let t0 = Instant::now();
        let mut pair = MeshPair::new(ma, mb, sign);
        let build = ms_since(t0);
        let mut r = query_record(&mut pair, &p, sweep, turn);
        r.ms = PairMs { build: Some(build), total: Some(ms_since(t0)), ..r.ms };
        r
    });
    record_to_py(py, &v)
}
