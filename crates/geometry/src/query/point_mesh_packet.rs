//! Closest points for a packet of points at once: one walk of the four-wide tree serves sixteen
//! points with AVX-512F (the grid bake's 2×2×4 blocks of samples) or eight with AVX2 (2×2×2),
//! each point in its own SIMD lane with its own best distance so far. A subtree is opened when it
//! may improve any lane and a leaf's triangle is tested against every point in one go.
//!
//! Subtrees are pruned with the single search's rounding slack, so both find the exact minimum
//! of the computed distances.
//!
//! Neighbouring samples open nearly the same subtrees, so the packet makes a fraction of the
//! node visits that single searches make, and its triangle test has no branches to mispredict.
//! The point–triangle test is Ericson's (as [`closest_on_triangle`]) with every region computed
//! in lanes and the first region that holds selected, the same operations in the same order, so
//! each lane's squared distance is the same bits as the scalar test's; the answer, the smallest of
//! them over the mesh, is therefore the single search's bit for bit (only the triangle and point
//! of an exact tie may differ, and a zero coordinate of the point its sign).

#[cfg(target_arch = "x86_64")]
use super::point_box::{aabb_distance_squared, obb_distance_squared};
#[cfg(target_arch = "x86_64")]
use super::point_triangle::closest_on_triangle;
#[cfg(target_arch = "x86_64")]
use super::slack::Slack;
use crate::bvh::MeshBvh;
#[cfg(target_arch = "x86_64")]
use crate::bvh::wide4::{LEAF_BIT, Node4};
#[cfg(target_arch = "x86_64")]
use crate::bvh::{LeafTriangle, Stack};
use crate::simd::lanes::Lanes16;
#[cfg(target_arch = "x86_64")]
use crate::simd::lanes::{Arith, Avx2, Avx512, Simd};
use glam::Vec3A;

/// The most points in a packet.
pub const LANES: usize = 16;

/// Up to sixteen queries and their answers, a lane each.
#[derive(Debug, Clone, Copy)]
pub struct Packet {
    /// The query points' x, y and z.
    pub p: [Lanes16; 3],
    /// Squared distance to the nearest surface point (+∞ for an empty mesh). Set before the
    /// search, it bounds it: only triangles no farther than that are looked for, and a lane with
    /// none keeps its bound (with `q` its own point and `tri` 0).
    pub d2: Lanes16,
    /// The nearest surface point's x, y and z.
    pub q: [Lanes16; 3],
    /// Its triangle in the BVH's leaf order.
    pub tri: [u32; LANES],
}

impl Packet {
    /// A packet of `points` (lane l is `points[l]`; at most [`LANES`]), not yet answered.
    pub fn new(points: &[Vec3A]) -> Packet {
        let mut p = [Lanes16([0.0; LANES]); 3];
        for (l, v) in points.iter().take(LANES).enumerate() {
            for a in 0..3 {
                p[a].0[l] = v[a];
            }
        }
        Packet { p, d2: Lanes16([f32::INFINITY; LANES]), q: p, tri: [0; LANES] }
    }
}

/// Which packet width this CPU runs: 16 (AVX-512F), 8 (AVX2) or `None`.
pub fn width() -> Option<usize> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Some(16);
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return Some(8);
        }
    }
    None
}

/// Answers the first `lanes` points of `pk` exactly (16 or 8, as [`width`] allows): each gets
/// its nearest surface point. The search starts from the leaf-order triangles `seeds` (a
/// neighbouring packet's answers; any will do, they only bound the search sooner). Returns
/// false, answering nothing, when this CPU cannot run that width.
pub fn closest(bvh: &MeshBvh, pk: &mut Packet, lanes: usize, seeds: &[u32]) -> bool {
    #[cfg(target_arch = "x86_64")]
    match lanes {
        16 if std::arch::is_x86_feature_detected!("avx512f") => {
            // SAFETY: AVX-512F was detected.
            unsafe { closest16(bvh, pk, seeds) };
            return true;
        }
        8 if std::arch::is_x86_feature_detected!("avx2") => {
            // SAFETY: AVX2 was detected.
            unsafe { closest8(bvh, pk, seeds) };
            return true;
        }
        _ => {}
    }
    let _ = (bvh, pk, lanes, seeds);
    false
}

/// As [`closest`] for the first eight points with AVX2, looking only at the leaf-order
/// triangles `first` and then `tris` (the grid bake's candidate lists, which hold every triangle
/// that can be nearest to them): each lane gets the least of their computed squared distances,
/// the same bits as [`closest`] whenever they hold its answer. `balls[k]` is a ball (centre,
/// radius) holding leaf-order triangle k with room for rounding ([`Balls`]): a triangle whose
/// ball is farther from every lane than its best so far is skipped. Returns false, answering
/// nothing, without AVX2.
pub fn closest8_among(bvh: &MeshBvh, pk: &mut Packet, first: u32, tris: &[u32], balls: &Balls) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected.
        unsafe { among8(bvh, pk, first, tris, balls) };
        return true;
    }
    let _ = (bvh, pk, first, tris, balls);
    false
}

/// A ball around each leaf-order triangle of a tree: its centroid and the largest distance to a
/// corner, that radius grown by the rounding of the distances the searches compute (see
/// [`Slack`]), so that a triangle is at least the distance to its ball's centre less the radius
/// from any point, as the searches compute it, wherever the queries lie within `reach` of the
/// origin (in their largest coordinate).
pub struct Balls(pub Vec<glam::Vec4>);

impl Balls {
    /// The balls of `bvh`'s triangles, for queries whose coordinates are at most `reach` in size.
    pub fn new(bvh: &MeshBvh, reach: f32) -> Balls {
        let round = Slack::REL * (reach + bvh.extent);
        Balls(
            bvh.triangles
                .iter()
                .map(|t| {
                    let c = (t.a + t.b + t.c) / 3.0;
                    let r = (t.a - c).length().max((t.b - c).length()).max((t.c - c).length());
                    c.extend(r * (1.0 + 4.0 * Slack::REL) + 8.0 * round)
                })
                .collect(),
        )
    }
}

/// The squared distance from each of the first eight points of `pk` to each leaf-order
/// triangle of `tris` (the same bits as [`closest`] computes), in `out` (cleared first) in
/// `tris`' order, with AVX2. Returns false, computing nothing, without it.
pub fn distances8(bvh: &MeshBvh, pk: &Packet, tris: &[u32], out: &mut Vec<[f32; 8]>) -> bool {
    out.clear();
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected.
        unsafe { distances_avx2(bvh, pk, tris, out) };
        return true;
    }
    let _ = (bvh, pk, tris);
    false
}

/// [`closest8_among`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn among8(bvh: &MeshBvh, pk: &mut Packet, first: u32, tris: &[u32], balls: &Balls) {
    // SAFETY: this function is compiled for AVX2 and runs only where the CPU has it.
    let mut s = unsafe { start::<Avx2>(bvh, pk) };
    if let Some(t) = bvh.triangles.get(first as usize) {
        test_triangle(&mut s, t, first);
    }
    let proof = s.p[0];
    let b = |x: f32| proof.splat_like(x);
    // √best, grown past its rounding.
    let grown = |best: Avx2| Avx2::mul(Avx2::sqrt(best), b(1.0 + 2.0 * Slack::REL));
    let mut reach = grown(s.best);
    for &k in tris {
        let ball = balls.0[k as usize];
        let d = [Avx2::sub(s.p[0], b(ball.x)), Avx2::sub(s.p[1], b(ball.y)), Avx2::sub(s.p[2], b(ball.z))];
        let d2 = Avx2::add(Avx2::add(Avx2::mul(d[0], d[0]), Avx2::mul(d[1], d[1])), Avx2::mul(d[2], d[2]));
        let lim = Avx2::add(reach, b(ball.w));
        // No lane's best can improve: its distance to the ball's centre exceeds best + radius.
        if Avx2::bits(Avx2::le(d2, Avx2::mul(lim, lim))) == 0 {
            continue;
        }
        test_triangle(&mut s, &bvh.triangles[k as usize], k);
        reach = grown(s.best);
    }
    finish(s, pk);
}

/// [`distances8`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn distances_avx2(bvh: &MeshBvh, pk: &Packet, tris: &[u32], out: &mut Vec<[f32; 8]>) {
    // SAFETY: this function is compiled for AVX2 and runs only where the CPU has it.
    let px = unsafe { Avx2::load(&pk.p[0]) };
    let p = [px, px.load_like(&pk.p[1]), px.load_like(&pk.p[2])];
    let mut l = Lanes16([0.0; LANES]);
    out.extend(tris.iter().map(|&k| {
        lane_closest(&p, &bvh.triangles[k as usize]).0.store(&mut l);
        std::array::from_fn(|i| l.0[i])
    }));
}

/// [`answer`] compiled for AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn closest16(bvh: &MeshBvh, pk: &mut Packet, seeds: &[u32]) {
    // SAFETY: this function is compiled for AVX-512F and runs only where the CPU has it.
    unsafe { answer::<Avx512>(bvh, pk, seeds) }
}

/// [`answer`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn closest8(bvh: &MeshBvh, pk: &mut Packet, seeds: &[u32]) {
    // SAFETY: this function is compiled for AVX2 and runs only where the CPU has it.
    unsafe { answer::<Avx2>(bvh, pk, seeds) }
}

/// A pending subtree: its lanes' squared distances when it was pushed, its reference and count.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Entry<S> {
    d: S,
    e: u32,
    count: u32,
}

/// The lanes as the walk keeps them, in registers; `tri` holds triangle indices as float bits
/// (only ever blended, never computed with).
#[cfg(target_arch = "x86_64")]
struct State<S> {
    p: [S; 3],
    best: S,
    /// Subtrees within this stay open: the best plus the rounding slack (see [`Slack`]).
    open: S,
    /// The slack's term independent of the distance.
    floor: S,
    q: [S; 3],
    tri: S,
}

/// The packet search with lanes `S`, inlined into a function compiled for its feature.
///
/// # Safety
/// The CPU must have `S`'s target feature.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn answer<S: Simd>(bvh: &MeshBvh, pk: &mut Packet, seeds: &[u32]) {
    // SAFETY: the caller guarantees `S`'s feature.
    let mut s = unsafe { start::<S>(bvh, pk) };
    if !bvh.triangles.is_empty() && bvh.wide.root != u32::MAX {
        // A handful of distinct seeds (neighbours mostly share theirs).
        let mut tried = [u32::MAX; 4];
        for &k in seeds {
            if (k as usize) < bvh.triangles.len()
                && !tried.contains(&k)
                && let Some(slot) = tried.iter_mut().find(|t| **t == u32::MAX)
            {
                *slot = k;
                test_triangle(&mut s, &bvh.triangles[k as usize], k);
            }
        }
        walk(bvh, &mut s);
    }
    finish(s, pk);
}

/// The lanes of `pk` loaded, with its bounds as the best so far.
///
/// # Safety
/// The CPU must have `S`'s target feature.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn start<S: Simd>(bvh: &MeshBvh, pk: &Packet) -> State<S> {
    // SAFETY: the caller guarantees `S`'s feature; from here on the lane values prove it.
    let px = unsafe { S::load(&pk.p[0]) };
    let p = [px, px.load_like(&pk.p[1]), px.load_like(&pk.p[2])];
    let mut floor = Lanes16([0.0; LANES]);
    for (l, f) in floor.0.iter_mut().enumerate().take(S::N) {
        let m = pk.p[0].0[l].abs().max(pk.p[1].0[l].abs()).max(pk.p[2].0[l].abs());
        *f = Slack::floor(bvh, m);
    }
    let best = px.load_like(&pk.d2);
    let floor = px.load_like(&floor);
    let open = S::add(S::mul(best, px.splat_like(Slack::GROW)), floor);
    State { p, best, open, floor, q: p, tri: px.splat_like(f32::from_bits(0)) }
}

/// The answers written back to `pk`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn finish<S: Simd>(s: State<S>, pk: &mut Packet) {
    s.best.store(&mut pk.d2);
    for a in 0..3 {
        s.q[a].store(&mut pk.q[a]);
    }
    let mut t = Lanes16([0.0; LANES]);
    s.tri.store(&mut t);
    for (o, v) in pk.tri.iter_mut().zip(t.0).take(S::N) {
        *o = v.to_bits();
    }
}

/// The walk: nearer subtrees first (by their nearest lane), a subtree skipped once no lane can
/// improve inside it.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn walk<S: Simd>(bvh: &MeshBvh, s: &mut State<S>) {
    let wide = &bvh.wide;
    let zero = s.best.splat_like(0.0);
    let mut stack: Stack<Entry<S>> = Stack::new();
    stack.push(Entry { d: zero, e: wide.root, count: wide.root_count });
    while let Some(en) = stack.pop() {
        if S::bits(S::le(en.d, s.open)) == 0 {
            continue;
        }
        if en.e & LEAF_BIT != 0 {
            let start = en.e & !LEAF_BIT;
            for k in start..start + en.count {
                test_triangle(s, &bvh.triangles[k as usize], k);
            }
            continue;
        }
        let node = &wide.nodes[en.e as usize];
        // The open children's distances and nearest lanes; then their indices by decreasing
        // key, so the nearest is pushed last and popped first.
        let mut ds = [zero; 4];
        let mut keys = [0.0f32; 4];
        let mut order = [0usize; 4];
        let mut n = 0;
        for c in 0..4 {
            if node.child[c] == u32::MAX {
                continue;
            }
            let dc = child_distances(node, c, &s.p, s.open);
            let m = S::le(dc, s.open);
            if S::bits(m) == 0 {
                continue;
            }
            ds[c] = dc;
            keys[c] = S::min_where(m, dc);
            let mut at = n;
            while at > 0 && keys[order[at - 1]] < keys[c] {
                order[at] = order[at - 1];
                at -= 1;
            }
            order[at] = c;
            n += 1;
        }
        for &c in &order[..n] {
            stack.push(Entry { d: ds[c], e: node.child[c], count: node.count[c] });
        }
    }
}

/// Squared distance from every lane's point to child `c`'s boxes ([`super::point_box::box_distance_squared`],
/// lanes being points here), or its axis-aligned box's alone where that puts every lane
/// beyond `open` (the oriented box would only put them farther).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn child_distances<S: Simd>(n: &Node4, c: usize, p: &[S; 3], open: S) -> S {
    let b = |x: f32| p[0].splat_like(x);
    // Through the arrays: `Vec4`'s own index by a runtime lane is a match.
    let lanes = |v: &[glam::Vec4; 3]| [b(v[0].as_ref()[c]), b(v[1].as_ref()[c]), b(v[2].as_ref()[c])];
    let aabb = aabb_distance_squared(p, &lanes(&n.min), &lanes(&n.max));
    if S::bits(S::le(aabb, open)) == 0 {
        return aabb;
    }
    let axes = [lanes(&n.axes[0]), lanes(&n.axes[1]), lanes(&n.axes[2])];
    S::max(aabb, obb_distance_squared(p, &lanes(&n.centre), &axes, &lanes(&n.half)))
}

/// Ericson's closest point on triangle `t` (leaf-order index `k`) for every lane, keeping it
/// where it is no farther than the lane's best.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn test_triangle<S: Simd>(s: &mut State<S>, t: &LeafTriangle, k: u32) {
    let (d2, q) = lane_closest(&s.p, t);
    let upd = S::le(d2, s.best);
    if S::bits(upd) == 0 {
        return;
    }
    let b = |x: f32| d2.splat_like(x);
    s.best = S::blend(upd, s.best, d2);
    s.open = S::add(S::mul(s.best, b(Slack::GROW)), s.floor);
    for (sa, qa) in s.q.iter_mut().zip(q) {
        *sa = S::blend(upd, *sa, qa);
    }
    s.tri = S::blend(upd, s.tri, b(f32::from_bits(k)));
}

/// Ericson's closest point on triangle `t` to every lane's point `p`, and its squared distance.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn lane_closest<S: Simd>(p: &[S; 3], t: &LeafTriangle) -> (S, [S; 3]) {
    {
        let proof = p[0];
        let b = |x: f32| proof.splat_like(x);
        let (mul, add, sub) = (S::mul, S::add, S::sub);
        let zero = b(0.0);
        let (ab, ac, cb) = (t.b - t.a, t.c - t.a, t.c - t.b);
        let p = *p;
        // u · (p − o) as the scalar `Vec3A::dot` sums it: (x + y) + z.
        let rel = |o: Vec3A| [sub(p[0], b(o.x)), sub(p[1], b(o.y)), sub(p[2], b(o.z))];
        let dot = |u: Vec3A, v: &[S; 3]| add(add(mul(b(u.x), v[0]), mul(b(u.y), v[1])), mul(b(u.z), v[2]));
        let (ap, bp, cp) = (rel(t.a), rel(t.b), rel(t.c));
        let (d1, d2) = (dot(ab, &ap), dot(ac, &ap));
        let (d3, d4) = (dot(ab, &bp), dot(ac, &bp));
        let (d5, d6) = (dot(ab, &cp), dot(ac, &cp));
        let vc = sub(mul(d1, d4), mul(d3, d2));
        let vb = sub(mul(d5, d2), mul(d1, d6));
        let va = sub(mul(d3, d6), mul(d5, d4));
        let (e1n, e1m) = (sub(d4, d3), sub(d5, d6));
        let (le, ge, and) = (S::le, S::ge, S::and);
        // The regions in the scalar test's order; the first that holds is taken.
        let conds = [
            and(le(d1, zero), le(d2, zero)),
            and(ge(d3, zero), le(d4, d3)),
            and(and(le(vc, zero), ge(d1, zero)), le(d3, zero)),
            and(ge(d6, zero), le(d5, d6)),
            and(and(le(vb, zero), ge(d2, zero)), le(d6, zero)),
            and(and(le(va, zero), ge(e1n, zero)), ge(e1m, zero)),
        ];
        let mut taken = conds[0];
        let mut r = [conds[0]; 6];
        for i in 1..6 {
            r[i] = S::and_not(taken, conds[i]);
            taken = S::or(taken, conds[i]);
        }
        let [_, v1, e0, v2, e2, e1] = r;
        let denom = add(add(va, vb), vc);
        // One division serves every lane: the edge parameter, or the face's 1 / denom.
        let mut num = b(1.0);
        let mut den = denom;
        num = S::blend(e0, num, d1);
        den = S::blend(e0, den, sub(d1, d3));
        num = S::blend(e2, num, d2);
        den = S::blend(e2, den, sub(d2, d6));
        num = S::blend(e1, num, e1n);
        den = S::blend(e1, den, add(e1n, e1m));
        let tt = S::div(num, den);
        let (v, w) = (mul(vb, tt), mul(vc, tt));
        // Every region as (base + u·su) + ac·sw: the face (a, ab, v, w), edge ab (a, ab, tt, 0),
        // edge ac (a, ab, 0, tt), edge bc (b, cb, tt, 0) and the corners (su = sw = 0), the
        // scalar test's own products and sums in its order; a zero term added can only turn
        // a coordinate's −0 into +0, so the squared distance is the same bits.
        let su = S::blend(S::or(e0, e1), S::blend(taken, v, zero), tt);
        let sw = S::blend(e2, S::blend(taken, w, zero), tt);
        let at_b = S::or(v1, e1);
        let mut q = [zero; 3];
        for (a, qa) in q.iter_mut().enumerate() {
            let base = S::blend(v2, S::blend(at_b, b(t.a[a]), b(t.b[a])), b(t.c[a]));
            let u = S::blend(e1, b(ab[a]), b(cb[a]));
            *qa = add(add(base, mul(u, su)), mul(b(ac[a]), sw));
        }
        let dd = [sub(q[0], p[0]), sub(q[1], p[1]), sub(q[2], p[2])];
        let mut d2 = add(add(mul(dd[0], dd[0]), mul(dd[1], dd[1])), mul(dd[2], dd[2]));
        // Collinear corners that reached the face formula: the scalar test's fallback, by lane.
        let ad = S::abs(denom);
        let bad = S::and_not(taken, S::or(le(ad, b(f32::MIN_POSITIVE)), S::not_lt(ad, b(f32::INFINITY))));
        let bad = S::bits(bad);
        if bad != 0 {
            let mut lanes = [Lanes16([0.0; LANES]); 7];
            for a in 0..3 {
                q[a].store(&mut lanes[a]);
                p[a].store(&mut lanes[4 + a]);
            }
            d2.store(&mut lanes[3]);
            for l in (0..S::N).filter(|l| bad & (1 << l) != 0) {
                let pp = Vec3A::new(lanes[4].0[l], lanes[5].0[l], lanes[6].0[l]);
                let (qq, _) = closest_on_triangle(pp, t.a, t.b, t.c);
                for a in 0..3 {
                    lanes[a].0[l] = qq[a];
                }
                lanes[3].0[l] = (qq - pp).length_squared();
            }
            for a in 0..3 {
                q[a] = d2.load_like(&lanes[a]);
            }
            d2 = d2.load_like(&lanes[3]);
        }
        (d2, q)
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::Mesh;
    use crate::query::point_mesh::closest_point_brute;
    use glam::Vec3;

    /// A mesh of the given triangles, unshared corners.
    fn soup(corners: impl IntoIterator<Item = [Vec3; 3]>) -> Mesh {
        let pos: Vec<Vec3> = corners.into_iter().flatten().collect();
        let tris = (0..pos.len() as u32 / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        Mesh::new(pos, tris).unwrap()
    }

    #[test]
    fn packets_give_the_brute_force_distance_bits_degenerate_triangles_included() {
        let mut rng = crate::mesh::sample::SplitMix64(17);
        let mut r = || rng.next_f64() as f32 * 2.0 - 1.0;
        let mut ran = 0;
        for round in 0..40 {
            // Random triangles, with collinear ones (some with repeated corners) among them.
            let corners: Vec<[Vec3; 3]> = (0..(3 + round * 3))
                .map(|t| {
                    let a = Vec3::new(r(), r(), r());
                    let b = Vec3::new(r(), r(), r());
                    let c = match t % 5 {
                        0 => a + (b - a) * 0.3,
                        1 => a,
                        _ => Vec3::new(r(), r(), r()),
                    };
                    [a, b, c]
                })
                .collect();
            let m = soup(corners);
            let bvh = MeshBvh::new(&m);
            let pts: [Vec3A; LANES] = std::array::from_fn(|_| Vec3A::new(r(), r(), r()) * 1.5);
            for lanes in [16, 8] {
                let mut pk = Packet::new(&pts);
                if !closest(&bvh, &mut pk, lanes, &[round as u32 % 3, 0]) {
                    continue;
                }
                ran += 1;
                for (l, p) in pts.iter().enumerate().take(lanes) {
                    let want = closest_point_brute(&m, (*p).into());
                    let got = pk.d2.0[l].sqrt();
                    assert_eq!(got.to_bits(), want.distance.to_bits(), "{lanes} lanes, round {round} lane {l}");
                    let q = Vec3A::new(pk.q[0].0[l], pk.q[1].0[l], pk.q[2].0[l]);
                    assert_eq!((q - *p).length_squared().to_bits(), pk.d2.0[l].to_bits(), "its point is that far");
                    let t = &bvh.triangles[pk.tri[l] as usize];
                    let (tq, _) = closest_on_triangle(*p, t.a, t.b, t.c);
                    assert_eq!(tq, q, "the point is on its triangle");
                }
            }
        }
        if width().is_some() {
            assert!(ran >= 40, "every round ran at this CPU's width");
        }
    }

    #[test]
    fn lists_give_the_brute_force_bits_of_their_triangles() {
        // Among a list (the grid bake's candidates): each lane's answer is the least of the
        // listed triangles' scalar distances, bit for bit, however far the points (the balls
        // skip most triangles); `distances8` gives each listed triangle's scalar distance.
        let mut rng = crate::mesh::sample::SplitMix64(5);
        let mut r = || rng.next_f64() as f32 * 2.0 - 1.0;
        let mut ran = 0;
        for round in 0..30 {
            let corners: Vec<[Vec3; 3]> = (0..(4 + round * 5))
                .map(|t| {
                    let a = Vec3::new(r(), r(), r());
                    let b = a + Vec3::new(r(), r(), r()) * 0.2;
                    let c = if t % 7 == 0 { a + (b - a) * 0.5 } else { a + Vec3::new(r(), r(), r()) * 0.2 };
                    [a, b, c]
                })
                .collect();
            let m = soup(corners);
            let bvh = MeshBvh::new(&m);
            let scale = [0.1, 1.0, 30.0][round % 3];
            let pts: [Vec3A; 8] = std::array::from_fn(|_| Vec3A::new(r(), r(), r()) * scale);
            let balls = Balls::new(&bvh, 2.0 * scale.max(1.0));
            // Every other triangle, from the middle of the list.
            let list: Vec<u32> = (0..bvh.triangles.len() as u32).filter(|k| k % 2 == round as u32 % 2).collect();
            let first = list[list.len() / 2];
            let mut pk = Packet::new(&pts);
            let mut d2 = Vec::new();
            if !closest8_among(&bvh, &mut pk, first, &list, &balls) {
                continue;
            }
            assert!(distances8(&bvh, &pk, &list, &mut d2));
            ran += 1;
            for (l, p) in pts.iter().enumerate() {
                let scalar = |k: u32| {
                    let t = &bvh.triangles[k as usize];
                    (closest_on_triangle(*p, t.a, t.b, t.c).0 - *p).length_squared()
                };
                let want = list.iter().map(|&k| scalar(k)).fold(f32::INFINITY, f32::min);
                assert_eq!(pk.d2.0[l].to_bits(), want.to_bits(), "round {round} lane {l}");
                assert!(list.contains(&pk.tri[l]), "round {round} lane {l}: a listed triangle");
                assert_eq!(scalar(pk.tri[l]).to_bits(), want.to_bits(), "its own triangle's distance");
                for (k, d) in list.iter().zip(&d2) {
                    assert_eq!(d[l].to_bits(), scalar(*k).to_bits(), "round {round} lane {l} triangle {k}");
                }
            }
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            assert_eq!(ran, 30, "every round ran");
        }
    }
}
