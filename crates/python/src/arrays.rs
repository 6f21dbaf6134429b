//! numpy in and out: inputs checked (shape, dtype, finite values, index range) with a
//! `ValueError` that names the argument; float32 C-contiguous points borrowed without a copy.

use glam::Vec3;
use numpy::{
    PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArray2, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The shape of an array as Python prints it: `(3, 4)`.
fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// `obj` as a numpy array; anything else (a list, a tuple) through `numpy.asarray(obj, dtype)`.
fn as_ndarray<'py>(obj: &Bound<'py, PyAny>, name: &str, dtype: &str) -> PyResult<Bound<'py, PyUntypedArray>> {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        return Ok(a.clone());
    }
    let np = obj.py().import("numpy")?;
    let a = np
        .call_method1("asarray", (obj, dtype))
        .map_err(|e| PyValueError::new_err(format!("{name}: not convertible to a numpy array ({e})")))?;
    Ok(a.cast_into::<PyUntypedArray>()?)
}

/// Checks that `a` has shape (n, width).
fn check_rows(a: &Bound<'_, PyUntypedArray>, name: &str, width: usize) -> PyResult<usize> {
    let shape = a.shape();
    if shape.len() != 2 || shape[1] != width {
        return Err(PyValueError::new_err(format!(
            "{name}: expected an array of shape (n, {width}), got shape {}",
            shape_str(shape)
        )));
    }
    Ok(shape[0])
}

/// Points given to a query: borrowed from a float32 C-contiguous array, or copied from any other
/// float32/float64 layout.
pub enum Points<'py> {
    /// The caller's own memory.
    Borrowed(PyReadonlyArray2<'py, f32>),
    /// A converted copy.
    Owned(Vec<Vec3>),
}

impl Points<'_> {
    /// The points.
    pub fn as_slice(&self) -> &[Vec3] {
        match self {
            Points::Borrowed(a) => bytemuck::cast_slice(a.as_slice().expect("checked contiguous")),
            Points::Owned(v) => v,
        }
    }
}

/// Reads a float32/float64 (n, 3) array of finite values named `name`.
pub fn points<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Points<'py>> {
    let a = as_ndarray(obj, name, "float64")?;
    let n = check_rows(&a, name, 3)?;
    let points = if let Ok(f) = a.cast::<PyArray2<f32>>() {
        let ro = f.readonly();
        // Borrowed only where the bytes are Vec3s as they lie: C order, f32-aligned.
        if ro.as_slice().is_ok_and(|s| bytemuck::try_cast_slice::<f32, Vec3>(s).is_ok()) {
            Points::Borrowed(ro)
        } else {
            Points::Owned(ro.as_array().rows().into_iter().map(|r| Vec3::new(r[0], r[1], r[2])).collect())
        }
    } else if let Ok(d) = a.cast::<PyArray2<f64>>() {
        let ro = d.readonly();
        let v = ro.as_array();
        let mut out = Vec::with_capacity(n);
        out.extend(v.rows().into_iter().map(|r| Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32)));
        Points::Owned(out)
    } else {
        return Err(PyValueError::new_err(format!(
            "{name}: expected float32 or float64 values, got dtype {}",
            a.dtype().str()?
        )));
    };
    if let Some(k) = points.as_slice().iter().position(|p| !p.is_finite()) {
        return Err(PyValueError::new_err(format!("{name}: row {k} is not finite ({})", points.as_slice()[k])));
    }
    Ok(points)
}

/// Reads an integer (m, 3) array of vertex indices named `name`, each in [0, vertices).
pub fn triangles(obj: &Bound<'_, PyAny>, name: &str, vertices: usize) -> PyResult<Vec<[u32; 3]>> {
    let a = as_ndarray(obj, name, "int64")?;
    check_rows(&a, name, 3)?;
    let kind = a.dtype().kind();
    if kind != b'i' && kind != b'u' {
        return Err(PyValueError::new_err(format!(
            "{name}: expected integer vertex indices, got dtype {}",
            a.dtype().str()?
        )));
    }
    // Any integer width: read as int64 (numpy's own cast; exact for every index a mesh can have).
    let wide = a.call_method1("astype", ("int64",))?;
    let wide = wide.cast::<PyArray2<i64>>()?.readonly();
    let mut out = Vec::with_capacity(wide.shape()[0]);
    for (t, r) in wide.as_array().rows().into_iter().enumerate() {
        let mut tri = [0u32; 3];
        for (c, &i) in r.iter().enumerate() {
            if i < 0 || i as u64 >= vertices as u64 {
                return Err(PyValueError::new_err(format!(
                    "{name}: row {t} refers to vertex {i}, but there are {vertices} vertices"
                )));
            }
            tri[c] = i as u32;
        }
        out.push(tri);
    }
    Ok(out)
}

/// A float32 (n,) array that takes over `values`' buffer.
pub fn vector<'py>(py: Python<'py>, values: Vec<f32>) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_vec(py, values)
}

/// A float32 (n, 3) array of `v`.
pub fn rows3<'py>(py: Python<'py>, v: &[Vec3]) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let flat: Vec<f32> = bytemuck::cast_slice(v).to_vec();
    PyArray1::from_vec(py, flat).reshape([v.len(), 3])
}

/// A float32 array of `shape` that takes over `flat` (its length is the shape's product).
pub fn shaped<'py>(py: Python<'py>, flat: Vec<f32>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    PyArray1::from_vec(py, flat).reshape(shape)
}

/// A record (`geometry::collide::record`) as the dict the CLI's `--json` prints.
pub fn record_to_py<'py, T: serde::Serialize>(py: Python<'py>, record: &T) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(record).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

/// serde_json's value as the matching Python object (dicts, lists, floats, ints, bools, None), so
/// a result has the keys and nesting of the CLI's `--json` output.
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::types::{PyDict, PyList};
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (_, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            PyList::new(py, a.iter().map(|x| json_to_py(py, x)).collect::<PyResult<Vec<_>>>()?)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}
