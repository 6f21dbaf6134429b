//! Taubin smoothing by SPEC's conventions, on the uniform Laplacian δ:
//! - shrink:  v ← v − λ δ(v)
//! - inflate: v′ = v + μ δ(v), then v ← v′ − λ δ(v′)
//! - taubin:  v′ = v − λ δ(v), then v ← v′ + μ δ(v′)   (μ > λ > 0, k_PB = 1/λ − 1/μ > 0)
//!
//! One pass is a parallel sweep (`smooth::sweep`) into a second buffer; the buffers swap, so
//! iterating allocates nothing.

use super::sweep::Sweep;
use crate::mesh::adjacency::Adjacency;
use crate::mesh::morton::{inverse, morton_order};
use glam::{Vec3, Vec3A};
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;

/// Which filter `smooth` applies each iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// v ← v − λδ.
    Shrink,
    /// v + μδ, then − λδ.
    Inflate,
    /// Taubin's λ|μ: − λδ, then + μδ.
    Taubin,
}

impl Mode {
    /// λ when none is given: 0.5 for shrink, 0.25 for inflate, 0.6307 for taubin.
    pub fn default_lambda(self) -> f32 {
        match self {
            Mode::Shrink => 0.5,
            Mode::Inflate => 0.25,
            Mode::Taubin => 0.6307,
        }
    }

    /// μ when none is given: unused by shrink, 0.30 for inflate, 0.6732 for taubin (Taubin's
    /// pass-band k_PB = 1/λ − 1/μ = 0.1 with the default λ).
    pub fn default_mu(self) -> f32 {
        match self {
            Mode::Shrink => 0.0,
            Mode::Inflate => 0.30,
            Mode::Taubin => 0.6732,
        }
    }

    /// Checks λ and μ against the mode's range (shrink 0<λ<1; inflate 0<λ,μ<1; taubin μ>λ>0).
    pub fn check(self, lambda: f32, mu: f32) -> Result<(), String> {
        let unit = |x: f32| x > 0.0 && x < 1.0;
        match self {
            Mode::Shrink if !unit(lambda) => Err(format!("shrink needs 0 < lambda < 1, got {lambda}")),
            Mode::Inflate if !unit(lambda) || !unit(mu) => {
                Err(format!("inflate needs 0 < lambda, mu < 1, got lambda {lambda}, mu {mu}"))
            }
            Mode::Taubin if !(lambda > 0.0 && mu > lambda) => {
                Err(format!("taubin needs mu > lambda > 0 (k_PB = 1/lambda - 1/mu > 0), got lambda {lambda}, mu {mu}"))
            }
            _ => Ok(()),
        }
    }
}

impl FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "shrink" => Ok(Mode::Shrink),
            "inflate" => Ok(Mode::Inflate),
            "taubin" => Ok(Mode::Taubin),
            _ => Err(format!("unknown mode '{s}' (shrink, inflate or taubin)")),
        }
    }
}

/// λ per iteration: runs of `count × λ`, then one λ for every later iteration.
/// Text form: `10x0.1,0.5` (ten at 0.1, then 0.5); a plain `0.3` is constant.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    runs: Vec<(usize, f32)>,
    rest: f32,
}

impl Schedule {
    /// The same λ at every iteration.
    pub fn constant(lambda: f32) -> Schedule {
        Schedule { runs: Vec::new(), rest: lambda }
    }

    /// λ at iteration `it` (0-based).
    pub fn lambda_at(&self, it: usize) -> f32 {
        let mut start = 0;
        for &(n, l) in &self.runs {
            if it < start + n {
                return l;
            }
            start += n;
        }
        self.rest
    }

    /// Every distinct λ the schedule can give (for range checks).
    pub fn lambdas(&self) -> impl Iterator<Item = f32> + '_ {
        self.runs.iter().map(|r| r.1).chain(std::iter::once(self.rest))
    }
}

impl FromStr for Schedule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let num = |t: &str| -> Result<f32, String> {
            t.parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("schedule '{s}': '{t}' is not a number"))
        };
        let mut runs = Vec::new();
        let mut rest = None;
        for (k, p) in parts.iter().enumerate() {
            match p.split_once('x') {
                Some((n, l)) => {
                    let n: usize = n.parse().map_err(|_| format!("schedule '{s}': '{n}' is not a count"))?;
                    runs.push((n, num(l)?));
                }
                None if k + 1 == parts.len() => rest = Some(num(p)?),
                None => {
                    return Err(format!("schedule '{s}': only the last entry may omit 'COUNTx'"));
                }
            }
        }
        // Without a trailing λ the last run's λ continues.
        let rest = match rest.or_else(|| runs.last().map(|r| r.1)) {
            Some(r) => r,
            None => return Err(format!("schedule '{s}' is empty")),
        };
        Ok(Schedule { runs, rest })
    }
}

impl fmt::Display for Schedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, l) in &self.runs {
            write!(f, "{n}x{l},")?;
        }
        write!(f, "{}", self.rest)
    }
}

/// A smoothing state: the adjacency and two position buffers. `step` advances one iteration of a
/// mode without allocating, so the window can call it every frame with a λ the user changes.
///
/// Internally the vertices are renumbered along a Morton curve so the sweep's neighbour gathers
/// stay in cache (on bunny this makes a pass several times faster); `positions` gives them back in
/// the input's order.
pub struct Smoother {
    adj: Adjacency,
    sweep: Sweep,
    order: Vec<u32>,
    /// Input vertex `i` is internal vertex `inverse[i]`.
    inverse: Vec<u32>,
    /// Internal positions plus the zero sentinel at the end.
    cur: Vec<Vec3A>,
    tmp: Vec<Vec3A>,
    out: Vec<Vec3>,
}

impl Smoother {
    /// A smoother starting at `positions` over `adj` (same vertex count).
    pub fn new(positions: &[Vec3], adj: Adjacency) -> Smoother {
        assert_eq!(positions.len(), adj.len(), "adjacency and positions disagree on the vertex count");
        let mut order = morton_order(positions);
        if order.len() != positions.len() {
            // Non-finite positions have no place on the curve: keep the input's order.
            order = (0..positions.len() as u32).collect();
        }
        Sweep::block_order(&mut order, &adj);
        let adj = adj.permuted(&order);
        let mut cur: Vec<Vec3A> = order.iter().map(|&o| Vec3A::from(positions[o as usize])).collect();
        cur.push(Vec3A::ZERO);
        let inverse = inverse(&order);
        let sweep = Sweep::new(&adj);
        Smoother { sweep, adj, tmp: cur.clone(), cur, order, inverse, out: positions.to_vec() }
    }

    /// The current positions, in the input's order.
    pub fn positions(&self) -> &[Vec3] {
        &self.out
    }

    /// The adjacency in use (in the internal, Morton order; see [`Smoother::order`]).
    pub fn adjacency(&self) -> &Adjacency {
        &self.adj
    }

    /// The internal order: internal vertex `a` is input vertex `order()[a]`.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Restarts from `positions` (same vertex count, input order).
    pub fn reset(&mut self, positions: &[Vec3]) {
        for (c, &o) in self.cur.iter_mut().zip(&self.order) {
            *c = positions[o as usize].into();
        }
        self.out.copy_from_slice(positions);
    }

    fn pass(&mut self, factor: f32) {
        self.sweep.pass(&self.cur, &mut self.tmp, factor);
        std::mem::swap(&mut self.cur, &mut self.tmp);
    }

    /// Writes the internal positions back in the input's order: a parallel gather with
    /// sequential writes (a scatter in internal order costs a cache miss per vertex, as much as
    /// a whole iteration on bunny).
    fn publish(&mut self) {
        let cur = &self.cur;
        self.out.par_iter_mut().zip(self.inverse.par_iter()).with_min_len(4096).for_each(|(o, &k)| {
            *o = cur[k as usize].into();
        });
    }

    fn iterate(&mut self, mode: Mode, lambda: f32, mu: f32) {
        match mode {
            Mode::Shrink => self.pass(lambda),
            Mode::Inflate => {
                self.pass(-mu);
                self.pass(lambda);
            }
            Mode::Taubin => {
                self.pass(lambda);
                self.pass(-mu);
            }
        }
    }

    /// One iteration of `mode` with λ and μ (μ unused by shrink).
    pub fn step(&mut self, mode: Mode, lambda: f32, mu: f32) {
        self.iterate(mode, lambda, mu);
        self.publish();
    }

    /// `iterations` iterations, λ from the schedule.
    pub fn run(&mut self, mode: Mode, schedule: &Schedule, mu: f32, iterations: usize) {
        self.run_range(mode, schedule, mu, 0..iterations);
    }

    /// Iterations `range` of a longer run (λ from the schedule at those indices), so a caller can
    /// run in chunks and report progress between them.
    pub fn run_range(&mut self, mode: Mode, schedule: &Schedule, mu: f32, range: std::ops::Range<usize>) {
        for it in range {
            self.iterate(mode, schedule.lambda_at(it), mu);
        }
        self.publish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    #[test]
    fn schedule_parses_and_continues() {
        let s: Schedule = "10x0.1,0.5".parse().unwrap();
        assert_eq!((s.lambda_at(0), s.lambda_at(9), s.lambda_at(10), s.lambda_at(1000)), (0.1, 0.1, 0.5, 0.5));
        let s: Schedule = "2x0.2,3x0.4".parse().unwrap();
        assert_eq!((s.lambda_at(1), s.lambda_at(4), s.lambda_at(9)), (0.2, 0.4, 0.4));
        assert!("0.1,0.5".parse::<Schedule>().is_err());
        assert!("x".parse::<Schedule>().is_err());
    }

    #[test]
    fn mode_ranges() {
        assert!(Mode::Taubin.check(0.6307, 0.6732).is_ok());
        assert!(Mode::Taubin.check(0.6, 0.5).is_err());
        assert!(Mode::Shrink.check(1.5, 0.0).is_err());
        assert!(Mode::Inflate.check(0.25, 0.30).is_ok());
    }

    #[test]
    fn one_shrink_step_on_the_cube_by_hand() {
        // Unit cube as 12 triangles (quads split along one diagonal). Vertex 0 = (0,0,0) has, with
        // the diagonals below, the ring {1, 2, 3, 4, 5, 6}; its mean is (3,3,3)/6... computed next.
        let p: Vec<Vec3> =
            (0..8).map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32)).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let polys: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
        let m = Mesh::from_polygons(p.clone(), &polys).unwrap();
        let adj = Adjacency::from_mesh(&m);
        // Fans from each quad's first corner: vertex 0 touches 2,3,1 (bottom), 1,5,4 (front), 4,6,2 (left).
        assert_eq!(adj.neighbors(0), &[1, 2, 3, 4, 5, 6]);
        let mean = [1, 2, 3, 4, 5, 6].iter().map(|&j| p[j]).sum::<Vec3>() / 6.0; // (3,3,3)/6 = 0.5
        assert_eq!(mean, Vec3::splat(0.5));
        let mut s = Smoother::new(&m.positions, adj);
        s.step(Mode::Shrink, 0.5, 0.0);
        // v − λδ = 0 − 0.5·(0 − 0.5) = 0.25 on every axis.
        assert!((s.positions()[0] - Vec3::splat(0.25)).length() < 1e-7);
    }
}
