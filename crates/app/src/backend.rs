//! `--backend cpu|gpu|auto`: which device runs the work, and saying so on stderr.

use anyhow::{Result, bail};
use compute::{AdapterPolicy, GpuContext};
use std::str::FromStr;

/// The user's choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// Always the CPU.
    Cpu,
    /// Any GPU adapter (software ones such as lavapipe count), or fail.
    Gpu,
    /// A real GPU adapter when one is found (discrete, then integrated, then virtual; software
    /// adapters do not count), else the CPU.
    Auto,
}

impl FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "cpu" => Ok(Backend::Cpu),
            "gpu" => Ok(Backend::Gpu),
            "auto" => Ok(Backend::Auto),
            _ => Err(format!("unknown backend '{s}' (cpu, gpu or auto)")),
        }
    }
}

/// Where the work runs.
pub enum Choice {
    /// On this GPU.
    Gpu(GpuContext),
    /// On the CPU (all threads).
    Cpu,
}

impl Choice {
    /// The name reported in JSON: the adapter's, or "cpu".
    pub fn name(&self) -> String {
        match self {
            Choice::Gpu(c) => c.info.name.clone(),
            Choice::Cpu => "cpu".into(),
        }
    }
}

/// Opens a GPU for `gpu` (any adapter) and `auto` (real GPUs only, else the CPU), saying in
/// one line on stderr which it runs on.
pub fn choose(b: Backend, quiet: bool) -> Result<Choice> {
    let policy = match b {
        Backend::Cpu => return Ok(Choice::Cpu),
        Backend::Gpu => AdapterPolicy::Any,
        Backend::Auto => AdapterPolicy::HardwareOnly,
    };
    match GpuContext::with_policy(policy) {
        Ok(ctx) => {
            if !quiet {
                eprintln!("backend: GPU adapter {}", ctx.describe());
            }
            Ok(Choice::Gpu(ctx))
        }
        Err(e) if b == Backend::Auto => {
            if !quiet {
                let why = match e {
                    compute::GpuError::SoftwareOnly(name) => format!("no real GPU (only the software adapter {name})"),
                    compute::GpuError::NoAdapter => "no GPU adapter".to_string(),
                    e => e.to_string(),
                };
                eprintln!("backend: {why}; running on the CPU");
            }
            Ok(Choice::Cpu)
        }
        Err(e) => bail!("--backend gpu: {e}"),
    }
}

/// Runs `gpu` on the GPU `choice` holds, or `cpu` on the CPU. When the GPU work fails (out of
/// memory, a failed submission, a lost device, a limit exceeded) and the user asked for `auto`,
/// says so in one line and runs `cpu`; with `gpu` the failure is the command's error. Returns
/// the result and where it ran ("cpu" or the adapter's name).
pub fn run_with_fallback<T>(
    choice: &Choice,
    asked: Backend,
    quiet: bool,
    what: &str,
    gpu: impl FnOnce(&GpuContext) -> Result<T>,
    cpu: impl FnOnce() -> T,
) -> Result<(T, String)> {
    match choice {
        Choice::Cpu => Ok((cpu(), "cpu".into())),
        Choice::Gpu(ctx) => match gpu(ctx) {
            Ok(v) => Ok((v, ctx.info.name.clone())),
            Err(e) if asked == Backend::Auto => {
                if !quiet {
                    eprintln!("backend: {what} failed on the GPU ({e:#}); running on the CPU");
                }
                Ok((cpu(), "cpu".into()))
            }
            Err(e) => Err(e.context(format!("{what} on the GPU"))),
        },
    }
}

/// Prepares the process environment so that opening a GPU prints nothing of its own: a private
/// `XDG_RUNTIME_DIR` where none usable is set (Mesa's Wayland code otherwise complains that it
/// is invalid), and Mesa's warning that lavapipe is not a conformant driver silenced (`--backend
/// gpu` on lavapipe is a deliberate choice, and the one line above names the adapter).
///
/// Call it first thing in `main`, before any thread starts: it sets environment variables.
pub fn quiet_gpu_environment() {
    let usable = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| private_dir(std::path::Path::new(&d)));
    if !usable {
        let dir = std::env::temp_dir().join(format!("levelsets-runtime-{}", uid()));
        let made = std::fs::create_dir_all(&dir).is_ok() && make_private(&dir);
        if made && private_dir(&dir) {
            // SAFETY: called at the start of `main`, before any other thread exists, so nothing
            // reads the environment concurrently.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
    if std::env::var_os("MESA_VK_IGNORE_CONFORMANCE_WARNING").is_none() {
        // SAFETY: as above.
        unsafe { std::env::set_var("MESA_VK_IGNORE_CONFORMANCE_WARNING", "1") };
    }
}

/// Whether `d` is a directory only its owner may enter (what the XDG spec asks of the runtime
/// directory; elsewhere any directory).
fn private_dir(d: &std::path::Path) -> bool {
    let Ok(meta) = std::fs::metadata(d) else { return false };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        meta.is_dir() && meta.mode() & 0o077 == 0 && meta.uid() == uid()
    }
    #[cfg(not(unix))]
    meta.is_dir()
}

#[cfg(unix)]
fn make_private(d: &std::path::Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(d, std::fs::Permissions::from_mode(0o700)).is_ok()
}

#[cfg(not(unix))]
fn make_private(_: &std::path::Path) -> bool {
    true
}

/// The user's id (for a per-user runtime directory).
fn uid() -> u32 {
    #[cfg(unix)]
    // SAFETY: getuid has no preconditions and cannot fail.
    unsafe {
        libc::getuid()
    }
    #[cfg(not(unix))]
    0
}

/// The stored bricks of sparse plan `p` filled on `choice` (the GPU's bake shader, or the CPU's
/// threads with `md` prepared for it), with a progress bar labelled `label`; with `auto`, a
/// failure on the GPU runs the CPU. Returns the values, `md` (as prepared) and where they ran.
pub fn fill_sparse(
    md: geometry::MeshDistance,
    p: &geometry::grid::sparse::bake::Plan,
    choice: &Choice,
    asked: Backend,
    quiet: bool,
    label: &'static str,
) -> Result<(Vec<f32>, geometry::MeshDistance, String)> {
    use geometry::grid::sparse::bake::{fill_values, prepare};
    // The occupancy grid serves the CPU's fill only.
    let md = if matches!(choice, Choice::Cpu) { prepare(md, p) } else { md };
    let pb = crate::output::progress(p.stored.len() as u64, quiet, label);
    let tick = |n: usize| {
        if n.is_multiple_of(256) {
            pb.set_position(n as u64);
        }
    };
    let (values, name) = run_with_fallback(
        choice,
        asked,
        quiet,
        "the sparse bake",
        |ctx| Ok(compute::bake::GpuBaker::new(ctx, &md)?.sparse_values(p, &tick)?),
        || fill_values(&md, p, &tick),
    )?;
    pb.finish_and_clear();
    Ok((values, md, name))
}
