//! Triangle–triangle intersection (Möller 1997, "A Fast Triangle-Triangle Intersection Test"),
//! in f64: each triangle against the other's plane, then the overlap of the two intervals on the
//! planes' common line; coplanar pairs by edge crossings and containment in 2D. Touching counts.

use glam::{DVec2, DVec3};

/// Whether triangles (a0, a1, a2) and (b0, b1, b2) share at least one point.
pub fn triangles_intersect(a: [DVec3; 3], b: [DVec3; 3]) -> bool {
    let nb = (b[1] - b[0]).cross(b[2] - b[0]);
    let da = a.map(|p| nb.dot(p - b[0]));
    if same_side(da) {
        return false;
    }
    let na = (a[1] - a[0]).cross(a[2] - a[0]);
    let db = b.map(|p| na.dot(p - a[0]));
    if same_side(db) {
        return false;
    }
    if da.iter().all(|&d| d == 0.0) || na.cross(nb).length_squared() == 0.0 {
        return coplanar(a, b, na);
    }
    let dir = na.cross(nb);
    // Project onto the largest axis of the line's direction (Möller's simplification).
    let axis = dir.abs().max_position();
    let (ia, ib) = (interval(a.map(|p| p[axis]), da), interval(b.map(|p| p[axis]), db));
    match (ia, ib) {
        (Some((a0, a1)), Some((b0, b1))) => a0 <= b1 && b0 <= a1,
        _ => false,
    }
}

/// All three distances strictly on one side of the plane.
fn same_side(d: [f64; 3]) -> bool {
    (d[0] > 0.0 && d[1] > 0.0 && d[2] > 0.0) || (d[0] < 0.0 && d[1] < 0.0 && d[2] < 0.0)
}

/// The interval where a triangle (projected coordinates `p`, signed plane distances `d`) meets the
/// other plane's line.
fn interval(p: [f64; 3], d: [f64; 3]) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |t: f64| {
        lo = lo.min(t);
        hi = hi.max(t);
    };
    for i in 0..3 {
        let j = (i + 1) % 3;
        if d[i] == 0.0 {
            take(p[i]);
        }
        if (d[i] < 0.0 && d[j] > 0.0) || (d[i] > 0.0 && d[j] < 0.0) {
            take(p[i] + (p[j] - p[i]) * d[i] / (d[i] - d[j]));
        }
    }
    (lo <= hi).then_some((lo, hi))
}

fn coplanar(a: [DVec3; 3], b: [DVec3; 3], n: DVec3) -> bool {
    // Drop the normal's largest axis.
    let k = n.abs().max_position();
    let (u, v) = ((k + 1) % 3, (k + 2) % 3);
    let p = |x: DVec3| DVec2::new(x[u], x[v]);
    let (a2, b2) = (a.map(p), b.map(p));
    for i in 0..3 {
        for j in 0..3 {
            if segments_intersect(a2[i], a2[(i + 1) % 3], b2[j], b2[(j + 1) % 3]) {
                return true;
            }
        }
    }
    point_in_triangle(a2[0], b2) || point_in_triangle(b2[0], a2)
}

fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

fn segments_intersect(p1: DVec2, p2: DVec2, q1: DVec2, q2: DVec2) -> bool {
    let (d1, d2) = (orient(q1, q2, p1), orient(q1, q2, p2));
    let (d3, d4) = (orient(p1, p2, q1), orient(p1, p2, q2));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    let on = |a: DVec2, b: DVec2, c: DVec2, d: f64| {
        d == 0.0 && c.x >= a.x.min(b.x) && c.x <= a.x.max(b.x) && c.y >= a.y.min(b.y) && c.y <= a.y.max(b.y)
    };
    on(q1, q2, p1, d1) || on(q1, q2, p2, d2) || on(p1, p2, q1, d3) || on(p1, p2, q2, d4)
}

fn point_in_triangle(p: DVec2, t: [DVec2; 3]) -> bool {
    let (d0, d1, d2) = (orient(t[0], t[1], p), orient(t[1], t[2], p), orient(t[2], t[0], p));
    (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(p: [[f64; 3]; 3]) -> [DVec3; 3] {
        p.map(DVec3::from_array)
    }

    #[test]
    fn crossing_separated_touching_coplanar() {
        let a = t([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]]);
        assert!(triangles_intersect(a, t([[0.5, 0.5, -1.0], [0.5, 0.5, 1.0], [1.5, 0.5, 0.0]])), "piercing");
        assert!(!triangles_intersect(a, t([[0.5, 0.5, 0.1], [0.5, 0.5, 1.0], [1.5, 0.5, 0.5]])), "above");
        assert!(
            !triangles_intersect(a, t([[3.0, 3.0, -1.0], [3.0, 3.0, 1.0], [4.0, 3.0, 0.0]])),
            "beside, crossing the plane"
        );
        assert!(
            triangles_intersect(a, t([[0.5, 0.5, 0.0], [0.5, 0.5, 1.0], [1.5, 0.5, 1.0]])),
            "vertex touching the face"
        );
        assert!(triangles_intersect(a, t([[1.0, 1.0, 0.0], [3.0, 1.0, 0.0], [1.0, 3.0, 0.0]])), "coplanar overlap");
        assert!(!triangles_intersect(a, t([[3.0, 0.0, 0.0], [4.0, 0.0, 0.0], [3.0, 1.0, 0.0]])), "coplanar apart");
        assert!(triangles_intersect(a, t([[0.2, 0.2, 0.0], [0.4, 0.2, 0.0], [0.2, 0.4, 0.0]])), "coplanar inside");
    }
}
