//! `levelsets.mesh_distance`: the distance between two meshes' surfaces, B placed as `collide`
//! places it, with the depth, deepest point and contacts where the solids overlap: the dict
//! `distance --json` prints.

use crate::arrays::json_to_py;
use crate::collide::placement;
use crate::distance::sign_method;
use crate::mesh::PyMesh;
use geometry::collide::pair::{MeshPair, hit_record};
use glam::Vec3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde_json::{Value, json};
use std::time::Instant;

/// B scaled about its box centre, rotated (degrees about X, then Y, then Z, about that centre)
/// and translated; ``sweep`` (x, y, z) also gives the time of impact ``toi`` of B moving by it
/// (``None`` when it never touches). Returns the dict of ``distance A B --json``.
#[pyfunction]
#[pyo3(signature = (a, b, scale = 1.0, rotate = [0.0; 3], translate = [0.0; 3], sweep = None, sign = "auto"))]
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
) -> PyResult<Bound<'py, PyAny>> {
    let p = placement(scale, rotate, translate)?;
    let sign = sign_method(sign)?;
    let sweep = sweep.map(Vec3::from);
    if sweep.is_some_and(|s| !s.is_finite()) {
        return Err(PyValueError::new_err("sweep: not finite"));
    }
    let (ma, mb) = (a.mesh(), b.mesh());
    let t0 = Instant::now();
    let (record, pair_sign, build) = py.detach(|| {
        let mut pair = MeshPair::new(ma, mb, sign);
        let build = t0.elapsed().as_secs_f64() * 1e3;
        let tq = Instant::now();
        let mut v = pair.query(&p).record();
        if let Some(s) = sweep {
            let toi = pair.time_of_impact(&p, s);
            v["toi"] = toi.map_or(Value::Null, |(t, _)| json!(t));
            if let Some((_, hit)) = toi {
                v["toi_closest"] = hit_record(&hit);
            }
        }
        let query = tq.elapsed().as_secs_f64() * 1e3;
        v["ms"] = json!({"build": build, "query": query, "total": t0.elapsed().as_secs_f64() * 1e3});
        (v, pair.a().sign.to_string(), build)
    });
    let _ = build;
    let mut record = record;
    record["sign"] = json!(pair_sign);
    json_to_py(py, &record)
}
