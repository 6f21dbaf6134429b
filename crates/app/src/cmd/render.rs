//! `levelsets render MESH -o IMAGE.png [--color flat|delta] [--yaw Y --pitch P] [--size WxH]`.

use crate::output::{check_extension, load_mesh, write_output};
use crate::render::{View, render};
use anyhow::{Result, bail};
use geometry::Adjacency;
use geometry::smooth::laplacian::{delta_colors, differential_coordinates, norm_quantile};
use std::path::PathBuf;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Color {
    /// Light grey.
    Flat,
    /// |δ| from white to blue, as `diffcoords` colours it.
    Delta,
}

#[derive(clap::Args)]
pub struct Args {
    /// The mesh.
    mesh: PathBuf,
    /// The picture (.png).
    #[arg(short, long)]
    output: PathBuf,
    /// Colouring.
    #[arg(long, value_enum, default_value = "flat")]
    color: Color,
    /// Quantile of |δ| that maps to full blue (with --color delta).
    #[arg(long, default_value_t = 0.99)]
    quantile: f32,
    /// Turn about the vertical axis, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    yaw: f32,
    /// Tilt about the horizontal axis, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pitch: f32,
    /// Picture size, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x480")]
    size: String,
}

pub fn run(a: Args) -> Result<()> {
    check_extension(&a.output, &["png"], "the picture")?;
    let (w, h) = a
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|&(w, h)| (8..=8192).contains(&w) && (8..=8192).contains(&h))
        .ok_or_else(|| {
            anyhow::anyhow!("--size '{}': expected WIDTHxHEIGHT between 8 and 8192, e.g. 640x480", a.size)
        })?;
    if !(a.yaw.is_finite() && a.pitch.is_finite()) {
        bail!("--yaw and --pitch must be finite");
    }
    let mesh = load_mesh(&a.mesh, crate::output::Input::default(), true)?;
    let colors = match a.color {
        Color::Flat => None,
        Color::Delta => {
            let d = differential_coordinates(&mesh.positions, &Adjacency::from_mesh(&mesh));
            Some(delta_colors(&d, norm_quantile(&d, a.quantile)))
        }
    };
    let img = render(&mesh, colors.as_deref(), View { yaw: a.yaw, pitch: a.pitch, width: w, height: h });
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    write_output(&a.output, &bytes)
}
