//! A's structures for the frame's queries, built from one version of A (and B) in the
//! background: the grid and its VFF (on the window's GPU when it has a real one), or a sparse
//! narrow-band grid for resolutions a dense one cannot hold, the mesh method's collider and the
//! pair for distances and contacts.

use geometry::collide::mesh::MeshCollider;
use geometry::collide::pair::MeshPair;
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::collide::sparse::SparseSdfCollider;
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::sign::SignMethod;
use geometry::{GridSpec, Mesh, MeshDistance, Placement, SdfGrid};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A's structures for collisions, built from one version of A.
pub struct Built {
    /// The version of A they were built from (the grid's).
    pub version: u64,
    /// The version of A the mesh method's and the pair's trees follow: refit to every smoothing
    /// step ([`Built::refit`]) while the grid re-bakes in the background.
    pub mesh_version: u64,
    /// A's grid (with its VFF, or sparse) and B, ready for per-vertex lookups.
    pub sdf: SdfMethod,
    /// Both meshes, ready for the mesh method.
    pub mesh: MeshCollider,
    /// Both meshes, ready for the distance, depth and contacts.
    pub pair: MeshPair,
    /// How long the build took, milliseconds.
    pub ms: f64,
}

/// The SDF method's grid: dense with its VFF, or sparse (exact in a narrow band).
pub enum SdfMethod {
    /// A dense grid and its VFF.
    Dense(Box<SdfCollider>),
    /// A sparse grid, with the slice last drawn from it (a dense layer, remade when the slice moves).
    Sparse(Box<SparseSdfCollider>, Mutex<Option<(usize, u32, Arc<SdfGrid>)>>),
}

/// The longest side, in samples, of a slice drawn from a sparse grid (every few samples beyond).
const SLICE_SIDE: u32 = 256;

impl SdfMethod {
    /// Tests B placed by `placement` (trilinear), elasticity `k`.
    pub fn query(&mut self, placement: &Placement, k: f32, out: &mut SdfContact) {
        match self {
            SdfMethod::Dense(c) => c.query(placement, Interp::Trilinear, k, out),
            SdfMethod::Sparse(c, _) => c.query(placement, k, out),
        }
    }

    /// Trilinear φ at `p` (None outside the grid).
    pub fn sample(&self, p: glam::Vec3) -> Option<f32> {
        match self {
            SdfMethod::Dense(c) => c.grid().trilinear(p),
            SdfMethod::Sparse(c, _) => c.grid().sample(p),
        }
    }

    /// The grid in a few words: its samples and, when sparse, the bricks stored and the bytes.
    pub fn describe(&self) -> String {
        match self {
            SdfMethod::Dense(c) => {
                let d = c.grid().spec.dims;
                format!("{}×{}×{} samples, dense", d.x, d.y, d.z)
            }
            SdfMethod::Sparse(c, _) => {
                let g = c.grid();
                let d = g.spec.dims;
                let mib = g.bytes() as f64 / (1u64 << 20) as f64;
                format!(
                    "{}×{}×{} samples, {} of {} bricks stored ({mib:.0} MiB)",
                    d.x,
                    d.y,
                    d.z,
                    g.stored(),
                    g.tile_sign.len()
                )
            }
        }
    }

    /// Runs `f` on the grid a slice at `at` is drawn from: the dense grid itself, or the sparse
    /// grid's layer there as a dense grid (at most [`SLICE_SIDE`] samples a side, its VFF from
    /// φ's gradient).
    pub fn with_slice<R>(&self, at: crate::slice::SliceAt, f: impl FnOnce(&SdfGrid) -> R) -> R {
        match self {
            SdfMethod::Dense(c) => f(c.grid()),
            SdfMethod::Sparse(c, last) => {
                let g = c.grid();
                let d = g.spec.dims.to_array();
                let layer = ((d[at.axis] - 1) as f32 * at.t).round() as u32;
                let mut cache = last.lock().unwrap_or_else(|e| e.into_inner());
                let layer_grid = match cache.as_ref() {
                    Some((axis, l, grid)) if *axis == at.axis && *l == layer => grid.clone(),
                    _ => {
                        let side = (0..3).filter(|&k| k != at.axis).map(|k| d[k]).max().unwrap_or(1);
                        let grid = Arc::new(g.layer(at.axis, layer, side.div_ceil(SLICE_SIDE)));
                        *cache = Some((at.axis, layer, grid.clone()));
                        grid
                    }
                };
                drop(cache);
                f(&layer_grid)
            }
        }
    }
}

impl Built {
    /// Builds everything for `a` and `b` (`version` is A's), the grid at `samples_x` along x on
    /// `gpu` when given (the CPU when it fails), dense, or sparse with a band of `narrow_band`
    /// samples; `done` counts the dense CPU bake's rows, or the sparse bake's bricks in
    /// thousandths. `None` when A's box cannot hold such a grid.
    pub fn build(
        a: &Mesh,
        b: &Mesh,
        version: u64,
        (samples_x, narrow_band): (u32, Option<f32>),
        gpu: Option<&compute::GpuContext>,
        done: &AtomicUsize,
    ) -> Option<Built> {
        let t0 = Instant::now();
        let md = MeshDistance::new(a, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&a.bounds(), samples_x, None).ok()?;
        let sdf = match narrow_band {
            Some(k) => {
                use geometry::grid::sparse::bake::{fill_values, plan, prepare};
                let p = plan(&md, spec, geometry::grid::sparse::BRICK, k * spec.spacing);
                let md = if gpu.is_some() { md } else { prepare(md, &p) };
                let n = p.stored.len().max(1);
                let tick = |k: usize| done.store(k * 1000 / n, Ordering::Relaxed);
                let on_gpu =
                    gpu.and_then(|ctx| compute::bake::GpuBaker::new(ctx, &md).ok()?.sparse_values(&p, &tick).ok());
                let values = on_gpu.unwrap_or_else(|| fill_values(&md, &p, &tick));
                let grid = Arc::new(p.into_grid(values));
                SdfMethod::Sparse(Box::new(SparseSdfCollider::new(grid, Arc::new(md), b)), Mutex::new(None))
            }
            None => {
                let on_gpu = gpu.and_then(|ctx| compute::bake::GpuBaker::new(ctx, &md).ok()?.bake(spec, true).ok());
                let grid: SdfGrid =
                    on_gpu.unwrap_or_else(|| bake(&md, spec, true, &|n| done.store(n, Ordering::Relaxed)));
                SdfMethod::Dense(Box::new(SdfCollider::new(grid, a.bounds(), b)))
            }
        };
        let (mesh, pair) =
            rayon::join(|| MeshCollider::new(a, b, SignMethod::Auto), || MeshPair::new(a, b, SignMethod::Auto));
        Some(Built { version, mesh_version: version, sdf, mesh, pair, ms: t0.elapsed().as_secs_f64() * 1e3 })
    }

    /// Moves the mesh method's and the pair's A to `a` (version `version`: the same triangles,
    /// moved vertices) by refitting their trees; the grid stays as baked. Returns the time in
    /// milliseconds, or `None` when `a` is not a moved copy of the mesh they were built from.
    pub fn refit(&mut self, a: &Mesh, version: u64) -> Option<f64> {
        let t0 = Instant::now();
        let (m, p) = rayon::join(|| self.mesh.refit_a(a), || self.pair.refit_a(a));
        (m.is_ok() && p.is_ok()).then(|| {
            self.mesh_version = version;
            t0.elapsed().as_secs_f64() * 1e3
        })
    }
}
