//! A sphere of radius r moving through centres c_0 … c_{n−1}: when does it touch the shape φ < 0?
//!
//! - `sampled` (the study's method): K random points on the sphere's surface at each centre;
//!   contact when one has φ < 0. Thin parts between the samples are missed.
//! - `exact`: the field itself, certified by a Lipschitz bound. With ‖∇φ‖ ≤ L, the points of a
//!   cell within ρ of a point q have φ ≥ φ(q) − L·ρ. The ball is tested as one cell (q = c,
//!   ρ = r), and a cell that this bound does not clear is split into 27 (ρ/3 each), up to
//!   [`MAX_DEPTH`] times; a cell centre inside the ball with φ ≤ 0 proves contact, and a cell left
//!   undecided at the last level counts as contact. So no contact of the field's zero set is
//!   missed while L bounds the gradient, and a false alarm needs the field within L·r/3⁴·√3 of
//!   zero in the ball. For an exact distance (the mesh's SDF, L = 1) min over the ball is
//!   φ(c) − r and no splitting is needed. A SIREN is only approximately a distance: L is measured
//!   on its gradient over the trajectory's region ([`crate::field::NeuralField::lipschitz_estimate`])
//!   and reported with the result.
//! - `swept`: also between centres, so a fast sphere cannot tunnel through a thin part. For an
//!   exact distance each segment is sphere-traced; otherwise balls of radius √(r² + (r/8)²) every
//!   r/4 along the segment (which cover the swept capsule) take the `exact` test.
//!
//! Each step's `min_sdf` is a lower bound on φ over the ball (over the swept part for `swept`):
//! the sampled minimum for `sampled`, a value at or below zero when contact is proved, else the
//! smallest bound that cleared a cell.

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

/// Times a cell of the `exact` test is split into 27 before it counts as contact.
pub const MAX_DEPTH: u32 = 4;

/// Sphere-tracing steps before a segment is declared touching (it only happens when the field
/// approaches L·r without crossing it, a graze within the tolerance).
const MAX_TRACE: usize = 2048;

/// Contact is declared within this fraction of r, so grazing segments end.
const TOLERANCE: f32 = 1e-4;

/// The box a trajectory sweeps, grown by the radius.
pub fn swept_bounds(radius: f32, centres: &[Vec3]) -> Bounds {
    Bounds::of_points(centres).padded(radius)
}

/// The certified test on many balls at once: (contact, lower bound on φ over the ball) each.
fn balls_exact(field: &dyn Field, balls: &[(Vec3, f32)], l: f32) -> Vec<(bool, f32)> {
    if field.is_exact_distance() {
        let v = field.values(&balls.iter().map(|b| b.0).collect::<Vec<_>>());
        return balls.iter().zip(v).map(|(b, v)| (v - b.1 <= 0.0, v - b.1)).collect();
    }
    // (ball, cell centre, half side of its cube (0: the ball itself), depth)
    let mut cells: Vec<(usize, Vec3, f32, u32)> = balls.iter().enumerate().map(|(i, b)| (i, b.0, 0.0, 0)).collect();
    let mut out: Vec<(bool, f32)> = vec![(false, f32::INFINITY); balls.len()];
    while !cells.is_empty() {
        let v = field.values(&cells.iter().map(|c| c.1).collect::<Vec<_>>());
        let mut next = Vec::new();
        for (&(i, q, h, depth), v) in cells.iter().zip(v) {
            if out[i].0 {
                continue;
            }
            let (c, r) = balls[i];
            let rho = if depth == 0 { r } else { 3f32.sqrt() * h };
            let bound = v - l * rho;
            if v <= 0.0 && q.distance(c) <= r {
                out[i] = (true, v.min(0.0));
            } else if bound > 0.0 {
                out[i].1 = out[i].1.min(bound);
            } else if depth == MAX_DEPTH {
                out[i] = (true, bound);
            } else {
                // The cube around this cell (the ball's own cube at the top) in 27 parts.
                let half = if depth == 0 { r } else { h };
                let child = half / 3.0;
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            let cq = q + 2.0 * child * Vec3::new(dx as f32, dy as f32, dz as f32);
                            // Only cubes that meet the ball.
                            let gap = ((cq - c).abs() - Vec3::splat(child)).max(Vec3::ZERO).length();
                            if gap <= r {
                                next.push((i, cq, child, depth + 1));
                            }
                        }
                    }
                }
            }
        }
        cells = next;
    }
    out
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
            let balls: Vec<(Vec3, f32)> = centres.iter().map(|c| (*c, radius)).collect();
            centres.iter().zip(balls_exact(field, &balls, l)).map(|(c, (hit, m))| step(*c, hit, m)).collect()
        }
        Mode::Swept if !field.is_exact_distance() => {
            // Balls every r/4 along each segment, grown to cover the capsule between them.
            let spacing = 0.25 * radius;
            let grown = (radius * radius + (0.5 * spacing) * (0.5 * spacing)).sqrt();
            let mut balls: Vec<(Vec3, f32)> = centres.iter().map(|c| (*c, radius)).collect();
            let mut owner: Vec<usize> = (0..centres.len()).collect();
            for i in 1..centres.len() {
                let n = (centres[i - 1].distance(centres[i]) / spacing).ceil() as usize;
                for k in 1..n.min(1 << 16) {
                    balls.push((centres[i - 1].lerp(centres[i], k as f32 / n as f32), grown));
                    owner.push(i);
                }
            }
            let mut out: Vec<Step> = centres.iter().map(|c| step(*c, false, f32::INFINITY)).collect();
            for ((hit, m), o) in balls_exact(field, &balls, l).into_iter().zip(owner) {
                out[o].colliding |= hit;
                out[o].min_sdf = out[o].min_sdf.min(m);
            }
            out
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
