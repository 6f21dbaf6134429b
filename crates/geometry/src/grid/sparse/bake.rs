//! The narrow-band bake: which bricks to store ([`plan`]), then their samples ([`fill`]).
//!
//! Planning walks an octree of bricks from the top. A node whose samples all lie within R of
//! its centre c, with no surface within R + band of c, holds no sample of the band; the ball of
//! radius R about c is free of the surface, so on a closed mesh (parity) one sign holds for the
//! whole node, the centre's. With winding numbers w varies off an open surface, but within that
//! ball by at most R times the bound on |∇w| from the boundary (Biot–Savart,
//! [`BoundaryTree::slope`]): the node takes the centre's sign when the certified w(c) misses ½
//! by more than that (w carried by the winding walk from node to node, [`Walk::inside_by`]), and
//! is split otherwise. Nodes near the surface are split down to single bricks, which are stored,
//! with their octants that hold no sample of the band marked. The work grows with the surface,
//! not the box.
//!
//! Filling a stored brick is the dense bake's work on its samples: the exact distance by the
//! packet search (bounded by the band: a sample with nothing within it holds ±band), then the
//! signs along a path through the brick where each sample neighbours the last, by the dense
//! bake's rules (parity copied where the surface cannot pass between neighbours, else rays; the
//! winding walk carried from sample to sample). Every sample within the band gets the bits the
//! dense bake gives it.

use super::{SparseGrid, tiles_for};
use crate::distance::MeshDistance;
use crate::grid::GridSpec;
use crate::grid::bake::Progress;
use crate::query::point_mesh::{any_within, closest_point};
use crate::sign::SignMethod;
use crate::sign::boundary::BoundaryTree;
use crate::sign::parity::inside_by_parity;
use crate::sign::walk::Walk;
use glam::{UVec3, Vec3, Vec3A};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Which bricks a sparse bake stores and the sign of every other one.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The full grid.
    pub spec: GridSpec,
    /// Brick edge in samples.
    pub brick: u32,
    /// The band's half-width in mesh units.
    pub band: f32,
    /// Bricks along x, y, z.
    pub tiles: UVec3,
    /// Per brick: −1 inside, +1 outside, 0 to be stored.
    pub tile_sign: Vec<i8>,
    /// The stored bricks' linear indices, increasing.
    pub stored: Vec<u64>,
    /// Per stored brick, its octants where they hold no sample of the band: −1 or +1 their
    /// sign, 2 a sign the fill finds; 0 where they are baked.
    pub octants: Vec<[i8; 8]>,
}

impl Plan {
    /// Bytes [`fill`] allocates for the stored bricks' values.
    pub fn bytes_needed(&self) -> u128 {
        self.stored.len() as u128 * (self.brick as u128).pow(3) * 4 + self.stored.len() as u128 * 20
    }

    /// The brick of linear index `t`.
    pub fn coord(&self, t: u64) -> UVec3 {
        let (ny, nz) = (self.tiles.y as u64, self.tiles.z as u64);
        UVec3::new((t / (ny * nz)) as u32, ((t / nz) % ny) as u32, (t % nz) as u32)
    }

    /// The samples of stored brick `k` in its C order: the position (padding repeats the nearest
    /// sample) and the octant's code: −1 or +1 a sample beyond the band of that sign, 2 one
    /// beyond the band whose sign is to be found, 0 one to bake.
    pub fn brick_points(&self, k: usize) -> Vec<(Vec3, i8)> {
        let (b, c, last) = (self.brick, self.coord(self.stored[k]), self.spec.dims - UVec3::ONE);
        let oct = &self.octants[k];
        let mut out = Vec::with_capacity((b as usize).pow(3));
        for x in 0..b {
            for y in 0..b {
                for z in 0..b {
                    let s = (c * b + UVec3::new(x, y, z)).min(last);
                    out.push((self.spec.point(s.x, s.y, s.z), octant_code(oct, b, x, y, z)));
                }
            }
        }
        out
    }

    /// The grid of this plan with the stored bricks' `values` (brick³ each, in `stored`'s order).
    ///
    /// # Panics
    /// When `values` does not hold brick³ values for each stored brick.
    pub fn into_grid(self, values: Vec<f32>) -> SparseGrid {
        assert_eq!(values.len(), self.stored.len() * (self.brick as usize).pow(3), "brick³ values per stored brick");
        let coords = self.stored.iter().map(|&t| self.coord(t)).collect();
        SparseGrid {
            spec: self.spec,
            brick: self.brick,
            band: self.band,
            tiles: self.tiles,
            tile_sign: self.tile_sign,
            coords,
            values,
            keys: self.stored,
        }
    }
}

/// Stored bricks from which the occupancy grid's build pays for itself in the fill.
const OCCUPANCY_FROM: usize = 8192;

/// `md` made ready to fill `plan` on the CPU: with parity signs and enough bricks it gets its
/// occupancy grid, whose cells answer the near-surface samples' signs locally rather than by
/// rays (the same answers on a closed mesh, for a build whose cost does not depend on the grid).
pub fn prepare(md: MeshDistance, plan: &Plan) -> MeshDistance {
    if md.sign == SignMethod::Parity && plan.stored.len() >= OCCUPANCY_FROM { md.with_occupancy() } else { md }
}

/// Bytes [`plan`] needs before it can say how many bricks are stored: one sign a brick.
pub fn plan_bytes(spec: &GridSpec, brick: u32) -> u128 {
    let t = tiles_for(spec.dims, brick.max(1));
    t.x as u128 * t.y as u128 * t.z as u128 * 2
}

/// Root nodes are this many bricks on a side (a power of two): enough of them to share among
/// threads, few enough that their own tests cost nothing.
const ROOT: u32 = 16;

/// Classifies every brick of `spec` for a band of `band` (mesh units) around `md`'s surface.
pub fn plan(md: &MeshDistance, spec: GridSpec, brick: u32, band: f32) -> Plan {
    let tiles = tiles_for(spec.dims, brick);
    let boundary = (md.sign == SignMethod::Winding).then(|| BoundaryTree::from_edges(md.boundary().to_vec()));
    let roots = (tiles + UVec3::splat(ROOT - 1)) / ROOT;
    let n_roots = roots.x as usize * roots.y as usize * roots.z as usize;
    let ctx = Classify { md, spec, brick, band, tiles, boundary: boundary.as_ref() };
    let parts: Vec<(Vec<Region>, Vec<StoredBrick>)> = (0..n_roots)
        .into_par_iter()
        .map(|r| {
            let (ry, rz) = (roots.y as usize, roots.z as usize);
            let at = UVec3::new((r / (ry * rz)) as u32, ((r / rz) % ry) as u32, (r % rz) as u32) * ROOT;
            let (mut free, mut stored) = (Vec::new(), Vec::new());
            // The winding walk carries w from node to node (the octree visits neighbours in turn).
            let mut walk = Walk::new(2.0 * brick as f32 * spec.spacing, md.bounds.diagonal());
            ctx.classify(at, ROOT, &mut free, &mut stored, &mut walk);
            (free, stored)
        })
        .collect();
    let n = tiles.x as usize * tiles.y as usize * tiles.z as usize;
    let mut tile_sign = vec![0i8; n];
    let mut stored = Vec::new();
    for (free, s) in parts {
        for reg in free {
            let hi = (reg.lo + UVec3::splat(reg.side)).min(tiles);
            for x in reg.lo.x..hi.x {
                for y in reg.lo.y..hi.y {
                    let row = (x as usize * tiles.y as usize + y as usize) * tiles.z as usize;
                    tile_sign[row + reg.lo.z as usize..row + hi.z as usize].fill(reg.sign);
                }
            }
        }
        stored.extend(s);
    }
    stored.sort_unstable_by_key(|s| s.0);
    let (stored, octants) = stored.into_iter().unzip();
    Plan { spec, brick, band, tiles, tile_sign, stored, octants }
}

/// The code of the octant of a brick of edge `b` holding its sample (x, y, z) (octant index: bit 2
/// along x, bit 1 y, bit 0 z); 0 for every sample of a brick planned without octants.
#[inline]
fn octant_code(octants: &[i8; 8], b: u32, x: u32, y: u32, z: u32) -> i8 {
    if octants.iter().all(|&o| o == 0) {
        return 0;
    }
    let half = b / 2;
    octants[(((x / half) << 2) | ((y / half) << 1) | (z / half)) as usize]
}

/// An octant of a stored brick with no sample in the band whose sign the fill finds.
const FREE: i8 = 2;

/// A brick to store: its linear index and its octants' codes (0: baked; ±1: its sign; [`FREE`]).
type StoredBrick = (u64, [i8; 8]);

/// A cube of bricks of one sign.
struct Region {
    lo: UVec3,
    side: u32,
    sign: i8,
}

/// What planning needs.
struct Classify<'a> {
    md: &'a MeshDistance,
    spec: GridSpec,
    brick: u32,
    band: f32,
    tiles: UVec3,
    boundary: Option<&'a BoundaryTree>,
}

impl Classify<'_> {
    /// Classifies the bricks `lo .. lo + side` (clipped to the grid): one region of one sign,
    /// or split in eight, down to bricks; a brick whose octants are all free of the band takes
    /// their sign, else it is stored with the octants that are.
    fn classify(&self, lo: UVec3, side: u32, free: &mut Vec<Region>, stored: &mut Vec<StoredBrick>, walk: &mut Walk) {
        if lo.cmpge(self.tiles).any() {
            return;
        }
        let hi = (lo + UVec3::splat(side)).min(self.tiles);
        // The samples these bricks hold (padding takes the nearest sample's value).
        let last = self.spec.dims - UVec3::ONE;
        if let Some(sign) = self.free_sign(lo * self.brick, (hi * self.brick - UVec3::ONE).min(last), walk) {
            free.push(Region { lo, side, sign });
            return;
        }
        if side == 1 {
            let oct = self.octants(lo, walk);
            if oct[0] != 0 && oct[0] != FREE && oct.iter().all(|&s| s == oct[0]) {
                free.push(Region { lo, side, sign: oct[0] });
            } else {
                let t = (lo.x as u64 * self.tiles.y as u64 + lo.y as u64) * self.tiles.z as u64 + lo.z as u64;
                stored.push((t, oct));
            }
            return;
        }
        let half = side / 2;
        for o in 0..8u32 {
            let d = UVec3::new(o >> 2, (o >> 1) & 1, o & 1) * half;
            self.classify(lo + d, half, free, stored, walk);
        }
    }

    /// Per octant of brick `c` (bit 2 of the index along x, bit 1 y, bit 0 z), when none of its
    /// samples lies in the band: with parity its sign (the centre's, one cheap test), with winding
    /// numbers [`FREE`] (its samples' signs are carried by the fill's walk, far cheaper than a
    /// certified w at the centre so near the surface); 0 otherwise (all 0 where the brick cannot
    /// be halved into whole packets).
    fn octants(&self, c: UVec3, walk: &mut Walk) -> [i8; 8] {
        let half = self.brick / 2;
        if !self.brick.is_multiple_of(2) || !half.is_multiple_of(4) {
            return [0; 8];
        }
        let last = self.spec.dims - UVec3::ONE;
        std::array::from_fn(|o| {
            let o = o as u32;
            let lo = c * self.brick + UVec3::new(o >> 2, (o >> 1) & 1, o & 1) * half;
            let (s_lo, s_hi) = (lo.min(last), (lo + UVec3::splat(half - 1)).min(last));
            match self.clear(s_lo, s_hi) {
                None => 0,
                Some(_) if self.md.sign == SignMethod::Winding => FREE,
                Some((c, r)) => self.uniform_sign(c, r, walk).unwrap_or(FREE),
            }
        })
    }

    /// The centre and radius of the samples `s_lo ..= s_hi` when none lies within the band.
    fn clear(&self, s_lo: UVec3, s_hi: UVec3) -> Option<(Vec3, f32)> {
        let h = self.spec.spacing;
        let c = self.spec.origin + h * (s_lo + s_hi).as_vec3() * 0.5;
        // Margins for the f32 rounding of the centre, the radius and the search's distances.
        let scale = self.md.bounds.diagonal() + c.abs().max_element() + h;
        let r = 0.5 * h * (s_hi - s_lo).as_vec3().length() * (1.0 + 1e-5) + 1e-6 * scale;
        let reach = (r + self.band) * (1.0 + 1e-5) + 1e-6 * scale;
        (!any_within(&self.md.bvh, c, reach)).then_some((c, r))
    }

    /// The one sign of the samples `s_lo ..= s_hi` when none lies within the band and the sign
    /// is certain (see [`Classify::uniform_sign`]).
    fn free_sign(&self, s_lo: UVec3, s_hi: UVec3, walk: &mut Walk) -> Option<i8> {
        let (c, r) = self.clear(s_lo, s_hi)?;
        self.uniform_sign(c, r, walk)
    }

    /// The sign every point within `r` of `c` has, no surface lying within `r` + band of `c`,
    /// or `None` where the winding number could reach ½ in that ball (w at `c` from the walk,
    /// carried from a neighbouring node where it can be, with its certified interval).
    fn uniform_sign(&self, c: Vec3, r: f32, walk: &mut Walk) -> Option<i8> {
        let md = self.md;
        let inside = match (md.sign, md.walk_mesh()) {
            (SignMethod::Winding, Some(wm)) => {
                let slope = match self.boundary {
                    Some(b) => {
                        let limit = 0.5 / r.max(f32::MIN_POSITIVE);
                        let s = b.slope(c.into(), r, limit, 4096);
                        if s >= limit {
                            return None;
                        }
                        s
                    }
                    None => 0.0,
                };
                let margin = (r as f64 * slope as f64) * (1.0 + 1e-6);
                // No surface within r + band of c: a lower bound on its distance.
                walk.inside_by(wm, c.into(), r + self.band, margin)?
            }
            _ => md.bounds.contains(c) && inside_by_parity(&md.bvh, c),
        };
        Some(if inside { -1 } else { 1 })
    }
}

/// Bakes the stored bricks of `plan` on all threads; `progress` gets the number of bricks done.
pub fn fill(md: &MeshDistance, plan: Plan, progress: Progress) -> SparseGrid {
    let values = fill_values(md, &plan, progress);
    plan.into_grid(values)
}

/// The stored bricks' values of `plan` (brick³ each, in `stored`'s order), on all threads.
pub fn fill_values(md: &MeshDistance, plan: &Plan, progress: Progress) -> Vec<f32> {
    let per = (plan.brick as usize).pow(3);
    let mut values = vec![0.0f32; plan.stored.len() * per];
    let done = AtomicUsize::new(0);
    let lanes = crate::query::point_mesh_packet::width().unwrap_or(0);
    let h = plan.spec.spacing;
    values.par_chunks_mut(per).zip(plan.stored.par_iter().zip(&plan.octants)).for_each_init(
        // Steps long enough to carry n from the last brick: each starts beside earlier ones.
        || Walk::new(2.0 * plan.brick as f32 * h, md.bounds.diagonal()),
        |walk, (out, (&t, oct))| {
            fill_brick(md, plan, plan.coord(t), oct, lanes, walk, out);
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(n);
        },
    );
    values
}

/// [`plan`] then [`fill`]: the sparse grid of `spec` with a band of `band_voxels` samples.
pub fn bake_sparse(md: &MeshDistance, spec: GridSpec, brick: u32, band_voxels: f32, progress: Progress) -> SparseGrid {
    fill(md, plan(md, spec, brick, band_voxels * spec.spacing), progress)
}

/// The values of brick `c`: ±band in the octants planning found free of the band, elsewhere the
/// distances, then the signs (see the module's notes).
fn fill_brick(
    md: &MeshDistance,
    plan: &Plan,
    c: UVec3,
    octants: &[i8; 8],
    lanes: usize,
    walk: &mut Walk,
    out: &mut [f32],
) {
    let spec = plan.spec;
    let b = plan.brick;
    let band = plan.band;
    let last = spec.dims - UVec3::ONE;
    // Padding samples repeat the nearest sample of the grid.
    let sample = |x: u32, y: u32, z: u32| (c * b + UVec3::new(x, y, z)).min(last);
    let at = |x: u32, y: u32, z: u32| ((x * b + y) * b + z) as usize;
    // Planning's code for sample (x, y, z)'s octant: 0 baked, else no sample within the band
    // (±1 its sign, FREE a sign found below).
    let fixed = |x: u32, y: u32, z: u32| octant_code(octants, b, x, y, z);
    // Nothing farther than this is looked for: a sample beyond it holds the band.
    let bound = band * (1.0 + 1e-5);
    let bound2 = bound * bound;
    let kz = (lanes / 4) as u32;
    if lanes > 0 && b.is_multiple_of(2) && b.is_multiple_of(kz) {
        use crate::query::point_mesh_packet::{LANES, Packet, closest};
        let mut seeds = [0u32; LANES];
        let mut first = true;
        let blocks = b / kz;
        for (n, (x0, y0)) in (0..b).step_by(2).flat_map(|x| (0..b).step_by(2).map(move |y| (x, y))).enumerate() {
            for bz in 0..blocks {
                // Snake along z so each packet starts from its neighbour's triangles.
                let z0 = kz * if n.is_multiple_of(2) { bz } else { blocks - 1 - bz };
                let lane = |l: usize| {
                    let l = l as u32;
                    (x0 + l / (2 * kz), y0 + (l / kz) % 2, z0 + l % kz)
                };
                // A packet lies within one octant (octants are made only of whole packets).
                let s = fixed(x0, y0, z0);
                if s != 0 {
                    for l in 0..lanes {
                        let (x, y, z) = lane(l);
                        out[at(x, y, z)] = band;
                    }
                    continue;
                }
                let pts: [Vec3A; LANES] = std::array::from_fn(|l| {
                    let (x, y, z) = lane(l.min(lanes - 1));
                    let s = sample(x, y, z);
                    spec.point(s.x, s.y, s.z).into()
                });
                let mut pk = Packet::new(&pts[..lanes]);
                pk.d2.0 = [bound2; LANES];
                let ran = closest(&md.bvh, &mut pk, lanes, if first { &[] } else { &seeds[..lanes] });
                debug_assert!(ran);
                first = false;
                for (l, seed) in seeds.iter_mut().enumerate().take(lanes) {
                    let d2 = pk.d2.0[l];
                    if d2 < bound2 {
                        *seed = pk.tri[l];
                    }
                    let (x, y, z) = lane(l);
                    out[at(x, y, z)] = if d2 < bound2 { d2.sqrt().min(band) } else { band };
                }
            }
        }
    } else {
        for x in 0..b {
            for y in 0..b {
                for z in 0..b {
                    let s = sample(x, y, z);
                    let p = spec.point(s.x, s.y, s.z);
                    out[at(x, y, z)] = if fixed(x, y, z) != 0 {
                        band
                    } else {
                        closest_point(&md.bvh, p, bound).map_or(band, |hit| hit.distance.min(band))
                    };
                }
            }
        }
    }
    // Signs along a path through the brick on which each sample neighbours the last.
    let h = spec.spacing;
    let slack = 1e-5 * (h + md.bounds.diagonal());
    let walk_mesh = md.walk_mesh();
    let mut prev: Option<(f32, bool)> = None;
    for x in 0..b {
        for yy in 0..b {
            let y = if x.is_multiple_of(2) { yy } else { b - 1 - yy };
            let row = x * b + yy;
            for zz in 0..b {
                let z = if row.is_multiple_of(2) { zz } else { b - 1 - zz };
                let k = at(x, y, z);
                let d = out[k];
                let f = fixed(x, y, z);
                let inside = if f == 1 || f == -1 {
                    f < 0
                } else if d == 0.0 {
                    false
                } else {
                    let s = sample(x, y, z);
                    let p = spec.point(s.x, s.y, s.z);
                    // The dense bake's rules; a value held at the band is a lower bound on the
                    // distance, which is all the copy and the walk need of it.
                    match (md.sign, prev, walk_mesh) {
                        (SignMethod::Parity, Some((pd, pin)), _) if pd.max(d) > h + slack => pin,
                        (SignMethod::Parity, _, _) if md.occupancy().is_some() => md.inside(p),
                        (SignMethod::Parity, _, _) => md.bounds.contains(p) && inside_by_parity(&md.bvh, p),
                        (_, _, Some(wm)) => walk.inside(wm, p.into(), d),
                        _ => md.inside(p),
                    }
                };
                out[k] = if inside { -d } else { d };
                prev = Some((d, inside));
            }
        }
    }
}
