//! What every command shares: reading the input mesh, writing outputs atomically, the `--json`
//! summary on stdout, timings and progress bars.

use anyhow::{Result, bail};
use geometry::Mesh;
use geometry::io::{read_mesh, write_atomic};
use std::io::IsTerminal;
use std::path::Path;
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
#[derive(clap::Args, Clone, Copy)]
pub struct Input {
    /// Merge vertices with bit-identical positions first (STL files need it to be closed).
    #[arg(long)]
    pub merge: bool,
}

/// Reads a mesh, optionally merging bit-identical vertices (and saying so on stderr).
pub fn load_mesh(path: &Path, merge: bool, quiet: bool) -> Result<Mesh> {
    let mesh = read_mesh(path)?;
    if merge {
        let (m, removed) = mesh.merged_duplicates();
        if !quiet {
            eprintln!("{}: merged {removed} duplicate vertices", path.display());
        }
        return Ok(m);
    }
    Ok(mesh)
}

/// Prints the summary: pretty JSON on stdout with `--json`.
pub fn emit_json(json: bool, value: &serde_json::Value) {
    if json {
        println!("{}", serde_json::to_string_pretty(value).unwrap_or_default());
    }
}

/// Writes bytes atomically (temporary file, then rename).
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(write_atomic(path, bytes)?)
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
