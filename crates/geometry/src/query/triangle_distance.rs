//! The distance between two triangles and a closest pair of points, in f64. Two disjoint
//! triangles are closest at a vertex of one and the face of the other or at an edge of each
//! (Ericson, Real-Time Collision Detection §5.1.9 for the segments); crossing triangles are at
//! distance 0, witnessed where an edge of one passes through the other (every crossing has such
//! a point: an end of the intersection segment, or for coplanar overlaps a vertex inside or two
//! edges crossing, which the vertex–face and edge–edge pairs already find at distance 0).

use glam::DVec3;

/// The closest points of two triangles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrianglePair {
    /// The distance between the triangles (0 when they touch or cross).
    pub distance: f64,
    /// The closest point on the first triangle.
    pub a: DVec3,
    /// The closest point on the second triangle.
    pub b: DVec3,
}

/// The distance between triangles `a` and `b` with a closest pair of points. Degenerate
/// triangles (segments, points) are handled as what they are.
pub fn triangle_distance(a: [DVec3; 3], b: [DVec3; 3]) -> TrianglePair {
    // Squared distances until the end.
    let mut best = TrianglePair { distance: f64::INFINITY, a: a[0], b: b[0] };
    let consider = |best: &mut TrianglePair, p: DVec3, q: DVec3| {
        let d = (p - q).length_squared();
        if d < best.distance {
            *best = TrianglePair { distance: d, a: p, b: q };
        }
    };
    for i in 0..3 {
        let (p0, p1) = (a[i], a[(i + 1) % 3]);
        for j in 0..3 {
            let (s, t) = segment_segment(p0, p1, b[j], b[(j + 1) % 3]);
            consider(&mut best, s, t);
        }
    }
    for &p in &a {
        consider(&mut best, p, closest_on_triangle(p, b));
    }
    for &q in &b {
        consider(&mut best, closest_on_triangle(q, a), q);
    }
    // Crossing needs overlapping boxes.
    let overlap = (0..3).all(|k| {
        let (alo, ahi) = (a[0][k].min(a[1][k]).min(a[2][k]), a[0][k].max(a[1][k]).max(a[2][k]));
        let (blo, bhi) = (b[0][k].min(b[1][k]).min(b[2][k]), b[0][k].max(b[1][k]).max(b[2][k]));
        alo <= bhi && blo <= ahi
    });
    if best.distance > 0.0 && overlap {
        for i in 0..3 {
            if let Some(x) = segment_through_triangle(a[i], a[(i + 1) % 3], b) {
                consider(&mut best, x, x);
            }
            if let Some(x) = segment_through_triangle(b[i], b[(i + 1) % 3], a) {
                consider(&mut best, x, x);
            }
        }
    }
    best.distance = best.distance.sqrt();
    best
}

/// The closest points of segments p0p1 and q0q1 (either may be a point).
pub fn segment_segment(p0: DVec3, p1: DVec3, q0: DVec3, q1: DVec3) -> (DVec3, DVec3) {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    if a == 0.0 && e == 0.0 {
        return (p0, q0);
    }
    let (s, t) = if a == 0.0 {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e == 0.0 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s = if denom > 0.0 { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p0 + d1 * s, q0 + d2 * t)
}

/// The closest point of triangle `t` to `p` (Ericson §5.1.5, in f64).
pub fn closest_on_triangle(p: DVec3, t: [DVec3; 3]) -> DVec3 {
    let [a, b, c] = t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom <= 0.0 || !denom.is_finite() {
        // A degenerate triangle: the nearest of its edges.
        let e = [(a, b), (b, c), (c, a)].map(|(u, v)| segment_segment(p, p, u, v).1);
        return e
            .into_iter()
            .min_by(|x, y| (*x - p).length_squared().total_cmp(&(*y - p).length_squared()))
            .unwrap_or(a);
    }
    a + ab * (vb / denom) + ac * (vc / denom)
}

/// Where segment p0p1 passes through triangle `t` (strictly crossing its plane), if it does.
fn segment_through_triangle(p0: DVec3, p1: DVec3, t: [DVec3; 3]) -> Option<DVec3> {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    let (s0, s1) = (n.dot(p0 - t[0]), n.dot(p1 - t[0]));
    if (s0 > 0.0) == (s1 > 0.0) || s0 == 0.0 || s1 == 0.0 {
        return None;
    }
    let x = p0 + (p1 - p0) * (s0 / (s0 - s1));
    // Inside when x is on the inner side of all three edges (within rounding: the point is a
    // witness, the distance it gives is 0 either way when the segment truly crosses).
    let inside = (0..3).all(|k| {
        let (u, v) = (t[k], t[(k + 1) % 3]);
        n.dot((v - u).cross(x - u)) >= 0.0
    });
    inside.then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [DVec3; 3] {
        [DVec3::from(a), DVec3::from(b), DVec3::from(c)]
    }

    #[test]
    fn parallel_triangles_apart() {
        let a = tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let b = tri([0.2, 0.2, 0.5], [1.0, 0.2, 0.5], [0.2, 1.0, 0.5]);
        let r = triangle_distance(a, b);
        assert!((r.distance - 0.5).abs() < 1e-12);
        assert!(((r.a - r.b).length() - r.distance).abs() < 1e-12);
    }

    #[test]
    fn crossing_triangles_are_at_zero() {
        let a = tri([-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]);
        let b = tri([0.0, 0.0, -1.0], [0.1, 0.0, 1.0], [0.0, 0.1, 1.0]);
        let r = triangle_distance(a, b);
        assert_eq!(r.distance, 0.0);
        assert!(r.a.z.abs() < 1e-12);
    }

    #[test]
    fn edges_crossed_like_an_x() {
        let a = tri([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
        let b = tri([0.0, -1.0, 0.3], [0.0, 1.0, 0.3], [0.0, 0.0, 1.0]);
        let r = triangle_distance(a, b);
        assert!((r.distance - 0.3).abs() < 1e-12);
        assert!((r.a - DVec3::ZERO).length() < 1e-12 && (r.b - DVec3::new(0.0, 0.0, 0.3)).length() < 1e-12);
    }

    #[test]
    fn symmetric_and_no_further_than_sampled_points() {
        let mut s = 3u64;
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..300 {
            let a = tri([r(), r(), r()], [r(), r(), r()], [r(), r(), r()]);
            let b = tri([r(), r(), r()], [r(), r(), r()], [r(), r(), r()]);
            let ab = triangle_distance(a, b);
            let ba = triangle_distance(b, a);
            assert!((ab.distance - ba.distance).abs() < 1e-12);
            // No pair of sampled points is closer than the answer.
            let point = |t: [DVec3; 3], u: f64, v: f64| {
                let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
                t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v
            };
            for _ in 0..50 {
                let p = point(a, r().abs(), r().abs());
                let q = point(b, r().abs(), r().abs());
                assert!((p - q).length() >= ab.distance - 1e-12);
            }
            assert!(((ab.a - ab.b).length() - ab.distance).abs() < 1e-9);
        }
    }
}
