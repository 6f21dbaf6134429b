//! Exact unsigned distances for blocks of grid samples by candidate descent: a block carries a
//! list of the triangles that can be nearest to any of its samples, and each of its eight
//! children keeps only those that can be nearest to any of its own.
//!
//! The rule: with c a block's centre and r its half-diagonal, every sample p of the block is
//! within r of c, so its nearest triangle t* has d(p, t*) ≤ d(p, t_c) ≤ d(c) + r and therefore
//! d(c, t*) ≤ d(c) + 2r. A child's list is its parent's triangles within d(c) + 2r of the
//! child's centre (plus the rounding slack), d(c) the least over the parent's list, which
//! holds c's nearest. Far from the surface the 2 is smaller ([`slope`]): d(p, t) − d(p, t_c)
//! changes with p by at most |u_t − u_c|, the difference of the unit vectors from the two
//! nearest points, and seen from farther than ρ from the centre of a ball of radius ρ that holds
//! both triangles, both lie in a cone of half-angle asin(ρ / D), so |u_t − u_c| ≤ 2ρ / D. The
//! triangles kept are then those within about the block's size of t_c, not the whole patch of
//! surface the ball of radius d(c) + 2r cuts.
//!
//! The eight children's centres are one packet against the parent's list ([`distances8`]); a
//! block of 2×2×2 samples is answered among its list ([`closest8_among`]: the centre's nearest
//! first, then every triangle whose ball comes within a lane's best), the same computed
//! distances as a tree walk, so the least is the same bits. A root block's list comes from the
//! tree: the triangles of every leaf whose box is within its bound. Where triangles are much
//! smaller than the spacing, lists stay long, and a block whose list is longer than its tree
//! walks would cost is answered by packet walks ([`closest`]) instead.
//!
//! Where triangles are about the spacing or larger, a packet is compared with a few dozen
//! triangles and no tree is walked, no box tested.

use crate::bvh::wide4::LEAF_BIT;
use crate::bvh::{MeshBvh, Stack};
use crate::grid::GridSpec;
use crate::query::point_mesh::closest_point_from;
use crate::query::point_mesh_packet::{self as packet, Balls, Packet, closest, closest8_among, distances8};
use crate::query::slack::Slack;
use glam::{UVec3, Vec3, Vec3A, Vec4};

/// A root block's side in samples: the slabs of planes [`slab_distances`] answers are this
/// thick.
pub(crate) const SIDE: u32 = 8;

/// The longest list a block of side 8, 4 and 2 descends with; longer, its samples are walked
/// in the tree instead (about where a list costs its packets' walks, measured on the shared
/// meshes).
const MOST: [usize; 3] = [512, 128, 48];

/// Lists and distances reused from block to block.
#[derive(Default)]
pub(crate) struct Scratch {
    root: Vec<u32>,
    /// Children's lists, eight per level below the root.
    lists: [Vec<Vec<u32>>; 2],
    d2: [Vec<[f32; 8]>; 2],
}

/// What every block of a slab shares.
struct Slab<'a, 'v> {
    bvh: &'a MeshBvh,
    balls: &'a Balls,
    spec: GridSpec,
    i0: u32,
    /// One past the slab's last sample along each axis.
    end: UVec3,
    /// The absolute rounding term of a distance: [`Slack::REL`] times the largest coordinate
    /// plus the mesh's extent.
    round: f32,
    vals: &'v mut [f32],
    dirs: Option<&'v mut [Vec3]>,
}

/// Unsigned distances (and vectors to the closest points when `dirs` is given) of the slab of
/// planes from `i0` whose values are `vals` (at most [`SIDE`] planes). False, answering
/// nothing, where the CPU lacks AVX2.
pub(crate) fn slab_distances(
    bvh: &MeshBvh,
    balls: &Balls,
    spec: GridSpec,
    i0: u32,
    vals: &mut [f32],
    dirs: Option<&mut [Vec3]>,
    scratch: &mut Scratch,
) -> bool {
    if packet::width().is_none() {
        return false;
    }
    let [_, ny, nz] = spec.dims.to_array();
    let planes = (vals.len() / (ny * nz) as usize) as u32;
    let round = Slack::REL * (far(spec) + bvh.extent);
    let mut slab = Slab { bvh, balls, spec, i0, end: UVec3::new(i0 + planes, ny, nz), round, vals, dirs };
    for lists in &mut scratch.lists {
        lists.resize_with(8, Vec::new);
    }
    let mut seed = 0;
    for j0 in (0..ny).step_by(SIDE as usize) {
        for k0 in (0..nz).step_by(SIDE as usize) {
            let lo = UVec3::new(i0, j0, k0);
            let (c, r) = slab.sphere(lo, SIDE);
            let hit = closest_point_from(bvh, c.into(), seed);
            seed = hit.leaf_triangle;
            let near = balls.0[seed as usize];
            if !slab.triangles_within(c, r, hit.distance(), near, MOST[0], &mut scratch.root) {
                slab.walk(lo, SIDE, seed);
                continue;
            }
            let root = std::mem::take(&mut scratch.root);
            slab.block(lo, SIDE, &root, seed, 0, scratch);
            scratch.root = root;
        }
    }
    true
}

impl Slab<'_, '_> {
    /// The last sample of the block of side `side` from `lo`, clipped to the slab.
    fn last(&self, lo: UVec3, side: u32) -> UVec3 {
        (lo + UVec3::splat(side)).min(self.end) - UVec3::ONE
    }

    /// The centre and half-diagonal of the box of the block's samples.
    fn sphere(&self, lo: UVec3, side: u32) -> (Vec3A, f32) {
        let hi = self.last(lo, side);
        let a = Vec3A::from(self.spec.point(lo.x, lo.y, lo.z));
        let b = Vec3A::from(self.spec.point(hi.x, hi.y, hi.z));
        ((a + b) * 0.5, (b - a).length() * 0.5)
    }

    /// How far from a block's centre, `d` from the surface, a triangle nearest to one of its
    /// samples can be (radius `r`), with room for the rounding of every distance involved.
    fn reach(&self, d: f32, r: f32) -> f32 {
        (d + 2.0 * r) * (1.0 + 8.0 * Slack::REL) + 8.0 * self.round
    }

    /// [`Slab::reach`] for the triangles within `ball`, where `near` is the ball of the triangle
    /// nearest to the block's centre `c` (radius `r`, `d` from the surface): see [`slope`].
    fn reach_near(&self, c: Vec3A, d: f32, r: f32, near: Vec4, ball: Vec4) -> f32 {
        (d + slope(c, r, near, ball, self.round) * r) * (1.0 + 8.0 * Slack::REL) + 8.0 * self.round
    }

    /// Every leaf-order triangle in a leaf whose boxes can hold one nearest to a sample of the
    /// block of centre `c` and radius `r`, `d` from the surface (`near` the ball of the triangle
    /// nearest to c), in `out` (cleared first); false, stopping early, once there are more than
    /// `most`. A box is opened when within [`Slab::reach`] of c and within [`Slab::reach_near`]
    /// for the ball around it (which holds all its triangles).
    fn triangles_within(&self, c: Vec3A, r: f32, d: f32, near: Vec4, most: usize, out: &mut Vec<u32>) -> bool {
        out.clear();
        let (bvh, wide) = (self.bvh, &self.bvh.wide);
        if bvh.triangles.is_empty() || wide.root == u32::MAX {
            return true;
        }
        let slack = Slack::new(bvh, c);
        let reach = self.reach(d, r);
        let bound = slack.bound(reach * reach);
        let mut stack: Stack<(u32, u32)> = Stack::new();
        stack.push((wide.root, wide.root_count));
        while let Some((e, count)) = stack.pop() {
            if e & LEAF_BIT != 0 {
                let start = e & !LEAF_BIT;
                out.extend(start..start + count);
                if out.len() > most {
                    return false;
                }
                continue;
            }
            let node = &wide.nodes[e as usize];
            let dist = node.distances_squared(c);
            for k in 0..4 {
                if node.child[k] == u32::MAX || dist[k] > bound {
                    continue;
                }
                if d <= 4.0 * r {
                    // Within r the slope is 2 (see [`slope`]); up to 4r the lists it would
                    // shorten overflow anyway on meshes finer than the grid, and on coarser
                    // ones the children's lists are cut in `block` (measured on the shared
                    // meshes: the test costs more than it saves nearer than that).
                    stack.push((node.child[k], node.count[k]));
                    continue;
                }
                let lo = Vec3A::new(node.min[0][k], node.min[1][k], node.min[2][k]);
                let hi = Vec3A::new(node.max[0][k], node.max[1][k], node.max[2][k]);
                let ball = (0.5 * (lo + hi)).extend(0.5 * (hi - lo).length());
                let tight = self.reach_near(c, d, r, near, ball);
                if dist[k] <= slack.bound(tight * tight) {
                    stack.push((node.child[k], node.count[k]));
                }
            }
        }
        true
    }

    /// Answers the block of side `side` from `lo` given `list` (every triangle that can be
    /// nearest to its samples; `seed` the nearest to its centre), `level` 0 for a root.
    fn block(&mut self, lo: UVec3, side: u32, list: &[u32], seed: u32, level: usize, scratch: &mut Scratch) {
        if list.len() > MOST[level] {
            return self.walk(lo, side, seed);
        }
        if side == 2 {
            let mut pk = self.packet(lo);
            let ran = closest8_among(self.bvh, &mut pk, seed, list, self.balls);
            debug_assert!(ran, "slab_distances checked for AVX2");
            return self.write(lo, &pk);
        }
        let half = side / 2;
        let kids: [Option<(UVec3, Vec3A, f32)>; 8] = std::array::from_fn(|l| {
            let at = lo + UVec3::new(l as u32 >> 2, (l as u32 >> 1) & 1, l as u32 & 1) * half;
            at.cmplt(self.end).all().then(|| {
                let (c, r) = self.sphere(at, half);
                (at, c, r)
            })
        });
        let centres: [Vec3A; 8] =
            std::array::from_fn(|l| kids[l].or(kids[0]).expect("the first child is in the slab").1);
        let pk = Packet::new(&centres);
        let mut d2 = std::mem::take(&mut scratch.d2[level]);
        let ran = distances8(self.bvh, &pk, list, &mut d2);
        debug_assert!(ran, "slab_distances checked for AVX2");
        // Each lane's nearest over the list, and the bound its child keeps triangles within.
        let mut best = [(f32::INFINITY, seed); 8];
        for (t, d) in list.iter().zip(&d2) {
            for l in 0..8 {
                if d[l] < best[l].0 {
                    best[l] = (d[l], *t);
                }
            }
        }
        let keep: [f32; 8] = std::array::from_fn(|l| match kids[l] {
            Some((_, _, r)) => {
                let reach = self.reach(best[l].0.sqrt(), r);
                reach * reach
            }
            None => -1.0,
        });
        let mut lists = std::mem::take(&mut scratch.lists[level]);
        for child in lists.iter_mut() {
            child.clear();
        }
        let lanes = Children {
            keep,
            centre: std::array::from_fn(|l| kids[l].map_or(Vec3A::ZERO, |k| k.1)),
            radius: std::array::from_fn(|l| kids[l].map_or(0.0, |k| k.2)),
            dist: std::array::from_fn(|l| best[l].0.sqrt()),
            near: std::array::from_fn(|l| self.balls.0[best[l].1 as usize]),
            round: self.round,
        };
        // [`slope`] is below 2 only for a child farther than its radius from the surface.
        if (0..8).any(|l| kids[l].is_some() && lanes.dist[l] > lanes.radius[l]) {
            let ran = keep_children(list, &d2, &lanes, self.balls, &mut lists);
            debug_assert!(ran, "slab_distances checked for AVX2");
        } else {
            for (t, d) in list.iter().zip(&d2) {
                for l in 0..8 {
                    if d[l] <= keep[l] {
                        lists[l].push(*t);
                    }
                }
            }
        }
        scratch.d2[level] = d2;
        for (l, kid) in kids.iter().enumerate() {
            if let Some((at, _, _)) = kid {
                self.block(*at, half, &lists[l], best[l].1, level + 1, scratch);
            }
        }
        scratch.lists[level] = lists;
    }

    /// The block's samples by packet walks of the tree, from `seed`.
    fn walk(&mut self, lo: UVec3, side: u32, seed: u32) {
        let hi = self.last(lo, side);
        let mut seeds = [seed; 8];
        for i in (lo.x..=hi.x).step_by(2) {
            for j in (lo.y..=hi.y).step_by(2) {
                for k in (lo.z..=hi.z).step_by(2) {
                    let at = UVec3::new(i, j, k);
                    let mut pk = self.packet(at);
                    let ran = closest(self.bvh, &mut pk, 8, &seeds);
                    debug_assert!(ran, "slab_distances checked for AVX2");
                    seeds.copy_from_slice(&pk.tri[..8]);
                    self.write(at, &pk);
                }
            }
        }
    }

    /// Sample (lo + (l >> 2, (l >> 1) & 1, l & 1)) of lane l, clipped to the slab: lanes past
    /// its end repeat the last sample (the same answers, written twice).
    fn lane(&self, lo: UVec3, l: usize) -> UVec3 {
        let l = l as u32;
        (lo + UVec3::new(l >> 2, (l >> 1) & 1, l & 1)).min(self.end - UVec3::ONE)
    }

    /// The packet of the 2×2×2 samples from `lo`.
    fn packet(&self, lo: UVec3) -> Packet {
        let pts: [Vec3A; 8] = std::array::from_fn(|l| {
            let s = self.lane(lo, l);
            self.spec.point(s.x, s.y, s.z).into()
        });
        Packet::new(&pts)
    }

    /// Writes the answered packet of the 2×2×2 samples from `lo`.
    fn write(&mut self, lo: UVec3, pk: &Packet) {
        for l in 0..8 {
            let s = self.lane(lo, l);
            let n = self.spec.index(s.x - self.i0, s.y, s.z);
            self.vals[n] = pk.d2.0[l].sqrt();
            if let Some(dv) = self.dirs.as_deref_mut() {
                let q = Vec3::new(pk.q[0].0[l], pk.q[1].0[l], pk.q[2].0[l]);
                dv[n] = q - self.spec.point(s.x, s.y, s.z);
            }
        }
    }
}

/// How fast d(p, t) − d(p, t_c) can change with p over the block of centre `c` and radius `r`
/// (at most 2), `near` and `ball` the balls (centre, radius) of t_c and t: 2ρ / D where D, the
/// distance from the block to the centre of a ball of radius ρ holding both, exceeds ρ (see
/// the module's comment), grown past the rounding of every term by `round` (an absolute
/// rounding term of the coordinates, as [`Slab::round`]). Below 2 only where the centre is
/// farther than r from the surface: D ≤ d(c) − r + ρ, t_c's nearest point being within d(c)
/// of c and ρ holding half the balls' distance and t_c's radius.
fn slope(c: Vec3A, r: f32, near: Vec4, ball: Vec4, round: f32) -> f32 {
    let (a, b) = (Vec3A::from(near.truncate()), Vec3A::from(ball.truncate()));
    let rho = (0.5 * (a - b).length() + near.w.max(ball.w)) * (1.0 + 1e-5) + round;
    let gap = ((c - 0.5 * (a + b)).length() - r) * (1.0 - 1e-5) - round;
    if gap > rho { (2.0 * rho / gap).min(2.0) } else { 2.0 }
}

/// The eight children of a block as lanes, for [`keep_children`].
struct Children {
    /// The squared bound of [`Slab::reach`] (−1 for a child outside the slab).
    keep: [f32; 8],
    centre: [Vec3A; 8],
    radius: [f32; 8],
    /// The distance from each centre to its nearest triangle in the parent's list.
    dist: [f32; 8],
    /// That triangle's ball.
    near: [Vec4; 8],
    round: f32,
}

/// Each child's list: the parent's triangles (`list`, with the squared distances `d2` from
/// the children's centres) within the child's [`Slab::reach`] and its [`Slab::reach_near`]
/// for the triangle's ball, the children as the eight AVX2 lanes. False, keeping nothing,
/// without AVX2.
fn keep_children(list: &[u32], d2: &[[f32; 8]], lanes: &Children, balls: &Balls, out: &mut [Vec<u32>]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected.
        unsafe { keep_children_avx2(list, d2, lanes, balls, out) };
        return true;
    }
    let _ = (list, d2, lanes, balls, out);
    false
}

/// [`keep_children`] compiled for AVX2: [`slope`]'s arithmetic in the eight lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn keep_children_avx2(list: &[u32], d2: &[[f32; 8]], lanes: &Children, balls: &Balls, out: &mut [Vec<u32>]) {
    use crate::simd::lanes::{Arith, Avx2, Lanes16, Simd};
    let put = |v: [f32; 8]| {
        let mut l = Lanes16([0.0; 16]);
        l.0[..8].copy_from_slice(&v);
        l
    };
    // SAFETY: this function is compiled for AVX2 and runs only where the CPU has it.
    let one = unsafe { Avx2::splat(1.0) };
    let load = |v: [f32; 8]| one.load_like(&put(v));
    let b = |x: f32| one.splat_like(x);
    let (add, sub, mul) = (Avx2::add, Avx2::sub, Avx2::mul);
    let keep = load(lanes.keep);
    let c = [0, 1, 2].map(|a| load(lanes.centre.map(|v| v[a])));
    let n = [0, 1, 2, 3].map(|a| load(lanes.near.map(|v| v[a])));
    let (r, dist, round) = (load(lanes.radius), load(lanes.dist), b(lanes.round));
    let length = |v: [Avx2; 3]| Avx2::sqrt(add(add(mul(v[0], v[0]), mul(v[1], v[1])), mul(v[2], v[2])));
    for (t, d) in list.iter().zip(d2) {
        let d = load(*d);
        let loose = Avx2::le(d, keep);
        if Avx2::bits(loose) == 0 {
            continue;
        }
        let ball = balls.0[*t as usize];
        let m = [ball.x, ball.y, ball.z].map(b);
        let apart = length([sub(n[0], m[0]), sub(n[1], m[1]), sub(n[2], m[2])]);
        let rho = add(mul(add(mul(b(0.5), apart), Avx2::max(n[3], b(ball.w))), b(1.0 + 1e-5)), round);
        let mid = [0, 1, 2].map(|a| sub(c[a], mul(b(0.5), add(n[a], m[a]))));
        let gap = sub(mul(sub(length(mid), r), b(1.0 - 1e-5)), round);
        // 2ρ / D where D > ρ (at most 2), else 2.
        let ratio = Avx2::div(mul(b(2.0), rho), gap);
        let ratio = Avx2::blend(Avx2::le(ratio, b(2.0)), b(2.0), ratio);
        let slope = Avx2::blend(Avx2::and(Avx2::le(rho, gap), Avx2::ge(gap, b(0.0))), b(2.0), ratio);
        let reach = add(mul(add(dist, mul(slope, r)), b(1.0 + 8.0 * Slack::REL)), mul(b(8.0), round));
        let mut bits = Avx2::bits(Avx2::and(loose, Avx2::le(d, mul(reach, reach))));
        while bits != 0 {
            out[bits.trailing_zeros() as usize].push(*t);
            bits &= bits - 1;
        }
    }
}

/// The triangles' balls for queries at `spec`'s samples.
pub(crate) fn balls(bvh: &MeshBvh, spec: GridSpec) -> Balls {
    Balls::new(bvh, far(spec))
}

/// The largest |coordinate| of any of `spec`'s samples (or a little beyond).
fn far(spec: GridSpec) -> f32 {
    let d = spec.dims;
    Vec3A::from(spec.point(0, 0, 0)).abs().max(Vec3A::from(spec.point(d.x, d.y, d.z)).abs()).max_element()
}
