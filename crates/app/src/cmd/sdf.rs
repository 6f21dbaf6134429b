//! `levelsets sdf MESH -o GRID.npy --samples-x N [--padding P] [--sign auto|parity|winding]
//! [--method exact|nearest-vertex] [--vff VFF.npy] [--slice AXIS=T --png SLICE.png]
//! [--mesh-out OUT.obj]`, or
//! `levelsets sdf MESH --points POINTS.npy -o VALUES.npy`: φ at given points instead of a grid, or
//! `levelsets sdf MESH --samples-x N --narrow-band K -o OUT.npz [--brick B] [--mesh-out OUT.obj]`:
//! a sparse grid, exact within K samples of the surface.

use crate::backend::Backend;
use crate::output::{check_extension, emit_json, load_mesh, ms_since, progress, write_mesh_output, write_output};
use crate::slice::{SliceAt, render_slice};
use anyhow::{Result, anyhow, bail};
use geometry::baseline::nearest_vertex::{NearestVertex, bake_nearest_vertex};
use geometry::grid::bake::{DistanceMethod, bake};
use geometry::grid::marching_cubes;
use geometry::io::{npy_f32_bytes, parse_npy_f32};
use geometry::sign::SignMethod;
use geometry::{EdgeCounts, GridSpec, MeshDistance, SdfGrid};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The mesh.
    mesh: PathBuf,
    /// The grid: float32 (nx, ny, nz) .npy; GRID.json is written beside it. With --points, the
    /// values: float32 (n,).
    #[arg(short, long)]
    output: PathBuf,
    /// φ at these points instead of a grid: float32 (n, 3) .npy in the mesh's coordinates.
    #[arg(long)]
    points: Option<PathBuf>,
    /// Samples along x; y and z keep the box's proportions.
    #[arg(long, default_value_t = 64)]
    samples_x: u32,
    /// Padding added to every side of the box, in mesh units (default 5 % of its largest side).
    #[arg(long)]
    padding: Option<f32>,
    /// auto (parity if closed, else winding), parity or winding.
    #[arg(long, default_value = "auto")]
    sign: SignMethod,
    /// exact (BVH closest point) or nearest-vertex (the study's approximation).
    #[arg(long, default_value = "exact")]
    method: DistanceMethod,
    /// Also write the vector force field, float32 (nx, ny, nz, 3).
    #[arg(long)]
    vff: Option<PathBuf>,
    /// A slice to draw, AXIS=T with T a fraction of the grid (e.g. z=0.5); needs --png.
    #[arg(long)]
    slice: Option<SliceAt>,
    /// Where to write the slice picture.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Also write the grid's zero level set, welded, by marching cubes (OBJ or PLY).
    #[arg(long)]
    mesh_out: Option<PathBuf>,
    /// A sparse grid instead of a dense one: exact within this many samples of the surface,
    /// stored by bricks (OUT.npz, SPEC's sparse layout); at least 1.
    #[arg(long)]
    narrow_band: Option<f32>,
    /// With --narrow-band: the brick's edge in samples (2 to 32).
    #[arg(long, default_value_t = geometry::grid::sparse::BRICK)]
    brick: u32,
    /// cpu, gpu or auto.
    #[arg(long, default_value = "auto")]
    backend: Backend,
    /// Refuse grids needing more memory than this (bytes; K, M, G suffixes). Default: a quarter of
    /// physical memory.
    #[arg(long)]
    max_memory: Option<String>,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run(a: Args) -> Result<()> {
    if let Some(k) = a.narrow_band {
        return run_sparse(&a, k);
    }
    check_extension(&a.output, &["npy"], "the grid")?;
    if let Some(v) = &a.vff {
        check_extension(v, &["npy"], "--vff")?;
    }
    if let Some(p) = &a.png {
        check_extension(p, &["png"], "--png")?;
    }
    if a.png.is_some() != a.slice.is_some() {
        bail!("--slice and --png go together");
    }
    if let Some(m) = &a.mesh_out {
        check_extension(m, &["obj", "ply"], "--mesh-out")?;
    }
    // Every output writable before any work: a late failure would leave the others behind.
    for p in [Some(&a.output), a.vff.as_ref(), a.png.as_ref(), a.mesh_out.as_ref()].into_iter().flatten() {
        crate::output::check_writable(p)?;
    }
    if let Some(points) = &a.points {
        return run_points(&a, points);
    }
    let mesh = load_mesh(&a.mesh, a.input, a.common.quiet)?;
    let spec = crate::memory::grid_spec(&mesh.bounds(), a.samples_x, a.padding)?;
    crate::memory::check_grid(&spec, spec.bytes_needed(a.vff.is_some()), a.max_memory.as_deref())?;
    // Before the clock: the adapter's set-up is not the grid's work, and the tree is built
    // for the backend that runs.
    let choice = match a.method {
        DistanceMethod::Exact => Some(crate::backend::choose(a.backend, a.common.quiet)?),
        DistanceMethod::NearestVertex => None,
    };
    let t0 = Instant::now();
    let (topo, boundary) = EdgeCounts::with_boundary(&mesh);
    crate::output::warn_degenerate(&a.mesh, &topo, a.common.quiet);
    let rows = spec.dims.x as u64 * spec.dims.y as u64;
    let pb = progress(rows, a.common.quiet, "sdf");
    let tick = |n: usize| {
        if n.is_multiple_of(64) {
            pb.set_position(n as u64);
        }
    };
    let with_vff = a.vff.is_some();
    let (grid, t_build, backend_name, sign) = match a.method {
        DistanceMethod::NearestVertex => {
            let nv = NearestVertex::new(&mesh);
            let tb = ms_since(t0);
            (bake_nearest_vertex(&nv, spec, with_vff, &tick), tb, "cpu".to_string(), None)
        }
        DistanceMethod::Exact => {
            let choice = choice.expect("chosen for the exact method");
            // The CPU bake's tree for its sample count; the GPU's as always.
            let queries = match choice {
                crate::backend::Choice::Cpu => spec.len().unwrap_or(usize::MAX),
                crate::backend::Choice::Gpu(_) => usize::MAX,
            };
            let md = MeshDistance::for_queries(&mesh, a.sign, &topo, boundary, queries);
            say_sign(&md, a.sign, a.common.quiet);
            let tb = ms_since(t0);
            let (g, name) = crate::backend::run_with_fallback(
                &choice,
                a.backend,
                a.common.quiet,
                "the bake",
                |ctx| gpu_bake(ctx, &md, spec, with_vff),
                || bake(&md, spec, with_vff, &tick),
            )?;
            (g, tb, name, Some(md.sign))
        }
    };
    pb.finish_and_clear();
    let total = ms_since(t0);
    let (min, max) = grid.values.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let inside = grid.values.iter().filter(|&&v| v < 0.0).count();
    let sign_name = sign.map_or("vertex-normals".to_string(), |s| s.to_string());
    let ms = json!({"total": total, "build": t_build, "bake": total - t_build});
    let info = json!({
        "origin": spec.origin.to_array(), "spacing": spec.spacing, "dims": spec.dims.to_array(),
        "sign": sign_name, "method": a.method.to_string(), "mesh": a.mesh.display().to_string(),
        "ms": ms,
    });
    write_grid(&a.output, &grid, &info)?;
    if let (Some(v), Some(vff)) = (&a.vff, &grid.vff) {
        let flat: Vec<f32> = vff.iter().flat_map(|d| d.to_array()).collect();
        let d = spec.dims;
        write_output(v, &npy_f32_bytes(&flat, &[d.x as usize, d.y as usize, d.z as usize, 3]))?;
    }
    if let (Some(at), Some(png)) = (a.slice, &a.png) {
        write_png(png, &render_slice(&grid, at, 512))?;
    }
    let mut surface = None;
    if let Some(out) = &a.mesh_out {
        let t = Instant::now();
        let m = marching_cubes(&spec, &grid.values, 0.0);
        let ms = ms_since(t);
        write_mesh_output(out, &m)?;
        surface = Some(json!({"vertices": m.positions.len(), "faces": m.triangles.len(), "ms": ms}));
    }
    let samples = spec.len().unwrap_or(0);
    if !a.common.quiet && !a.common.json {
        eprintln!(
            "{}x{}x{} samples, h = {}, min {min:.6} max {max:.6}, {inside} inside, {total:.1} ms ({:.2} M samples/s) on {backend_name}",
            spec.dims.x,
            spec.dims.y,
            spec.dims.z,
            spec.spacing,
            samples as f64 / (total - t_build).max(1e-9) / 1e3
        );
    }
    let mut summary = json!({"dims": spec.dims.to_array(), "origin": spec.origin.to_array(), "spacing": spec.spacing,
                "sign": sign_name, "method": a.method.to_string(), "min": min, "max": max,
                "inside_samples": inside, "samples": samples, "backend": backend_name, "ms": ms});
    if let Some(z) = surface {
        summary["zero_level_set"] = z;
    }
    emit_json(a.common.json, &summary);
    Ok(())
}

/// `--points`: φ at the points of a float32 (n, 3) array, written as float32 (n,) with
/// VALUES.json beside it (points, sign, method, mesh, timings). Runs on the CPU: exact
/// distances in packets along a Morton curve, or the study's nearest vertex.
fn run_points(a: &Args, path: &Path) -> Result<()> {
    if a.vff.is_some() || a.slice.is_some() || a.png.is_some() || a.mesh_out.is_some() {
        bail!("--points writes values at points; --vff, --slice, --png and --mesh-out are for grids");
    }
    if a.backend == Backend::Gpu {
        bail!("--points runs on the CPU only (no --backend gpu)");
    }
    let bytes = std::fs::read(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let (shape, flat) = parse_npy_f32(&bytes).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if shape.len() != 2 || shape[1] != 3 {
        bail!("{}: expected an array of shape (n, 3), found {shape:?}", path.display());
    }
    let pts: Vec<glam::Vec3> = flat.chunks_exact(3).map(|c| glam::Vec3::new(c[0], c[1], c[2])).collect();
    if let Some(k) = pts.iter().position(|p| !p.is_finite()) {
        bail!("{}: point {k} is not finite ({})", path.display(), pts[k]);
    }
    let mesh = load_mesh(&a.mesh, a.input, a.common.quiet)?;
    let t0 = Instant::now();
    let (topo, boundary) = EdgeCounts::with_boundary(&mesh);
    crate::output::warn_degenerate(&a.mesh, &topo, a.common.quiet);
    let mut values = vec![0.0f32; pts.len()];
    let t_build;
    let sign_name = match a.method {
        DistanceMethod::NearestVertex => {
            let nv = NearestVertex::new(&mesh);
            t_build = ms_since(t0);
            for (v, p) in values.iter_mut().zip(&pts) {
                *v = nv.signed(*p).0;
            }
            "vertex-normals".to_string()
        }
        DistanceMethod::Exact => {
            let md = MeshDistance::for_queries(&mesh, a.sign, &topo, boundary, pts.len());
            say_sign(&md, a.sign, a.common.quiet);
            t_build = ms_since(t0);
            md.signed_distances(&pts, &mut values);
            md.sign.to_string()
        }
    };
    let total = ms_since(t0);
    let ms = json!({"total": total, "build": t_build, "query": total - t_build});
    let (min, max) = values.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let inside = values.iter().filter(|&&v| v < 0.0).count();
    let info = json!({"points": pts.len(), "sign": sign_name, "method": a.method.to_string(),
                      "mesh": a.mesh.display().to_string(), "ms": ms});
    write_output(&a.output, &npy_f32_bytes(&values, &[values.len()]))?;
    write_output(&a.output.with_extension("json"), serde_json::to_string_pretty(&info)?.as_bytes())?;
    if !a.common.quiet && !a.common.json {
        eprintln!(
            "{} points, min {min:.6} max {max:.6}, {inside} inside, {total:.1} ms ({:.2} M points/s) on cpu",
            pts.len(),
            pts.len() as f64 / (total - t_build).max(1e-9) / 1e3
        );
    }
    emit_json(
        a.common.json,
        &json!({"points": pts.len(), "sign": sign_name, "method": a.method.to_string(), "min": min, "max": max,
                "inside_points": inside, "backend": "cpu", "ms": ms}),
    );
    Ok(())
}

/// `--narrow-band K`: the sparse grid (SPEC, "Sparse grid"), planned on the CPU (which bricks
/// hold the band), checked against the memory limit, its bricks filled on the CPU or the GPU,
/// and written as one `.npz`.
fn run_sparse(a: &Args, k: f32) -> Result<()> {
    use geometry::grid::sparse::bake::{plan, plan_bytes};
    check_extension(&a.output, &["npz"], "the sparse grid (--narrow-band)")?;
    if !(k.is_finite() && k >= 1.0) {
        bail!("--narrow-band: the band's half-width must be at least 1 sample, got {k}");
    }
    if !(2..=32).contains(&a.brick) {
        bail!("--brick: a brick's edge must be 2 to 32 samples, got {}", a.brick);
    }
    if a.points.is_some() || a.vff.is_some() {
        bail!("--narrow-band makes a sparse grid; --points and --vff are for dense grids");
    }
    if a.png.is_some() != a.slice.is_some() {
        bail!("--slice and --png go together");
    }
    if let Some(p) = &a.png {
        check_extension(p, &["png"], "--png")?;
    }
    if a.method != DistanceMethod::Exact {
        bail!("--narrow-band takes exact distances only (no --method {})", a.method);
    }
    if let Some(m) = &a.mesh_out {
        check_extension(m, &["obj", "ply"], "--mesh-out")?;
    }
    // Every output writable before any work: a late failure would leave the others behind.
    for p in [Some(&a.output), a.png.as_ref(), a.mesh_out.as_ref()].into_iter().flatten() {
        crate::output::check_writable(p)?;
    }
    let mesh = load_mesh(&a.mesh, a.input, a.common.quiet)?;
    let spec = crate::memory::grid_spec(&mesh.bounds(), a.samples_x, a.padding)?;
    crate::memory::check_grid(&spec, plan_bytes(&spec, a.brick), a.max_memory.as_deref())?;
    let t0 = Instant::now();
    let (topo, boundary) = EdgeCounts::with_boundary(&mesh);
    crate::output::warn_degenerate(&a.mesh, &topo, a.common.quiet);
    let md = MeshDistance::with_boundary(&mesh, a.sign, &topo, boundary);
    say_sign(&md, a.sign, a.common.quiet);
    // The mesh is in the tree now; on large meshes it is a good part of the peak memory.
    drop((mesh, topo));
    let t_build = ms_since(t0);
    let choice = crate::backend::choose(a.backend, a.common.quiet)?;
    let band = k * spec.spacing;
    // The plan runs on the CPU either way: which bricks hold the band, the sign of the rest.
    let p = plan(&md, spec, a.brick, band);
    let t_plan = ms_since(t0) - t_build;
    let (stored, total) = (p.stored.len(), p.tile_sign.len());
    crate::memory::check_bytes(
        &format!("the sparse grid ({stored} of {total} bricks of {}^3 stored)", a.brick),
        p.bytes_needed() + plan_bytes(&spec, a.brick),
        a.max_memory.as_deref(),
    )?;
    let (values, md, backend_name) = crate::backend::fill_sparse(md, &p, &choice, a.backend, a.common.quiet, "sdf")?;
    let grid = p.into_grid(values);
    let total_ms = ms_since(t0);
    // Nothing below needs the tree: the grid's memory alone is held while it is written.
    let sign = md.sign;
    drop(md);
    let (min, max) = grid.values.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let active = grid.values.iter().filter(|v| v.abs() < band).count();
    let t = Instant::now();
    let tmp = crate::output::TempFile::for_target(&a.output);
    grid.write_npz(tmp.path())?;
    tmp.persist(&a.output)?;
    let t_write = ms_since(t);
    if let (Some(at), Some(png)) = (a.slice, &a.png) {
        // The layer as a dense grid, every few samples past 1024 a side.
        let d = spec.dims.to_array();
        let layer = ((d[at.axis] - 1) as f32 * at.t).round() as u32;
        let side = (0..3).filter(|&k| k != at.axis).map(|k| d[k]).max().unwrap_or(1);
        let slab = grid.layer(at.axis, layer, side.div_ceil(1024));
        write_png(png, &render_slice(&slab, SliceAt { axis: at.axis, t: 0.0 }, 512))?;
    }
    let mut surface = None;
    if let Some(out) = &a.mesh_out {
        let t = Instant::now();
        let m = grid.zero_level_set(0.0);
        let ms = ms_since(t);
        write_mesh_output(out, &m)?;
        surface = Some(json!({"vertices": m.positions.len(), "faces": m.triangles.len(), "ms": ms}));
    }
    if !a.common.quiet && !a.common.json {
        eprintln!(
            "{}x{}x{} samples, h = {}, band {band} ({k} samples): {stored} of {total} bricks stored, {active} samples in the band, {:.1} MiB, {total_ms:.1} ms on {backend_name}",
            spec.dims.x,
            spec.dims.y,
            spec.dims.z,
            spec.spacing,
            grid.bytes() as f64 / (1u64 << 20) as f64,
        );
    }
    let ms = json!({"total": total_ms, "build": t_build, "plan": t_plan, "fill": total_ms - t_build - t_plan, "write": t_write});
    let mut summary = json!({"dims": spec.dims.to_array(), "origin": spec.origin.to_array(), "spacing": spec.spacing,
        "sign": sign.to_string(), "method": "exact", "min": min, "max": max, "band": band, "band_samples": k,
        "brick": a.brick, "bricks": total, "bricks_stored": stored, "active_samples": active,
        "bytes": grid.bytes(), "backend": backend_name, "ms": ms});
    if let Some(z) = surface {
        summary["zero_level_set"] = z;
    }
    emit_json(a.common.json, &summary);
    Ok(())
}

/// The one line that says how signs are decided, and why when `auto` chose.
fn say_sign(md: &MeshDistance, asked: SignMethod, quiet: bool) {
    if !quiet {
        let why = if asked == SignMethod::Auto { format!(" (auto: {})", md.facts.reason()) } else { String::new() };
        eprintln!("sign: {}{why}", md.sign);
    }
}

/// Writes a picture as PNG (atomically).
fn write_png(path: &Path, img: &image::RgbImage) -> Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    write_output(path, &bytes)
}

/// Writes GRID.npy and GRID.json beside it.
fn write_grid(path: &Path, grid: &SdfGrid, info: &serde_json::Value) -> Result<()> {
    let d = grid.spec.dims;
    write_output(path, &npy_f32_bytes(&grid.values, &[d.x as usize, d.y as usize, d.z as usize]))?;
    let json_path = path.with_extension("json");
    write_output(&json_path, serde_json::to_string_pretty(info)?.as_bytes())
}

fn gpu_bake(ctx: &compute::GpuContext, md: &MeshDistance, spec: GridSpec, with_vff: bool) -> Result<SdfGrid> {
    let baker = compute::bake::GpuBaker::new(ctx, md)?;
    Ok(baker.bake(spec, with_vff)?)
}
