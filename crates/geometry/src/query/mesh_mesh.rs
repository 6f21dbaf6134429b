//! The distance between two triangle meshes, B placed by a similarity transform, with a closest
//! pair of points and their triangles: B's tree pruned by A's exact distance at its nodes'
//! centres (distance is 1-Lipschitz), B's surviving triangles each searched against A's tree,
//! pairs settled by [`triangle_distance`] in f64. Exact for the triangles as placed (B's
//! corners transformed in f32, as every collision path places them).

use super::triangle_distance::triangle_distance;
use crate::bvh::MeshBvh;
use crate::collide::placement::SimilarityTransform;
use glam::{DVec3, Vec3, Vec3A};

/// The closest pair of two meshes' surfaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshPairHit {
    /// The distance between the surfaces (0 where they touch or cross).
    pub distance: f64,
    /// The closest point on A (world).
    pub a: Vec3,
    /// The closest point on B (world).
    pub b: Vec3,
    /// A's triangle holding `a` (mesh index).
    pub triangle_a: u32,
    /// B's triangle holding `b` (mesh index).
    pub triangle_b: u32,
}

/// Reusable storage for [`mesh_distance`]: once it has grown to a query's needs, queries of the
/// same meshes allocate nothing.
#[derive(Default)]
pub struct PairScratch {
    b_stack: Vec<u32>,
    a_stack: Vec<u32>,
}

/// The distance between the surfaces of A (world frame) and B placed by `xf` (B-local to
/// world), with the witnesses; `None` when either tree is empty. Stops at the first pair at
/// distance 0 (touching or crossing surfaces).
///
/// B's tree is walked top down; a node whose ball (its box's centre c and half diagonal r,
/// placed) has d_A(c) − r at least the best distance so far is dropped, d_A by the exact
/// closest-point search of A's tree (bounded, so it stops early). Each triangle of a leaf that
/// survives is searched against A's tree, A's boxes bounding the distance from below, and
/// settled triangle pair by triangle pair by [`triangle_distance`].
pub fn mesh_distance(
    a: &MeshBvh,
    b: &MeshBvh,
    xf: &SimilarityTransform,
    scratch: &mut PairScratch,
) -> Option<MeshPairHit> {
    let (an, bn) = (&a.bvh.nodes, &b.bvh.nodes);
    if an.is_empty() || bn.is_empty() {
        return None;
    }
    let mut best = MeshPairHit { distance: f64::INFINITY, a: Vec3::ZERO, b: Vec3::ZERO, triangle_a: 0, triangle_b: 0 };
    let corners_b = |t: usize| {
        let t = &b.triangles[t];
        [t.a, t.b, t.c].map(|v| DVec3::from(Vec3::from(xf.forward.transform_point3a(v))))
    };
    let PairScratch { b_stack, a_stack } = scratch;
    b_stack.clear();
    b_stack.push(0);
    while let Some(ib) = b_stack.pop() {
        let nb = &bn[ib as usize];
        let centre = xf.forward.transform_point3a((nb.aabb.min + nb.aabb.max) * 0.5);
        let radius =
            0.5 * (nb.aabb.max - nb.aabb.min).length() * xf.scale * (1.0 + 1e-5) + 1e-6 * centre.abs().max_element();
        // Only a surface point of A within best + radius of the centre can bring anything in
        // this node closer than `best`.
        let reach = (best.distance as f32 + radius) * (1.0 + 1e-6);
        let Some(hit) = super::point_mesh::closest_point(a, centre.into(), reach) else { continue };
        if ((hit.distance - radius) as f64) * (1.0 - 1e-6) >= best.distance {
            continue;
        }
        if nb.prim_count == 0 {
            // The child nearer A last, so that it is taken first.
            let (l, r) = (nb.first_index, nb.first_index + 1);
            let near = |i: u32| {
                let n = &bn[i as usize];
                (xf.forward.transform_point3a((n.aabb.min + n.aabb.max) * 0.5) - Vec3A::from(hit.point))
                    .length_squared()
            };
            if near(l) <= near(r) {
                b_stack.extend([r, l]);
            } else {
                b_stack.extend([l, r]);
            }
            continue;
        }
        for tb in nb.first_index..nb.first_index + nb.prim_count {
            let cb = corners_b(tb as usize);
            triangle_to_mesh(a, &cb, b.triangle_ids[tb as usize], a_stack, &mut best);
            if best.distance == 0.0 {
                return Some(best);
            }
        }
    }
    Some(best)
}

/// Lowers `best` to the distance between triangle `tri` (world, B's triangle `id`) and A's
/// surface where that is closer.
fn triangle_to_mesh(a: &MeshBvh, tri: &[DVec3; 3], id: u32, stack: &mut Vec<u32>, best: &mut MeshPairHit) {
    let (tlo, thi) = (tri[0].min(tri[1]).min(tri[2]), tri[0].max(tri[1]).max(tri[2]));
    let centroid = (tri[0] + tri[1] + tri[2]) / 3.0;
    let radius = tri.iter().map(|v| (*v - centroid).length()).fold(0.0, f64::max);
    let gap = |lo: DVec3, hi: DVec3| DVec3::ZERO.max(lo - thi).max(tlo - hi).length() * (1.0 - 1e-9);
    let an = &a.bvh.nodes;
    stack.clear();
    stack.push(0);
    while let Some(i) = stack.pop() {
        let n = &an[i as usize];
        let (lo, hi) = (DVec3::from(Vec3::from(n.aabb.min)), DVec3::from(Vec3::from(n.aabb.max)));
        if gap(lo, hi) >= best.distance {
            continue;
        }
        if n.prim_count == 0 {
            stack.extend([n.first_index, n.first_index + 1]);
            continue;
        }
        for ta in n.first_index..n.first_index + n.prim_count {
            let t = &a.triangles[ta as usize];
            let ca = [t.a, t.b, t.c].map(|v| DVec3::from(Vec3::from(v)));
            let (alo, ahi) = (ca[0].min(ca[1]).min(ca[2]), ca[0].max(ca[1]).max(ca[2]));
            let c = (ca[0] + ca[1] + ca[2]) / 3.0;
            let r = ca.iter().map(|v| (*v - c).length()).fold(0.0, f64::max);
            // The triangles' boxes and balls first: most pairs of a leaf are farther.
            if gap(alo, ahi).max(((c - centroid).length() - r - radius) * (1.0 - 1e-9)) >= best.distance {
                continue;
            }
            let d = triangle_distance(ca, *tri);
            if d.distance < best.distance {
                *best = MeshPairHit {
                    distance: d.distance,
                    a: d.a.as_vec3(),
                    b: d.b.as_vec3(),
                    triangle_a: a.triangle_ids[ta as usize],
                    triangle_b: id,
                };
                if d.distance == 0.0 {
                    return;
                }
            }
        }
    }
}

/// [`mesh_distance`] by brute force over every pair of triangles (tests and small meshes).
pub fn mesh_distance_brute(a: &crate::Mesh, b: &crate::Mesh, xf: &SimilarityTransform) -> MeshPairHit {
    let mut best = MeshPairHit { distance: f64::INFINITY, a: Vec3::ZERO, b: Vec3::ZERO, triangle_a: 0, triangle_b: 0 };
    let bw: Vec<[DVec3; 3]> = (0..b.triangle_count())
        .map(|t| b.corners(t).map(|v| DVec3::from(Vec3::from(xf.forward.transform_point3a(v.into())))))
        .collect();
    for ta in 0..a.triangle_count() {
        let ca = a.corners(ta).map(|v| v.as_dvec3());
        for (tb, cb) in bw.iter().enumerate() {
            let r = triangle_distance(ca, *cb);
            if r.distance < best.distance {
                best = MeshPairHit {
                    distance: r.distance,
                    a: r.a.as_vec3(),
                    b: r.b.as_vec3(),
                    triangle_a: ta as u32,
                    triangle_b: tb as u32,
                };
            }
        }
    }
    best
}
