//! Closest points for sixteen points at once with AVX-512F: one walk of the four-wide tree serves
//! a whole packet (the grid bake's 2×2×4 blocks of samples), each point in its own SIMD lane with
//! its own best distance so far. A subtree is opened when it may improve any lane and a leaf's
//! triangle is tested against all sixteen points in one go.
//!
//! Neighbouring samples open nearly the same subtrees, so the packet makes a fraction of the
//! node visits sixteen single searches make, and its triangle test has no branches to mispredict.
//! The point–triangle test is Ericson's (as [`closest_on_triangle`]) with every region computed
//! in lanes and the first region that holds selected, the same operations in the same order, so
//! each lane's squared distance is the same bits as the scalar test's; the answer, the smallest of
//! them over the mesh, is therefore the single search's bit for bit (only the triangle and point
//! of an exact tie may differ).

#[cfg(target_arch = "x86_64")]
use crate::bvh::{LeafTriangle, MeshBvh, Stack};
#[cfg(target_arch = "x86_64")]
use crate::bvh4::{LEAF, Node4};
use crate::bvh16::Lanes16;
#[cfg(target_arch = "x86_64")]
use crate::closest_point::closest_on_triangle;
#[cfg(target_arch = "x86_64")]
use glam::Vec3A;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// Points in a packet.
pub const LANES: usize = 16;

/// Sixteen queries and their answers, a lane each.
#[derive(Debug, Clone, Copy)]
pub struct Packet {
    /// The query points' x, y and z.
    pub p: [Lanes16; 3],
    /// Squared distance to the nearest surface point (+∞ for an empty mesh).
    pub d2: Lanes16,
    /// The nearest surface point's x, y and z.
    pub q: [Lanes16; 3],
    /// Its triangle in the BVH's leaf order.
    pub tri: [u32; LANES],
}

impl Packet {
    /// A packet of `points` (lane l is `points[l]`), not yet answered.
    pub fn new(points: &[Vec3A; LANES]) -> Packet {
        let mut p = [Lanes16([0.0; LANES]); 3];
        for (l, v) in points.iter().enumerate() {
            for a in 0..3 {
                p[a].0[l] = v[a];
            }
        }
        Packet { p, d2: Lanes16([f32::INFINITY; LANES]), q: p, tri: [0; LANES] }
    }
}

/// A pending subtree: its lanes' squared distances when it was pushed, its reference and count.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Entry {
    d: Lanes16,
    e: u32,
    count: u32,
}

#[cfg(target_arch = "x86_64")]
impl Default for Entry {
    fn default() -> Entry {
        Entry { d: Lanes16([0.0; LANES]), e: 0, count: 0 }
    }
}

/// The lanes as the walk keeps them, in registers.
#[cfg(target_arch = "x86_64")]
struct State {
    p: [__m512; 3],
    best: __m512,
    q: [__m512; 3],
    tri: __m512i,
}

/// Answers `pk` exactly: every lane gets its point's nearest surface point. The search starts
/// from the leaf-order triangles `seeds` (a neighbouring packet's answers; any will do, they only
/// bound the search sooner).
///
/// # Safety
/// The CPU must have AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub unsafe fn closest16(bvh: &MeshBvh, pk: &mut Packet, seeds: &[u32]) {
    // SAFETY: `Lanes16` is 64-byte aligned and holds sixteen floats.
    let ld = |l: &Lanes16| unsafe { _mm512_load_ps(l.0.as_ptr()) };
    let p = [ld(&pk.p[0]), ld(&pk.p[1]), ld(&pk.p[2])];
    let mut s = State { p, best: _mm512_set1_ps(f32::INFINITY), q: p, tri: _mm512_setzero_si512() };
    let wide = &bvh.wide;
    if !bvh.triangles.is_empty() && wide.root != u32::MAX {
        // A handful of distinct seeds (neighbours mostly share theirs).
        let mut tried = [u32::MAX; 4];
        for &k in seeds {
            if (k as usize) < bvh.triangles.len()
                && !tried.contains(&k)
                && let Some(slot) = tried.iter_mut().find(|t| **t == u32::MAX)
            {
                *slot = k;
                // SAFETY: AVX-512F as this function requires.
                unsafe { test_triangle(&mut s, &bvh.triangles[k as usize], k) };
            }
        }
        // SAFETY: as above.
        unsafe { walk(bvh, &mut s) };
    }
    // SAFETY: sixteen lanes into sixteen floats (unaligned stores are fine).
    unsafe {
        _mm512_storeu_ps(pk.d2.0.as_mut_ptr(), s.best);
        for a in 0..3 {
            _mm512_storeu_ps(pk.q[a].0.as_mut_ptr(), s.q[a]);
        }
        _mm512_storeu_si512(pk.tri.as_mut_ptr().cast(), s.tri);
    }
}

/// The walk: nearer subtrees first (by their nearest lane), a subtree skipped once no lane can
/// improve inside it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn walk(bvh: &MeshBvh, s: &mut State) {
    let wide = &bvh.wide;
    let mut stack: Stack<Entry> = Stack::new();
    stack.push(Entry { d: Lanes16([0.0; LANES]), e: wide.root, count: wide.root_count });
    while let Some(en) = stack.pop() {
        // SAFETY: an aligned sixteen-float load.
        let dv = unsafe { _mm512_load_ps(en.d.0.as_ptr()) };
        if _mm512_cmp_ps_mask::<_CMP_LE_OQ>(dv, s.best) == 0 {
            continue;
        }
        if en.e & LEAF != 0 {
            let start = en.e & !LEAF;
            for k in start..start + en.count {
                // SAFETY: AVX-512F as this function requires.
                unsafe { test_triangle(s, &bvh.triangles[k as usize], k) };
            }
            continue;
        }
        let node = &wide.nodes[en.e as usize];
        let mut kids = [(0.0f32, Entry::default()); 4];
        let mut n = 0;
        for c in 0..4 {
            if node.child[c] == u32::MAX {
                continue;
            }
            let dc = child_distances(node, c, &s.p);
            let m = _mm512_cmp_ps_mask::<_CMP_LE_OQ>(dc, s.best);
            if m == 0 {
                continue;
            }
            let key = _mm512_mask_reduce_min_ps(m, dc);
            let mut en = Entry { d: Lanes16([0.0; LANES]), e: node.child[c], count: node.count[c] };
            // SAFETY: an aligned sixteen-float store.
            unsafe { _mm512_store_ps(en.d.0.as_mut_ptr(), dc) };
            // Insertion by decreasing key: the nearest is pushed last, popped first.
            let mut at = n;
            while at > 0 && kids[at - 1].0 < key {
                kids[at] = kids[at - 1];
                at -= 1;
            }
            kids[at] = (key, en);
            n += 1;
        }
        for (_, en) in &kids[..n] {
            stack.push(*en);
        }
    }
}

/// Squared distance from every lane's point to child `c`'s boxes: the larger of the axis-aligned
/// and the oriented box's ([`Node4::distances_squared`]'s formula, lanes being points here).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
fn child_distances(n: &Node4, c: usize, p: &[__m512; 3]) -> __m512 {
    let b = _mm512_set1_ps;
    let zero = _mm512_setzero_ps();
    let gap = |a: usize| {
        let (lo, hi) = (b(n.min[a][c]), b(n.max[a][c]));
        _mm512_max_ps(_mm512_max_ps(_mm512_sub_ps(lo, p[a]), _mm512_sub_ps(p[a], hi)), zero)
    };
    let (ax, ay, az) = (gap(0), gap(1), gap(2));
    let aabb = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(ax, ax), _mm512_mul_ps(ay, ay)), _mm512_mul_ps(az, az));
    let d = [
        _mm512_sub_ps(p[0], b(n.centre[0][c])),
        _mm512_sub_ps(p[1], b(n.centre[1][c])),
        _mm512_sub_ps(p[2], b(n.centre[2][c])),
    ];
    let mut obb = zero;
    for r in 0..3 {
        let row = &n.axes[r];
        let q = _mm512_add_ps(
            _mm512_add_ps(_mm512_mul_ps(b(row[0][c]), d[0]), _mm512_mul_ps(b(row[1][c]), d[1])),
            _mm512_mul_ps(b(row[2][c]), d[2]),
        );
        let q = _mm512_max_ps(_mm512_sub_ps(_mm512_abs_ps(q), b(n.half[r][c])), zero);
        obb = _mm512_add_ps(obb, _mm512_mul_ps(q, q));
    }
    _mm512_max_ps(aabb, obb)
}

/// Ericson's closest point on triangle `t` (leaf-order index `k`) for every lane, keeping it
/// where it is no farther than the lane's best.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn test_triangle(s: &mut State, t: &LeafTriangle, k: u32) {
    let b = _mm512_set1_ps;
    let (mul, add, sub) = (_mm512_mul_ps, _mm512_add_ps, _mm512_sub_ps);
    let le = |x, y| _mm512_cmp_ps_mask::<_CMP_LE_OQ>(x, y);
    let ge = |x, y| _mm512_cmp_ps_mask::<_CMP_GE_OQ>(x, y);
    let zero = _mm512_setzero_ps();
    let (ab, ac, cb) = (t.b - t.a, t.c - t.a, t.c - t.b);
    let p = s.p;
    // u · (p − o) as the scalar `Vec3A::dot` sums it: (x + y) + z.
    let rel = |o: Vec3A| [sub(p[0], b(o.x)), sub(p[1], b(o.y)), sub(p[2], b(o.z))];
    let dot = |u: Vec3A, v: &[__m512; 3]| add(add(mul(b(u.x), v[0]), mul(b(u.y), v[1])), mul(b(u.z), v[2]));
    let (ap, bp, cp) = (rel(t.a), rel(t.b), rel(t.c));
    let (d1, d2) = (dot(ab, &ap), dot(ac, &ap));
    let (d3, d4) = (dot(ab, &bp), dot(ac, &bp));
    let (d5, d6) = (dot(ab, &cp), dot(ac, &cp));
    let vc = sub(mul(d1, d4), mul(d3, d2));
    let vb = sub(mul(d5, d2), mul(d1, d6));
    let va = sub(mul(d3, d6), mul(d5, d4));
    let (e1n, e1m) = (sub(d4, d3), sub(d5, d6));
    // The regions in the scalar test's order; the first that holds is taken.
    let conds = [
        le(d1, zero) & le(d2, zero),
        ge(d3, zero) & le(d4, d3),
        le(vc, zero) & ge(d1, zero) & le(d3, zero),
        ge(d6, zero) & le(d5, d6),
        le(vb, zero) & ge(d2, zero) & le(d6, zero),
        le(va, zero) & ge(e1n, zero) & ge(e1m, zero),
    ];
    let mut taken = 0u16;
    let mut r = [0u16; 6];
    for (ri, c) in r.iter_mut().zip(conds) {
        *ri = c & !taken;
        taken |= c;
    }
    let [v0, v1, e0, v2, e2, e1] = r;
    let denom = add(add(va, vb), vc);
    // One division serves every lane: the edge parameter, or the face's 1 / denom.
    let mut num = b(1.0);
    let mut den = denom;
    num = _mm512_mask_blend_ps(e0, num, d1);
    den = _mm512_mask_blend_ps(e0, den, sub(d1, d3));
    num = _mm512_mask_blend_ps(e2, num, d2);
    den = _mm512_mask_blend_ps(e2, den, sub(d2, d6));
    num = _mm512_mask_blend_ps(e1, num, e1n);
    den = _mm512_mask_blend_ps(e1, den, add(e1n, e1m));
    let tt = _mm512_div_ps(num, den);
    let (v, w) = (mul(vb, tt), mul(vc, tt));
    let edges = e0 | e2 | e1;
    let mut q = [zero; 3];
    for (a, qa) in q.iter_mut().enumerate() {
        let face = add(add(b(t.a[a]), mul(b(ab[a]), v)), mul(b(ac[a]), w));
        let base = _mm512_mask_blend_ps(e1, b(t.a[a]), b(t.b[a]));
        let mut dir = _mm512_mask_blend_ps(e2, b(ab[a]), b(ac[a]));
        dir = _mm512_mask_blend_ps(e1, dir, b(cb[a]));
        let edge = add(base, mul(tt, dir));
        let mut x = _mm512_mask_blend_ps(edges, face, edge);
        x = _mm512_mask_blend_ps(v0, x, b(t.a[a]));
        x = _mm512_mask_blend_ps(v1, x, b(t.b[a]));
        x = _mm512_mask_blend_ps(v2, x, b(t.c[a]));
        *qa = x;
    }
    let dd = [sub(q[0], p[0]), sub(q[1], p[1]), sub(q[2], p[2])];
    let mut d2 = add(add(mul(dd[0], dd[0]), mul(dd[1], dd[1])), mul(dd[2], dd[2]));
    // Collinear corners that reached the face formula: the scalar test's fallback, lane by lane.
    let ad = _mm512_abs_ps(denom);
    let bad = !taken
        & (_mm512_cmp_ps_mask::<_CMP_LE_OQ>(ad, b(f32::MIN_POSITIVE))
            | _mm512_cmp_ps_mask::<_CMP_NLT_UQ>(ad, b(f32::INFINITY)));
    if bad != 0 {
        let mut lanes = [[0.0f32; LANES]; 4];
        let mut pl = [[0.0f32; LANES]; 3];
        // SAFETY: sixteen lanes into sixteen floats.
        unsafe {
            for a in 0..3 {
                _mm512_storeu_ps(lanes[a].as_mut_ptr(), q[a]);
                _mm512_storeu_ps(pl[a].as_mut_ptr(), p[a]);
            }
            _mm512_storeu_ps(lanes[3].as_mut_ptr(), d2);
        }
        for l in (0..LANES).filter(|l| bad & (1 << l) != 0) {
            let pp = Vec3A::new(pl[0][l], pl[1][l], pl[2][l]);
            let (qq, _) = closest_on_triangle(pp, t.a, t.b, t.c);
            for a in 0..3 {
                lanes[a][l] = qq[a];
            }
            lanes[3][l] = (qq - pp).length_squared();
        }
        // SAFETY: as above.
        unsafe {
            for a in 0..3 {
                q[a] = _mm512_loadu_ps(lanes[a].as_ptr());
            }
            d2 = _mm512_loadu_ps(lanes[3].as_ptr());
        }
    }
    let upd = le(d2, s.best);
    s.best = _mm512_mask_blend_ps(upd, s.best, d2);
    for (sa, qa) in s.q.iter_mut().zip(q) {
        *sa = _mm512_mask_blend_ps(upd, *sa, qa);
    }
    s.tri = _mm512_mask_blend_epi32(upd, s.tri, _mm512_set1_epi32(k as i32));
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::Mesh;
    use crate::closest_point::closest_point_brute;
    use glam::Vec3;

    #[test]
    fn packets_give_the_brute_force_distance_bits_degenerate_triangles_included() {
        if !is_x86_feature_detected!("avx512f") {
            return;
        }
        let mut rng = crate::sample::SplitMix64(17);
        let mut r = || rng.next_f64() as f32 * 2.0 - 1.0;
        for round in 0..40 {
            // Random triangles, with collinear ones (some with repeated corners) among them.
            let mut pos = Vec::new();
            let mut tris = Vec::new();
            for t in 0..(3 + round * 3) {
                let a = Vec3::new(r(), r(), r());
                let b = Vec3::new(r(), r(), r());
                let c = match t % 5 {
                    0 => a + (b - a) * 0.3,
                    1 => a,
                    _ => Vec3::new(r(), r(), r()),
                };
                let n = pos.len() as u32;
                pos.extend([a, b, c]);
                tris.push([n, n + 1, n + 2]);
            }
            let m = Mesh::new(pos, tris).unwrap();
            let bvh = MeshBvh::new(&m);
            let pts: [Vec3A; LANES] = std::array::from_fn(|_| Vec3A::new(r(), r(), r()) * 1.5);
            let mut pk = Packet::new(&pts);
            // SAFETY: AVX-512F was detected above.
            unsafe { closest16(&bvh, &mut pk, &[round as u32 % 3, 0]) };
            for (l, p) in pts.iter().enumerate() {
                let want = closest_point_brute(&m, (*p).into());
                let got = pk.d2.0[l].sqrt();
                assert_eq!(
                    got.to_bits(),
                    want.distance.to_bits(),
                    "round {round} lane {l}: {got} vs {}",
                    want.distance
                );
                let q = Vec3A::new(pk.q[0].0[l], pk.q[1].0[l], pk.q[2].0[l]);
                assert_eq!((q - *p).length_squared().to_bits(), pk.d2.0[l].to_bits(), "its point is at that distance");
                let t = &bvh.triangles[pk.tri[l] as usize];
                let (tq, _) = closest_on_triangle(*p, t.a, t.b, t.c);
                assert_eq!(tq, q, "the point is on its triangle");
            }
        }
    }
}
