//! The distance between two triangle meshes, B placed by a similarity transform, with a closest
//! pair of points and their triangles: best-first branch and bound over pairs of nodes of the
//! two trees, each pair bounded below by the gap between A's box and the world box of B's
//! (transformed) box, leaf pairs settled by [`triangle_distance`] in f64. Exact for the
//! triangles as placed (B's corners transformed in f32, as every collision path places them).

use super::triangle_distance::triangle_distance;
use crate::bvh::MeshBvh;
use crate::collide::placement::SimilarityTransform;
use glam::{DVec3, Vec3, Vec3A};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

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
    heap: BinaryHeap<Reverse<(u64, u32, u32)>>,
}

/// The distance between the surfaces of A (world frame) and B placed by `xf` (B-local to
/// world), with the witnesses; `None` when either tree is empty. Stops at the first pair at
/// distance 0 (touching or crossing surfaces).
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
    let world_box = |i: u32| {
        let n = &bn[i as usize];
        let (lo, hi) = (n.aabb.min, n.aabb.max);
        let (mut wlo, mut whi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for k in 0..8 {
            let c = Vec3A::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let w = xf.forward.transform_point3a(c);
            wlo = wlo.min(w);
            whi = whi.max(w);
        }
        // Rounding in the transform: widen by a hair so the bound stays a lower bound.
        let pad = Vec3A::splat(4.0 * f32::EPSILON * whi.abs().max(wlo.abs()).max_element());
        (wlo - pad, whi + pad)
    };
    let gap = |ia: u32, (blo, bhi): (Vec3A, Vec3A)| {
        let n = &an[ia as usize];
        let g = Vec3A::ZERO.max(n.aabb.min - bhi).max(blo - n.aabb.max);
        // f32 → f64 and down a hair: a lower bound on the true gap.
        (g.length() as f64 * (1.0 - 1e-6)).max(0.0)
    };
    let key = |d: f64| d.to_bits();
    let heap = &mut scratch.heap;
    heap.clear();
    heap.push(Reverse((key(gap(0, world_box(0))), 0, 0)));
    let mut best = MeshPairHit { distance: f64::INFINITY, a: Vec3::ZERO, b: Vec3::ZERO, triangle_a: 0, triangle_b: 0 };
    let corners_a = |t: usize| {
        let t = &a.triangles[t];
        [t.a, t.b, t.c].map(|v| DVec3::from(Vec3::from(v)))
    };
    let corners_b = |t: usize| {
        let t = &b.triangles[t];
        [t.a, t.b, t.c].map(|v| DVec3::from(Vec3::from(xf.forward.transform_point3a(v))))
    };
    while let Some(Reverse((lb, ia, ib))) = heap.pop() {
        if f64::from_bits(lb) >= best.distance {
            break;
        }
        let (na, nb) = (&an[ia as usize], &bn[ib as usize]);
        match (na.prim_count > 0, nb.prim_count > 0) {
            (true, true) => {
                for ta in na.first_index..na.first_index + na.prim_count {
                    let ca = corners_a(ta as usize);
                    for tb in nb.first_index..nb.first_index + nb.prim_count {
                        let r = triangle_distance(ca, corners_b(tb as usize));
                        if r.distance < best.distance {
                            best = MeshPairHit {
                                distance: r.distance,
                                a: r.a.as_vec3(),
                                b: r.b.as_vec3(),
                                triangle_a: a.triangle_ids[ta as usize],
                                triangle_b: b.triangle_ids[tb as usize],
                            };
                        }
                    }
                }
                if best.distance == 0.0 {
                    break;
                }
            }
            (a_leaf, b_leaf) => {
                // Open the larger box (or the only inner node).
                let size = |lo: Vec3A, hi: Vec3A| (hi - lo).length_squared();
                let open_a = !a_leaf
                    && (b_leaf || size(na.aabb.min, na.aabb.max) >= xf.scale.powi(2) * size(nb.aabb.min, nb.aabb.max));
                if open_a {
                    let wb = world_box(ib);
                    for c in [na.first_index, na.first_index + 1] {
                        let g = gap(c, wb);
                        if g < best.distance {
                            heap.push(Reverse((key(g), c, ib)));
                        }
                    }
                } else {
                    for c in [nb.first_index, nb.first_index + 1] {
                        let g = gap(ia, world_box(c));
                        if g < best.distance {
                            heap.push(Reverse((key(g), ia, c)));
                        }
                    }
                }
            }
        }
    }
    Some(best)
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
