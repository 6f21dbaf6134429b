//! The distance between two triangle meshes, B placed by a similarity transform, with a closest
//! pair of points and their triangles: the two four-wide trees walked together, four children
//! at a time bounded by their axis-aligned and oriented boxes against the other subtree's, pairs
//! settled by [`triangle_distance`] in f64. Exact for the triangles as placed (B's corners
//! transformed in f32, as every collision path places them).

use super::point_mesh::{closest_leaf, closest_point_from};
use super::triangle_distance::triangle_distance;
use crate::bvh::MeshBvh;
use crate::bvh::wide4::{Bvh4, LEAF_BIT, Node4};
use crate::collide::placement::SimilarityTransform;
use glam::{Affine3A, DVec3, Mat3A, Vec3, Vec3A, Vec4};

/// The closest pair of two meshes' surfaces.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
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

/// A child slot of a wide node, `node << 2 | lane`, or [`ROOT`]: the walk's handle on a subtree,
/// whose boxes are in its parent's lanes.
const ROOT: u32 = u32::MAX;

/// Half sizes are clamped to this, so that a box with none (+∞) multiplies without NaNs and
/// still bounds nothing.
const HUGE: f32 = 1e30;

/// A subtree's two boxes in one frame: axis-aligned (centre, half sizes) and oriented (centre,
/// axes as rows, half sizes at most [`HUGE`]).
#[derive(Clone, Copy)]
struct Boxes {
    centre: Vec3A,
    half: Vec3A,
    o_centre: Vec3A,
    o_axes: Mat3A,
    o_half: Vec3A,
}

impl Boxes {
    /// The boxes of `slot` in its tree's frame; `None` for the root (no box: it bounds nothing).
    fn of(w: &Bvh4, slot: u32) -> Option<Boxes> {
        if slot == ROOT {
            return None;
        }
        let (n, l) = (&w.nodes[(slot >> 2) as usize], (slot & 3) as usize);
        let v = |x: &[Vec4; 3]| Vec3A::new(x[0][l], x[1][l], x[2][l]);
        let (min, max) = (v(&n.min), v(&n.max));
        let row = |r: usize| v(&n.axes[r]);
        Some(Boxes {
            centre: (min + max) * 0.5,
            half: (max - min) * 0.5,
            o_centre: v(&n.centre),
            o_axes: Mat3A::from_cols(row(0), row(1), row(2)).transpose(),
            o_half: v(&n.half).min(Vec3A::splat(HUGE)),
        })
    }

    /// The boxes' images under the similarity `m` = rotation × `scale` (+ translation), given
    /// `abs_linear` (|m's linear part| entry by entry) and `rot_t` (the rotation's transpose):
    /// the axis-aligned box's image's bounding box, the oriented box exactly.
    fn mapped(&self, m: &Affine3A, abs_linear: &Mat3A, rot_t: &Mat3A, scale: f32) -> Boxes {
        Boxes {
            centre: m.transform_point3a(self.centre),
            half: *abs_linear * self.half,
            o_centre: m.transform_point3a(self.o_centre),
            o_axes: self.o_axes * *rot_t,
            o_half: (self.o_half * scale).min(Vec3A::splat(HUGE)),
        }
    }

    /// Squared half diagonal of the axis-aligned box: which of a pair to open.
    fn size(b: &Option<Boxes>) -> f32 {
        b.map_or(f32::INFINITY, |b| b.half.length_squared())
    }
}

/// Squared lower bounds of the distance from each child of `node` to the subtree boxed by `o`
/// (in the node's frame): the largest of the gap between the axis-aligned boxes, the gap in
/// each child's oriented frame and the gap in `o`'s oriented frame. Each is the distance of two
/// boxes aligned in one frame, each bounding one side, so never above the true distance.
/// Unused lanes are +∞.
#[inline(always)]
fn lane_bounds_squared(node: &Node4, o: &Boxes) -> Vec4 {
    let s = Vec4::splat;
    let zero = Vec4::ZERO;
    let (lo, hi) = (o.centre - o.half, o.centre + o.half);
    let mut aabb = zero;
    for k in 0..3 {
        let g = (s(lo[k]) - node.max[k]).max(node.min[k] - s(hi[k])).max(zero);
        aabb += g * g;
    }
    let d = [s(o.o_centre.x) - node.centre[0], s(o.o_centre.y) - node.centre[1], s(o.o_centre.z) - node.centre[2]];
    let half = [node.half[0].min(s(HUGE)), node.half[1].min(s(HUGE)), node.half[2].min(s(HUGE))];
    let o_rows = [o.o_axes.row(0), o.o_axes.row(1), o.o_axes.row(2)];
    // |M|, M[r][k] = child axis r · o's axis k, shared by both oriented bounds.
    let mut m_abs = [[zero; 3]; 3];
    let mut child_frame = zero;
    for (r, row) in node.axes.iter().enumerate() {
        let delta = row[0] * d[0] + row[1] * d[1] + row[2] * d[2];
        let mut reach = half[r];
        for (k, ok) in o_rows.iter().enumerate() {
            let m = (row[0] * s(ok.x) + row[1] * s(ok.y) + row[2] * s(ok.z)).abs();
            m_abs[r][k] = m;
            reach += m * s(o.o_half[k]);
        }
        let g = (delta.abs() - reach).max(zero);
        child_frame += g * g;
    }
    let mut o_frame = zero;
    for (k, ok) in o_rows.iter().enumerate() {
        let delta = s(ok.x) * d[0] + s(ok.y) * d[1] + s(ok.z) * d[2];
        let reach = s(o.o_half[k]) + m_abs[0][k] * half[0] + m_abs[1][k] * half[1] + m_abs[2][k] * half[2];
        let g = (delta.abs() - reach).max(zero);
        o_frame += g * g;
    }
    aabb.max(child_frame).max(o_frame)
}

/// Squared distance from each child's axis-aligned box centre to that of `o`: the walk's visit
/// order only, never a bound (unused lanes give NaN; the walk skips them).
#[inline(always)]
fn centre_gaps_squared(node: &Node4, o: &Boxes) -> Vec4 {
    let mut c = Vec4::ZERO;
    for k in 0..3 {
        let g = (node.min[k] + node.max[k]) * 0.5 - Vec4::splat(o.centre[k]);
        c += g * g;
    }
    c
}

/// The distance between the surfaces of A (world frame) and B placed by `xf` (B-local to
/// world), with the witnesses; `None` when either tree is empty. Stops at the first pair at
/// distance 0 (touching or crossing surfaces).
///
/// Both four-wide trees are walked together, depth first: a pair of subtrees is dropped when a
/// lower bound of the distance between their boxes is at least the best distance so far. The
/// larger of the two (by its axis-aligned box) is opened and its four children bounded at once
/// against the other's boxes, taken into the opened tree's frame (A's boxes into B's by the
/// inverse placement, the bound then times the scale): the largest of the axis-aligned gap and
/// the gaps in either box's oriented frame ([`lane_bounds_squared`]), less a margin for f32
/// rounding. Children whose box centres are nearest the other's go first; leaf pairs are
/// settled triangle by triangle by [`triangle_distance`] in f64 after box, ball and
/// projection tests. The search starts from the distance of the last query's witness triangles
/// when `scratch` holds them, else from the triangles of A's closest point to B's centre and of
/// B's closest point to that, improved by alternating projections between the surfaces.
pub fn mesh_distance(
    a: &MeshBvh,
    b: &MeshBvh,
    xf: &SimilarityTransform,
    scratch: &mut PairScratch,
) -> Option<MeshPairHit> {
    let (aw, bw) = (&a.wide, &b.wide);
    if a.bvh.nodes.is_empty() || b.bvh.nodes.is_empty() || a.triangles.is_empty() || b.triangles.is_empty() {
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
        // triangles bound the answer from above before the walk starts. Then projections from
        // one surface onto the other in turn, while each round brings the pair nearer by a
        // tenth: apart they soon settle on a locally closest pair, and where the surfaces cross
        // they walk to the crossing, whose pair at distance 0 ends the search before any node
        // is opened (otherwise, with every box overlapping, the walk has no bound to steer by).
        const ROUNDS: usize = 8;
        let root = &b.bvh.nodes[0];
        let q = xf.forward.transform_point3a((root.aabb.min + root.aabb.max) * 0.5);
        if let Some(mut on_a) = closest_leaf(a, q)
            && let Some(mut on_b) = closest_leaf(b, xf.inverse.transform_point3a(on_a.point()))
        {
            settle(on_a.leaf_triangle, on_b.leaf_triangle, &mut best);
            // Each search starts from the last one's triangle, which bounds it tightly where
            // the projections have almost stopped moving.
            for _ in 0..ROUNDS {
                let before = best.distance;
                on_a = closest_point_from(a, xf.forward.transform_point3a(on_b.point()).into(), on_a.leaf_triangle);
                on_b = closest_point_from(b, xf.inverse.transform_point3a(on_a.point()).into(), on_b.leaf_triangle);
                settle(on_a.leaf_triangle, on_b.leaf_triangle, &mut best);
                if best.distance == 0.0 || best.distance > 0.9 * before {
                    break;
                }
            }
        }
    }
    let (fwd, inv) = (&xf.forward, &xf.inverse);
    let (fwd_abs, inv_abs) = (abs3(fwd.matrix3), abs3(inv.matrix3));
    // The rotation R = forward / scale: B's axes go to world by Rᵀ on the right, A's back by R.
    let rot = fwd.matrix3 * (1.0 / xf.scale);
    let rot_t = rot.transpose();
    // f32 rounding of the boxes, their placement and the bounds: a margin relative to the
    // largest world coordinate either mesh reaches.
    let b_reach = fwd.translation.abs().max_element() + 2.0 * xf.scale * b.extent;
    let slack = 1e-5 * (a.extent + b_reach);
    let child = |w: &Bvh4, slot: u32| {
        if slot == ROOT {
            (w.root, w.root_count)
        } else {
            let n = &w.nodes[(slot >> 2) as usize];
            (n.child[(slot & 3) as usize], n.count[(slot & 3) as usize])
        }
    };
    stack.clear();
    stack.push((ROOT, ROOT, 0.0));
    while let Some((sa, sb, lower)) = stack.pop() {
        if lower as f64 >= best.distance {
            continue;
        }
        let ((ra, ca), (rb, cb)) = (child(aw, sa), child(bw, sb));
        let (leaf_a, leaf_b) = (ra & LEAF_BIT != 0, rb & LEAF_BIT != 0);
        if leaf_a && leaf_b {
            leaf_pair(a, b, xf, (ra & !LEAF_BIT, ca), (rb & !LEAF_BIT, cb), &mut best, &mut settle);
            if best.distance == 0.0 {
                break;
            }
            continue;
        }
        let box_a = Boxes::of(aw, sa);
        let box_b = Boxes::of(bw, sb).map(|x| x.mapped(fwd, &fwd_abs, &rot_t, xf.scale));
        // Open the larger subtree (a leaf cannot be opened).
        let open_a = leaf_b || (!leaf_a && Boxes::size(&box_a) >= Boxes::size(&box_b));
        let (node, other, scale) = if open_a {
            (&aw.nodes[ra as usize], box_b, 1.0)
        } else {
            let to_b = box_a.map(|x| x.mapped(inv, &inv_abs, &rot, 1.0 / xf.scale));
            (&bw.nodes[rb as usize], to_b, xf.scale)
        };
        let (d2, near) =
            other.map_or((Vec4::ZERO, Vec4::ZERO), |o| (lane_bounds_squared(node, &o), centre_gaps_squared(node, &o)));
        let mut kids = [(f32::INFINITY, 0u32, 0.0f32); 4];
        let mut n = 0;
        for lane in 0..4 {
            let bound = d2[lane].sqrt() * scale - slack;
            if node.child[lane] != u32::MAX && (bound as f64) < best.distance {
                kids[n] = (bound, lane as u32, near[lane]);
                n += 1;
            }
        }
        // Nearest centres last on the stack, so first off it: where boxes overlap (touching and
        // crossing surfaces) the lower bounds are all about 0 and order nothing, while the
        // subtrees nearest the other's middle hold its closest (or crossing) triangles most
        // often, and the sooner those are met the more the bound prunes.
        kids[..n].sort_unstable_by(|x, y| y.2.total_cmp(&x.2));
        let opened = if open_a { ra } else { rb };
        for &(bound, lane, _) in &kids[..n] {
            let slot = opened << 2 | lane;
            stack.push(if open_a { (slot, sb, bound) } else { (sa, slot, bound) });
        }
    }
    *last = witness;
    Some(best)
}

/// |m| entry by entry: maps a box's half extents to those of its image's bounding box.
fn abs3(m: glam::Mat3A) -> glam::Mat3A {
    glam::Mat3A::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs())
}

/// A triangle in the world with what the pair tests need: its box, a ball around it, its
/// (unnormalised) normal and its corners' offset along it.
#[derive(Clone, Copy)]
struct Tri {
    corners: [Vec3A; 3],
    lo: Vec3A,
    hi: Vec3A,
    centre: Vec3A,
    radius: f32,
    normal: Vec3A,
    /// 1 / |normal| (0 for a degenerate triangle: its plane bounds nothing).
    inv_len: f32,
    /// normal · the first corner.
    offset: f32,
}

impl Tri {
    fn new(c: [Vec3A; 3]) -> Tri {
        let centre = (c[0] + c[1] + c[2]) / 3.0;
        let normal = (c[1] - c[0]).cross(c[2] - c[0]);
        let len = normal.length();
        Tri {
            corners: c,
            lo: c[0].min(c[1]).min(c[2]),
            hi: c[0].max(c[1]).max(c[2]),
            centre,
            radius: c.iter().map(|v| (*v - centre).length()).fold(0.0, f32::max),
            normal,
            inv_len: if len > 0.0 { 1.0 / len } else { 0.0 },
            offset: normal.dot(c[0]),
        }
    }

    /// How far `other` lies beyond this triangle's plane on either side (a lower bound of
    /// their distance; ≤ 0 where it reaches the plane).
    #[inline(always)]
    fn plane_gap(&self, other: &Tri) -> f32 {
        let p = other.corners.map(|v| self.normal.dot(v) - self.offset);
        let (lo, hi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
        lo.max(-hi) * self.inv_len
    }
}

/// Leaves hold at most this many triangles at a time here (longer ones are taken in chunks).
const CHUNK: usize = 8;

/// Every triangle pair of two leaves (A's and B's leaf-order ranges: first and count) that box,
/// ball, plane and projection tests cannot rule out, settled by `settle`.
fn leaf_pair(
    a: &MeshBvh,
    b: &MeshBvh,
    xf: &SimilarityTransform,
    (first_a, count_a): (u32, u32),
    (first_b, count_b): (u32, u32),
    best: &mut MeshPairHit,
    settle: &mut impl FnMut(u32, u32, &mut MeshPairHit),
) {
    let gather = |first: u32,
                  count: u32,
                  place: &dyn Fn(Vec3A) -> Vec3A,
                  out: &mut [Tri; CHUNK],
                  tris: &[crate::bvh::LeafTriangle]| {
        for (k, t) in tris[first as usize..(first + count) as usize].iter().enumerate() {
            out[k] = Tri::new([t.a, t.b, t.c].map(place));
        }
    };
    let none = Tri::new([Vec3A::ZERO; 3]);
    let (mut ta, mut tb) = ([none; CHUNK], [none; CHUNK]);
    let place_b = |v: Vec3A| xf.forward.transform_point3a(v);
    for fb in (first_b..first_b + count_b).step_by(CHUNK) {
        let nb = (first_b + count_b - fb).min(CHUNK as u32);
        gather(fb, nb, &place_b, &mut tb, &b.triangles);
        for fa in (first_a..first_a + count_a).step_by(CHUNK) {
            let na = (first_a + count_a - fa).min(CHUNK as u32);
            gather(fa, na, &|v| v, &mut ta, &a.triangles);
            for (ib, tb) in tb[..nb as usize].iter().enumerate() {
                for (ia, ta) in ta[..na as usize].iter().enumerate() {
                    // Most pairs of two leaves are farther apart than the best: boxes and balls
                    // first, in f32 with a margin for its rounding.
                    let gap = Vec3A::ZERO
                        .max(ta.lo - tb.hi)
                        .max(tb.lo - ta.hi)
                        .length()
                        .max((ta.centre - tb.centre).length() - ta.radius - tb.radius);
                    let slack =
                        1e-5 * (ta.centre.abs().max_element() + tb.centre.abs().max_element() + ta.radius + tb.radius);
                    let reach = best.distance as f32 + slack;
                    if gap >= reach || ta.plane_gap(tb) >= reach || tb.plane_gap(ta) >= reach {
                        continue;
                    }
                    // Then their projections on the line of their centres.
                    let axis = tb.centre - ta.centre;
                    let len = axis.length();
                    if len > 0.0 {
                        let pa = ta.corners.map(|v| v.dot(axis));
                        let pb = tb.corners.map(|v| v.dot(axis));
                        if pb[0].min(pb[1]).min(pb[2]) - pa[0].max(pa[1]).max(pa[2]) >= reach * len {
                            continue;
                        }
                    }
                    settle(fa + ia as u32, fb + ib as u32, best);
                    if best.distance == 0.0 {
                        return;
                    }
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
