//! A sphere of radius r moving through centres c_0 … c_{n−1}: when does it touch the shape φ < 0?
//!
//! - `sampled` (the study's method): K random points on the sphere's surface at each centre;
//!   contact when one has φ < 0. Thin parts between the samples are missed.
//! - `exact`: the field itself. For a distance, min over the ball of φ is φ(c) − r; a field with
//!   ‖∇φ‖ ≤ L over the region has min ≥ φ(c) − L·r, so contact is declared when
//!   φ(c) − L·r ≤ 0. With L a bound this never misses a contact of the field's zero set; it may
//!   over-report by up to (L − 1)·r. L is 1 for an exact SDF and the measured bound for a SIREN.
//! - `swept`: also between centres. Each segment is sphere-traced: at p, φ(p) − L·r > 0 proves
//!   no contact within (φ(p) − L·r)/L further along, so a fast sphere cannot tunnel through a
//!   thin part between two steps.
//!
//! Each step's `min_sdf` is the smallest value the test saw: the sampled minimum, the lower bound
//! φ(c) − L·r, or the smallest bound along the segment.

use crate::field::Field;
use geometry::Bounds;
use geometry::mesh::sample::SplitMix64;
use glam::Vec3;
use serde::Serialize;

/// How contact is tested.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// K random points on the sphere's surface.
    Sampled,
    /// The field's value at the centre against L·r.
    Exact,
    /// Exact at the centres and sphere tracing between them.
    Swept,
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Mode, String> {
        match s {
            "sampled" => Ok(Mode::Sampled),
            "exact" => Ok(Mode::Exact),
            "swept" => Ok(Mode::Swept),
            _ => Err(format!("unknown mode '{s}' (sampled, exact or swept)")),
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(match self {
            Mode::Sampled => "sampled",
            Mode::Exact => "exact",
            Mode::Swept => "swept",
        })
    }
}

/// One step's answer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Step {
    /// The centre.
    pub center: [f32; 3],
    /// Whether the sphere touches the shape here (for `swept`: on the way here from the last centre).
    pub colliding: bool,
    /// The smallest value the test saw (see the module's notes).
    pub min_sdf: f32,
}

/// The test's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Test {
    /// The method.
    pub mode: Mode,
    /// K for `sampled`.
    pub samples: usize,
    /// Seed of the `sampled` points.
    pub seed: u64,
    /// The bound L on ‖∇φ‖ that `exact` and `swept` use.
    pub lipschitz: f32,
}

/// Sphere-tracing steps before a segment is declared touching (it only happens when the field
/// approaches L·r without crossing it, a graze within the tolerance).
const MAX_TRACE: usize = 2048;

/// Contact is declared within this fraction of r, so grazing segments end.
const TOLERANCE: f32 = 1e-4;

/// The box a trajectory sweeps, grown by the radius.
pub fn swept_bounds(radius: f32, centres: &[Vec3]) -> Bounds {
    Bounds::of_points(centres).padded(radius)
}

/// Runs the test over the trajectory.
pub fn run(field: &dyn Field, radius: f32, centres: &[Vec3], test: &Test) -> Vec<Step> {
    let l = test.lipschitz.max(f32::MIN_POSITIVE);
    let step = |c: Vec3, colliding: bool, min_sdf: f32| Step { center: c.to_array(), colliding, min_sdf };
    match test.mode {
        Mode::Sampled => {
            let k = test.samples.max(1);
            let mut rng = SplitMix64(test.seed);
            let mut pts = Vec::with_capacity(centres.len() * k);
            for c in centres {
                for _ in 0..k {
                    // Uniform on the sphere: z uniform in [−1, 1], angle uniform (Archimedes).
                    let z = rng.next_f64() * 2.0 - 1.0;
                    let a = rng.next_f64() * std::f64::consts::TAU;
                    let s = (1.0 - z * z).max(0.0).sqrt();
                    pts.push(*c + radius * Vec3::new((s * a.cos()) as f32, (s * a.sin()) as f32, z as f32));
                }
            }
            let v = field.values(&pts);
            centres
                .iter()
                .zip(v.chunks_exact(k))
                .map(|(c, vs)| {
                    let m = vs.iter().copied().fold(f32::INFINITY, f32::min);
                    step(*c, m < 0.0, m)
                })
                .collect()
        }
        Mode::Exact => {
            let v = field.values(centres);
            centres.iter().zip(v).map(|(c, v)| step(*c, v - l * radius <= 0.0, v - l * radius)).collect()
        }
        Mode::Swept => {
            let lr = l * radius;
            let tol = TOLERANCE * radius;
            let at_centres = field.values(centres);
            let mut out: Vec<Step> =
                centres.iter().zip(&at_centres).map(|(c, v)| step(*c, *v - lr <= tol, *v - lr)).collect();
            // Trace every segment whose end points are both clear, all in lockstep so each round
            // is one batched evaluation.
            let mut active: Vec<(usize, f32)> =
                (1..centres.len()).filter(|&i| !out[i].colliding && !out[i - 1].colliding).map(|i| (i, 0.0)).collect();
            let mut rounds = 0;
            while !active.is_empty() {
                rounds += 1;
                let pts: Vec<Vec3> = active.iter().map(|&(i, t)| centres[i - 1].lerp(centres[i], t)).collect();
                let v = field.values(&pts);
                let mut next = Vec::with_capacity(active.len());
                for (&(i, t), v) in active.iter().zip(v) {
                    let b = v - lr;
                    out[i].min_sdf = out[i].min_sdf.min(b);
                    if b <= tol || rounds >= MAX_TRACE {
                        out[i].colliding = true;
                        continue;
                    }
                    let len = centres[i - 1].distance(centres[i]);
                    if len <= 0.0 {
                        continue;
                    }
                    let t = t + (b / l).max(tol) / len;
                    if t < 1.0 {
                        next.push((i, t));
                    }
                }
                active = next;
            }
            out
        }
    }
}

/// Misses (truth says contact, the test not) and false alarms (the reverse).
pub fn compare(test: &[Step], truth: &[Step]) -> (usize, usize) {
    let missed = test.iter().zip(truth).filter(|(a, t)| t.colliding && !a.colliding).count();
    let false_alarms = test.iter().zip(truth).filter(|(a, t)| a.colliding && !t.colliding).count();
    (missed, false_alarms)
}
