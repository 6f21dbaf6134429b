//! The closest point on one triangle to a point (Ericson, Real-Time Collision Detection
//! §5.1.5), and which feature of the triangle it lies on.

use glam::Vec3A;

/// Which part of a triangle the closest point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// The interior of the face.
    Face,
    /// Edge k: 0 = ab, 1 = bc, 2 = ca.
    Edge(u8),
    /// Corner k: 0 = a, 1 = b, 2 = c.
    Vertex(u8),
}

/// The closest point on triangle (a, b, c) to `p`, and the feature it lies on. Degenerate
/// triangles (segments, points) get the closest point on what they are.
#[inline]
pub fn closest_on_triangle(p: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> (Vec3A, Feature) {
    // Inlined, the unused coordinates cost nothing.
    let (q, f, _) = closest_with_barycentric(p, a, b, c);
    (q, f)
}

/// [`closest_on_triangle`] with the closest point's barycentric coordinates (u, v, w) in
/// (a, b, c), as the region tests find them (Ericson's v and w): each in [0, 1], summing to 1
/// up to one rounding; the point is the same bits. On a degenerate triangle, [`barycentric`]'s.
#[inline(always)]
pub fn closest_with_barycentric(p: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> (Vec3A, Feature, glam::Vec3) {
    use glam::Vec3 as V;
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0), V::X);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1), V::Y);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, Feature::Edge(0), V::new(1.0 - v, v, 0.0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2), V::Z);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, Feature::Edge(2), V::new(1.0 - w, 0.0, w));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), Feature::Edge(1), V::new(0.0, 1.0 - w, w));
    }
    let denom = va + vb + vc;
    if denom.abs() <= f32::MIN_POSITIVE || !denom.is_finite() {
        // Collinear corners that passed the region tests: take the best of the three edges.
        let (q, f) = closest_on_degenerate(p, a, b, c);
        return (q, f, barycentric(q, a, b, c, f));
    }
    let inv = 1.0 / denom;
    let v = vb * inv;
    let w = vc * inv;
    (a + ab * v + ac * w, Feature::Face, V::new((1.0 - v - w).max(0.0), v, w))
}

fn closest_on_degenerate(p: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> (Vec3A, Feature) {
    let seg = |s: Vec3A, e: Vec3A| {
        let d = e - s;
        let l = d.dot(d);
        let t = if l > 0.0 { ((p - s).dot(d) / l).clamp(0.0, 1.0) } else { 0.0 };
        s + d * t
    };
    let cands = [(seg(a, b), Feature::Edge(0)), (seg(b, c), Feature::Edge(1)), (seg(c, a), Feature::Edge(2))];
    let mut best = cands[0];
    for c in &cands[1..] {
        if (c.0 - p).length_squared() < (best.0 - p).length_squared() {
            best = *c;
        }
    }
    best
}

/// The barycentric coordinates (u, v, w) of `q`, a point of triangle (a, b, c) on `feature`
/// (as [`closest_on_triangle`] returns them), so that q ≈ u·a + v·b + w·c: one-hot at a
/// corner, two coordinates on an edge, all three in the face (solved in f64 from the
/// triangle's Gram matrix). Each is in [0, 1] and they sum to 1 up to one rounding; on a
/// degenerate triangle the coordinates along its longest edge.
pub fn barycentric(q: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A, feature: Feature) -> glam::Vec3 {
    // Where q lies along segment s -> e, clamped.
    let along = |s: Vec3A, e: Vec3A| {
        let (d, t) = ((e - s).as_dvec3(), (q - s).as_dvec3());
        let l = d.length_squared();
        if l > 0.0 { (t.dot(d) / l).clamp(0.0, 1.0) as f32 } else { 0.0 }
    };
    let face = || {
        let (e0, e1, t) = ((b - a).as_dvec3(), (c - a).as_dvec3(), (q - a).as_dvec3());
        let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
        let (d20, d21) = (t.dot(e0), t.dot(e1));
        let det = d00 * d11 - d01 * d01;
        if det <= 0.0 || !det.is_finite() {
            return None;
        }
        let v = ((d11 * d20 - d01 * d21) / det).clamp(0.0, 1.0);
        let w = ((d00 * d21 - d01 * d20) / det).clamp(0.0, 1.0 - v);
        Some(glam::Vec3::new((1.0 - v - w) as f32, v as f32, w as f32))
    };
    let edge = |k: u8| {
        let (s, e) = [(a, b), (b, c), (c, a)][k as usize];
        let t = along(s, e);
        let mut out = [0.0f32; 3];
        out[k as usize] = 1.0 - t;
        out[(k as usize + 1) % 3] = t;
        glam::Vec3::from_array(out)
    };
    match feature {
        Feature::Vertex(k) => {
            let mut out = [0.0f32; 3];
            out[k as usize] = 1.0;
            glam::Vec3::from_array(out)
        }
        Feature::Edge(k) => edge(k),
        Feature::Face => face().unwrap_or_else(|| {
            // Collinear corners: the edge q was found on is the longest one.
            let l = [(b - a).length_squared(), (c - b).length_squared(), (a - c).length_squared()];
            edge((0..3).max_by(|&i, &j| l[i].total_cmp(&l[j])).unwrap_or(0) as u8)
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_of_a_right_triangle() {
        let (a, b, c) = (Vec3A::ZERO, Vec3A::X, Vec3A::Y);
        let cases = [
            (Vec3A::new(0.2, 0.2, 1.0), Vec3A::new(0.2, 0.2, 0.0), Feature::Face),
            (Vec3A::new(-1.0, -1.0, 0.0), a, Feature::Vertex(0)),
            (Vec3A::new(2.0, -0.5, 0.0), b, Feature::Vertex(1)),
            (Vec3A::new(-0.5, 3.0, 0.0), c, Feature::Vertex(2)),
            (Vec3A::new(0.5, -1.0, 0.3), Vec3A::new(0.5, 0.0, 0.0), Feature::Edge(0)),
            (Vec3A::new(1.0, 1.0, 0.0), Vec3A::new(0.5, 0.5, 0.0), Feature::Edge(1)),
            (Vec3A::new(-1.0, 0.5, 0.0), Vec3A::new(0.0, 0.5, 0.0), Feature::Edge(2)),
        ];
        for (p, q, f) in cases {
            let (got, gf) = closest_on_triangle(p, a, b, c);
            assert!((got - q).length() < 1e-6, "{p}: {got} vs {q}");
            assert_eq!(gf, f, "{p}");
        }
    }

    #[test]
    fn degenerate_triangle_is_a_segment() {
        let (q, _) = closest_on_triangle(Vec3A::new(0.5, 1.0, 0.0), Vec3A::ZERO, Vec3A::X, Vec3A::X * 2.0);
        assert!((q - Vec3A::new(0.5, 0.0, 0.0)).length() < 1e-6);
    }

    #[test]
    fn the_region_coordinates_are_the_solved_ones() {
        let (a, b, c) = (Vec3A::new(0.1, 0.2, 0.3), Vec3A::new(1.3, 0.1, -0.2), Vec3A::new(0.4, 1.1, 0.5));
        for k in 0..500 {
            let t = k as f32 * 0.37;
            let p = Vec3A::new(t.sin() * 2.0, (1.7 * t).cos() * 2.0, (0.3 * t).cos());
            let (q, f, w) = closest_with_barycentric(p, a, b, c);
            assert_eq!((q, f), closest_on_triangle(p, a, b, c));
            assert!((w - barycentric(q, a, b, c, f)).abs().max_element() < 1e-5, "{p}: {w}");
            assert!(w.min_element() >= 0.0 && (w.element_sum() - 1.0).abs() < 1e-6, "{w}");
        }
    }

    #[test]
    fn barycentric_coordinates_rebuild_the_point() {
        let (a, b, c) = (Vec3A::new(0.1, 0.2, 0.3), Vec3A::new(1.3, 0.1, -0.2), Vec3A::new(0.4, 1.1, 0.5));
        for k in 0..200 {
            let t = k as f32 * 0.73;
            let p = Vec3A::new(t.sin() * 2.0, (1.7 * t).cos() * 2.0, (0.3 * t).sin());
            let (q, f) = closest_on_triangle(p, a, b, c);
            let w = barycentric(q, a, b, c, f);
            assert!(w.min_element() >= 0.0 && (w.element_sum() - 1.0).abs() < 1e-6, "{w}");
            let back = a * w.x + b * w.y + c * w.z;
            assert!((back - q).length() < 1e-5, "{p}: {back} vs {q} ({f:?})");
        }
    }
}
