//! Triangle–box overlap by the separating-axis theorem (Akenine-Möller 2001): the box's three
//! axes, the triangle's normal and the nine cross products of edges and box axes.

use glam::Vec3A;

/// Whether triangle (a, b, c) meets the closed box with centre `centre` and half sizes `half`.
///
/// Conservative for degenerate triangles (a zero axis never separates). Exact up to rounding:
/// callers that need a guaranteed superset pad `half` by more than the rounding of their inputs.
pub fn triangle_overlaps_box(a: Vec3A, b: Vec3A, c: Vec3A, centre: Vec3A, half: Vec3A) -> bool {
    let (v0, v1, v2) = (a - centre, b - centre, c - centre);
    // The box's own axes: the triangle's box against the box.
    let (lo, hi) = (v0.min(v1).min(v2), v0.max(v1).max(v2));
    if lo.cmpgt(half).any() || hi.cmplt(-half).any() {
        return false;
    }
    let separated = |axis: Vec3A| {
        let (p0, p1, p2) = (axis.dot(v0), axis.dot(v1), axis.dot(v2));
        let r = half.dot(axis.abs());
        p0.min(p1).min(p2) > r || p0.max(p1).max(p2) < -r
    };
    let edges = [v1 - v0, v2 - v1, v0 - v2];
    if separated(edges[0].cross(edges[1])) {
        return false;
    }
    for e in edges {
        for u in [Vec3A::X, Vec3A::Y, Vec3A::Z] {
            if separated(e.cross(u)) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_by_hand() {
        let (c, h) = (Vec3A::ZERO, Vec3A::ONE);
        let t = |a: [f32; 3], b: [f32; 3], cc: [f32; 3]| {
            triangle_overlaps_box(Vec3A::from(a), Vec3A::from(b), Vec3A::from(cc), c, h)
        };
        // Through the box.
        assert!(t([-2.0, -2.0, 0.0], [2.0, -2.0, 0.0], [0.0, 3.0, 0.0]));
        // Touching a face from outside counts (closed box).
        assert!(t([1.0, -5.0, -5.0], [1.0, 5.0, -5.0], [1.0, 0.0, 5.0]));
        // Beside the box.
        assert!(!t([1.1, -5.0, -5.0], [1.1, 5.0, -5.0], [1.1, 0.0, 5.0]));
        // Its box overlaps the box's corner region but the plane x + y + z = 3.3 misses the box
        // (the corner (1,1,1) is at 3): only the normal axis separates it.
        assert!(!t([3.3, 0.0, 0.0], [0.0, 3.3, 0.0], [0.0, 0.0, 3.3]));
        assert!(t([2.9, 0.0, 0.0], [0.0, 2.9, 0.0], [0.0, 0.0, 2.9]));
    }

    /// The triangle clipped by the box's six half-spaces (Sutherland–Hodgman): non-empty exactly
    /// when they meet. An independent answer for the property test.
    fn clipped_is_nonempty(tri: [Vec3A; 3], c: Vec3A, h: Vec3A) -> bool {
        let mut poly: Vec<Vec3A> = tri.to_vec();
        for axis in 0..3 {
            for side in [-1.0f32, 1.0] {
                // Keep s·(p − c)[axis] ≤ h[axis].
                let f = |p: Vec3A| side * (p - c)[axis] - h[axis];
                let mut out = Vec::new();
                for i in 0..poly.len() {
                    let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                    let (fp, fq) = (f(p), f(q));
                    if fp <= 0.0 {
                        out.push(p);
                    }
                    if (fp < 0.0) != (fq < 0.0) && fp != fq {
                        out.push(p + (q - p) * (fp / (fp - fq)));
                    }
                }
                poly = out;
                if poly.is_empty() {
                    return false;
                }
            }
        }
        true
    }

    #[test]
    fn agrees_with_clipping() {
        let mut rng = crate::mesh::sample::SplitMix64(7);
        let (c, h) = (Vec3A::new(0.1, -0.2, 0.3), Vec3A::new(0.5, 0.7, 0.3));
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..20_000 {
            let mut v = || {
                Vec3A::new(rng.next_f64() as f32, rng.next_f64() as f32, rng.next_f64() as f32) * 3.0
                    - Vec3A::splat(1.4)
            };
            let tri = [v(), v(), v()];
            // Skip near-tangent cases, where either answer is right up to rounding.
            let padded = clipped_is_nonempty(tri, c, h * 1.001);
            let shrunk = clipped_is_nonempty(tri, c, h * 0.999);
            if padded != shrunk {
                continue;
            }
            let sat = triangle_overlaps_box(tri[0], tri[1], tri[2], c, h);
            assert_eq!(sat, padded, "{tri:?}");
            if sat { hits += 1 } else { misses += 1 }
        }
        assert!(hits > 1000 && misses > 1000, "both cases exercised: {hits} {misses}");
    }
}
