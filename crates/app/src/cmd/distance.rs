//! `levelsets distance MESH_A MESH_B [--translate X,Y,Z] [--rotate RX,RY,RZ] [--scale S]
//! [--sweep X,Y,Z] [--sweep-turn RX,RY,RZ] [--sign auto|parity|winding] [--json]`: the exact
//! distance between the two surfaces with its witnesses, and where the solids overlap the
//! certified depth, the deepest point and a reduced set of contacts (SPEC, Distance).

use crate::output::{emit_json, load_mesh, ms_since, parse_vec3};
use anyhow::Result;
use geometry::collide::pair::MeshPair;
use geometry::collide::placement::{checked_sweep, checked_sweep_turn};
use geometry::collide::record::PairMs;
use geometry::sign::SignMethod;
use glam::Vec3;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The central mesh A.
    mesh_a: PathBuf,
    /// The moving mesh B.
    mesh_b: PathBuf,
    #[command(flatten)]
    place: crate::output::PlacementArgs,
    /// B moving by this vector (mesh units) from its placement: also the time of impact in [0, 1].
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    sweep: Option<Vec3>,
    /// B also turning by this over the sweep: a rotation vector in degrees (axis times angle, in
    /// the world) about B's box centre, as a physics step turns it; with or without --sweep.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    sweep_turn: Option<Vec3>,
    /// How inside is decided for the depth: auto (parity if closed, else winding), parity or winding.
    #[arg(long, default_value = "auto")]
    sign: SignMethod,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run(a: Args) -> Result<()> {
    let placement = a.place.placement()?;
    if let Some(s) = a.sweep {
        checked_sweep(s).map_err(|e| anyhow::anyhow!("--{e}"))?;
    }
    let turn = a.sweep_turn.map(checked_sweep_turn).transpose().map_err(|e| anyhow::anyhow!("--{e}"))?;
    let mesh_a = load_mesh(&a.mesh_a, a.input, a.common.quiet)?;
    let mesh_b = load_mesh(&a.mesh_b, a.input, a.common.quiet)?;
    let t0 = Instant::now();
    let mut pair = MeshPair::new(&mesh_a, &mesh_b, a.sign);
    let build = ms_since(t0);
    let tq = Instant::now();
    let r = pair.query(&placement);
    let toi = pair.swept(&placement, a.sweep, turn);
    let query = ms_since(tq);
    let c = &r.closest;
    let ms = PairMs { build: Some(build), query, total: Some(ms_since(t0)) };
    let out = serde_json::to_value(r.record(pair.a().sign, toi, ms))?;
    if !a.common.json && !a.common.quiet {
        if r.intersecting {
            eprintln!(
                "intersecting: depth {:.6} (± {:.2e}), {} contacts; surface distance {:.6}",
                r.depth,
                r.tolerance,
                r.contacts.len(),
                c.distance
            );
        } else {
            eprintln!(
                "apart: distance {:.6} between {} on A (triangle {}) and {} on B (triangle {})",
                c.distance, c.a, c.triangle_a, c.b, c.triangle_b
            );
        }
        if let Some(toi) = toi {
            match toi {
                Some((t, _)) => eprintln!("time of impact along the sweep: {t:.6}"),
                None => eprintln!("no impact along the sweep"),
            }
        }
    }
    emit_json(a.common.json, &out);
    Ok(())
}
