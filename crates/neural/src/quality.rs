//! How good a fit is, against an independent answer: a mesh's exact signed distance, or the
//! oriented cloud itself (its winding number for the sign, its points for the surface).
//!
//! - `inside_iou`: |inside ∩ inside'| / |inside ∪ inside'| over [`UNIFORM_POINTS`] uniform
//!   points in the reference's box padded by 5 % of its largest side (as `sdf` pads).
//! - `ghost_fraction`: the share of those points that are outside, farther than
//!   [`GHOST_DISTANCE`] of the box diagonal from the surface, and called inside by the field.
//! - `chamfer`: the mean of the two one-sided mean distances between the reconstruction (marching
//!   cubes at `samples_x`) and the surface (the mesh, or the cloud's points), in the reference's
//!   units and over its box diagonal.
//! - `mean_abs_phi_surface`: mean |φ| at the cloud's points (or points sampled on the mesh).

use crate::field::{Field, NeuralField};
use crate::prior::SUBSAMPLE;
use geometry::grid::marching_cubes;
use geometry::mesh::sample::{SplitMix64, sample_surface};
use geometry::sign::SignMethod;
use geometry::{Bounds, GridSpec, Mesh, MeshDistance};
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;

/// Uniform points the sign figures are counted on.
pub const UNIFORM_POINTS: usize = 100_000;
/// Points sampled on a mesh for the Chamfer distance and mean |φ| on the surface.
pub const SURFACE_POINTS: usize = 100_000;
/// A wrong "inside" farther than this share of the diagonal from the surface is a ghost.
pub const GHOST_DISTANCE: f32 = 0.05;

/// The figures of one evaluation (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quality {
    /// What the field was held to: "mesh" or "cloud".
    pub reference: &'static str,
    /// Uniform points.
    pub points: usize,
    /// Inside IoU on them.
    pub inside_iou: f64,
    /// Share of them whose sign agrees.
    pub sign_agreement: f64,
    /// Share of them that are ghosts.
    pub ghost_fraction: f64,
    /// Share of them the reference calls inside.
    pub inside_fraction: f64,
    /// The Chamfer distance, reference units.
    pub chamfer: f64,
    /// The Chamfer distance over the reference box's diagonal.
    pub chamfer_over_diagonal: f64,
    /// Mean |φ| on the surface, reference units.
    pub mean_abs_phi_surface: f64,
    /// Vertices of the reconstruction (0: the zero level set does not cross the grid).
    pub reconstruction_vertices: usize,
    /// The reconstruction grid's samples along x.
    pub samples_x: u32,
}

/// The grid over the model's box [−1, 1]³ (mapped back to the cloud's frame) padded by two cells
/// that a reconstruction at `samples_x` samples, and its points in C order.
pub fn reconstruction_grid(field: &NeuralField, samples_x: u32) -> Result<(GridSpec, Vec<Vec3>), String> {
    if samples_x < 4 {
        return Err("--samples-x must be at least 4".into());
    }
    let nz = field.normalization;
    let h = 2.0 / (samples_x - 1) as f32 / nz.scale;
    let b = Bounds { min: nz.inverse(Vec3::splat(-1.0)), max: nz.inverse(Vec3::splat(1.0)) };
    let spec = GridSpec::for_bounds(&b, samples_x, Some(2.0 * h)).map_err(|e| e.to_string())?;
    let n = spec.len().unwrap_or(usize::MAX);
    if n > 1 << 28 {
        return Err(format!("--samples-x {samples_x} makes {n} samples; at most 2^28"));
    }
    let mut pts = Vec::with_capacity(n);
    for i in 0..spec.dims.x {
        for j in 0..spec.dims.y {
            for k in 0..spec.dims.z {
                pts.push(spec.point(i, j, k));
            }
        }
    }
    Ok((spec, pts))
}

/// The model's zero level set by marching cubes on [`reconstruction_grid`], in the cloud's frame.
pub fn reconstruct(field: &NeuralField, samples_x: u32) -> Result<(Mesh, GridSpec), String> {
    let (spec, pts) = reconstruction_grid(field, samples_x)?;
    let values = field.values(&pts);
    Ok((marching_cubes(&spec, &values, 0.0), spec))
}

/// `n` uniform points in `b` (seeded, so every evaluation of a box uses the same ones).
fn uniform(b: &Bounds, n: usize) -> Vec<Vec3> {
    let mut rng = SplitMix64(0x0E7A_1000);
    let mut r = || rng.next_f64() as f32;
    (0..n).map(|_| b.min + b.size() * Vec3::new(r(), r(), r())).collect()
}

/// The box the sign figures sample: `b` padded by 5 % of its largest side.
fn sign_box(b: &Bounds) -> Bounds {
    b.padded(0.05 * b.size().max_element())
}

/// The sign figures from the field's values and the reference's inside flags and distances.
struct Signs {
    iou: f64,
    agreement: f64,
    ghosts: f64,
    inside: f64,
}

fn signs(phi: &[f32], inside: &[bool], distance: &[f32], ghost_at: f32) -> Signs {
    let n = phi.len() as f64;
    let (mut both, mut either, mut agree, mut ghosts, mut ins) = (0usize, 0usize, 0usize, 0usize, 0usize);
    for ((&f, &t), &d) in phi.iter().zip(inside).zip(distance) {
        let p = f < 0.0;
        both += (p && t) as usize;
        either += (p || t) as usize;
        agree += (p == t) as usize;
        ghosts += (p && !t && d > ghost_at) as usize;
        ins += t as usize;
    }
    Signs {
        iou: if either == 0 { 1.0 } else { both as f64 / either as f64 },
        agreement: agree as f64 / n,
        ghosts: ghosts as f64 / n,
        inside: ins as f64 / n,
    }
}

/// The field held to `mesh`'s exact signed distance (signs `auto`), the reconstruction at
/// `samples_x`; `cloud`, when given, is where mean |φ| is taken (else points on the mesh).
pub fn against_mesh(
    field: &NeuralField,
    mesh: &Mesh,
    cloud: Option<&[Vec3]>,
    samples_x: u32,
) -> Result<Quality, String> {
    let md = MeshDistance::new(mesh, SignMethod::Auto);
    let b = mesh.bounds();
    let diag = b.diagonal();
    let pts = uniform(&sign_box(&b), UNIFORM_POINTS);
    let mut truth = vec![0.0f32; pts.len()];
    md.signed_distances(&pts, &mut truth);
    let phi = field.values(&pts);
    let inside: Vec<bool> = truth.iter().map(|d| *d < 0.0).collect();
    let dist: Vec<f32> = truth.iter().map(|d| d.abs()).collect();
    let s = signs(&phi, &inside, &dist, GHOST_DISTANCE * diag);
    let surface: Vec<Vec3> = sample_surface(mesh, SURFACE_POINTS, 1).into_iter().map(|(p, _)| p).collect();
    let to_mesh = |p: &[Vec3]| {
        let mut d = vec![0.0f32; p.len()];
        md.signed_distances(p, &mut d);
        d
    };
    let on = cloud.unwrap_or(&surface);
    figures("mesh", field, pts.len(), s, diag, on, &surface, to_mesh, samples_x)
}

/// The field held to the oriented cloud alone: the sign of the cloud's generalized winding
/// number (area-weighted dipoles, Barill et al. 2018) and the distance to its nearest point.
pub fn against_cloud(field: &NeuralField, cloud: &[(Vec3, Vec3)], samples_x: u32) -> Result<Quality, String> {
    if cloud.is_empty() {
        return Err("the cloud holds no point".into());
    }
    let points: Vec<[f32; 3]> = cloud.iter().map(|(p, _)| p.to_array()).collect();
    let tree = rstar::RTree::bulk_load(points.clone());
    let b = Bounds::of_points(cloud.iter().map(|(p, _)| p));
    let diag = b.diagonal();
    let pts = uniform(&sign_box(&b), UNIFORM_POINTS);
    let winding = cloud_winding(cloud, &tree, &pts);
    let inside: Vec<bool> = winding.iter().map(|w| *w > 0.5).collect();
    let nearest = |p: &Vec3| {
        tree.nearest_neighbor_iter_with_distance_2(p.to_array()).next().map_or(f32::INFINITY, |(_, d2)| d2.sqrt())
    };
    let dist: Vec<f32> = pts.par_iter().map(nearest).collect();
    let phi = field.values(&pts);
    let s = signs(&phi, &inside, &dist, GHOST_DISTANCE * diag);
    let on: Vec<Vec3> = cloud.iter().map(|(p, _)| *p).collect();
    let to_cloud = |p: &[Vec3]| p.par_iter().map(nearest).collect();
    figures("cloud", field, pts.len(), s, diag, &on, &on, to_cloud, samples_x)
}

/// The figures once the reference has answered the uniform points (`s`): mean |φ| at `on`, and
/// the Chamfer distance between the reconstruction and the points `surface` of the reference,
/// `to_reference` giving the distance from points to the reference's surface.
#[allow(clippy::too_many_arguments)]
fn figures(
    reference: &'static str,
    field: &NeuralField,
    points: usize,
    s: Signs,
    diag: f32,
    on: &[Vec3],
    surface: &[Vec3],
    to_reference: impl Fn(&[Vec3]) -> Vec<f32>,
    samples_x: u32,
) -> Result<Quality, String> {
    let mean_abs = mean_abs_of(&field.values(on));
    let (recon, _) = reconstruct(field, samples_x)?;
    let chamfer = if recon.triangles.is_empty() {
        f64::INFINITY
    } else {
        let d1 = to_reference(&recon.positions);
        let rd = MeshDistance::new(&recon, SignMethod::Parity);
        let mut d2 = vec![0.0f32; surface.len()];
        rd.signed_distances(surface, &mut d2);
        0.5 * (mean_abs_of(&d1) + mean_abs_of(&d2))
    };
    Ok(Quality {
        reference,
        points,
        inside_iou: s.iou,
        sign_agreement: s.agreement,
        ghost_fraction: s.ghosts,
        inside_fraction: s.inside,
        chamfer,
        chamfer_over_diagonal: chamfer / diag as f64,
        mean_abs_phi_surface: mean_abs,
        reconstruction_vertices: recon.positions.len(),
        samples_x,
    })
}

/// The oriented cloud's winding number at `at`: dipoles of at most [`SUBSAMPLE`] points (an even
/// stride), each weighted by the area π r₈² / 8 its eighth neighbour's distance gives.
pub fn cloud_winding(cloud: &[(Vec3, Vec3)], tree: &rstar::RTree<[f32; 3]>, at: &[Vec3]) -> Vec<f32> {
    let stride = cloud.len().div_ceil(SUBSAMPLE).max(1);
    let sub: Vec<(Vec3, Vec3)> = cloud.iter().step_by(stride).copied().collect();
    // Each dipole's area from its neighbours in the whole cloud, scaled to the subsample's share.
    let dipoles: Vec<(Vec3, Vec3)> = sub
        .par_iter()
        .map(|(p, n)| {
            let r2 = tree.nearest_neighbor_iter_with_distance_2(p.to_array()).nth(8).map_or(0.0, |(_, d2)| d2);
            let a = std::f32::consts::PI * r2 / 8.0 * stride as f32;
            (*p, n.normalize_or_zero() * a / (4.0 * std::f32::consts::PI))
        })
        .collect();
    at.par_iter()
        .map(|q| {
            dipoles
                .iter()
                .map(|(p, an)| {
                    let d = *p - *q;
                    let r2 = d.length_squared().max(1e-30);
                    d.dot(*an) / (r2 * r2.sqrt())
                })
                .sum()
        })
        .collect()
}

fn mean_abs_of(v: &[f32]) -> f64 {
    v.iter().map(|x| x.abs() as f64).sum::<f64>() / v.len().max(1) as f64
}
