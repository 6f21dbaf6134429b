//! `levelsets`: command-line tools for level sets of triangle meshes (see SPEC.md).
//! Exit codes: 0 success, 1 bad input, 2 usage error (clap's own).
//!
//! # Map
//! | module | what it holds |
//! |---|---|
//! | `cmd` | one subcommand a file: its flags, its checks and its output (SPEC's records) |
//! | `output` | what the commands share: reading meshes and models, placement flags, JSON, progress, writing files atomically |
//! | `memory`, `cache`, `backend` | the memory guard, the on-disk grid cache, the CPU / GPU choice |
//! | `view` | the view without a window: scene and B's pose, A's structures built in the background, camera, physics, built-in shapes, what is drawn |
//! | `ui` | the window (eframe): `ViewApp` composing the side panel's sections (`ui::panels`, one struct a file), the 3D view (`viewport`), scripts and pictures (`capture`); over `view` |
//! | `render`, `slice`, `plot` | software pictures: meshes, grid slices, loss curves |

mod backend;
mod cache;
mod cmd;
mod memory;
mod output;
mod plot;
mod render;
mod slice;
mod ui;
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// mimalloc keeps freed pages for the next allocation, where the system allocator hands large
/// blocks back to the kernel and the next one faults every page in afresh (the bakes and
/// builds allocate and drop several large arrays in turn).
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Level sets of triangle meshes: smoothing, exact signed distance fields, collisions.
#[derive(Parser)]
#[command(name = "levelsets", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Counts, box, closedness, boundary and non-manifold edges, components, volume and genus.
    Info(cmd::info::Args),
    /// Differential coordinates δ = v − mean(one-ring): a coloured PLY and the raw δ as .npy.
    Diffcoords(cmd::diffcoords::Args),
    /// Taubin shrinking, inflation or λ|μ smoothing.
    Smooth(cmd::smooth::Args),
    /// Signed distance grid (and vector force field) over the mesh's padded box.
    Sdf(cmd::sdf::Args),
    /// Does mesh B, moved, touch mesh A? Mesh and SDF methods, penalty forces on B.
    Collide(cmd::collide::Args),
    /// Exact distance between two meshes' surfaces; depth, deepest point and contacts where they overlap.
    Distance(cmd::distance::Args),
    /// Per-point records against meshes and scenes: signed distance, closest point, triangle, barycentrics, normal, mesh.
    Query(cmd::query::Args),
    /// Oriented point cloud sampled on the surface, area-weighted.
    SamplePoints(cmd::sample_points::Args),
    /// DeepSDF-style training samples with exact signed distances (.npz: pos, neg, scale, offset).
    SampleSdf(cmd::sample_sdf::Args),
    /// SIREN neural SDF: train on an oriented cloud, query, reconstruct, test a moving sphere.
    #[command(subcommand)]
    Siren(cmd::siren::Command),
    /// The window's 3D view drawn headless: A and B placed, contact or δ colours, force arrows, a slice.
    Render(cmd::render::Args),
    /// The real-time window: meshes, smoothing, SDF, collisions with force arrows, physics.
    View(ui::Args),
}

fn main() -> ExitCode {
    // A closed pipe on stdout (`levelsets info --json | head`) ends the process quietly as it
    // ends other Unix tools, not with a panic in println!.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to the default before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    backend::quiet_gpu_environment();
    output::on_interrupt();
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::View(ui::Args::default())) {
        Command::View(a) => ui::run(a),
        Command::Info(a) => cmd::info::run(a),
        Command::Diffcoords(a) => cmd::diffcoords::run(a),
        Command::Smooth(a) => cmd::smooth::run(a),
        Command::Sdf(a) => cmd::sdf::run(a),
        Command::Collide(a) => cmd::collide::run(a),
        Command::Distance(a) => cmd::distance::run(a),
        Command::Query(a) => cmd::query::run(a),
        Command::SamplePoints(a) => cmd::sample_points::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Siren(c) => cmd::siren::run_command(c),
        Command::SampleSdf(a) => cmd::sample_sdf::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
