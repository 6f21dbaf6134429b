//! A's structures for the frame's queries, built from one version of A (and B) in the
//! background: the grid and its VFF (on the window's GPU when it has a real one), the mesh
//! method's collider and the pair for distances and contacts.

use geometry::collide::mesh::MeshCollider;
use geometry::collide::pair::MeshPair;
use geometry::collide::sdf::SdfCollider;
use geometry::grid::bake::bake;
use geometry::sign::SignMethod;
use geometry::{GridSpec, Mesh, MeshDistance, SdfGrid};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// A's structures for collisions, built from one version of A.
pub struct Built {
    /// The version of A they were built from (the grid's).
    pub version: u64,
    /// The version of A the mesh method's and the pair's trees follow: refit to every smoothing
    /// step ([`Built::refit`]) while the grid re-bakes in the background.
    pub mesh_version: u64,
    /// A's grid (with its VFF) and B, ready for per-vertex lookups.
    pub sdf: SdfCollider,
    /// Both meshes, ready for the mesh method.
    pub mesh: MeshCollider,
    /// Both meshes, ready for the distance, depth and contacts.
    pub pair: MeshPair,
    /// How long the build took, milliseconds.
    pub ms: f64,
}

impl Built {
    /// Builds everything for `a` and `b` (`version` is A's), the grid at `samples_x` along x on
    /// `gpu` when given (the CPU when it fails), counting the CPU bake's rows done in `done`.
    /// `None` when A's box cannot hold such a grid.
    pub fn build(
        a: &Mesh,
        b: &Mesh,
        version: u64,
        samples_x: u32,
        gpu: Option<&compute::GpuContext>,
        done: &AtomicUsize,
    ) -> Option<Built> {
        let t0 = Instant::now();
        let md = MeshDistance::new(a, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&a.bounds(), samples_x, None).ok()?;
        let on_gpu = gpu.and_then(|ctx| compute::bake::GpuBaker::new(ctx, &md).ok()?.bake(spec, true).ok());
        let grid: SdfGrid = on_gpu.unwrap_or_else(|| bake(&md, spec, true, &|n| done.store(n, Ordering::Relaxed)));
        let sdf = SdfCollider::new(grid, a.bounds(), b);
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
