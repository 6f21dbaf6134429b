//! `levelsets sample-sdf MESH -o OUT.npz -n N [--near F] [--sigma S1,S2] [--normalize sphere|box]
//! [--seed S] [--closest]`: DeepSDF-style training samples with exact signed distances.

use crate::output::{check_extension, emit_json, load_mesh, ms_since, write_output};
use anyhow::{Result, bail};
use geometry::distance::samples::{Normalize, SampleOptions, sample_sdf};
use geometry::io::npz_f32_bytes;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The mesh.
    mesh: PathBuf,
    /// The samples: `pos` and `neg` float32 (k, 4) = x, y, z, sdf in the normalised frame, `scale`
    /// and `offset` (x_n = (x + offset)·scale), as DeepSDF's .npz files.
    #[arg(short, long)]
    output: PathBuf,
    /// Points in all.
    #[arg(short, default_value_t = 250_000)]
    n: usize,
    /// Fraction near the surface (the rest uniform in [−1, 1]³).
    #[arg(long, default_value_t = 0.95)]
    near: f32,
    /// The two noise standard deviations of the near samples, normalised units.
    #[arg(long, default_value = "0.05,0.0158")]
    sigma: String,
    /// sphere (the farthest vertex at 1) or box (the largest side spans [−1, 1]).
    #[arg(long, default_value = "sphere")]
    normalize: Normalize,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Also write each sample's closest surface point and its triangle's normal
    /// (`pos_closest`, `pos_normals`, `neg_closest`, `neg_normals`, float32 (k, 3)).
    #[arg(long)]
    closest: bool,
    /// Refuse more samples than fit in this much memory (bytes; K, M, G; default a quarter of RAM).
    #[arg(long)]
    max_memory: Option<String>,
    #[command(flatten)]
    common: crate::output::Common,
    #[command(flatten)]
    input: crate::output::Input,
}

pub fn run(a: Args) -> Result<()> {
    check_extension(&a.output, &["npz"], "the samples")?;
    let s: Vec<f32> = a
        .sigma
        .split(',')
        .map(|t| t.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("--sigma takes two standard deviations S1,S2, got '{}'", a.sigma))?;
    if s.len() != 2 {
        bail!("--sigma takes two non-negative standard deviations S1,S2, got '{}'", a.sigma);
    }
    let o = SampleOptions {
        n: a.n,
        near: a.near,
        sigmas: [s[0], s[1]],
        normalize: a.normalize,
        seed: a.seed,
        closest: a.closest,
    };
    // The options as the CLI spells them: -n, --near, --sigma.
    o.check().map_err(|e| anyhow::anyhow!("{}{e}", if e.starts_with("n ") { "-" } else { "--" }))?;
    crate::memory::check_bytes(&format!("{} samples", a.n), o.bytes_needed(), a.max_memory.as_deref())?;
    let mesh = load_mesh(&a.mesh, a.input, a.common.quiet)?;
    let t0 = Instant::now();
    let r = sample_sdf(&mesh, &o);
    let total = ms_since(t0);
    let d = r.split();
    let (kp, kn) = (d.pos.len() / 4, d.neg.len() / 4);
    let offset = r.offset.to_array();
    let mut arrays: Vec<(&str, &[f32], Vec<usize>)> = vec![
        ("pos", &d.pos, vec![kp, 4]),
        ("neg", &d.neg, vec![kn, 4]),
        ("scale", std::slice::from_ref(&r.scale), vec![]),
        ("offset", &offset, vec![3]),
    ];
    if a.closest {
        arrays.extend([
            ("pos_closest", &d.pos_closest[..], vec![kp, 3]),
            ("pos_normals", &d.pos_normals[..], vec![kp, 3]),
        ]);
        arrays.extend([
            ("neg_closest", &d.neg_closest[..], vec![kn, 3]),
            ("neg_normals", &d.neg_normals[..], vec![kn, 3]),
        ]);
    }
    let list: Vec<(&str, &[f32], &[usize])> = arrays.iter().map(|(n, d, s)| (*n, *d, &s[..])).collect();
    write_output(&a.output, &npz_f32_bytes(&list)?)?;
    if !a.common.quiet && !a.common.json {
        eprintln!("{} samples ({kp} outside, {kn} inside), scale {}, {total:.1} ms", a.n, r.scale);
    }
    emit_json(
        a.common.json,
        &json!({"samples": a.n, "pos": kp, "neg": kn, "scale": r.scale, "offset": offset,
                "near": a.near, "sigma": s, "normalize": format!("{:?}", a.normalize).to_lowercase(),
                "ms": {"total": total}}),
    );
    Ok(())
}
