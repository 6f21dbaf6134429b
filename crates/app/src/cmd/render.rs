//! `levelsets render MESH_A [MESH_B] -o IMAGE.png [--translate/--rotate/--scale] [--color
//! flat|delta|sdf|contact] [--arrows] [--slice AXIS=T] [--yaw D --pitch D] [--size WxH]`: the
//! window's 3D view drawn headless by the same renderer, on any GPU adapter (software ones
//! included); where none exists, the software rasterizer draws A alone (flat or δ colours).

use crate::output::{check_extension, load_mesh, write_output};
use crate::render::{View, render};
use crate::slice::SliceAt;
use crate::view::camera::Camera;
use crate::view::draw::{colours, mesh_vertices, overlay, slice_plane, view_bounds};
use crate::view::scene::{Method, Scene};
use anyhow::{Result, bail};
use compute::render::{MeshStyle, Renderer};
use geometry::Adjacency;
use geometry::smooth::laplacian::{delta_colors, differential_coordinates, norm_quantile};
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Color {
    /// Plain colours.
    Flat,
    /// A by |δ|, white to blue.
    Delta,
    /// B's vertices by A's φ at them (the slice's colours).
    Sdf,
    /// The window's contact colours: B's vertices inside A light green, A's inside B dark green.
    Contact,
}

#[derive(clap::Args)]
pub struct Args {
    /// Mesh A.
    mesh: PathBuf,
    /// Mesh B (placed as `collide` places it).
    mesh_b: Option<PathBuf>,
    /// The picture (.png).
    #[arg(short, long)]
    output: PathBuf,
    /// Colouring.
    #[arg(long, value_enum, default_value = "flat")]
    color: Color,
    /// Quantile of |δ| that maps to full blue (with --color delta).
    #[arg(long, default_value_t = 0.99)]
    quantile: f32,
    #[command(flatten)]
    place: crate::output::PlacementArgs,
    /// The penalty forces on B as arrows (the SDF method; needs B).
    #[arg(long)]
    arrows: bool,
    /// A slice through A's grid, e.g. z=0.5, drawn as a plane with its VFF arrows.
    #[arg(long)]
    slice: Option<SliceAt>,
    /// Samples along x of A's grid (for --slice, --arrows, --color sdf|contact).
    #[arg(long, default_value_t = 64)]
    samples_x: u32,
    /// A's grid sparse, exact within this many samples of the surface (as `sdf --narrow-band`;
    /// at least 2): --samples-x then up to 2048.
    #[arg(long)]
    narrow_band: Option<f32>,
    /// Turn about the vertical axis, degrees.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    yaw: f32,
    /// Tilt above the horizon, degrees.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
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
    let placement = a.place.placement()?;
    if let Some(k) = a.narrow_band
        && !(k.is_finite() && k >= 2.0)
    {
        bail!("--narrow-band: the band's half-width must be at least 2 samples, got {k}");
    }
    let most = if a.narrow_band.is_some() { 2048 } else { 512 };
    if !(16..=most).contains(&a.samples_x) {
        bail!("--samples-x must be between 16 and {most} for a picture, got {}", a.samples_x);
    }
    let needs_b = a.arrows || matches!(a.color, Color::Sdf | Color::Contact);
    if needs_b && a.mesh_b.is_none() {
        bail!("--arrows and --color sdf|contact need mesh B");
    }
    let mesh_a = load_mesh(&a.mesh, crate::output::Input::default(), true)?;
    let mesh_b = a.mesh_b.as_ref().map(|p| load_mesh(p, crate::output::Input::default(), true)).transpose()?;
    let ctx = match compute::GpuContext::with_policy(compute::AdapterPolicy::Any) {
        Ok(ctx) => ctx,
        Err(e) => {
            if mesh_b.is_some() || a.slice.is_some() || a.arrows || matches!(a.color, Color::Sdf | Color::Contact) {
                bail!("no GPU adapter ({e}): the software fallback draws mesh A alone, flat or by δ");
            }
            eprintln!("render: no GPU adapter ({e}); drawing with the software rasterizer");
            let colors = (a.color == Color::Delta).then(|| delta_of(&mesh_a, a.quantile));
            let img = render(&mesh_a, colors.as_deref(), View { yaw: a.yaw, pitch: a.pitch, width: w, height: h });
            let mut bytes = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
            return write_output(&a.output, &bytes);
        }
    };
    // The scene as the window holds it; without B, a point far away stands in (never drawn).
    let b_or_dot = mesh_b.clone().unwrap_or_else(|| crate::view::builtin::builtin("cube").expect("built in"));
    let mut scene = Scene::new(mesh_a.clone(), b_or_dot);
    scene.placement = placement;
    scene.samples_x = a.samples_x;
    scene.narrow_band = a.narrow_band;
    scene.method = Method::Both;
    scene.slice = a.slice;
    scene.show_vff = a.slice.is_some();
    let grid_needed = needs_b || a.slice.is_some();
    if grid_needed {
        scene.rebuild();
        scene.wait_rebuild();
    }
    // B's pose (and, with A's structures, the frame's contacts) as the window makes them.
    scene.query();
    scene.delta_quantile = (a.color == Color::Delta).then_some(a.quantile);
    // Contact colours only when asked (the forces stay for the arrows).
    let (a_colors, mut b_colors) = if a.color == Color::Contact {
        colours(&scene)
    } else {
        let (m, s) = (std::mem::take(&mut scene.mesh_contact), std::mem::take(&mut scene.sdf_contact));
        let plain = colours(&scene);
        (scene.mesh_contact, scene.sdf_contact) = (m, s);
        plain
    };
    if a.color == Color::Sdf
        && let Some(built) = &scene.built
    {
        let world = scene.b_world();
        let phis: Vec<f32> = world.iter().map(|p| built.sdf.sample(*p).unwrap_or(f32::INFINITY)).collect();
        let (max_out, max_in) = phis
            .iter()
            .filter(|x| x.is_finite())
            .fold((1e-30f32, 1e-30f32), |(o, i), &x| if x >= 0.0 { (o.max(x), i) } else { (o, i.max(-x)) });
        b_colors = phis
            .iter()
            .map(|&x| {
                let c = if x.is_finite() { crate::slice::phi_color(x, max_out, max_in) } else { [200, 200, 200] };
                [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0, 1.0]
            })
            .collect();
    }
    let mut r = Renderer::new(&ctx, None);
    let a_gpu = r.upload(&mesh_vertices(&scene.a, &a_colors), &scene.a.triangles, MeshStyle::default());
    let b_model = glam::Mat4::from(scene.pose().forward);
    let b_gpu = mesh_b.as_ref().map(|b| {
        r.upload(&mesh_vertices(b, &b_colors), &b.triangles, MeshStyle { model: b_model, ..Default::default() })
    });
    let slice_gpu = match (a.slice, &scene.built) {
        (Some(at), Some(built)) => {
            let (v, t) = built.sdf.with_slice(at, |g| slice_plane(g, at));
            Some(r.upload(&v, &t, MeshStyle { unlit: true, ..Default::default() }))
        }
        _ => None,
    };
    let overlay = overlay(&scene, 0.15, a.arrows, a.arrows);
    let bounds = if mesh_b.is_some() { view_bounds(&scene) } else { mesh_a.bounds() };
    let aspect = w as f32 / h as f32;
    let camera = Camera::fit(&bounds, a.yaw.to_radians(), a.pitch.to_radians(), aspect);
    let meshes: Vec<&compute::render::GpuMesh> =
        [Some(&a_gpu), b_gpu.as_ref(), slice_gpu.as_ref()].into_iter().flatten().collect();
    r.draw((w, h), camera.view_proj(aspect), camera.eye(), &meshes, &overlay);
    let (_, _, px) = r.read_pixels()?;
    let img = image::RgbaImage::from_raw(w, h, px).ok_or_else(|| anyhow::anyhow!("the picture has the wrong size"))?;
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    write_output(&a.output, &bytes)
}

fn delta_of(mesh: &geometry::Mesh, q: f32) -> Vec<[u8; 3]> {
    let d = differential_coordinates(&mesh.positions, &Adjacency::from_mesh(mesh));
    delta_colors(&d, norm_quantile(&d, q))
}
