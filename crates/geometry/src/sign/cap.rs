//! Closing an open mesh: a cap C whose boundary is the mesh's boundary reversed, so that S + C is
//! closed and its winding number n = w_S + w_C is an integer that changes only where a path
//! crosses S or C (by ±1 a triangle). Then w_S = n − w_C: n is carried from point to point by
//! counting crossings, as parity is on a closed mesh, and only the cap's winding number w_C is
//! evaluated, which is small and quick to bound away from the holes.
//!
//! The mesh's boundary ([`boundary_edges`]) is a cycle of directed edges with integer weights,
//! so it splits into closed walks (each edge taken weight times, followed from vertex to vertex
//! until the walk returns). Walks nearly opposite and near each other (a lid's rim in its
//! opening, the two sides of a seam sampled differently) are first joined into one by a bridge
//! that cancels itself ([`join_walks`]), so the gap between them is filled rather than each rim
//! with a wide disc. Each walk is triangulated by clipping ears, the one with the shortest new
//! diagonal first: a crack or seam zips shut with thin triangles along it, a round hole fills
//! from the rim inward, so the cap stays close to the boundary and small, and w_C is near 0 away
//! from it. Each triangle (v_{i+1}, v_i, v_{i−1}) runs the cap's boundary against the walk (the
//! edge u → v appears as v → u); the cap's corners are the mesh's exact boundary vertices, so
//! crossings through any edge are counted once, by the tie rules.

use crate::bvh::MeshBvh;
use crate::mesh::Mesh;
use crate::query::segment_mesh::winding_jump;
use crate::sign::boundary::{BoundaryTree, boundary_edges};
use crate::sign::winding::{DEFAULT_BETA, Goal, Winding, WindingTree, solid_angle_lane};
use glam::{Vec3, Vec3A};
use std::collections::HashMap;

/// The cap of an open mesh: its triangles' tree and winding-number expansion, and the
/// boundary's tree for the bound on how fast w_C (and w_S) change off the surfaces.
pub struct Cap {
    bvh: MeshBvh,
    tree: WindingTree,
    boundary: BoundaryTree,
    /// The triangles lane by lane, for caps small enough to sum whole ([`SUM_WHOLE`]).
    lanes: Option<Lanes>,
    /// The cap's unsigned area (rounded up).
    area: f64,
    /// Each closed walk's triangles' box and unsigned area (rounded up), for the far bound
    /// (walks of no area left out; empty for a cap of one walk or more than [`MOST_GROUPS`]).
    groups: Vec<(Vec3A, Vec3A, f64)>,
}

/// The most walks whose boxes [`Cap::far_decides`] bounds one by one.
const MOST_GROUPS: usize = 16;

/// The unsigned area of the triangle with corners `t`, in f64.
fn triangle_area(t: [Vec3; 3]) -> f64 {
    let [a, b, c] = t.map(Vec3::as_dvec3);
    0.5 * (b - a).cross(c - a).length()
}

/// Caps of at most this many triangles are summed whole, sixteen at a time, rather than through
/// their tree (the sum then costs less than one bound on w_C's slope near the boundary).
pub const SUM_WHOLE: usize = 1024;

/// Lanes summed at a time.
const WIDTH: usize = 16;

/// Cap triangles in blocks of [`WIDTH`], by coordinate (a.x, a.y, a.z, b.x, … c.z of each block's
/// triangles), the last block padded with triangles shrunk to the origin (each adds 0 and about
/// the arctangent's error bound). Blocks follow the tree's leaf order, so each is a compact
/// piece of the cap: with its box and area it is bounded whole where it is far from a point.
struct Lanes {
    blocks: Vec<[[f32; WIDTH]; 9]>,
    /// Each block's box (its real triangles').
    boxes: Vec<(Vec3A, Vec3A)>,
    /// Each block's unsigned area over 4π, rounded up: |w| of the block ≤ this / g², g the
    /// distance to its box.
    reach: Vec<f64>,
    /// Each triangle's box and its unsigned area, in the blocks' order.
    triangles: Vec<(Vec3A, Vec3A, f64)>,
}

/// Where the triangles' bound on the bend lets a cube's trilinear interpolation err by at most
/// this (3/8 of its side squared times the bend), [`Cap::bends`] does not also ask the boundary.
const BENDS_ENOUGH: f64 = 2e-3;

/// A block whose bound on |w| at the point is at most this is bounded, not summed, when
/// deciding a point ([`Cap::winding`] with a threshold).
const SKIP_BLOCK: f64 = 1e-2;

impl Cap {
    /// The cap over `mesh`'s boundary; `None` for a mesh without boundary (w_S is then the
    /// integer itself) or whose boundary spans no area.
    pub fn new(mesh: &Mesh) -> Option<Cap> {
        Self::from_edges(boundary_edges(mesh))
    }

    /// The cap over the boundary `edges` (from, to, weight), as [`boundary_edges`] gives them.
    pub fn from_edges(edges: Vec<(Vec3A, Vec3A, f32)>) -> Option<Cap> {
        if edges.is_empty() {
            return None;
        }
        let boundary = BoundaryTree::from_edges(edges.clone());
        let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
        let mut positions: Vec<Vec3> = Vec::new();
        let mut id = |p: Vec3| {
            *ids.entry(p.to_array().map(f32::to_bits)).or_insert_with(|| {
                positions.push(p);
                positions.len() as u32 - 1
            })
        };
        // Out-edges by vertex, each edge weight times.
        let mut out: HashMap<u32, Vec<u32>> = HashMap::new();
        for &(a, b, w) in &edges {
            let (ia, ib) = (id(a.into()), id(b.into()));
            out.entry(ia).or_default().extend(std::iter::repeat_n(ib, w as usize));
        }
        let mut starts: Vec<u32> = out.keys().copied().collect();
        starts.sort_unstable();
        let mut walks: Vec<Vec<u32>> = Vec::new();
        for start in starts {
            while let Some(next) = out.get_mut(&start).and_then(|v| v.pop()) {
                // Every vertex has as many edges in as out: the walk comes back to `start`.
                let mut walk = vec![start];
                let mut at = next;
                while at != start {
                    walk.push(at);
                    at = out.get_mut(&at).and_then(|v| v.pop()).expect("the boundary is a cycle");
                }
                walks.push(walk);
            }
        }
        let caps = join_walks(walks, &positions);
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        let mut groups = Vec::new();
        for cap in &caps {
            let corners = || cap.triangles.iter().flatten().map(|&i| Vec3A::from(positions[i as usize]));
            let lo = corners().fold(Vec3A::splat(f32::INFINITY), Vec3A::min);
            let hi = corners().fold(Vec3A::splat(f32::NEG_INFINITY), Vec3A::max);
            // A walk capped by triangles of no area (a seam zipped shut) adds nothing to w_C.
            if cap.area > 0.0 {
                groups.push((lo, hi, cap.area * (1.0 + 1e-5)));
            }
            triangles.extend(&cap.triangles);
        }
        // With one walk, its box is the cap's own.
        if groups.len() > MOST_GROUPS || caps.len() < 2 {
            groups.clear();
        }
        let mesh = Mesh::new(positions, triangles).ok()?;
        let bvh = MeshBvh::new(&mesh);
        let tree = WindingTree::new(&bvh, DEFAULT_BETA);
        let lanes = (bvh.triangles.len() <= SUM_WHOLE).then(|| {
            // Triangles of no area (exactly collinear corners: a seam zipped shut) subtend no
            // solid angle and are left out of the sums.
            let live: Vec<_> =
                bvh.triangles.iter().filter(|t| triangle_area([t.a, t.b, t.c].map(Vec3::from)) > 0.0).collect();
            let mut blocks = vec![[[0.0f32; WIDTH]; 9]; live.len().div_ceil(WIDTH)];
            for (i, t) in live.iter().enumerate() {
                for (k, v) in [t.a, t.b, t.c].iter().enumerate() {
                    for a in 0..3 {
                        blocks[i / WIDTH][3 * k + a][i % WIDTH] = v[a];
                    }
                }
            }
            let triangles: Vec<(Vec3A, Vec3A, f64)> = live
                .iter()
                .map(|t| {
                    (t.a.min(t.b).min(t.c), t.a.max(t.b).max(t.c), 0.5 * (t.b - t.a).cross(t.c - t.a).length() as f64)
                })
                .collect();
            let chunks = triangles.chunks(WIDTH);
            let boxes = chunks
                .clone()
                .map(|c| {
                    c.iter().fold((Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)), |(lo, hi), t| {
                        (lo.min(t.0), hi.max(t.1))
                    })
                })
                .collect();
            let reach = chunks
                .map(|c| c.iter().map(|t| t.2).sum::<f64>() / (4.0 * std::f64::consts::PI) * (1.0 + 1e-5))
                .collect();
            Lanes { blocks, boxes, reach, triangles }
        });
        let area = bvh.triangles.iter().map(|t| 0.5 * (t.b - t.a).cross(t.c - t.a).length() as f64).sum::<f64>()
            * (1.0 + 1e-5);
        Some(Cap { bvh, tree, boundary, lanes, area, groups })
    }

    /// The cap's area.
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Number of cap triangles.
    pub fn triangle_count(&self) -> usize {
        self.bvh.triangles.len()
    }

    /// The jump of the cap's winding number along the open segment `from` → `to` (see
    /// [`winding_jump`]).
    pub fn jump(&self, from: Vec3A, to: Vec3A) -> i32 {
        // Most segments are nowhere near the cap: one box test.
        let Some(root) = self.bvh.bvh.nodes.first() else { return 0 };
        let (lo, hi) = (root.aabb.min, root.aabb.max);
        if (from.max(to).cmplt(lo) | from.min(to).cmpgt(hi)).any() {
            return 0;
        }
        winding_jump(&self.bvh, from.into(), to.into())
    }

    /// A bound on how fast w_C changes within `radius` of `centre` off its jumps: for a cap
    /// summed whole, its blocks' bound (each block's area over its distance cubed, +∞ where the
    /// ball reaches a block's box: a few box distances); else the smaller of the cap's own area
    /// bound ([`WindingTree::gradient_bound`], small away from a cap of little area, +∞ where
    /// the ball reaches the cap) and the Biot–Savart bound of the boundary
    /// ([`BoundaryTree::slope`]: the smooth part of w_C changes as w_S's does, across the cap
    /// too). Stops early once both reach `limit`.
    pub fn slope(&self, centre: Vec3A, radius: f32, limit: f32) -> f32 {
        if let Some(lanes) = &self.lanes {
            return block_slope(lanes, centre, radius);
        }
        let area = self.tree.gradient_bound(centre, radius, limit, usize::MAX);
        area.min(self.boundary.slope(centre, radius, limit.min(area), usize::MAX))
    }

    /// Bounds on |∇w_C| and on |∂²w_C/∂u²| along any unit direction u over the box `lo`..`hi`,
    /// or `None` where the box reaches a triangle's box, or the cap is too large to be summed
    /// whole. Per triangle of area A at distance g the kernel n·y/|y|³ changes w_C by at most
    /// 2 A / (4π g³) per unit length ([`Cap::slope`]); it is a derivative of 1/|y| along n, and
    /// the third derivatives of 1/|y| are at most 3!/|y|⁴ along any directions (the Legendre
    /// expansion bounds the directional one; a symmetric form's norm is its polynomial's), so
    /// it bends w_C by at most 6 A / (4π g⁴). Blocks far from the box are bounded whole, near
    /// ones triangle by triangle. Where that bend is not already small ([`BENDS_ENOUGH`]), each
    /// bound is the smaller of it and the boundary's ([`BoundaryTree::bends`]: off the cap, w_C's
    /// derivatives are its boundary's Biot–Savart field's, small over the middle of a wide cap,
    /// where the triangles' sum of worst cases is not).
    pub fn bends(&self, lo: Vec3A, hi: Vec3A) -> Option<(f64, f64)> {
        let lanes = self.lanes.as_ref()?;
        let gap = |blo: Vec3A, bhi: Vec3A| Vec3A::ZERO.max(blo - hi).max(lo - bhi).length() as f64 * (1.0 - 1e-5);
        let size = (hi - lo).length() as f64;
        let (mut slope, mut bend) = (0.0f64, 0.0f64);
        let mut add = |reach: f64, g: f64| {
            let g2 = g * g;
            slope += 2.0 * reach / (g2 * g);
            bend += 6.0 * reach / (g2 * g2);
        };
        let blocks = lanes.boxes.iter().zip(&lanes.reach).zip(lanes.triangles.chunks(WIDTH));
        for (((blo, bhi), reach), triangles) in blocks {
            let g = gap(*blo, *bhi);
            if g > size + (*bhi - *blo).length() as f64 {
                add(*reach, g);
                continue;
            }
            for &(tlo, thi, area) in triangles.iter().filter(|t| t.2 > 0.0) {
                let g = gap(tlo, thi);
                if g <= 0.0 {
                    return None;
                }
                add(area / (4.0 * std::f64::consts::PI) * (1.0 + 1e-5), g);
            }
        }
        let (slope, bend) = (slope * (1.0 + 1e-5), bend * (1.0 + 1e-5));
        if size * size / 8.0 * bend <= BENDS_ENOUGH {
            return Some((slope, bend));
        }
        let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
        let (s, b) = self.boundary.bends((lo + hi) * 0.5, 0.5 * (hi - lo).length() * (1.0 + 1e-12));
        Some((slope.min(s), bend.min(b)))
    }

    /// w_C(p) refined until `goal` is reached (where it can be): for a small cap, with a
    /// threshold to decide, first the sum over the blocks near p with the far ones bounded
    /// ([`SKIP_BLOCK`] each), then the whole sum ([`Cap::sum`]); else
    /// [`WindingTree::certified_at`] on the cap.
    pub fn winding(&self, p: Vec3A, goal: Goal) -> Winding {
        if goal.threshold.is_some()
            && let Some(w) = self.sum_with(p, SKIP_BLOCK)
            && goal.reached(w)
        {
            return w;
        }
        if let Some(w) = self.sum(p)
            && goal.reached(w)
        {
            return w;
        }
        self.tree.certified_at(&self.bvh, p.into(), goal)
    }

    /// w_C(p) as 0 ± A_C / (4π g²), g the distance from p to the cap's box (each cap
    /// triangle's |Ω| ≤ a / g²): decides most points far from the holes in O(1). +∞ inside the
    /// box.
    #[inline]
    pub fn far_bound(&self, p: Vec3A) -> Winding {
        let Some(root) = self.bvh.bvh.nodes.first() else { return Winding { w: 0.0, err: 0.0 } };
        let (lo, hi) = (root.aabb.min, root.aabb.max);
        let g2 = Vec3A::ZERO.max(lo - p).max(p - hi).length_squared() as f64;
        let err = if g2 > 0.0 { self.area / (4.0 * std::f64::consts::PI * g2) * (1.0 + 1e-5) } else { f64::INFINITY };
        Winding { w: 0.0, err }
    }

    /// Whether w_C(p) is certainly within |t| − `margin` of 0: [`Cap::far_bound`] without its
    /// division, and inside the cap's box the sum of each walk's A_i / (4π g_i²), g_i the
    /// distance to that walk's triangles' box (caps of several walks, at most [`MOST_GROUPS`]
    /// with area: holes apart in one mesh leave most of its box far from every one).
    #[inline]
    pub fn far_decides(&self, p: Vec3A, t: f64, margin: f64) -> bool {
        let Some(root) = self.bvh.bvh.nodes.first() else { return t.abs() > margin };
        let (lo, hi) = (root.aabb.min, root.aabb.max);
        let g2 = Vec3A::ZERO.max(lo - p).max(p - hi).length_squared() as f64;
        // |t| − margin > A / (4π g²) · (1 + 1e-5), with room for the product's rounding.
        let room = (t.abs() - margin) * 4.0 * std::f64::consts::PI;
        if room * g2 > self.area * (1.0 + 2e-5) {
            return true;
        }
        // Inside the cap's box: the walks' boxes one by one, each |w| ≤ A_i / (4π g_i²).
        if self.groups.is_empty() || room <= 0.0 {
            return false;
        }
        let mut sum = 0.0;
        for &(lo, hi, area) in &self.groups {
            let g2 = Vec3A::ZERO.max(lo - p).max(p - hi).length_squared() as f64 * (1.0 - 1e-5);
            if g2 <= 0.0 {
                return false;
            }
            sum += area / g2;
        }
        room > sum * (1.0 + 2e-5)
    }

    /// w_C(p) summed over every cap triangle in f32, sixteen lanes at a time, with the bound on
    /// its error (each term's, as [`solid_angle_fast_bounded`] gives it, plus the f32 sums');
    /// `None` for a cap too large to sum whole.
    pub fn sum(&self, p: Vec3A) -> Option<Winding> {
        self.sum_with(p, 0.0)
    }

    /// [`Cap::sum`] with every block whose bound on |w| at `p` is at most `skip` bounded
    /// instead of summed (its bound added to the error).
    fn sum_with(&self, p: Vec3A, skip: f64) -> Option<Winding> {
        let lanes = self.lanes.as_ref()?;
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: AVX-512F was detected.
                return Some(unsafe { sum_avx512(lanes, p, skip) });
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 was detected.
                return Some(unsafe { sum_avx2(lanes, p, skip) });
            }
        }
        Some(sum_lanes(lanes, p, skip))
    }
}

/// A bound on |∇w_C| over the ball of `radius` about `centre` for a cap summed whole, +∞ where the
/// ball reaches a block's box. Per triangle, ∇ of n·y/|y|³ is (n − 3 cos θ ŷ)/|y|³, at most
/// 2/|y|³, so a block of area A at distance g changes w by at most 2 A / (4π g³) per unit.
fn block_slope(lanes: &Lanes, centre: Vec3A, radius: f32) -> f32 {
    let mut s = 0.0f64;
    for ((lo, hi), reach) in lanes.boxes.iter().zip(&lanes.reach) {
        let g = Vec3A::ZERO.max(*lo - centre).max(centre - *hi).length() as f64 * (1.0 - 1e-5) - radius as f64;
        if g <= 0.0 {
            return f32::INFINITY;
        }
        s += 2.0 * reach / (g * g * g);
    }
    (s * (1.0 + 1e-5)) as f32
}

/// [`sum_lanes`] compiled for AVX-512F (sixteen lanes a register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn sum_avx512(lanes: &Lanes, p: Vec3A, skip: f64) -> Winding {
    sum_lanes(lanes, p, skip)
}

/// [`sum_lanes`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn sum_avx2(lanes: &Lanes, p: Vec3A, skip: f64) -> Winding {
    sum_lanes(lanes, p, skip)
}

/// See [`Cap::sum_with`]. The same operations in every lane and no branch within a block, so
/// however it is compiled each term and its bound are [`solid_angle_lane`]'s.
#[inline(always)]
fn sum_lanes(lanes: &Lanes, p: Vec3A, skip: f64) -> Winding {
    let (mut sum, mut err, mut size) = ([0.0f32; WIDTH], [0.0f32; WIDTH], [0.0f32; WIDTH]);
    let (px, py, pz) = (p.x, p.y, p.z);
    let mut bounded = 0.0f64;
    for ((c, (lo, hi)), reach) in lanes.blocks.iter().zip(&lanes.boxes).zip(&lanes.reach) {
        if skip > 0.0 {
            // |Ω| ≤ a / g² per triangle (g ≥ the distance to the block's box); the square's
            // rounding is covered by the margin.
            let g2 = Vec3A::ZERO.max(*lo - p).max(p - *hi).length_squared() as f64 * (1.0 - 1e-5);
            if g2 > 0.0 && *reach <= skip * g2 {
                bounded += reach / g2;
                continue;
            }
        }
        for l in 0..WIDTH {
            let a = [c[0][l] - px, c[1][l] - py, c[2][l] - pz];
            let b = [c[3][l] - px, c[4][l] - py, c[5][l] - pz];
            let cc = [c[6][l] - px, c[7][l] - py, c[8][l] - pz];
            let (v, e) = solid_angle_lane(a, b, cc);
            sum[l] += v;
            err[l] += e;
            size[l] += v.abs();
        }
    }
    let w: f64 = sum.iter().map(|&v| v as f64).sum();
    let terms = lanes.blocks.len() as f32;
    // Each lane's f32 sum of `terms` values rounds by at most terms·ε times their sizes.
    let round: f32 = size.iter().map(|s| s * terms * f32::EPSILON).sum();
    let e: f64 = err.iter().map(|&e| e as f64).sum::<f64>() + round as f64 + bounded;
    Winding { w, err: if e.is_nan() { f64::INFINITY } else { e * (1.0 + 1e-6) } }
}

/// The most vertex pairs [`join_walks`] compares to bridge two walks.
const BRIDGE_PAIRS: usize = 1 << 22;

/// Joins walks whose caps are smaller as one: two loops nearly opposite, like the rims on either
/// side of a gap (a lid in its opening, a patch sewn to another along a seam whose vertices do
/// not match), capped each by itself, are two wide discs of opposite winding, whose w_C cancel
/// almost everywhere but are near ±½ over each disc; bridged at their nearest vertices (the
/// bridge u → v → u cancels, so the boundary is unchanged), the shortest-diagonal ears fill the
/// gap between them instead. A pair is tried when the sum of their vector areas is less than
/// half their sizes' sum and their boxes are within a quarter of the smaller's diagonal, and
/// kept when the ears' area is smaller joined.
fn join_walks(walks: Vec<Vec<u32>>, positions: &[Vec3]) -> Vec<WalkCap> {
    let at = |i: u32| positions[i as usize].as_dvec3();
    // What joining two walks may save: their vector areas' lengths less their sum's, where the
    // boxes are near and the sum is under half the lengths.
    let gain = |a: &WalkCap, b: &WalkCap| {
        let size = (a.hi - a.lo).length().min((b.hi - b.lo).length());
        let apart = (a.lo - b.hi).max(b.lo - a.hi).max_element() > 0.25 * size;
        let (la, lb, sum) = (a.turn.length(), b.turn.length(), (a.turn + b.turn).length());
        (!apart && 2.0 * sum <= la + lb).then_some(la + lb - sum)
    };
    let mut caps: Vec<WalkCap> = walks.into_iter().map(|w| WalkCap::new(w, positions)).collect();
    let n = caps.len();
    // Pairs whose boxes are near, swept along x (a scan's many small holes rarely are).
    let mut by_x: Vec<usize> = (0..n).collect();
    by_x.sort_by(|&a, &b| caps[a].lo.x.total_cmp(&caps[b].lo.x));
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (s, &i) in by_x.iter().enumerate() {
        let reach = caps[i].hi.x + 0.25 * (caps[i].hi - caps[i].lo).length();
        for &j in by_x[s + 1..].iter().take_while(|&&j| caps[j].lo.x <= reach) {
            if let Some(g) = gain(&caps[i], &caps[j]) {
                pairs.push((g, i.min(j), i.max(j)));
            }
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    // The walk each one has been joined into.
    let mut into: Vec<usize> = (0..n).collect();
    let find = |into: &[usize], mut i: usize| {
        while into[i] != i {
            i = into[i];
        }
        i
    };
    for (_, i, j) in pairs {
        let (i, j) = (find(&into, i), find(&into, j));
        if i == j || gain(&caps[i], &caps[j]).is_none() || caps[i].walk.len() * caps[j].walk.len() > BRIDGE_PAIRS {
            continue;
        }
        // Bridged at the nearest pair of vertices, one of each walk.
        let (mut ki, mut kj, mut d) = (0, 0, f64::INFINITY);
        for (a, &u) in caps[i].walk.iter().enumerate() {
            for (b, &v) in caps[j].walk.iter().enumerate() {
                let e = (at(u) - at(v)).length_squared();
                if e < d {
                    (ki, kj, d) = (a, b, e);
                }
            }
        }
        let (wi, wj) = (&caps[i].walk, &caps[j].walk);
        let mut joined: Vec<u32> = wi[..=ki].to_vec();
        joined.extend(wj[kj..].iter().chain(&wj[..=kj]));
        joined.extend(&wi[ki..]);
        let joint = WalkCap::new(joined, positions);
        if joint.area < caps[i].area + caps[j].area {
            caps[i] = joint;
            caps[j].walk.clear();
            into[j] = i;
        }
    }
    caps.retain(|c| !c.walk.is_empty());
    caps
}

/// A closed walk of the boundary and its ear-clipped cap.
struct WalkCap {
    walk: Vec<u32>,
    /// The walk's vector area (½ Σ of its edges' cross products about its first vertex).
    turn: glam::DVec3,
    /// The box of its vertices.
    lo: Vec3,
    hi: Vec3,
    /// The cap's triangles ([`ear_cap`]) and their unsigned area.
    triangles: Vec<[u32; 3]>,
    area: f64,
}

impl WalkCap {
    fn new(walk: Vec<u32>, positions: &[Vec3]) -> WalkCap {
        let at = |i: u32| positions[i as usize].as_dvec3();
        let o = at(walk[0]);
        let m = walk.len();
        let turn = (1..m).map(|k| (at(walk[k]) - o).cross(at(walk[(k + 1) % m]) - o)).sum::<glam::DVec3>() * 0.5;
        let (lo, hi) =
            walk.iter().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), &i| {
                (lo.min(positions[i as usize]), hi.max(positions[i as usize]))
            });
        let mut triangles = Vec::new();
        ear_cap(&walk, positions, &mut triangles);
        let area = triangles.iter().map(|t| triangle_area(t.map(|i| positions[i as usize]))).sum();
        WalkCap { walk, turn, lo, hi, triangles, area }
    }
}

/// Caps the closed walk `walk` (vertex ids into `positions`, edges walk[i] → walk[i + 1]) by
/// clipping ears, shortest diagonal first, into triangles whose boundary is the walk reversed.
fn ear_cap(walk: &[u32], positions: &[Vec3], out: &mut Vec<[u32; 3]>) {
    let m = walk.len();
    if m < 3 {
        // Two vertices: u → v → u cancels itself; one: nothing.
        return;
    }
    let (mut prev, mut next): (Vec<usize>, Vec<usize>) =
        ((0..m).map(|i| (i + m - 1) % m).collect(), (0..m).map(|i| (i + 1) % m).collect());
    let pos = |i: usize| positions[walk[i] as usize];
    let diagonal = |prev: &[usize], next: &[usize], i: usize| (pos(next[i]) - pos(prev[i])).length_squared();
    // Min-heap of (diagonal², vertex, version); a vertex's version changes when a neighbour goes.
    let mut version = vec![0u32; m];
    let mut heap: std::collections::BinaryHeap<std::cmp::Reverse<(u32, usize, u32)>> =
        (0..m).map(|i| std::cmp::Reverse((diagonal(&prev, &next, i).to_bits(), i, 0))).collect();
    let mut left = m;
    while left > 3 {
        let Some(std::cmp::Reverse((_, i, v))) = heap.pop() else { break };
        if v != version[i] {
            continue;
        }
        let (a, c) = (prev[i], next[i]);
        if walk[a] != walk[c] {
            out.push([walk[c], walk[i], walk[a]]);
        }
        // Clip i: a and c become neighbours (when a and c are one vertex, the walk goes there and
        // back, which cancels, and the triangle is left out).
        next[a] = c;
        prev[c] = a;
        version[i] = u32::MAX;
        left -= 1;
        for j in [a, c] {
            version[j] += 1;
            heap.push(std::cmp::Reverse((diagonal(&prev, &next, j).to_bits(), j, version[j])));
        }
    }
    if left == 3 {
        let i = (0..m).find(|&i| version[i] != u32::MAX).expect("three vertices are left");
        let (a, c) = (prev[i], next[i]);
        out.push([walk[c], walk[i], walk[a]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_closes_the_mesh() {
        // A hemisphere-like open bowl: a grid patch bent up, with its rim as boundary; S + C
        // must have no boundary edge left, and w_S + w_C must be an integer off both.
        let n = 24;
        let mut positions = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let (x, y) = (i as f32 / n as f32 * 2.0 - 1.0, j as f32 / n as f32 * 2.0 - 1.0);
                positions.push(Vec3::new(x, y, 0.5 * (x * x + y * y) + 0.1 * (3.0 * x).sin()));
            }
        }
        let mut triangles = Vec::new();
        let v = |i: usize, j: usize| (i * (n + 1) + j) as u32;
        for i in 0..n {
            for j in 0..n {
                triangles.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                triangles.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        let mesh = Mesh::new(positions, triangles).unwrap();
        let bvh = MeshBvh::new(&mesh);
        let cap = Cap::new(&mesh).unwrap();
        let mut positions = mesh.positions.clone();
        let mut triangles = mesh.triangles.clone();
        for t in &cap.bvh.triangles {
            let base = positions.len() as u32;
            positions.extend([t.a, t.b, t.c].map(Vec3::from));
            triangles.push([base, base + 1, base + 2]);
        }
        let union = Mesh::new(positions, triangles).unwrap();
        assert!(boundary_edges(&union).is_empty(), "S + C has no boundary");
        let mut rng = crate::mesh::sample::SplitMix64(9);
        let mut r = || rng.next_f64() as f32 * 3.0 - 1.5;
        let ws = WindingTree::new(&bvh, DEFAULT_BETA);
        for _ in 0..300 {
            let p = Vec3::new(r(), r(), r());
            let total = ws.certified_at(&bvh, p, Goal::within(1e-3)).w + cap.winding(p.into(), Goal::within(1e-3)).w;
            assert!((total - total.round()).abs() < 1e-2, "{p}: w_S + w_C = {total}");
        }
        assert_eq!(cap.triangle_count(), 4 * n - 2, "a simple loop of 4n edges: 4n - 2 ears");
        // The sum with far blocks bounded holds the exact (f64) sum within its bound, near the
        // cap and far from it, and the threshold goal takes it where it decides.
        let mut far_used = 0;
        for k in 0..600 {
            let scale = [1.0, 4.0, 20.0][k % 3];
            let p = Vec3A::new(r(), r(), r()) * scale;
            let exact: f64 = cap
                .bvh
                .triangles
                .iter()
                .map(|t| {
                    let d = |v: Vec3A| glam::DVec3::new(v.x as f64, v.y as f64, v.z as f64);
                    crate::sign::winding::solid_angle(d(p), d(t.a), d(t.b), d(t.c))
                })
                .sum();
            for skip in [0.0, SKIP_BLOCK, 0.1] {
                let w = cap.sum_with(p, skip).unwrap();
                assert!((w.w - exact).abs() <= w.err, "{p} skip {skip}: {} ± {} against {exact}", w.w, w.err);
            }
            let whole = cap.sum(p).unwrap();
            far_used += usize::from(cap.sum_with(p, SKIP_BLOCK).unwrap().err > whole.err);
        }
        assert!(far_used > 100, "far blocks were bounded at {far_used} of 600 points");
        // The blocks' slope bound holds between points of a ball clear of the cap.
        let exact_at = |p: Vec3A| -> f64 {
            let d = |v: Vec3A| glam::DVec3::new(v.x as f64, v.y as f64, v.z as f64);
            cap.bvh.triangles.iter().map(|t| crate::sign::winding::solid_angle(d(p), d(t.a), d(t.b), d(t.c))).sum()
        };
        let mut bounded = 0;
        for k in 0..300 {
            let c = Vec3A::new(r(), r(), r()) * [1.0, 3.0][k % 2];
            let radius = 0.05 + 0.1 * (k % 5) as f32;
            let s = cap.slope(c, radius, f32::INFINITY);
            if !s.is_finite() {
                continue;
            }
            bounded += 1;
            let u = Vec3A::new(r(), r(), r()).normalize_or_zero() * radius * 0.99;
            let (p, q) = (c + u, c - u);
            let change = (exact_at(p) - exact_at(q)).abs();
            assert!(change <= s as f64 * (p - q).length() as f64 + 1e-9, "{c} r {radius}: {change} > {s}·|p − q|");
        }
        assert!(bounded > 50, "{bounded} balls clear of the cap");
        // Walks of every length close too.
        for m in 3..40 {
            let ring: Vec<u32> = (0..m).collect();
            let positions: Vec<Vec3> = (0..m)
                .map(|i| {
                    let a = i as f32 / m as f32 * std::f32::consts::TAU;
                    Vec3::new(a.cos(), a.sin(), 0.3 * (2.0 * a).sin())
                })
                .collect();
            let mut tris = Vec::new();
            ear_cap(&ring, &positions, &mut tris);
            let mut net: HashMap<(u32, u32), i32> = HashMap::new();
            for t in &tris {
                for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    *net.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
                }
            }
            for i in 0..m {
                let (a, b) = (i, (i + 1) % m);
                // The walk's edge a → b must be left once, reversed.
                let want = if a < b { -1 } else { 1 };
                assert_eq!(net.remove(&(a.min(b), a.max(b))), Some(want), "m = {m}, edge {a} -> {b}");
            }
            assert!(net.values().all(|&v| v == 0), "m = {m}: the cap's own edges cancel");
        }
    }

    /// The boundary edges (from, to, weight 1) of closed loops of points.
    fn loops(rings: &[Vec<Vec3A>]) -> Vec<(Vec3A, Vec3A, f32)> {
        rings.iter().flat_map(|r| (0..r.len()).map(move |i| (r[i], r[(i + 1) % r.len()], 1.0))).collect()
    }

    /// A circle of `n` points of radius `r` at height `z`, counter-clockwise seen from +z (or
    /// clockwise).
    fn circle(n: usize, r: f32, z: f32, ccw: bool) -> Vec<Vec3A> {
        (0..n)
            .map(|i| {
                let a = i as f32 / n as f32 * std::f32::consts::TAU * if ccw { 1.0 } else { -1.0 };
                Vec3A::new(r * a.cos(), r * a.sin(), z)
            })
            .collect()
    }

    /// Whether the cap's edges cancel `edges` exactly: every directed edge of the boundary is
    /// left by the cap once reversed, and the cap's own edges cancel one another.
    fn closes(cap: &Cap, edges: &[(Vec3A, Vec3A, f32)]) -> bool {
        let key = |p: Vec3A| p.to_array().map(f32::to_bits);
        let mut net: HashMap<([u32; 3], [u32; 3]), i32> = HashMap::new();
        let mut add = |a: Vec3A, b: Vec3A| {
            let (ka, kb) = (key(a), key(b));
            *net.entry((ka.min(kb), ka.max(kb))).or_default() += if ka < kb { 1 } else { -1 };
        };
        for &(a, b, _) in edges {
            add(a, b);
        }
        for t in &cap.bvh.triangles {
            for (a, b) in [(t.a, t.b), (t.b, t.c), (t.c, t.a)] {
                add(a, b);
            }
        }
        net.values().all(|&v| v == 0)
    }

    #[test]
    fn rims_on_either_side_of_a_gap_are_capped_across_the_gap() {
        // A lid of radius 1 in an opening of radius 1.2 (the two rims run opposite ways, with
        // different vertex counts): the cap fills the annulus between them, not two discs.
        let (lid, rim) = (circle(24, 1.0, 0.0, true), circle(31, 1.2, 0.0, false));
        let edges = loops(&[lid, rim]);
        let cap = Cap::from_edges(edges.clone()).unwrap();
        assert!(closes(&cap, &edges), "the joined walk's cap still closes the boundary");
        let annulus = std::f64::consts::PI * (1.44 - 1.0);
        assert!(cap.area() < 1.1 * annulus, "area {} against the annulus' {annulus}", cap.area());
        // Set back from the opening (an eye in its socket), the boxes do not meet: still joined.
        let (lid, rim) = (circle(24, 1.0, -0.1, true), circle(31, 1.2, 0.0, false));
        let edges = loops(&[lid, rim]);
        let cap = Cap::from_edges(edges.clone()).unwrap();
        assert!(closes(&cap, &edges));
        assert!(cap.area() < 1.2 * annulus, "area {} against the annulus' {annulus}", cap.area());
        // A seam whose two sides were sampled differently zips shut with slivers.
        let (a, b) = (circle(40, 1.0, 0.5, true), circle(37, 1.0, 0.5, false));
        let edges = loops(&[a, b]);
        let cap = Cap::from_edges(edges.clone()).unwrap();
        assert!(closes(&cap, &edges));
        assert!(cap.area() < 0.05, "a seam's cap has area {}", cap.area());
        // Opposite rims far apart (the two ends of a long tube) stay two discs: a cap joining
        // them would be the tube's length around.
        let (a, b) = (circle(20, 1.0, 0.0, true), circle(20, 1.0, 10.0, false));
        let edges = loops(&[a, b]);
        let cap = Cap::from_edges(edges.clone()).unwrap();
        assert!(closes(&cap, &edges));
        assert!(cap.area() < 2.0 * std::f64::consts::PI, "two discs: area {}", cap.area());
    }

    #[test]
    fn the_far_bound_by_walks_holds_and_decides_inside_the_caps_box() {
        // Three holes apart in one box: a point between them is inside the cap's box, where
        // only the walks' own boxes bound w_C. The bound must hold: it never decides a
        // threshold at |w_C| itself (exact, in f64), and it decides most points between.
        let rings = [
            circle(16, 0.3, 0.0, true),
            circle(12, 0.2, 3.0, false).into_iter().map(|p| p + Vec3A::new(2.0, 0.0, 0.0)).collect(),
            circle(20, 0.25, 1.5, true).into_iter().map(|p| p + Vec3A::new(-1.0, 2.0, 0.0)).collect(),
        ];
        let cap = Cap::from_edges(loops(&rings)).unwrap();
        assert_eq!(cap.groups.len(), 3, "a group a walk");
        let exact = |p: Vec3A| -> f64 {
            let d = |v: Vec3A| glam::DVec3::new(v.x as f64, v.y as f64, v.z as f64);
            cap.bvh.triangles.iter().map(|t| crate::sign::winding::solid_angle(d(p), d(t.a), d(t.b), d(t.c))).sum()
        };
        let root = cap.bvh.bvh.nodes[0].aabb;
        let mut rng = crate::mesh::sample::SplitMix64(4);
        let (mut inside_box, mut decided) = (0, 0);
        for _ in 0..2000 {
            let u = Vec3A::new(rng.next_f64() as f32, rng.next_f64() as f32, rng.next_f64() as f32);
            let p = root.min - 0.5 + u * (root.max - root.min + 1.0);
            let w = exact(p);
            assert!(!cap.far_decides(p, w.abs(), 0.0), "{p}: the bound is below |w_C| = {w}");
            assert!(!cap.far_decides(p, 0.6, 0.6 - w.abs()), "{p}: with the margin taking the room");
            let within = (p.cmpge(root.min) & p.cmple(root.max)).all();
            if within {
                inside_box += 1;
                decided += usize::from(cap.far_decides(p, 0.5, 0.0));
            }
        }
        assert!(inside_box > 200 && decided * 2 > inside_box, "{decided} of {inside_box} in the box decided");
    }

    #[test]
    fn triangles_of_no_area_are_left_out_of_the_sums() {
        // A T-junction on a seam (u → m → v one side, v → u the other, m exactly on uv) caps
        // to a triangle of no area; with a real hole beside it, the sums hold only the hole's
        // triangles and stay within their bound of the exact w_C over every cap triangle.
        let (u, m, v) = (Vec3A::new(0.0, 0.0, 0.0), Vec3A::new(2.0, 0.0, 0.0), Vec3A::new(4.0, 0.0, 0.0));
        let hole: Vec<Vec3A> = circle(12, 0.3, 0.2, true).into_iter().map(|p| p + Vec3A::new(0.5, 0.5, 0.0)).collect();
        let mut edges = vec![(u, m, 1.0), (m, v, 1.0), (v, u, 1.0)];
        edges.extend(loops(&[hole]));
        let cap = Cap::from_edges(edges.clone()).unwrap();
        assert!(closes(&cap, &edges));
        let lanes = cap.lanes.as_ref().unwrap();
        assert_eq!(cap.triangle_count(), 11, "the T-junction's triangle and the hole's ten");
        assert_eq!(lanes.triangles.len(), 10, "summed: the hole's ten");
        // The hole's own box bounds w_C beside it, inside the cap's box (which the seam widens).
        assert_eq!(cap.groups.len(), 1, "one walk with area");
        let p = Vec3A::new(3.8, 0.05, 0.1);
        let root = cap.bvh.bvh.nodes[0].aabb;
        assert!((p.cmpge(root.min) & p.cmple(root.max)).all(), "in the cap's box");
        assert!(cap.far_decides(p, 0.5, 0.0), "decided by the hole's box");
        let d = |v: Vec3A| glam::DVec3::new(v.x as f64, v.y as f64, v.z as f64);
        let mut rng = crate::mesh::sample::SplitMix64(21);
        for _ in 0..500 {
            let p = Vec3A::new(rng.next_f64() as f32, rng.next_f64() as f32, rng.next_f64() as f32) * 1.4 - 0.2;
            let exact: f64 =
                cap.bvh.triangles.iter().map(|t| crate::sign::winding::solid_angle(d(p), d(t.a), d(t.b), d(t.c))).sum();
            let w = cap.sum(p).unwrap();
            assert!((w.w - exact).abs() <= w.err, "{p}: {} ± {} against {exact}", w.w, w.err);
        }
    }
}
