//! DeepSDF-style training samples (Park et al. 2019): the mesh normalised to the unit sphere (or
//! its box to [−1, 1]), surface samples perturbed by Gaussian noise at two scales, uniform
//! samples in [−1, 1]³, each with its exact signed distance in the normalised frame.
//!
//! Normalised coordinates are x_n = (x + offset)·scale; distances scale by `scale` too.

use super::MeshDistance;
use crate::mesh::Mesh;
use crate::mesh::sample::{SplitMix64, sample_surface};
use crate::sign::SignMethod;
use glam::Vec3;
use rayon::prelude::*;

/// How the mesh is brought to a standard size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Normalize {
    /// Box centre to the origin, the farthest vertex at distance 1 (DeepSDF, mesh_to_sdf).
    Sphere,
    /// Box centre to the origin, the largest side spanning [−1, 1].
    Box,
}

impl std::str::FromStr for Normalize {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sphere" => Ok(Normalize::Sphere),
            "box" => Ok(Normalize::Box),
            _ => Err(format!("unknown normalisation '{s}' (sphere or box)")),
        }
    }
}

/// What to sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleOptions {
    /// Points in all.
    pub n: usize,
    /// Fraction near the surface (DeepSDF: 0.95); the rest is uniform in [−1, 1]³.
    pub near: f32,
    /// The two noise standard deviations, in normalised units (DeepSDF's variances 0.0025 and
    /// 0.00025: 0.05 and 0.0158); half the near points each.
    pub sigmas: [f32; 2],
    /// The normalisation.
    pub normalize: Normalize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Also return each point's closest surface point and that triangle's normal.
    pub closest: bool,
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            n: 250_000,
            near: 0.95,
            sigmas: [0.05, 0.0158],
            normalize: Normalize::Sphere,
            seed: 0,
            closest: false,
        }
    }
}

impl SampleOptions {
    /// Bytes the samples take while they are made: per point its (x, y, z, φ) and its index,
    /// and with `closest` its closest point too.
    pub fn bytes_needed(&self) -> u128 {
        let per: u128 = if self.closest { 16 + 24 + 8 } else { 16 + 8 };
        self.n as u128 * per
    }

    /// Checks the options: at least one point, `near` a fraction in [0, 1], two finite
    /// non-negative standard deviations. The message names the option as the CLI spells it.
    pub fn check(&self) -> Result<(), String> {
        if self.n == 0 {
            return Err("n must be at least 1".into());
        }
        if !(0.0..=1.0).contains(&self.near) {
            return Err(format!("near must be a fraction in [0, 1], got {}", self.near));
        }
        if self.sigmas.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(format!("sigma takes two non-negative standard deviations, got {:?}", self.sigmas));
        }
        Ok(())
    }
}

/// Samples with exact signed distances, in the normalised frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SdfSamples {
    /// The points.
    pub points: Vec<Vec3>,
    /// Their signed distances (negative inside).
    pub sdf: Vec<f32>,
    /// Closest surface points, with `closest`.
    pub closest: Option<Vec<Vec3>>,
    /// Unit normals of the closest points' triangles, with `closest`.
    pub normals: Option<Vec<Vec3>>,
    /// x_n = (x + offset)·scale.
    pub offset: Vec3,
    /// See `offset`.
    pub scale: f32,
}

/// The samples split by sign as DeepSDF's `.npz` files hold them: `pos` (φ ≥ 0) and `neg`
/// (φ < 0) rows of x, y, z, φ, in sample order, flattened; with `closest`, each side's closest
/// points and normals (rows of 3).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DeepSdfArrays {
    /// Rows (x, y, z, φ) with φ ≥ 0.
    pub pos: Vec<f32>,
    /// Rows (x, y, z, φ) with φ < 0.
    pub neg: Vec<f32>,
    /// Closest surface points of the `pos` rows (empty without `closest`).
    pub pos_closest: Vec<f32>,
    /// Triangle normals at those points.
    pub pos_normals: Vec<f32>,
    /// Closest surface points of the `neg` rows.
    pub neg_closest: Vec<f32>,
    /// Triangle normals at those points.
    pub neg_normals: Vec<f32>,
}

impl SdfSamples {
    /// The samples split by sign ([`DeepSdfArrays`]).
    pub fn split(&self) -> DeepSdfArrays {
        let mut a = DeepSdfArrays::default();
        for (i, (p, d)) in self.points.iter().zip(&self.sdf).enumerate() {
            let (rows, cl, nr) = if *d >= 0.0 {
                (&mut a.pos, &mut a.pos_closest, &mut a.pos_normals)
            } else {
                (&mut a.neg, &mut a.neg_closest, &mut a.neg_normals)
            };
            rows.extend([p.x, p.y, p.z, *d]);
            if let (Some(c), Some(n)) = (&self.closest, &self.normals) {
                cl.extend(c[i].to_array());
                nr.extend(n[i].to_array());
            }
        }
        a
    }
}

/// (offset, scale) of `normalize` for `mesh`.
pub fn normalization(mesh: &Mesh, normalize: Normalize) -> (Vec3, f32) {
    let b = mesh.bounds();
    let c = b.centre();
    let extent = match normalize {
        Normalize::Sphere => mesh.positions.iter().map(|p| p.distance(c)).fold(0.0, f32::max),
        Normalize::Box => 0.5 * b.size().max_element(),
    };
    (-c, if extent > 0.0 { 1.0 / extent } else { 1.0 })
}

/// A standard normal deviate (Box–Muller).
fn gaussian(rng: &mut SplitMix64) -> f32 {
    let u1 = rng.next_f64().max(f64::MIN_POSITIVE);
    let u2 = rng.next_f64();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

/// The samples: ⌊near·n⌋ perturbed surface points (the first half with σ1, the rest σ2), then
/// uniform ones; deterministic for a seed.
pub fn sample_sdf(mesh: &Mesh, o: &SampleOptions) -> SdfSamples {
    let (offset, scale) = normalization(mesh, o.normalize);
    let norm = Mesh {
        positions: mesh.positions.iter().map(|p| (*p + offset) * scale).collect(),
        triangles: mesh.triangles.clone(),
    };
    let near = ((o.near.clamp(0.0, 1.0) as f64) * o.n as f64) as usize;
    let surface = sample_surface(&norm, near, o.seed);
    let mut rng = SplitMix64(o.seed ^ 0xDEE9_5DF0_0000_0001);
    let mut points = Vec::with_capacity(o.n);
    for (i, (p, _)) in surface.iter().enumerate() {
        let s = if i < near / 2 { o.sigmas[0] } else { o.sigmas[1] };
        points.push(*p + s * Vec3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)));
    }
    while points.len() < o.n {
        let u = Vec3::new(rng.next_f64() as f32, rng.next_f64() as f32, rng.next_f64() as f32);
        points.push(u * 2.0 - Vec3::ONE);
    }
    let md = MeshDistance::new(&norm, SignMethod::Auto);
    let (sdf, closest, normals) = if o.closest {
        let hits: Vec<_> = points.par_iter().map(|p| md.signed(*p)).collect();
        let normal = |t: u32| {
            let [a, b, c] = norm.corners(t as usize);
            (b - a).cross(c - a).normalize_or_zero()
        };
        (
            hits.iter().map(|h| h.distance).collect(),
            Some(hits.iter().map(|h| h.hit.point).collect()),
            Some(hits.iter().map(|h| normal(h.hit.triangle)).collect()),
        )
    } else {
        let mut d = vec![0.0; points.len()];
        md.signed_distances(&points, &mut d);
        (d, None, None)
    };
    SdfSamples { points, sdf, closest, normals, offset, scale }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_sphere_normalisation_puts_the_farthest_vertex_at_one() {
        let m = Mesh::new(
            vec![
                Vec3::new(1.0, 2.0, 3.0),
                Vec3::new(3.0, 2.0, 3.0),
                Vec3::new(1.0, 6.0, 3.0),
                Vec3::new(1.0, 2.0, 5.0),
            ],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
        .unwrap();
        let (off, s) = normalization(&m, Normalize::Sphere);
        let far = m.positions.iter().map(|p| ((*p + off) * s).length()).fold(0.0, f32::max);
        assert!((far - 1.0).abs() < 1e-6);
        let (off, s) = normalization(&m, Normalize::Box);
        let b = crate::Bounds::of_points(&m.positions.iter().map(|p| (*p + off) * s).collect::<Vec<_>>());
        assert!((b.size().max_element() - 2.0).abs() < 1e-6 && b.centre().length() < 1e-6);
    }
}
