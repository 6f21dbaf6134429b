//! `levelsets collide MESH_A MESH_B [--translate X,Y,Z] [--rotate RX,RY,RZ] [--scale S]
//! [--method mesh|sdf|both] [--samples-x N] [--interp trilinear|idw] [--k K] [--indices]`.

use crate::backend::Backend;
use crate::cache;
use crate::output::{emit_json, load_mesh, ms_since};
use anyhow::Result;
use geometry::collide::force::exact_penalty;
use geometry::collide::mesh::{MeshCollider, MeshContact};
use geometry::collide::placement::checked_k;
use geometry::collide::record::{CollideRecord, DistanceRecord, ForceRecord, SdfRun, Total};
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::collide::sparse::SparseSdfCollider;
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::grid::corner_table::CornerTable;
use geometry::sign::SignMethod;
use geometry::{MeshDistance, SdfGrid};
use glam::Vec3;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Method {
    Mesh,
    Sdf,
    Both,
}

#[derive(clap::Args)]
pub struct Args {
    /// The central mesh A.
    mesh_a: PathBuf,
    /// The moving mesh B.
    mesh_b: PathBuf,
    #[command(flatten)]
    place: crate::output::PlacementArgs,
    /// mesh (containment both ways and triangle intersections), sdf (A's grid), or both.
    #[arg(long, value_enum, default_value = "both")]
    method: Method,
    /// Samples along x of A's grid (SDF method).
    #[arg(long, default_value_t = 64)]
    samples_x: u32,
    /// The SDF method on a sparse grid of A, exact within this many samples of the surface (at
    /// least 2): --samples-x can then reach 1024 and more. The force's direction is φ's
    /// gradient (a sparse grid has no VFF); trilinear only.
    #[arg(long)]
    narrow_band: Option<f32>,
    /// Padding of A's grid in mesh units (default 5 % of the box's largest side).
    #[arg(long)]
    padding: Option<f32>,
    /// trilinear, or idw (the study's inverse-distance weights).
    #[arg(long, default_value = "trilinear")]
    interp: Interp,
    /// Elasticity k of the penalty force F = −k·φ·VFF.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    k: f32,
    /// Also list the inside vertices' indices.
    #[arg(long)]
    indices: bool,
    /// How containment is decided: auto (parity if closed, else winding), parity or winding.
    #[arg(long, default_value = "auto")]
    sign: SignMethod,
    /// cpu, gpu or auto (the SDF method's bake and lookups).
    #[arg(long, default_value = "auto")]
    backend: Backend,
    /// Bake A's grid even if a cached one exists.
    #[arg(long)]
    no_cache: bool,
    /// Refuse A's grid (with its VFF and lookup table) above this size, e.g. 8G (default: a
    /// quarter of physical memory).
    #[arg(long)]
    max_memory: Option<String>,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run(a: Args) -> Result<()> {
    let placement = a.place.placement()?;
    checked_k(a.k).map_err(|e| anyhow::anyhow!("--{e}"))?;
    let mesh_a = load_mesh(&a.mesh_a, a.input, a.common.quiet)?;
    let mesh_b = load_mesh(&a.mesh_b, a.input, a.common.quiet)?;
    crate::output::warn_degenerate(&a.mesh_a, &geometry::EdgeCounts::of(&mesh_a), a.common.quiet);
    crate::output::warn_degenerate(&a.mesh_b, &geometry::EdgeCounts::of(&mesh_b), a.common.quiet);
    if a.method != Method::Mesh {
        // Checked before any work: the bake (φ, VFF, the cache file) and the collider's table,
        // or a sparse grid's brick signs (its bricks are checked once planned).
        let spec = crate::memory::grid_spec(&mesh_a.bounds(), a.samples_x, a.padding)?;
        let need = match a.narrow_band {
            Some(k) => {
                if !(k.is_finite() && k >= 2.0) {
                    anyhow::bail!("--narrow-band: the band's half-width must be at least 2 samples, got {k}");
                }
                if a.interp != Interp::Trilinear {
                    anyhow::bail!("--narrow-band looks φ up trilinearly only (no --interp {})", a.interp);
                }
                geometry::grid::sparse::bake::plan_bytes(&spec, geometry::grid::sparse::BRICK)
            }
            None => spec.bytes_needed(true) + CornerTable::bytes_for(&spec),
        };
        crate::memory::check_grid(&spec, need, a.max_memory.as_deref())?;
    }
    let t0 = Instant::now();
    let mut out = CollideRecord {
        mesh: None,
        distance: None,
        sdf: None,
        aabb_overlap: false,
        force: None,
        ms: Total { total: 0.0 },
    };

    if a.method != Method::Sdf {
        let tb = Instant::now();
        let mut mc = MeshCollider::new(&mesh_a, &mesh_b, a.sign);
        let build = ms_since(tb);
        let mut c = MeshContact::default();
        let tq = Instant::now();
        mc.query(&placement, &mut c);
        let ms = ms_since(tq);
        out.aabb_overlap = c.aabb_overlap;
        out.mesh = Some(c.record(mc.a().sign, a.indices, ms, build));
        // The surfaces' exact distance and witnesses on the collider's own trees (SPEC Distance's
        // `distance` and `closest`; `levelsets distance` adds the depth and contacts).
        let td = Instant::now();
        out.distance = mc.distance(&placement).map(|hit| DistanceRecord::new(&hit, ms_since(td)));
        if a.method == Method::Mesh {
            let b_world: Vec<Vec3> = mc.b_world().collect();
            let f = exact_penalty(mc.a(), &b_world, &c.b_in_a, a.k, &mesh_b, &placement);
            out.force = Some(ForceRecord::new(&f, a.k, "exact"));
        }
    }
    if a.method != Method::Mesh
        && let Some(k) = a.narrow_band
    {
        let (sdf, force, overlap) = sparse_sdf(&a, k, &mesh_a, &mesh_b, &placement)?;
        out.aabb_overlap = overlap;
        out.sdf = Some(sdf);
        out.force = Some(force);
    } else if a.method != Method::Mesh {
        let tb = Instant::now();
        let spec = crate::memory::grid_spec(&mesh_a.bounds(), a.samples_x, a.padding)?;
        let topo = geometry::EdgeCounts::of(&mesh_a);
        // The requested method: with the mesh in the key, what `auto` resolves to is fixed.
        let settings = format!("{:?}|{:?}|{}", spec, a.padding.map(f32::to_bits), a.sign);
        let key = cache::key(&mesh_a, &settings);
        let cache_max = cache::max_bytes().map_err(|e| anyhow::anyhow!(e))?;
        let cached = if a.no_cache {
            None
        } else {
            cache::load(&key, a.common.quiet).filter(|g| g.spec == spec && g.vff.is_some())
        };
        let was_cached = cached.is_some();
        let choice = crate::backend::choose(a.backend, a.common.quiet)?;
        let grid: SdfGrid = match cached {
            Some(g) => g,
            None => {
                let md = MeshDistance::with_edge_counts(&mesh_a, a.sign, &topo);
                let cpu_bake = || {
                    let pb = crate::output::progress(spec.dims.x as u64 * spec.dims.y as u64, a.common.quiet, "bake A");
                    let g = bake(&md, spec, true, &|n| {
                        if n.is_multiple_of(64) {
                            pb.set_position(n as u64);
                        }
                    });
                    pb.finish_and_clear();
                    g
                };
                let (g, _) = crate::backend::run_with_fallback(
                    &choice,
                    a.backend,
                    a.common.quiet,
                    "the bake",
                    |ctx| Ok(compute::bake::GpuBaker::new(ctx, &md)?.bake(spec, true)?),
                    cpu_bake,
                )?;
                cache::store(&key, &g, cache_max);
                g
            }
        };
        let bake_ms = ms_since(tb);
        let mut sc = SdfCollider::new(grid, mesh_a.bounds(), &mesh_b);
        let mut c = SdfContact::default();
        let ts = Instant::now();
        let (mut gpu, _) = crate::backend::run_with_fallback(
            &choice,
            a.backend,
            a.common.quiet,
            "the collision setup",
            |ctx| Ok(Some(compute::collide::GpuCollider::new(ctx, sc.grid(), mesh_a.bounds(), &mesh_b)?)),
            || None,
        )?;
        let setup_ms = ms_since(ts);
        let tq = Instant::now();
        let on_gpu = match gpu.as_mut() {
            Some(g) => g.query(&placement, a.interp, a.k, &mut c).map_err(anyhow::Error::from),
            None => Err(anyhow::anyhow!("no GPU")),
        };
        match on_gpu {
            Ok(()) => {}
            Err(e) if gpu.is_some() && a.backend != Backend::Auto => {
                return Err(e.context("the collision query on the GPU"));
            }
            Err(e) => {
                if gpu.take().is_some() && !a.common.quiet {
                    eprintln!("backend: the collision query failed on the GPU ({e:#}); running on the CPU");
                }
                sc.query(&placement, a.interp, a.k, &mut c);
            }
        }
        let ms = ms_since(tq);
        out.aabb_overlap = c.aabb_overlap;
        let backend = if gpu.is_some() { choice.name() } else { "cpu".to_string() };
        let run = SdfRun {
            ms,
            bake_ms,
            cached: was_cached,
            gpu_setup_ms: setup_ms,
            interp: a.interp,
            backend,
            dims: spec.dims.to_array(),
            narrow_band: None,
        };
        out.sdf = Some(c.record(a.indices, run));
        out.force = Some(ForceRecord::new(&c.summary(), a.k, "sdf"));
    }
    out.ms.total = ms_since(t0);
    let v = serde_json::to_value(&out)?;
    if !a.common.json && !a.common.quiet {
        eprintln!("{}", serde_json::to_string_pretty(&v)?);
    }
    emit_json(a.common.json, &v);
    Ok(())
}

/// `--narrow-band K`: A's sparse grid (planned on the CPU, its bricks on the CPU or the GPU),
/// then B's vertices looked up in it on the CPU ([`SparseSdfCollider`]). Returns the `sdf` and
/// `force` records and whether the boxes overlap.
fn sparse_sdf(
    a: &Args,
    k: f32,
    mesh_a: &geometry::Mesh,
    mesh_b: &geometry::Mesh,
    placement: &geometry::Placement,
) -> Result<(geometry::collide::record::SdfRecord, ForceRecord, bool)> {
    use geometry::grid::sparse::bake::plan;
    let tb = Instant::now();
    let spec = crate::memory::grid_spec(&mesh_a.bounds(), a.samples_x, a.padding)?;
    let (topo, boundary) = geometry::EdgeCounts::with_boundary(mesh_a);
    let md = MeshDistance::with_boundary(mesh_a, a.sign, &topo, boundary);
    let choice = crate::backend::choose(a.backend, a.common.quiet)?;
    let p = plan(&md, spec, geometry::grid::sparse::BRICK, k * spec.spacing);
    crate::memory::check_bytes(
        &format!("A's sparse grid ({} bricks stored)", p.stored.len()),
        p.bytes_needed(),
        a.max_memory.as_deref(),
    )?;
    let (values, md, _) = crate::backend::fill_sparse(md, &p, &choice, a.backend, a.common.quiet, "bake A")?;
    let grid = std::sync::Arc::new(p.into_grid(values));
    let bake_ms = ms_since(tb);
    let mut sc = SparseSdfCollider::new(grid, std::sync::Arc::new(md), mesh_b);
    let mut c = SdfContact::default();
    let tq = Instant::now();
    sc.query(placement, a.k, &mut c);
    let run = SdfRun {
        ms: ms_since(tq),
        bake_ms,
        cached: false,
        gpu_setup_ms: 0.0,
        interp: Interp::Trilinear,
        backend: "cpu".into(),
        dims: spec.dims.to_array(),
        narrow_band: Some(k),
    };
    Ok((c.record(a.indices, run), ForceRecord::new(&c.summary(), a.k, "sdf"), c.aabb_overlap))
}
