//! `--backend cpu|gpu|auto`: which device runs the work, and saying so on stderr.

use anyhow::{Result, bail};
use compute::GpuContext;
use std::str::FromStr;

/// The user's choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// Always the CPU.
    Cpu,
    /// A GPU adapter (lavapipe counts), or fail.
    Gpu,
    /// A GPU adapter when one is found, else the CPU.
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

/// Opens a GPU for `gpu` and `auto` (falling back for `auto`), saying which on stderr.
pub fn choose(b: Backend, quiet: bool) -> Result<Choice> {
    if b == Backend::Cpu {
        return Ok(Choice::Cpu);
    }
    match GpuContext::new() {
        Ok(ctx) => {
            if !quiet {
                eprintln!("backend: GPU adapter {}", ctx.describe());
            }
            Ok(Choice::Gpu(ctx))
        }
        Err(e) if b == Backend::Auto => {
            if !quiet {
                eprintln!("backend: {e}; falling back to the CPU");
            }
            Ok(Choice::Cpu)
        }
        Err(e) => bail!("--backend gpu: {e}"),
    }
}
