//! `levelsets query MESH... --points P.npy -o OUT.npz|DIR/ [--fields F,...] [--sign S]
//! [--backend B] [--json]`: per-point records against the nearest of the meshes and scene
//! instances (SPEC, Queries), streamed: the points are read, answered and written a chunk at a
//! time, so memory is bounded by the chunk whatever the number of points.

use crate::backend::{Backend, Choice};
use crate::output::{TempFile, emit_json, load_mesh, load_scene, ms_since, progress};
use anyhow::{Result, bail};
use compute::bake::GpuBaker;
use geometry::distance::record::{BLOCK, PointRecord};
use geometry::io::{NpyPoints, NpyWriter, npz_from_files, read_points};
use geometry::scene::Scene;
use geometry::scene::file::is_scene_path;
use geometry::sign::SignMethod;
use geometry::{EdgeCounts, MeshDistance, Placement};
use glam::Vec3;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Points answered per chunk: one block, so the answers are the one-shot ones bit for bit
/// ([`geometry::distance::record`]). The points, their records, the search's sort and the
/// output buffers of a chunk come to about 200 MB at peak (10^7 points against armadillo),
/// whatever the input's size.
pub const CHUNK: usize = BLOCK;

/// One per-point output array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Field {
    /// Signed distance, float32 (n,).
    Distance,
    /// Closest surface point, float32 (n, 3).
    Closest,
    /// Its triangle in its mesh, int32 (n,).
    Triangle,
    /// Its barycentric coordinates in that triangle, float32 (n, 3).
    Barycentric,
    /// The triangle's unit normal, float32 (n, 3).
    Normal,
    /// The mesh or scene instance, by its place on the command line, int32 (n,).
    Mesh,
}

impl Field {
    const ALL: [Field; 6] =
        [Field::Distance, Field::Closest, Field::Triangle, Field::Barycentric, Field::Normal, Field::Mesh];

    fn name(self) -> &'static str {
        match self {
            Field::Distance => "distance",
            Field::Closest => "closest",
            Field::Triangle => "triangle",
            Field::Barycentric => "barycentric",
            Field::Normal => "normal",
            Field::Mesh => "mesh",
        }
    }

    /// The array's `.npy` type and its columns.
    fn layout(self) -> (&'static str, usize) {
        match self {
            Field::Distance => ("<f4", 1),
            Field::Triangle | Field::Mesh => ("<i4", 1),
            Field::Closest | Field::Barycentric | Field::Normal => ("<f4", 3),
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// Meshes and scene files (.json); records name the nearest by its place on this list
    /// (a scene's instances in its order).
    #[arg(required = true)]
    meshes: Vec<PathBuf>,
    /// The query points: float32 or float64 (n, 3) .npy (read a chunk at a time), or .xyz.
    #[arg(long)]
    points: PathBuf,
    /// An .npz of one array per field, or a folder (ending in /) of FIELD.npy files.
    #[arg(short, long)]
    output: PathBuf,
    /// The fields to write, comma-separated (default: all).
    #[arg(long, value_delimiter = ',', default_values = ["distance", "closest", "triangle", "barycentric", "normal", "mesh"])]
    fields: Vec<Field>,
    /// auto (parity if closed, else winding), parity or winding, for every mesh.
    #[arg(long, default_value = "auto")]
    sign: SignMethod,
    /// cpu, gpu or auto: on the GPU each mesh's search and sign run in WGSL (the bake's), the
    /// records' other fields from the triangle found.
    #[arg(long, default_value = "auto")]
    backend: Backend,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

/// Where the arrays go.
enum Target {
    Npz(PathBuf),
    Folder(PathBuf),
}

impl Target {
    /// The output named by `-o`: a folder when it ends in `/` (it must exist), else an `.npz`
    /// in an existing folder. Checked before any work.
    fn of(path: &Path) -> Result<Target> {
        if path.to_string_lossy().ends_with('/') {
            if !path.is_dir() {
                bail!("{}: no such folder (create it first)", path.display());
            }
            return Ok(Target::Folder(path.to_path_buf()));
        }
        let npz = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("npz"));
        if !npz {
            bail!(
                "{}: the output must end in .npz, or name a folder ending in / for one .npy per field",
                path.display()
            );
        }
        if path.is_dir() {
            bail!("{}: is a folder (name the .npz file, or end the path in / for one .npy per field)", path.display());
        }
        crate::output::check_writable(path)?;
        Ok(Target::Npz(path.to_path_buf()))
    }

    /// Where field `f`'s array is written first: its final place in a folder, or beside the
    /// archive (gathered into it at the end).
    fn field_target(&self, f: Field) -> PathBuf {
        match self {
            Target::Folder(d) => d.join(format!("{}.npy", f.name())),
            Target::Npz(p) => {
                let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                p.with_file_name(format!("{name}.{}.npy", f.name()))
            }
        }
    }
}

/// The query points, in the file or in memory.
enum Source {
    File(NpyPoints),
    Memory(Vec<Vec3>),
}

impl Source {
    fn open(path: &Path) -> Result<Source> {
        let npy = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
        Ok(if npy { Source::File(NpyPoints::open(path)?) } else { Source::Memory(read_points(path)?) })
    }

    fn len(&self) -> usize {
        match self {
            Source::File(f) => f.len(),
            Source::Memory(v) => v.len(),
        }
    }

    fn read(&mut self, first: usize, out: &mut [Vec3]) -> Result<()> {
        match self {
            Source::File(f) => Ok(f.read(first, out)?),
            Source::Memory(v) => {
                out.copy_from_slice(&v[first..first + out.len()]);
                Ok(())
            }
        }
    }
}

pub fn run(a: Args) -> Result<()> {
    let target = Target::of(&a.output)?;
    // Each field once, in the order first named.
    let mut fields: Vec<Field> = Vec::with_capacity(a.fields.len());
    for f in &a.fields {
        if !fields.contains(f) {
            fields.push(*f);
        }
    }
    if fields.is_empty() {
        bail!("--fields: name at least one of {}", Field::ALL.map(Field::name).join(", "));
    }
    let mut source = Source::open(&a.points)?;
    let n = source.len();
    let t0 = Instant::now();
    let (scene, signs) = build_scene(&a)?;
    let mut gpu = gpu_bakers(&a, &scene)?;
    let build = ms_since(t0);

    // Each field streams into a temporary file; nothing is in place until every chunk is done.
    let mut writers = Vec::with_capacity(fields.len());
    for &f in &fields {
        let place = target.field_target(f);
        let tmp = TempFile::for_target(&place);
        let (descr, cols) = f.layout();
        let shape: Vec<usize> = if cols == 1 { vec![n] } else { vec![n, cols] };
        writers.push((f, place, NpyWriter::create(tmp.path(), descr, &shape)?, tmp));
    }
    let tq = Instant::now();
    let pb = progress(n as u64, a.common.quiet, "query");
    let mut pts = vec![Vec3::ZERO; CHUNK.min(n)];
    let mut recs = vec![PointRecord::NONE; CHUNK.min(n)];
    let (mut floats, mut ints) = (Vec::new(), Vec::new());
    let (mut min, mut max, mut inside) = (f32::INFINITY, f32::NEG_INFINITY, 0usize);
    let mut first = 0;
    while first < n {
        let len = CHUNK.min(n - first);
        source.read(first, &mut pts[..len])?;
        if let Some((bakers, _)) = &gpu
            && let Err(e) = gpu_records(&scene, bakers, &pts[..len], &mut recs[..len])
        {
            if a.backend == Backend::Gpu {
                bail!("--backend gpu: {e}");
            }
            if !a.common.quiet {
                eprintln!("backend: the query failed on the GPU ({e}); running on the CPU");
            }
            gpu = None;
        }
        if gpu.is_none() {
            scene.records(&pts[..len], &mut recs[..len]);
        }
        for r in &recs[..len] {
            min = min.min(r.distance);
            max = max.max(r.distance);
            inside += usize::from(r.distance < 0.0);
        }
        for (f, _, w, _) in &mut writers {
            write_field(*f, &recs[..len], w, &mut floats, &mut ints)?;
        }
        first += len;
        pb.set_position(first as u64);
    }
    pb.finish_and_clear();
    let query = ms_since(tq);
    let tw = Instant::now();
    match &target {
        Target::Folder(_) => {
            let mut done = Vec::with_capacity(writers.len());
            for (_, place, w, tmp) in writers {
                w.finish()?;
                done.push((place, tmp));
            }
            for (place, tmp) in done {
                tmp.persist(&place)?;
            }
        }
        Target::Npz(out) => {
            let mut files = Vec::with_capacity(writers.len());
            for (f, _, w, tmp) in writers {
                w.finish()?;
                files.push((f, tmp));
            }
            let archive = TempFile::for_target(out);
            let list: Vec<(&str, &Path)> = files.iter().map(|(f, t)| (f.name(), t.path())).collect();
            npz_from_files(archive.path(), &list)?;
            archive.persist(out)?;
        }
    }
    let write = ms_since(tw);
    let total = ms_since(t0);
    if !a.common.quiet && !a.common.json {
        eprintln!(
            "{n} points against {} instance(s): min {min:.6} max {max:.6}, {inside} inside, {total:.1} ms ({:.2} M points/s)",
            scene.instances().len(),
            n as f64 / query.max(1e-9) / 1e3
        );
    }
    emit_json(
        a.common.json,
        &json!({"points": n, "meshes": scene.meshes().len(), "instances": scene.instances().len(),
                "fields": fields.iter().map(|f| f.name()).collect::<Vec<_>>(), "sign": signs,
                "min": finite_or_null(min), "max": finite_or_null(max), "inside_points": inside,
                "backend": gpu.as_ref().map_or("cpu".to_string(), |(_, name)| name.clone()),
                "chunk": CHUNK,
                "ms": {"build": build, "query": query, "write": write, "total": total}}),
    );
    Ok(())
}

fn finite_or_null(v: f32) -> serde_json::Value {
    if v.is_finite() { json!(v) } else { serde_json::Value::Null }
}

/// The GPU's copy of every mesh of the scene and the adapter's name, when the backend asks for
/// one and it has one (`auto` without a real GPU, or a mesh the GPU cannot take: the CPU).
fn gpu_bakers(a: &Args, scene: &Scene) -> Result<Option<(Vec<GpuBaker>, String)>> {
    let Choice::Gpu(ctx) = crate::backend::choose(a.backend, a.common.quiet)? else { return Ok(None) };
    match scene.meshes().iter().map(|md| GpuBaker::new(&ctx, md)).collect::<Result<Vec<_>, _>>() {
        Ok(b) => Ok(Some((b, ctx.info.name.clone()))),
        Err(e) if a.backend == Backend::Gpu => bail!("--backend gpu: {e}"),
        Err(e) => {
            if !a.common.quiet {
                eprintln!("backend: {e}; running on the CPU");
            }
            Ok(None)
        }
    }
}

/// A chunk's records on the GPU: each mesh's candidates through its baker, one at a time.
fn gpu_records(scene: &Scene, bakers: &[GpuBaker], points: &[Vec3], out: &mut [PointRecord]) -> Result<()> {
    let failed = std::sync::Mutex::new(None);
    let one = std::sync::Mutex::new(());
    scene.records_with(points, out, &|m, p, o| {
        let _turn = one.lock();
        if let Err(e) = bakers[m as usize].records(&scene.meshes()[m as usize], p, o)
            && let Ok(mut f) = failed.lock()
        {
            *f = Some(e);
        }
    });
    match failed.into_inner().ok().flatten() {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}

/// Every mesh argument into one scene: a mesh file is one unmoved instance, a scene file its
/// instances (its meshes read and prepared once). Returns the sign method of each mesh.
fn build_scene(a: &Args) -> Result<(Scene, Vec<String>)> {
    let mut scene = Scene::new();
    let mut signs = Vec::new();
    let mut prepare = |scene: &mut Scene, path: &Path, mesh: &geometry::Mesh| {
        let (topo, boundary) = EdgeCounts::with_boundary(mesh);
        crate::output::warn_degenerate(path, &topo, a.common.quiet);
        let md = MeshDistance::with_boundary(mesh, a.sign, &topo, boundary);
        if !a.common.quiet {
            let why =
                if a.sign == SignMethod::Auto { format!(" (auto: {})", md.facts.reason()) } else { String::new() };
            eprintln!("{}: sign {}{why}", path.display(), md.sign);
        }
        signs.push(md.sign.to_string());
        scene.add_mesh(md)
    };
    for path in &a.meshes {
        if is_scene_path(path) {
            let (file, meshes) = load_scene(path, a.input, a.common.quiet)?;
            let ids: Vec<u32> = file.meshes.iter().zip(&meshes).map(|(p, m)| prepare(&mut scene, p, m)).collect();
            for &(m, placement) in &file.instances {
                scene.add_instance(ids[m as usize], placement);
            }
        } else {
            let mesh = load_mesh(path, a.input, a.common.quiet)?;
            let id = prepare(&mut scene, path, &mesh);
            scene.add_instance(id, Placement::default());
        }
    }
    Ok((scene, signs))
}

/// One field of a chunk's records, appended to its array.
fn write_field(
    f: Field,
    recs: &[PointRecord],
    w: &mut NpyWriter,
    floats: &mut Vec<f32>,
    ints: &mut Vec<i32>,
) -> Result<()> {
    floats.clear();
    ints.clear();
    let v3 = |floats: &mut Vec<f32>, get: fn(&PointRecord) -> Vec3| {
        floats.extend(recs.iter().flat_map(|r| get(r).to_array()));
    };
    match f {
        Field::Distance => floats.extend(recs.iter().map(|r| r.distance)),
        Field::Closest => v3(floats, |r| r.point),
        Field::Barycentric => v3(floats, |r| r.barycentric),
        Field::Normal => v3(floats, |r| r.normal),
        Field::Triangle => ints.extend(recs.iter().map(|r| r.triangle as i32)),
        Field::Mesh => ints.extend(recs.iter().map(|r| r.mesh as i32)),
    }
    if ints.is_empty() {
        w.write(floats)?
    } else {
        w.write(ints)?
    }
    Ok(())
}
