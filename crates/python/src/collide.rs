//! `levelsets.MeshCollider` and `levelsets.SdfCollider`: contact of a moving mesh B with a central
//! mesh A, by the meshes and by A's grid; each query returns the dict `collide --json` prints.

use crate::arrays::record_to_py;
use crate::distance::{check_memory, sign_method};
use crate::mesh::PyMesh;
use geometry::collide::force::exact_penalty;
use geometry::collide::mesh::{MeshCollider, MeshContact};
use geometry::collide::record::{CollideRecord, DistanceRecord, ForceRecord, SdfRun, Total};
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::grid::corner_table::CornerTable;
use geometry::{GridSpec, Mesh, MeshDistance, Placement};
use glam::Vec3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The placement the CLI's `--scale`, `--rotate`, `--translate` make, checked the same way.
pub(crate) fn placement(scale: f32, rotate: [f32; 3], translate: [f32; 3]) -> PyResult<Placement> {
    Placement::checked(scale, Vec3::from(rotate), Vec3::from(translate))
        .map_err(|e| PyValueError::new_err(format!("{}: {}", e.field, e.problem)))
}

fn check_k(k: f32) -> PyResult<()> {
    geometry::collide::placement::checked_k(k)
        .map(|_| ())
        .map_err(|e| PyValueError::new_err(format!("{}: {}", e.field, e.problem)))
}

/// Milliseconds since `t`.
pub(crate) fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Contact of B with A by the meshes themselves: B's vertices inside A, A's inside B, and
/// whether the surfaces cross; the penalty force from A's exact distances.
#[pyclass(name = "MeshCollider", module = "levelsets")]
pub struct PyMeshCollider {
    inner: MeshCollider,
    b: Arc<Mesh>,
    build_ms: f64,
}

#[pymethods]
impl PyMeshCollider {
    #[new]
    #[pyo3(signature = (a, b, sign = "auto"))]
    fn new(py: Python<'_>, a: &PyMesh, b: &PyMesh, sign: &str) -> PyResult<Self> {
        let sign = sign_method(sign)?;
        let t = Instant::now();
        let inner = py.detach(|| MeshCollider::new(a.mesh(), b.mesh(), sign));
        Ok(PyMeshCollider { inner, b: b.inner.clone(), build_ms: ms_since(t) })
    }

    /// B scaled about its box centre, rotated (degrees about X, then Y, then Z, about that
    /// centre) and translated: the dict of ``collide A B --method mesh --json`` (keys ``mesh``,
    /// ``aabb_overlap``, ``distance``, ``force``, ``ms``); ``indices`` adds the inside vertices' indices.
    #[pyo3(signature = (scale = 1.0, rotate = [0.0; 3], translate = [0.0; 3], k = 1.0, indices = false))]
    fn query<'py>(
        &mut self,
        py: Python<'py>,
        scale: f32,
        rotate: [f32; 3],
        translate: [f32; 3],
        k: f32,
        indices: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = placement(scale, rotate, translate)?;
        check_k(k)?;
        let (mc, b, build) = (&mut self.inner, &self.b, self.build_ms);
        let v = py.detach(|| {
            let t0 = Instant::now();
            let mut c = MeshContact::default();
            mc.query(&p, &mut c);
            let ms = ms_since(t0);
            let mesh = Some(c.record(mc.a().sign, indices, ms, build));
            let td = Instant::now();
            let distance = mc.distance(&p).map(|hit| DistanceRecord::new(&hit, ms_since(td)));
            let b_world: Vec<Vec3> = mc.b_world().collect();
            let f = exact_penalty(mc.a(), &b_world, &c.b_in_a, k, b, &p);
            let force = Some(ForceRecord::new(&f, k, "exact"));
            let ms = Total { total: ms_since(t0) };
            CollideRecord { mesh, distance, sdf: None, aabb_overlap: c.aabb_overlap, force, ms }
        });
        record_to_py(py, &v)
    }
}

/// Contact of B with A by A's signed distance grid (baked once, with its force field): B's
/// vertices where the interpolated φ is negative, and the penalty force F = −k·φ·VFF. With
/// ``narrow_band=K`` A's grid is sparse (``collide --narrow-band K``): exact within K samples of
/// the surface, so ``samples_x`` can reach 1024 and more; the force's direction is φ's gradient
/// (the exact one deeper than the band).
#[pyclass(name = "SdfCollider", module = "levelsets")]
pub struct PySdfCollider {
    inner: Grid,
    bake_ms: f64,
    dims: [u32; 3],
    narrow_band: Option<f32>,
}

/// A's grid as the collider holds it.
enum Grid {
    Dense(Box<SdfCollider>),
    Sparse(Box<geometry::collide::sparse::SparseSdfCollider>),
}

#[pymethods]
impl PySdfCollider {
    /// Bakes A's grid as ``collide --method sdf`` does (``samples_x``, ``padding`` in mesh units,
    /// default 5 % of the largest side; ``sign``; ``narrow_band`` as ``--narrow-band``), on the CPU.
    #[new]
    #[pyo3(signature = (a, b, samples_x = 64, padding = None, sign = "auto", max_memory = None, narrow_band = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        a: &PyMesh,
        b: &PyMesh,
        samples_x: u32,
        padding: Option<f32>,
        sign: &str,
        max_memory: Option<u64>,
        narrow_band: Option<f32>,
    ) -> PyResult<Self> {
        use geometry::grid::sparse::bake::{fill, plan, plan_bytes, prepare};
        let sign = sign_method(sign)?;
        let ma = a.mesh();
        let spec = GridSpec::for_bounds(&ma.bounds(), samples_x, padding)
            .map_err(|e| PyValueError::new_err(format!("samples_x/padding: {e}")))?;
        let t = Instant::now();
        let inner = match narrow_band {
            Some(k) => {
                if !(k.is_finite() && k >= 2.0) {
                    return Err(PyValueError::new_err(format!("narrow_band: at least 2 samples, got {k}")));
                }
                check_memory(plan_bytes(&spec, geometry::grid::sparse::BRICK), max_memory, "A's brick signs")?;
                let (md, p) = py.detach(|| {
                    let md = MeshDistance::new(ma, sign);
                    let p = plan(&md, spec, geometry::grid::sparse::BRICK, k * spec.spacing);
                    (prepare(md, &p), p)
                });
                check_memory(p.bytes_needed(), max_memory, "A's stored bricks")?;
                Grid::Sparse(Box::new(py.detach(|| {
                    let g = std::sync::Arc::new(fill(&md, p, &|_| {}));
                    geometry::collide::sparse::SparseSdfCollider::new(g, std::sync::Arc::new(md), b.mesh())
                })))
            }
            None => {
                check_memory(spec.bytes_needed(true) + CornerTable::bytes_for(&spec), max_memory, "A's grid")?;
                Grid::Dense(Box::new(py.detach(|| {
                    let md = MeshDistance::new(ma, sign);
                    SdfCollider::new(bake(&md, spec, true, &|_| {}), ma.bounds(), b.mesh())
                })))
            }
        };
        Ok(PySdfCollider { inner, bake_ms: ms_since(t), dims: spec.dims.to_array(), narrow_band })
    }

    /// The dict of ``collide A B --method sdf --json --backend cpu`` (keys ``sdf``,
    /// ``aabb_overlap``, ``force``, ``ms``); ``interp`` is ``"trilinear"`` or ``"idw"``.
    #[pyo3(signature = (scale = 1.0, rotate = [0.0; 3], translate = [0.0; 3], interp = "trilinear", k = 1.0, indices = false))]
    #[allow(clippy::too_many_arguments)]
    fn query<'py>(
        &mut self,
        py: Python<'py>,
        scale: f32,
        rotate: [f32; 3],
        translate: [f32; 3],
        interp: &str,
        k: f32,
        indices: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = placement(scale, rotate, translate)?;
        check_k(k)?;
        let interp: Interp = interp.parse().map_err(|e| PyValueError::new_err(format!("interp: {e}")))?;
        if self.narrow_band.is_some() && interp != Interp::Trilinear {
            return Err(PyValueError::new_err("interp: a sparse grid (narrow_band) is looked up trilinearly only"));
        }
        let (sc, bake_ms, dims, narrow_band) = (&mut self.inner, self.bake_ms, self.dims, self.narrow_band);
        let v = py.detach(|| {
            let t0 = Instant::now();
            let mut c = SdfContact::default();
            match sc {
                Grid::Dense(sc) => sc.query(&p, interp, k, &mut c),
                Grid::Sparse(sc) => sc.query(&p, k, &mut c),
            }
            let ms = ms_since(t0);
            let run = SdfRun {
                ms,
                bake_ms,
                cached: false,
                gpu_setup_ms: 0.0,
                interp,
                backend: "cpu".into(),
                dims,
                narrow_band,
            };
            CollideRecord {
                mesh: None,
                distance: None,
                sdf: Some(c.record(indices, run)),
                aabb_overlap: c.aabb_overlap,
                force: Some(ForceRecord::new(&c.summary(), k, "sdf")),
                ms: Total { total: ms_since(t0) },
            }
        });
        record_to_py(py, &v)
    }
}
