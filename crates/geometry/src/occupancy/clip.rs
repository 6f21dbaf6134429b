//! Clipping a triangle to an axis-aligned box (Sutherland–Hodgman).

use glam::Vec3A;

/// Triangle `t` clipped to the box [lo, hi] (Sutherland–Hodgman, one axis-aligned plane at a
/// time): the polygon's corners and their count (0 when it misses the box).
pub(super) fn clip_to_box(t: [Vec3A; 3], lo: Vec3A, hi: Vec3A) -> ([Vec3A; 12], usize) {
    // Each plane adds at most one corner: 3 + 6 ≤ 12.
    let (mut a, mut b) = ([Vec3A::ZERO; 12], [Vec3A::ZERO; 12]);
    a[..3].copy_from_slice(&t);
    let (mut src, mut dst, mut len) = (&mut a, &mut b, 3);
    for axis in 0..3 {
        for (bound, keep_below) in [(lo[axis], false), (hi[axis], true)] {
            let inside = |v: Vec3A| if keep_below { v[axis] <= bound } else { v[axis] >= bound };
            if src[..len].iter().all(|v| inside(*v)) {
                continue;
            }
            let mut n = 0;
            for i in 0..len {
                let (p, q) = (src[i], src[(i + 1) % len]);
                if inside(p) {
                    dst[n] = p;
                    n += 1;
                }
                if inside(p) != inside(q) {
                    let s = (bound - p[axis]) / (q[axis] - p[axis]);
                    dst[n] = p + (q - p) * s;
                    n += 1;
                }
            }
            std::mem::swap(&mut src, &mut dst);
            len = n;
            if len == 0 {
                return (*src, 0);
            }
        }
    }
    (*src, len)
}
