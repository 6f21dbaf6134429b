//! How fast the winding number can change near an open mesh: w's gradient is the Biot–Savart
//! field of the mesh's boundary curve (interior edges, traversed both ways, cancel), so
//! |∇w(p)| ≤ Σₑ |eₑ| / (4π dₑ(p)²) over the boundary edges e at distance dₑ. On a closed mesh
//! there are no such edges and w is constant off the surface. The occupancy grids use the bound
//! to decide whole cells and blocks of an open mesh's w > ½.

use crate::bvh::MeshBvh;
use glam::Vec3A;
use std::collections::HashMap;

/// The edges whose traversals by the triangles do not cancel (boundary, non-manifold or
/// inconsistently oriented ones), as (from, to, net number of traversals), matched by position.
pub fn boundary_edges(bvh: &MeshBvh) -> Vec<(Vec3A, Vec3A, f32)> {
    type Key = [u32; 3];
    let key = |p: Vec3A| -> Key { p.to_array().map(f32::to_bits) };
    let mut net: HashMap<(Key, Key), (Vec3A, Vec3A, i32)> = HashMap::new();
    for t in &bvh.triangles {
        for (p, q) in [(t.a, t.b), (t.b, t.c), (t.c, t.a)] {
            let (kp, kq) = (key(p), key(q));
            if kp == kq {
                continue;
            }
            let (k, e, s) = if kp < kq { ((kp, kq), (p, q), 1) } else { ((kq, kp), (q, p), -1) };
            net.entry(k).or_insert((e.0, e.1, 0)).2 += s;
        }
    }
    net.into_values().filter(|e| e.2 != 0).map(|(a, b, n)| (a, b, n.unsigned_abs() as f32)).collect()
}

/// `Some(w > ½)` when every value within `spread` of `w` is on the same side of ½.
#[inline]
pub fn clears_half(w: f32, spread: f32) -> Option<bool> {
    if w - spread > 0.5 {
        Some(true)
    } else if w + spread < 0.5 {
        Some(false)
    } else {
        None
    }
}

/// The bound on |∇w| anywhere within `radius` of `centre` from the boundary edges (+∞ when
/// one of them comes that close).
pub fn winding_slope(edges: &[(Vec3A, Vec3A, f32)], centre: Vec3A, radius: f32) -> f32 {
    let mut slope = 0.0;
    for &(a, b, weight) in edges {
        let d = segment_distance(centre, a, b) - radius;
        if d <= 0.0 {
            return f32::INFINITY;
        }
        slope += weight * (b - a).length() / (4.0 * std::f32::consts::PI * d * d);
    }
    slope
}

/// Distance from `p` to the segment [a, b].
fn segment_distance(p: Vec3A, a: Vec3A, b: Vec3A) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}
