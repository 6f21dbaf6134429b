//! What the oriented cloud says about inside and outside by itself: its generalized winding
//! number (Barill et al. 2018, for points: w(q) = Σ aᵢ (pᵢ − q)·nᵢ / (4π‖pᵢ − q‖³) with area
//! weights aᵢ) on a coarse lattice over the box the uniform samples are drawn in, [−d, d]³ in the
//! network's frame. Away from the cloud w is
//! near 0 outside and 1 inside a closed shape, so a uniform sample there has a known sign: the
//! robust loss's sign term holds the field to it, which forbids "inside" blobs in empty space,
//! and [`SignPrior::ghosts`] finds such blobs in a fitted field without a mesh.
//!
//! Near the cloud (within [`NEAR_CELLS`] lattice cells of a point), or where w is not clearly 0
//! or 1 (an open scan's mouth), the sign is left unknown: the data terms decide there.

use crate::cloud::NormalizedCloud;
use rayon::prelude::*;
use serde::Serialize;

/// Lattice cells per side.
pub const CELLS: usize = 40;
/// Cloud points the winding number sums over at most (an even stride through the cloud; the far
/// field the prior is used in is smooth, so a subsample serves).
pub const SUBSAMPLE: usize = 8_000;
/// Neighbours whose distance sets a point's area weight: aᵢ = π rₖ² / k.
const NEIGHBOURS: usize = 8;
/// A sample's sign is known only when w is farther than this from ½.
pub const CONFIDENT: f32 = 0.3;
/// Cells within this many cells of a cloud point are near the surface: no sign there.
pub const NEAR_CELLS: usize = 1;

/// The cloud's winding number on the lattice, and which cells are near the cloud.
#[derive(Debug, Clone)]
pub struct SignPrior {
    /// w at the (CELLS + 1)³ lattice corners, x slowest.
    pub winding: Vec<f32>,
    /// Per cell (CELLS³, x slowest): within [`NEAR_CELLS`] cells of a cloud point.
    pub near: Vec<bool>,
    /// Whether the prior knows any sign at all (false for a cloud whose w never leaves ½'s band).
    pub informative: bool,
    /// The lattice spans [−half, half]³.
    pub half: f32,
}

const N1: usize = CELLS + 1;

impl SignPrior {
    /// Lattice corner coordinate `i` (0..=CELLS).
    fn corner(&self, i: usize) -> f32 {
        self.half * (-1.0 + 2.0 * i as f32 / CELLS as f32)
    }

    /// The cell holding coordinate `x` (clamped).
    fn cell_of(&self, x: f32) -> usize {
        (((x / self.half + 1.0) * 0.5 * CELLS as f32).floor().max(0.0) as usize).min(CELLS - 1)
    }

    /// The prior of `cloud` (in the network's frame) over [−half, half]³. Deterministic; all
    /// threads.
    pub fn new(cloud: &NormalizedCloud, half: f32) -> SignPrior {
        let mut prior = SignPrior { winding: Vec::new(), near: Vec::new(), informative: false, half };
        let n = cloud.len();
        let stride = n.div_ceil(SUBSAMPLE).max(1);
        let idx: Vec<usize> = (0..n).step_by(stride).collect();
        let pt = |i: usize| [cloud.points[3 * i], cloud.points[3 * i + 1], cloud.points[3 * i + 2]];
        let pts: Vec<[f32; 3]> = idx.iter().map(|&i| pt(i)).collect();
        let tree = rstar::RTree::bulk_load(pts.clone());
        // Area weights from the k-th neighbour's distance (the point itself is the first hit).
        let area: Vec<f32> = pts
            .par_iter()
            .map(|p| {
                let r2 = tree.nearest_neighbor_iter_with_distance_2(*p).nth(NEIGHBOURS).map_or(0.0, |(_, d2)| d2);
                std::f32::consts::PI * r2 / NEIGHBOURS as f32
            })
            .collect();
        // Structure of arrays, the area folded into the normal: the sum vectorises.
        let (mut px, mut py, mut pz, mut ax, mut ay, mut az) = (vec![], vec![], vec![], vec![], vec![], vec![]);
        for (k, &i) in idx.iter().enumerate() {
            let s = area[k] / (4.0 * std::f32::consts::PI);
            px.push(pts[k][0]);
            py.push(pts[k][1]);
            pz.push(pts[k][2]);
            ax.push(cloud.normals[3 * i] * s);
            ay.push(cloud.normals[3 * i + 1] * s);
            az.push(cloud.normals[3 * i + 2] * s);
        }
        let p = &prior;
        let winding: Vec<f32> = (0..N1 * N1 * N1)
            .into_par_iter()
            .with_min_len(64)
            .map(|c| {
                let q = [p.corner(c / (N1 * N1)), p.corner(c / N1 % N1), p.corner(c % N1)];
                let mut w = 0.0f32;
                for k in 0..px.len() {
                    let (dx, dy, dz) = (px[k] - q[0], py[k] - q[1], pz[k] - q[2]);
                    let r2 = (dx * dx + dy * dy + dz * dz).max(1e-12);
                    w += (dx * ax[k] + dy * ay[k] + dz * az[k]) / (r2 * r2.sqrt());
                }
                w
            })
            .collect();
        // Cells holding a cloud point (every point, not the subsample), grown by NEAR_CELLS.
        let mut hit = vec![false; CELLS * CELLS * CELLS];
        for p in cloud.points.chunks_exact(3) {
            hit[(prior.cell_of(p[0]) * CELLS + prior.cell_of(p[1])) * CELLS + prior.cell_of(p[2])] = true;
        }
        let r = NEAR_CELLS as isize;
        let near: Vec<bool> = (0..hit.len())
            .into_par_iter()
            .map(|c| {
                let (i, j, k) = ((c / (CELLS * CELLS)) as isize, (c / CELLS % CELLS) as isize, (c % CELLS) as isize);
                let m = CELLS as isize;
                (-r..=r).any(|a| {
                    (-r..=r).any(|b| {
                        (-r..=r).any(|d| {
                            let (x, y, z) = (i + a, j + b, k + d);
                            (0..m).contains(&x)
                                && (0..m).contains(&y)
                                && (0..m).contains(&z)
                                && hit[((x * m + y) * m + z) as usize]
                        })
                    })
                })
            })
            .collect();
        (prior.winding, prior.near) = (winding, near);
        prior.informative = (0..N1 * N1 * N1).any(|c| prior.corner_sign(c) != 0.0);
        prior
    }

    /// The known sign at a point of the network's frame: +1 outside, −1 inside, 0 unknown (near
    /// the cloud, outside the lattice, or w within [`CONFIDENT`] of ½).
    pub fn sign(&self, p: [f32; 3]) -> f32 {
        if p.iter().any(|x| !(-self.half..=self.half).contains(x)) {
            return 0.0;
        }
        let (i, j, k) = (self.cell_of(p[0]), self.cell_of(p[1]), self.cell_of(p[2]));
        if self.near[(i * CELLS + j) * CELLS + k] {
            return 0.0;
        }
        // Trilinear w in the cell.
        let t = |x: f32, c: usize| ((x / self.half + 1.0) * 0.5 * CELLS as f32 - c as f32).clamp(0.0, 1.0);
        let (u, v, s) = (t(p[0], i), t(p[1], j), t(p[2], k));
        let at = |a: usize, b: usize, c: usize| self.winding[((i + a) * N1 + j + b) * N1 + k + c];
        let lerp = |a: f32, b: f32, x: f32| a + (b - a) * x;
        let w = lerp(
            lerp(lerp(at(0, 0, 0), at(0, 0, 1), s), lerp(at(0, 1, 0), at(0, 1, 1), s), v),
            lerp(lerp(at(1, 0, 0), at(1, 0, 1), s), lerp(at(1, 1, 0), at(1, 1, 1), s), v),
            u,
        );
        Self::classify(w)
    }

    fn classify(w: f32) -> f32 {
        if w > 0.5 + CONFIDENT {
            -1.0
        } else if w < 0.5 - CONFIDENT {
            1.0
        } else {
            0.0
        }
    }

    /// The share of the lattice's corners whose sign the prior knows.
    pub fn known_fraction(&self) -> f64 {
        let n = self.winding.len();
        (0..n).filter(|&c| self.corner_sign(c) != 0.0).count() as f64 / n.max(1) as f64
    }

    /// Whether lattice corner `c` touches only cells away from the cloud.
    fn corner_far(&self, c: usize) -> bool {
        let (i, j, k) = (c / (N1 * N1), c / N1 % N1, c % N1);
        let lo = |x: usize| x.saturating_sub(1);
        let hi = |x: usize| x.min(CELLS - 1);
        (lo(i)..=hi(i))
            .all(|a| (lo(j)..=hi(j)).all(|b| (lo(k)..=hi(k)).all(|d| !self.near[(a * CELLS + b) * CELLS + d])))
    }

    /// The known sign at lattice corner `c` (0 when near the cloud or unsure).
    fn corner_sign(&self, c: usize) -> f32 {
        if self.corner_far(c) { Self::classify(self.winding[c]) } else { 0.0 }
    }

    /// The lattice corners in the network's frame, x slowest: where [`SignPrior::ghosts`] wants
    /// the field's values.
    pub fn corners(&self) -> Vec<[f32; 3]> {
        (0..N1 * N1 * N1).map(|c| [self.corner(c / (N1 * N1)), self.corner(c / N1 % N1), self.corner(c % N1)]).collect()
    }

    /// The ghost check, from the field's values at [`SignPrior::corners`]: corners away from the
    /// cloud whose sign the cloud knows and the field contradicts, and the zero crossings between
    /// neighbouring corners that are both away from the cloud (a surface where there is no data).
    pub fn ghosts(&self, values: &[f32]) -> GhostCheck {
        assert_eq!(values.len(), N1 * N1 * N1, "one value per lattice corner");
        let total = values.len();
        let far: Vec<bool> = (0..total).map(|c| self.corner_far(c)).collect();
        let wrong: Vec<bool> = (0..total)
            .map(|c| {
                let s = self.corner_sign(c);
                s != 0.0 && (values[c] < 0.0) != (s < 0.0)
            })
            .collect();
        let mut crossings = 0;
        let steps = [N1 * N1, N1, 1];
        for c in 0..total {
            let coord = [c / (N1 * N1), c / N1 % N1, c % N1];
            for (axis, &st) in steps.iter().enumerate() {
                if coord[axis] + 1 < N1 && far[c] && far[c + st] && (values[c] < 0.0) != (values[c + st] < 0.0) {
                    crossings += 1;
                }
            }
        }
        // The largest 6-connected blob of contradicted corners.
        let mut seen = vec![false; total];
        let (mut largest, mut extent) = (0usize, 0.0f32);
        for start in 0..total {
            if !wrong[start] || seen[start] {
                continue;
            }
            seen[start] = true;
            let mut stack = vec![start];
            let (mut size, mut lo, mut hi) = (0usize, [usize::MAX; 3], [0usize; 3]);
            while let Some(c) = stack.pop() {
                size += 1;
                let coord = [c / (N1 * N1), c / N1 % N1, c % N1];
                for a in 0..3 {
                    lo[a] = lo[a].min(coord[a]);
                    hi[a] = hi[a].max(coord[a]);
                }
                for (axis, &st) in steps.iter().enumerate() {
                    for next in [(coord[axis] > 0).then(|| c - st), (coord[axis] + 1 < N1).then(|| c + st)]
                        .into_iter()
                        .flatten()
                    {
                        if wrong[next] && !seen[next] {
                            seen[next] = true;
                            stack.push(next);
                        }
                    }
                }
            }
            if size > largest {
                largest = size;
                let d: f32 = (0..3).map(|a| ((hi[a] - lo[a]) as f32 * 2.0 * self.half / CELLS as f32).powi(2)).sum();
                extent = d.sqrt();
            }
        }
        let far_count = far.iter().filter(|f| **f).count();
        let ghost = wrong.iter().filter(|w| **w).count();
        GhostCheck {
            points: total,
            far_points: far_count,
            ghost_points: ghost,
            ghost_fraction: ghost as f64 / total as f64,
            far_crossings: crossings,
            largest_blob_points: largest,
            largest_blob_extent: extent,
        }
    }
}

/// What [`SignPrior::ghosts`] found, on the (CELLS + 1)³ lattice over the network's box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GhostCheck {
    /// Lattice corners.
    pub points: usize,
    /// Corners away from every cloud point (beyond [`NEAR_CELLS`] cells).
    pub far_points: usize,
    /// Far corners whose sign the cloud knows and the field contradicts.
    pub ghost_points: usize,
    /// `ghost_points / points`: the share of the box that is a ghost.
    pub ghost_fraction: f64,
    /// Sign changes between neighbouring far corners: zero crossings where there is no data.
    pub far_crossings: usize,
    /// Corners in the largest 6-connected blob of ghost corners.
    pub largest_blob_points: usize,
    /// That blob's box diagonal in the network's frame (the cloud's largest side is 2).
    pub largest_blob_extent: f32,
}

impl GhostCheck {
    /// The share of the box a fit may get wrong away from its data before it is called haunted.
    pub const TOLERANCE: f64 = 1e-3;

    /// Whether the field has ghosts: more than [`GhostCheck::TOLERANCE`] of the box contradicts
    /// the cloud far from it.
    pub fn haunted(&self) -> bool {
        self.ghost_fraction > Self::TOLERANCE
    }
}
