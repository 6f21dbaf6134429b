//! What every command shares: reading the input mesh, writing outputs atomically, the `--json`
//! summary on stdout, timings and progress bars.

use anyhow::{Context, Result, bail};
use geometry::Mesh;
use geometry::io::{read_mesh, write_atomic};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Flags every computing command shares.
#[derive(clap::Args, Clone, Copy)]
pub struct Common {
    /// Print one JSON object on stdout (human text goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// No progress bars or notes on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Reading the input mesh.
#[derive(clap::Args, Clone, Copy, Default)]
pub struct Input {
    /// Merge vertices with bit-identical positions first (STL files need it to be closed).
    #[arg(long)]
    pub merge: bool,
    /// Turn triangles so the orientation is consistent and closed parts face outward (then
    /// ray parity may decide signs; without it an inconsistently oriented mesh gets winding
    /// numbers).
    #[arg(long)]
    pub orient: bool,
}

/// Reads a mesh, merging bit-identical vertices and making the orientation consistent when
/// `input` asks (saying so on stderr unless `quiet`).
///
/// A scene file (`.json`, [`geometry::scene::file`]) is read as one mesh of all its placed
/// instances ([`geometry::scene::Scene::flatten`]): what `sdf`, `collide` and the window take.
pub fn load_mesh(path: &Path, input: Input, quiet: bool) -> Result<Mesh> {
    if geometry::scene::file::is_scene_path(path) {
        let (file, meshes) = load_scene(path, input, quiet)?;
        return Ok(geometry::scene::Scene::flatten(&meshes, &file.instances));
    }
    let mut mesh = read_mesh(path)?;
    if input.merge {
        let (m, removed) = mesh.merged_duplicates();
        if !quiet {
            eprintln!("{}: merged {removed} duplicate vertices", path.display());
        }
        mesh = m;
    }
    if input.orient {
        let (m, turned) = geometry::mesh::orient::orient_consistently(&mesh);
        if !quiet {
            eprintln!("{}: turned {turned} triangles to a consistent, outward orientation", path.display());
        }
        mesh = m;
    }
    Ok(mesh)
}

/// Reads a scene file and its meshes (each once, as [`load_mesh`] reads a mesh). Errors name
/// the scene file and the key, or the mesh file.
pub fn load_scene(path: &Path, input: Input, quiet: bool) -> Result<(geometry::scene::file::SceneFile, Vec<Mesh>)> {
    let bytes = geometry::io::read_file(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|_| anyhow::anyhow!("{}: not UTF-8 text", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let file =
        geometry::scene::file::SceneFile::parse(text, dir).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let meshes = file
        .meshes
        .iter()
        .map(|m| {
            if geometry::scene::file::is_scene_path(m) {
                bail!("{}: {}: a scene's instances are meshes, not scenes", path.display(), m.display());
            }
            load_mesh(m, input, quiet).with_context(|| format!("{}: instance mesh", path.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((file, meshes))
}

/// Reads and checks a model file, naming it in any error.
pub fn load_model(path: &Path) -> Result<neural::model::Model> {
    let bytes = geometry::io::read_file(path)?;
    neural::model::Model::from_bytes(&bytes).with_context(|| format!("{}: cannot read the model", path.display()))
}

/// One warning line on stderr (unless `quiet`) naming what is degenerate in the mesh: zero-area
/// and duplicate triangles, unreferenced vertices, inconsistently oriented edges. The commands
/// still answer (degenerate triangles bound nothing; unreferenced vertices do not move; an
/// inconsistent orientation takes winding-number signs unless `--orient` mends it).
pub fn warn_degenerate(path: &Path, topo: &geometry::EdgeCounts, quiet: bool) {
    if quiet {
        return;
    }
    let mut parts = Vec::new();
    let mut say = |n: usize, what: &str| {
        if n > 0 {
            parts.push(format!("{n} {what}"));
        }
    };
    say(topo.degenerate_faces, "zero-area triangles");
    say(topo.duplicate_faces, "duplicate triangles");
    say(topo.isolated_vertices, "unreferenced vertices");
    say(topo.inconsistent_edges, "inconsistently oriented edges (winding-number signs; --orient mends it)");
    if !parts.is_empty() {
        eprintln!("warning: {}: {}", path.display(), parts.join(", "));
    }
}

/// Prints the summary: pretty JSON on stdout with `--json`.
pub fn emit_json(json: bool, value: &serde_json::Value) {
    if json {
        println!("{}", serde_json::to_string_pretty(value).unwrap_or_default());
    }
}

/// Outputs being written now: an interrupt removes their temporary files.
static WRITING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Temporary files of outputs written a chunk at a time: an interrupt removes them.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// A temporary file that is removed when dropped (an error or a panic mid-write) and on an
/// interrupt, unless [`TempFile::persist`] has renamed it into place.
pub struct TempFile {
    path: PathBuf,
}

impl TempFile {
    /// The temporary file beside `target` ([`geometry::io::temp_path`]), registered for removal.
    pub fn for_target(target: &Path) -> TempFile {
        let path = geometry::io::temp_path(target);
        if let Ok(mut t) = TEMPS.lock() {
            t.push(path.clone());
        }
        TempFile { path }
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames it to `target`.
    pub fn persist(self, target: &Path) -> Result<()> {
        std::fs::rename(&self.path, target).with_context(|| format!("{}: cannot write", target.display()))
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        // After `persist` the file is gone and this removes nothing.
        let _ = std::fs::remove_file(&self.path);
        if let Ok(mut t) = TEMPS.lock() {
            t.retain(|p| p != &self.path);
        }
    }
}

/// Refuses an output path before any work: one that names a folder, or lies in a folder that
/// does not exist (the write would fail only at the end, after the work).
pub fn check_writable(path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!("{}: is a folder (name the file to write)", path.display());
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        bail!("{}: no such folder {}", path.display(), parent.display());
    }
    Ok(())
}

/// Writes bytes atomically (temporary file, then rename). An interrupt while it writes removes
/// the temporary file ([`on_interrupt`]).
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Ok(mut w) = WRITING.lock() {
        w.push(path.to_path_buf());
    }
    let result = write_atomic(path, bytes);
    if let Ok(mut w) = WRITING.lock() {
        w.retain(|p| p != path);
    }
    Ok(result?)
}

/// Writes a mesh as OBJ or PLY (binary) by the path's extension, atomically as
/// [`write_output`]; the caller has checked the extension.
pub fn write_mesh_output(path: &Path, mesh: &geometry::Mesh) -> Result<()> {
    let ply = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ply"));
    let bytes = if ply { geometry::io::ply_bytes(mesh, None) } else { geometry::io::obj_string(mesh).into_bytes() };
    write_output(path, &bytes)
}

/// Ctrl-C (SIGINT, and SIGTERM): stop at once, removing the temporary file of any output being
/// written (a finished output was renamed into place whole; an unstarted one does not exist),
/// and exit with 130. Installed once at the start of `main`.
pub fn on_interrupt() {
    let _ = ctrlc::set_handler(|| {
        if let Ok(w) = WRITING.lock() {
            for p in w.iter() {
                let _ = std::fs::remove_file(geometry::io::temp_path(p));
            }
        }
        if let Ok(t) = TEMPS.lock() {
            for p in t.iter() {
                let _ = std::fs::remove_file(p);
            }
        }
        eprintln!("interrupted");
        std::process::exit(130);
    });
}

/// Checks that an output's extension is one of `allowed` before any work is done.
pub fn check_extension(path: &Path, allowed: &[&str], what: &str) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !allowed.contains(&ext.as_str()) {
        bail!(
            "{}: {what} must end in {}",
            path.display(),
            allowed.iter().map(|a| format!(".{a}")).collect::<Vec<_>>().join(" or ")
        );
    }
    Ok(())
}

/// Milliseconds since `t`.
pub fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// A progress bar on stderr when it is a terminal and `quiet` is off; hidden otherwise.
pub fn progress(len: u64, quiet: bool, msg: &'static str) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(msg);
    pb
}

/// Parses `X,Y,Z` (negative components allowed).
pub fn parse_vec3(s: &str) -> Result<glam::Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("'{s}': expected three comma-separated numbers X,Y,Z"));
    }
    let mut v = [0.0f32; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{s}': '{p}' is not a finite number"))?;
    }
    Ok(glam::Vec3::from_array(v))
}

/// B's placement flags, as `collide`, `distance` and `render` take them (SPEC): scaled about its
/// box centre, rotated (degrees, X then Y then Z) about it, then translated.
#[derive(clap::Args, Clone, Copy)]
pub struct PlacementArgs {
    /// Translation of B, X,Y,Z in mesh units.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,0,0")]
    pub translate: glam::Vec3,
    /// Rotation of B in degrees about X, then Y, then Z, about B's box centre.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,0,0")]
    pub rotate: glam::Vec3,
    /// Uniform scale of B about its box centre.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub scale: f32,
}

impl PlacementArgs {
    /// The placement, or an error naming the flag when the scale is not a positive number or
    /// an angle or offset is not finite.
    pub fn placement(&self) -> Result<geometry::Placement> {
        geometry::Placement::checked(self.scale, self.rotate, self.translate)
            .map_err(|e| anyhow::anyhow!("--{} {}", e.field, e.problem))
    }
}
