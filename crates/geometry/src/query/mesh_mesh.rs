//! The distance between two triangle meshes, B placed by a similarity transform, with a closest
//! pair of points and their triangles: the two trees walked together with box-gap lower
//! bounds in both frames, pairs settled by [`triangle_distance`] in f64. Exact for the triangles as placed (B's
//! corners transformed in f32, as every collision path places them).

use super::point_mesh::closest_leaf;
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
/// same meshes allocate nothing. It also keeps the last query's witness triangles, whose
/// distance under the next placement bounds the answer from above before any node is opened
/// (the warm start of a physics step, where B has moved a little).
#[derive(Default)]
pub struct PairScratch {
    stack: Vec<(u32, u32, f32)>,
    /// The last answer's triangles, as leaf positions in A's and B's trees.
    last: Option<(u32, u32)>,
}

impl PairScratch {
    /// Forgets the last witnesses (the next query starts cold).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

/// A node's box, placed: centre and half extents in world coordinates (B's by the transform,
/// its half extents those of the rotated box's bounding box).
#[derive(Clone, Copy)]
struct Placed {
    centre: Vec3A,
    half: Vec3A,
}

/// The distance between the surfaces of A (world frame) and B placed by `xf` (B-local to
/// world), with the witnesses; `None` when either tree is empty. Stops at the first pair at
/// distance 0 (touching or crossing surfaces).
///
/// Both trees are walked together, depth first: a pair of nodes is dropped when a lower bound
/// of the distance between their boxes is at least the best distance so far. The bound is
/// the larger of two box gaps: A's box against the world box of B's placed box, and B's box
/// against the box of A's box taken into B's frame (times the scale), each a gap along three
/// axes that separate the true boxes, so never above their distance. The larger node is
/// opened, nearer child first; leaf pairs are settled triangle by triangle by
/// [`triangle_distance`] in f64 after a box and ball test. The search starts from the
/// distance of the last query's witness triangles when `scratch` holds them, else from the
/// triangles of A's closest point to B's centre and of B's closest point to that.
pub fn mesh_distance(
    a: &MeshBvh,
    b: &MeshBvh,
    xf: &SimilarityTransform,
    scratch: &mut PairScratch,
) -> Option<MeshPairHit> {
    let (an, bn) = (&a.bvh.nodes, &b.bvh.nodes);
    if an.is_empty() || bn.is_empty() || a.triangles.is_empty() || b.triangles.is_empty() {
        return None;
    }
    let mut best = MeshPairHit { distance: f64::INFINITY, a: Vec3::ZERO, b: Vec3::ZERO, triangle_a: 0, triangle_b: 0 };
    let corners_a = |t: u32| {
        let t = &a.triangles[t as usize];
        [t.a, t.b, t.c].map(|v| DVec3::from(Vec3::from(v)))
    };
    let corners_b = |t: u32| {
        let t = &b.triangles[t as usize];
        [t.a, t.b, t.c].map(|v| DVec3::from(Vec3::from(xf.forward.transform_point3a(v))))
    };
    let PairScratch { stack, last } = scratch;
    let mut witness = last.filter(|&(ta, tb)| (ta as usize) < a.triangles.len() && (tb as usize) < b.triangles.len());
    let seed = witness;
    let mut settle = |ta: u32, tb: u32, best: &mut MeshPairHit| {
        let d = triangle_distance(corners_a(ta), corners_b(tb));
        if d.distance < best.distance {
            *best = MeshPairHit {
                distance: d.distance,
                a: d.a.as_vec3(),
                b: d.b.as_vec3(),
                triangle_a: a.triangle_ids[ta as usize],
                triangle_b: b.triangle_ids[tb as usize],
            };
            witness = Some((ta, tb));
        }
    };
    if let Some((ta, tb)) = seed {
        settle(ta, tb, &mut best);
    } else {
        // Cold: the closest point of A to B's box centre and B's closest point to that: their
        // triangles bound the answer from above before the walk starts.
        let root = &bn[0];
        let q = xf.forward.transform_point3a((root.aabb.min + root.aabb.max) * 0.5);
        if let Some(on_a) = closest_leaf(a, q)
            && let Some(on_b) = closest_leaf(b, xf.inverse.transform_point3a(on_a.point()))
        {
            settle(on_a.leaf_triangle, on_b.leaf_triangle, &mut best);
        }
    }
    let fwd = xf.forward.matrix3;
    let (fwd_abs, inv_abs) = (abs3(fwd), abs3(xf.inverse.matrix3));
    let place_a = |i: u32| {
        let n = &an[i as usize];
        Placed { centre: (n.aabb.min + n.aabb.max) * 0.5, half: (n.aabb.max - n.aabb.min) * 0.5 }
    };
    let place_b = |i: u32| {
        let n = &bn[i as usize];
        let (c, h) = ((n.aabb.min + n.aabb.max) * 0.5, (n.aabb.max - n.aabb.min) * 0.5);
        Placed { centre: xf.forward.transform_point3a(c), half: fwd_abs * h }
    };
    // The lower bound of two placed boxes' distance. In B's frame A's box is the box of its
    // corners mapped back; B's own box there is its local box, whose half extents are the
    // placed ones' preimage: the gap there, times the scale, is the world distance bound.
    let bound = |pa: &Placed, ia: u32, pb: &Placed, ib: u32, best: f64| {
        // f32 rounding of the centres and extents: a relative margin on the coordinates.
        let slack = 1e-5
            * (pa.centre.abs().max_element()
                + pb.centre.abs().max_element()
                + pa.half.max_element()
                + pb.half.max_element());
        let world = ((pa.centre - pb.centre).abs() - pa.half - pb.half).max(Vec3A::ZERO).length() - slack;
        if world as f64 >= best {
            // Dropped by the world gap alone: B's frame need not be consulted.
            return world;
        }
        let nb = &bn[ib as usize];
        let (cb, hb) = ((nb.aabb.min + nb.aabb.max) * 0.5, (nb.aabb.max - nb.aabb.min) * 0.5);
        let na = &an[ia as usize];
        let ca = xf.inverse.transform_point3a((na.aabb.min + na.aabb.max) * 0.5);
        let ha = inv_abs * ((na.aabb.max - na.aabb.min) * 0.5);
        let local = ((ca - cb).abs() - ha - hb).max(Vec3A::ZERO).length() * xf.scale - slack;
        world.max(local).max(0.0)
    };
    stack.clear();
    stack.push((0, 0, 0.0));
    while let Some((ia, ib, lower)) = stack.pop() {
        if lower as f64 >= best.distance {
            continue;
        }
        let (na, nb) = (&an[ia as usize], &bn[ib as usize]);
        if na.prim_count > 0 && nb.prim_count > 0 {
            leaf_pair(a, b, xf, ia, ib, &mut best, &mut settle);
            if best.distance == 0.0 {
                break;
            }
            continue;
        }
        let (pa, pb) = (place_a(ia), place_b(ib));
        // Open the node with the larger placed box (a leaf cannot be opened).
        let open_a = nb.prim_count > 0 || (na.prim_count == 0 && pa.half.length_squared() >= pb.half.length_squared());
        let pairs = if open_a {
            let (l, r) = (na.first_index, na.first_index + 1);
            let (ql, qr) = (place_a(l), place_a(r));
            [(l, ib, bound(&ql, l, &pb, ib, best.distance)), (r, ib, bound(&qr, r, &pb, ib, best.distance))]
        } else {
            let (l, r) = (nb.first_index, nb.first_index + 1);
            let (ql, qr) = (place_b(l), place_b(r));
            [(ia, l, bound(&pa, ia, &ql, l, best.distance)), (ia, r, bound(&pa, ia, &qr, r, best.distance))]
        };
        let [near, far] = if pairs[0].2 <= pairs[1].2 { pairs } else { [pairs[1], pairs[0]] };
        for p in [far, near] {
            if (p.2 as f64) < best.distance {
                stack.push(p);
            }
        }
    }
    *last = witness;
    Some(best)
}

/// |m| entry by entry: maps a box's half extents to those of its image's bounding box.
fn abs3(m: glam::Mat3A) -> glam::Mat3A {
    glam::Mat3A::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs())
}

/// Every triangle pair of leaves `ia` (A) and `ib` (B) that a box and ball test cannot rule
/// out, settled by `settle`.
fn leaf_pair(
    a: &MeshBvh,
    b: &MeshBvh,
    xf: &SimilarityTransform,
    ia: u32,
    ib: u32,
    best: &mut MeshPairHit,
    settle: &mut impl FnMut(u32, u32, &mut MeshPairHit),
) {
    let (na, nb) = (&a.bvh.nodes[ia as usize], &b.bvh.nodes[ib as usize]);
    for tb in nb.first_index..nb.first_index + nb.prim_count {
        let t = &b.triangles[tb as usize];
        let cb = [t.a, t.b, t.c].map(|v| xf.forward.transform_point3a(v));
        let (blo, bhi) = (cb[0].min(cb[1]).min(cb[2]), cb[0].max(cb[1]).max(cb[2]));
        let bc = (cb[0] + cb[1] + cb[2]) / 3.0;
        let br = cb.iter().map(|v| (*v - bc).length()).fold(0.0, f32::max);
        let nb = (cb[1] - cb[0]).cross(cb[2] - cb[0]);
        for ta in na.first_index..na.first_index + na.prim_count {
            let t = &a.triangles[ta as usize];
            let ca = [t.a, t.b, t.c];
            let (alo, ahi) = (ca[0].min(ca[1]).min(ca[2]), ca[0].max(ca[1]).max(ca[2]));
            let ac = (ca[0] + ca[1] + ca[2]) / 3.0;
            let ar = ca.iter().map(|v| (*v - ac).length()).fold(0.0, f32::max);
            // Most pairs of two leaves are farther apart than the best: boxes and balls first,
            // in f32 with a margin for its rounding.
            let gap = Vec3A::ZERO.max(alo - bhi).max(blo - ahi).length().max((ac - bc).length() - ar - br);
            let slack = 1e-5 * (ac.abs().max_element() + bc.abs().max_element() + ar + br);
            let reach = best.distance as f32 + slack;
            if gap >= reach {
                continue;
            }
            // Then the gaps of the two triangles' projections on each one's normal and on the
            // line of their centroids: each bounds their distance from below.
            let gap_along = |axis: Vec3A| {
                let len = axis.length();
                if len == 0.0 {
                    return 0.0;
                }
                let pa = [ca[0].dot(axis), ca[1].dot(axis), ca[2].dot(axis)];
                let pb = [cb[0].dot(axis), cb[1].dot(axis), cb[2].dot(axis)];
                let (alo, ahi) = (pa[0].min(pa[1]).min(pa[2]), pa[0].max(pa[1]).max(pa[2]));
                let (blo, bhi) = (pb[0].min(pb[1]).min(pb[2]), pb[0].max(pb[1]).max(pb[2]));
                (blo - ahi).max(alo - bhi) / len
            };
            let na = (ca[1] - ca[0]).cross(ca[2] - ca[0]);
            if gap_along(na) >= reach || gap_along(nb) >= reach || gap_along(bc - ac) >= reach {
                continue;
            }
            settle(ta, tb, best);
            if best.distance == 0.0 {
                return;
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
