//! Whether a ray (or a segment) crosses a triangle: the watertight test of Woop, Benthin and
//! Wald (JCGT 2013), four triangles at a time with SSE2, and the ray–box slab test.
//!
//! Watertightness alone counts a ray through a shared edge twice; here an edge function that is
//! exactly zero counts as a hit only on one side of the edge (a top-left rule on the edge's
//! direction in ray space, taken in the triangle's facing), so a ray through an edge or a vertex
//! crosses once, and grazing a silhouette edge counts 0 or 2 times.

use crate::bvh::LeafTriangle;
use glam::{DVec2, Vec3, Vec3A};

/// A ray prepared for the watertight test: the axis permutation and shear constants.
#[derive(Clone, Copy)]
pub struct WatertightRay {
    origin: Vec3A,
    inv_dir: Vec3A,
    k: [usize; 3],
    shear: [f32; 3],
}

impl WatertightRay {
    /// Prepares the ray from `origin` along `dir` (need not be unit).
    pub fn new(origin: Vec3, dir: Vec3) -> WatertightRay {
        let d = dir.to_array();
        let abs = dir.abs();
        let kz = if abs.x >= abs.y && abs.x >= abs.z {
            0
        } else if abs.y >= abs.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keep the triangles' winding under the permutation.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let shear = [d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]];
        WatertightRay { origin: origin.into(), inv_dir: Vec3A::ONE / Vec3A::from(dir), k: [kx, ky, kz], shear }
    }

    /// The signed crossing of triangle (a, b, c): +1 or −1 (by facing) when the ray's open half
    /// line `t > 0` crosses it, 0 when it does not.
    #[inline]
    pub fn crossing(&self, a: Vec3A, b: Vec3A, c: Vec3A) -> i32 {
        self.crossing_within::<false>(a, b, c)
    }

    /// As [`WatertightRay::crossing`] for the open segment `0 < t < 1` (the ray's direction
    /// vector as the segment), with the same tie rules, so crossings along a segment and along
    /// the ray beyond it add up to the ray's.
    #[inline]
    pub fn segment_crossing(&self, a: Vec3A, b: Vec3A, c: Vec3A) -> i32 {
        self.crossing_within::<true>(a, b, c)
    }

    /// [`WatertightRay::segment_crossing`] of four triangles at once, lane for lane the same
    /// answers: the f32 steps are the scalar test's, in the same order, four triangles to a
    /// register; a lane with an exactly zero edge function (and no sign mix) takes the scalar
    /// test, which settles it in f64.
    #[inline]
    pub fn segment_crossings4(&self, t: [&LeafTriangle; 4]) -> [i32; 4] {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of the x86-64 baseline, so the target feature is always present.
        unsafe {
            self.segment_crossings4_sse2(t)
        }
        #[cfg(not(target_arch = "x86_64"))]
        t.map(|t| self.segment_crossing(t.a, t.b, t.c))
    }

    /// The lanes (bits 0–3) whose triangle [`WatertightRay::segment_crossing`] crosses, either
    /// way: the parity along the segment is the popcount's.
    #[inline]
    pub fn segment_crossed4(&self, t: [&LeafTriangle; 4]) -> u32 {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: SSE2 is part of the x86-64 baseline, so the target feature is always present.
            let (hit, _, tie) = unsafe { self.segment_masks4_sse2(t) };
            let mut crossed = hit & !tie;
            let mut ties = tie;
            while ties != 0 {
                let l = ties.trailing_zeros() as usize;
                ties &= ties - 1;
                crossed |= ((self.segment_crossing(t[l].a, t[l].b, t[l].c) != 0) as u32) << l;
            }
            crossed
        }
        #[cfg(not(target_arch = "x86_64"))]
        t.iter().enumerate().fold(0, |m, (l, t)| m | (((self.segment_crossing(t.a, t.b, t.c) != 0) as u32) << l))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse2")]
    #[inline]
    fn segment_crossings4_sse2(&self, t: [&LeafTriangle; 4]) -> [i32; 4] {
        let (hit, up, tie) = self.segment_masks4_sse2(t);
        std::array::from_fn(|l| {
            if tie & (1 << l) != 0 {
                self.segment_crossing(t[l].a, t[l].b, t[l].c)
            } else if hit & (1 << l) == 0 {
                0
            } else if up & (1 << l) != 0 {
                1
            } else {
                -1
            }
        })
    }

    /// The four lanes' hits, facings (det > 0) and ties (an exactly zero edge function with no
    /// sign mix: the scalar test must settle those) as bit masks; hits and ties are disjoint.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse2")]
    #[inline]
    fn segment_masks4_sse2(&self, t: [&LeafTriangle; 4]) -> (u32, u32, u32) {
        use std::arch::x86_64::*;
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.shear.map(|s| _mm_set1_ps(s));
        let o: __m128 = self.origin.into();
        // One corner of the four triangles, relative to the origin, as x, y, z registers, then
        // permuted and sheared.
        let corner = |p: [Vec3A; 4]| {
            let [r0, r1, r2, r3] = p.map(|p| _mm_sub_ps(p.into(), o));
            let (t0, t1) = (_mm_unpacklo_ps(r0, r1), _mm_unpacklo_ps(r2, r3));
            let (t2, t3) = (_mm_unpackhi_ps(r0, r1), _mm_unpackhi_ps(r2, r3));
            let xyz = [_mm_movelh_ps(t0, t1), _mm_movehl_ps(t1, t0), _mm_movelh_ps(t2, t3)];
            let z = xyz[kz];
            (_mm_sub_ps(xyz[kx], _mm_mul_ps(sx, z)), _mm_sub_ps(xyz[ky], _mm_mul_ps(sy, z)), _mm_mul_ps(sz, z))
        };
        let (ax, ay, az) = corner(t.map(|t| t.a));
        let (bx, by, bz) = corner(t.map(|t| t.b));
        let (cx, cy, cz) = corner(t.map(|t| t.c));
        let u = _mm_sub_ps(_mm_mul_ps(cx, by), _mm_mul_ps(cy, bx));
        let v = _mm_sub_ps(_mm_mul_ps(ax, cy), _mm_mul_ps(ay, cx));
        let w = _mm_sub_ps(_mm_mul_ps(bx, ay), _mm_mul_ps(by, ax));
        let zero = _mm_setzero_ps();
        let neg = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(u, zero), _mm_cmplt_ps(v, zero)), _mm_cmplt_ps(w, zero));
        let pos = _mm_or_ps(_mm_or_ps(_mm_cmpgt_ps(u, zero), _mm_cmpgt_ps(v, zero)), _mm_cmpgt_ps(w, zero));
        let naught = _mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(u, zero), _mm_cmpeq_ps(v, zero)), _mm_cmpeq_ps(w, zero));
        let miss = _mm_movemask_ps(_mm_and_ps(neg, pos));
        let tie = _mm_movemask_ps(naught) & !miss;
        let det = _mm_add_ps(_mm_add_ps(u, v), w);
        let tt = _mm_add_ps(_mm_add_ps(_mm_mul_ps(u, az), _mm_mul_ps(v, bz)), _mm_mul_ps(w, cz));
        let abs = |x| _mm_andnot_ps(_mm_set1_ps(-0.0), x);
        let agree = _mm_xor_ps(_mm_cmpgt_ps(tt, zero), _mm_cmpgt_ps(det, zero));
        let hit = _mm_andnot_ps(agree, _mm_and_ps(_mm_cmpneq_ps(tt, zero), _mm_cmplt_ps(abs(tt), abs(det))));
        let (hit, up) = (_mm_movemask_ps(hit) & !miss & !tie, _mm_movemask_ps(_mm_cmpgt_ps(det, zero)));
        (hit as u32, up as u32, tie as u32)
    }

    /// Slab test: whether the ray's half line meets the box.
    #[inline(always)]
    pub fn hits_box(&self, min: Vec3A, max: Vec3A) -> bool {
        let t1 = (min - self.origin) * self.inv_dir;
        let t2 = (max - self.origin) * self.inv_dir;
        let tmin = t1.min(t2).max_element().max(0.0);
        let tmax = t1.max(t2).min_element();
        // A small relative margin so a ray through a box's face is never culled by rounding.
        tmin <= tmax * (1.0 + 4.0 * f32::EPSILON)
    }

    /// Slab test: whether the segment `0 ≤ t ≤ 1` meets the box (with the same margin).
    #[inline(always)]
    pub fn segment_hits_box(&self, min: Vec3A, max: Vec3A) -> bool {
        let t1 = (min - self.origin) * self.inv_dir;
        let t2 = (max - self.origin) * self.inv_dir;
        let tmin = t1.min(t2).max_element().max(0.0);
        let tmax = t1.max(t2).min_element().min(1.0 + 4.0 * f32::EPSILON);
        tmin <= tmax * (1.0 + 4.0 * f32::EPSILON)
    }

    #[inline(always)]
    fn crossing_within<const SEGMENT: bool>(&self, a: Vec3A, b: Vec3A, c: Vec3A) -> i32 {
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.shear;
        let (a, b, c) = (a - self.origin, b - self.origin, c - self.origin);
        let (a, b, c) = (a.to_array(), b.to_array(), c.to_array());
        let ax = a[kx] - sx * a[kz];
        let ay = a[ky] - sy * a[kz];
        let bx = b[kx] - sx * b[kz];
        let by = b[ky] - sy * b[kz];
        let cx = c[kx] - sx * c[kz];
        let cy = c[ky] - sy * c[kz];
        let (u, v, w) = (cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax);
        // Mixed signs: the ray passes outside. This decides nearly every miss in f32, and it is
        // consistent across a shared edge, whose edge function is computed from the same two
        // projected corners in both triangles and so comes out exactly negated.
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return 0;
        }
        let (az, bz, cz) = (sz * a[kz], sz * b[kz], sz * c[kz]);
        if u != 0.0 && v != 0.0 && w != 0.0 {
            let det = u + v + w;
            let t = u * az + v * bz + w * cz;
            // Same signs all round: a hit when t > 0, i.e. t and det agree in sign.
            // t / det is the hit's parameter: below 1 on the segment.
            let hit = (t > 0.0) == (det > 0.0) && t != 0.0 && (!SEGMENT || t.abs() < det.abs());
            return if hit { det.signum() as i32 } else { 0 };
        }
        // An edge function is exactly zero: redo them in f64 (the paper's fallback) so the zeros
        // are real, then break ties on the edge's direction.
        let (ax, ay, bx, by, cx, cy) = (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let det = u + v + w;
        if det == 0.0 {
            return 0;
        }
        let s = det.signum();
        let p = [DVec2::new(ax, ay), DVec2::new(bx, by), DVec2::new(cx, cy)];
        // Edge functions in the triangle's facing: u for b→c, v for c→a, w for a→b.
        for (e, (from, to)) in [(u, (1, 2)), (v, (2, 0)), (w, (0, 1))] {
            let e = e * s;
            if e < 0.0 {
                return 0;
            }
            if e == 0.0 {
                let d = (p[to] - p[from]) * s;
                // Top-left rule: of the two triangles on either side of an edge, which traverse it
                // in opposite directions, exactly one accepts.
                if !(d.y > 0.0 || (d.y == 0.0 && d.x > 0.0)) {
                    return 0;
                }
            }
        }
        let t = u * az as f64 + v * bz as f64 + w * cz as f64;
        if t * s > 0.0 && (!SEGMENT || t.abs() < det.abs()) { s as i32 } else { 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_at_once_equal_one_at_a_time() {
        let mut rng = crate::mesh::sample::SplitMix64(0x9E3779B97F4A7C15);
        let mut rnd = move || rng.next_f64() as f32;
        let (mut tied, mut hits) = (0, 0);
        for round in 0..20_000 {
            // Half the rounds on a coarse lattice, where edge functions are often exactly zero.
            let mut v = || {
                let p = Vec3A::new(rnd(), rnd(), rnd()) * 4.0 - 2.0;
                if round % 2 == 0 { (p * 2.0).round() * 0.5 } else { p }
            };
            let tris: Vec<LeafTriangle> = (0..4).map(|_| LeafTriangle { a: v(), b: v(), c: v() }).collect();
            let (o, d) = (v(), v() * 2.0);
            if d == Vec3A::ZERO {
                continue;
            }
            let ray = WatertightRay::new(o.into(), d.into());
            let got = ray.segment_crossings4(std::array::from_fn(|l| &tris[l]));
            let crossed = ray.segment_crossed4(std::array::from_fn(|l| &tris[l]));
            for (l, (t, g)) in tris.iter().zip(got).enumerate() {
                assert_eq!(g, ray.segment_crossing(t.a, t.b, t.c), "{t:?} from {o} along {d}");
                assert_eq!(crossed & (1 << l) != 0, g != 0, "the crossed mask, lane {l}");
                hits += (g != 0) as u32;
                let (ax, bx) = ((t.a - o).x, (t.b - o).x);
                tied += (ax == bx) as u32;
            }
        }
        assert!(hits > 1000 && tied > 1000, "{hits} hits, {tied} lattice ties");
    }

    #[test]
    fn crossing_interior_and_shared_edge_counts_once() {
        // Two triangles of the square [0,1]^2 at z = 1 sharing the diagonal (0,0)–(1,1).
        let (p00, p10, p11, p01) = (
            Vec3A::new(0.0, 0.0, 1.0),
            Vec3A::new(1.0, 0.0, 1.0),
            Vec3A::new(1.0, 1.0, 1.0),
            Vec3A::new(0.0, 1.0, 1.0),
        );
        let up = WatertightRay::new(Vec3::new(0.5, 0.5, 0.0), Vec3::Z);
        let hits = up.crossing(p00, p10, p11).abs() + up.crossing(p00, p11, p01).abs();
        assert_eq!(hits, 1, "a ray through the shared diagonal crosses once");
        let corner = WatertightRay::new(Vec3::new(1.0, 1.0, 0.0), Vec3::Z);
        // The shared corner (1,1) of the two triangles: on the square's boundary, counted at most once.
        let c = corner.crossing(p00, p10, p11).abs() + corner.crossing(p00, p11, p01).abs();
        assert!(c <= 1);
        let miss = WatertightRay::new(Vec3::new(2.0, 0.5, 0.0), Vec3::Z);
        assert_eq!(miss.crossing(p00, p10, p11), 0);
        let behind = WatertightRay::new(Vec3::new(0.5, 0.2, 2.0), Vec3::Z);
        assert_eq!(behind.crossing(p00, p10, p11), 0, "t > 0 only");
        // Segments: the direction's length is the segment's (the square is at t = 1 / length).
        let short = WatertightRay::new(Vec3::new(0.5, 0.2, 0.0), Vec3::Z * 0.99);
        assert_eq!(short.segment_crossing(p00, p10, p11), 0, "ends before the square");
        let long = WatertightRay::new(Vec3::new(0.5, 0.2, 0.0), Vec3::Z * 1.01);
        assert_eq!(long.segment_crossing(p00, p10, p11).abs(), 1, "reaches it");
        assert_eq!(long.segment_crossing(p00, p10, p11), long.crossing(p00, p10, p11), "same facing");
        let through = WatertightRay::new(Vec3::new(0.5, 0.5, 0.0), Vec3::Z * 2.0);
        let diag = through.segment_crossing(p00, p10, p11).abs() + through.segment_crossing(p00, p11, p01).abs();
        assert_eq!(diag, 1, "a segment through the shared diagonal crosses once");
    }
}
