//! The `levelsets._levelsets` extension module: levelsets' geometry crate for Python, numpy in
//! and out. It wraps; the computing is the geometry crate's, so every value equals the CLI's.
//! Long calls release the GIL and run on all cores (rayon; `RAYON_NUM_THREADS` caps them).
//!
//! # Map
//! | module | Python names |
//! |---|---|
//! | `mesh` | `Mesh` (load, build from arrays, save, info) |
//! | `distance` | `MeshDistance`, `SdfGrid`, `sdf_grid`; the memory guard and sign names |
//! | `collide` | `MeshCollider`, `SdfCollider`; the placement's checks |
//! | `query` | `Scene`; the per-point records as dicts of arrays (`MeshDistance.query`) |
//! | `pair` | `MeshPair`, `mesh_distance` |
//! | `sparse` | `SparseSdf`, `sparse_sdf` (narrow-band grids) |
//! | `smooth` | `diffcoords`, `smooth` |
//! | `samples` | `sample_points`, `sample_sdf` |
//! | `arrays` | numpy in and out, JSON records to dicts |

mod arrays;
mod collide;
mod distance;
mod mesh;
mod pair;
mod query;
mod samples;
mod smooth;
mod sparse;

use pyo3::prelude::*;

/// mimalloc for the module's own allocations, as the CLI has it: the system allocator hands
/// large freed blocks back to the kernel and each build's arrays fault their pages in afresh.
/// Arrays handed to numpy keep their Rust owner, so they are freed by the same allocator.
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[pymodule]
fn _levelsets(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<mesh::PyMesh>()?;
    m.add_class::<distance::PyMeshDistance>()?;
    m.add_class::<distance::PySdfGrid>()?;
    m.add_class::<collide::PyMeshCollider>()?;
    m.add_class::<collide::PySdfCollider>()?;
    m.add_function(wrap_pyfunction!(distance::sdf_grid, m)?)?;
    m.add_class::<sparse::PySparseSdf>()?;
    m.add_function(wrap_pyfunction!(sparse::sparse_sdf, m)?)?;
    m.add_class::<query::PyScene>()?;
    m.add_class::<pair::PyMeshPair>()?;
    m.add_function(wrap_pyfunction!(pair::mesh_distance, m)?)?;
    m.add_function(wrap_pyfunction!(smooth::diffcoords, m)?)?;
    m.add_function(wrap_pyfunction!(smooth::smooth, m)?)?;
    m.add_function(wrap_pyfunction!(samples::sample_points, m)?)?;
    m.add_function(wrap_pyfunction!(samples::sample_sdf, m)?)?;
    Ok(())
}
