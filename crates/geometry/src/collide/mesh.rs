//! The mesh method: vertices of B inside A and of A inside B through each mesh's BVH (parity on
//! closed meshes, winding numbers on open ones), and a BVH-against-BVH triangle–triangle test
//! for contacts with no vertex inside (two thin blades crossing).
//!
//! B keeps its BVH in its own frame: A's vertices are taken into B's frame by the inverse
//! placement and B's boxes into A's frame by the forward one, so moving B rebuilds nothing.
//!
//! What makes a query cheap: each closed mesh has an [`Occupancy`](crate::occupancy::Occupancy)
//! grid, so only vertices in cells the other's surface passes through cast rays; A's vertices
//! sit in a [`PointGrid`], so only those near B's box are visited; and the triangle–triangle
//! descent is skipped when a connected component of either mesh has vertices both inside and
//! outside the other, closed one, since its edges then cross the other's surface.

use super::broad_phase_with;
use super::tri_tri::triangles_intersect;
use crate::bvh::MeshBvh;
use crate::distance::MeshDistance;
use crate::mesh::Mesh;
use crate::placement::{Placement, RigidTransform};
use crate::point_grid::PointGrid;
use crate::sign::SignMethod;
use crate::union_find::UnionFind;
use glam::{DVec3, Vec3, Vec3A};
use rayon::prelude::*;

/// What the mesh method found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshContact {
    /// Whether A's box and B's moved box overlap (nothing else is computed when not).
    pub aabb_overlap: bool,
    /// Indices of B's vertices inside A.
    pub b_in_a: Vec<u32>,
    /// Indices of A's vertices inside B.
    pub a_in_b: Vec<u32>,
    /// Whether some triangle of A intersects some triangle of B.
    pub touching: bool,
    /// Any of the above.
    pub colliding: bool,
}

/// A and B prepared for the mesh method; `query` reuses its buffers (no allocation once warm).
pub struct MeshCollider {
    a: MeshDistance,
    b: MeshDistance,
    /// B's vertices in its own frame, 16-byte aligned (one load each in the per-vertex pass).
    b_local: Vec<Vec3A>,
    b_centre: Vec3,
    a_points: PointGrid,
    a_parts: Components,
    b_parts: Components,
    /// B's vertices in A's (world) frame, refreshed by each query.
    b_world: Vec<Vec3>,
    flags: Vec<bool>,
    /// Per vertex of B: inside A's free cells, outside, or near A's surface (`NEAR`).
    b_state: Vec<u8>,
    /// B's vertices near A's surface (or all of them without A's occupancy grid).
    b_near: Vec<u32>,
    /// A's vertices in B's moved box whose cell in B's occupancy grid holds B's surface (or
    /// all of them without a grid): indices, and positions in B's frame.
    near: Vec<(u32, Vec3A)>,
    /// One bit per vertex of A: inside B (sets `a_in_b` in index order without a sort).
    a_mask: Vec<u64>,
    counts: Vec<u32>,
    pairs: Vec<(u32, u32)>,
}

impl MeshCollider {
    /// Builds both BVHs, occupancy grids for closed meshes and the bucket grid of A's vertices;
    /// signs by `sign` (auto: parity for closed meshes, winding for open ones).
    pub fn new(a: &Mesh, b: &Mesh, sign: SignMethod) -> MeshCollider {
        let n = a.vertex_count().max(b.vertex_count());
        MeshCollider {
            a: MeshDistance::new(a, sign).with_occupancy(),
            b: MeshDistance::new(b, sign).with_occupancy(),
            b_local: b.positions.iter().map(|p| Vec3A::from(*p)).collect(),
            b_centre: b.bounds().center(),
            a_points: PointGrid::new(&a.positions),
            a_parts: Components::of(a),
            b_parts: Components::of(b),
            b_world: Vec::with_capacity(b.vertex_count()),
            flags: Vec::with_capacity(n),
            b_state: Vec::with_capacity(b.vertex_count()),
            b_near: Vec::with_capacity(b.vertex_count()),
            near: Vec::with_capacity(n),
            a_mask: vec![0; a.vertex_count().div_ceil(64)],
            counts: Vec::new(),
            pairs: Vec::with_capacity(256),
        }
    }

    /// A's distance structure (BVH and sign method).
    pub fn a(&self) -> &MeshDistance {
        &self.a
    }

    /// B's distance structure (BVH and sign method), in B's own frame.
    pub fn b(&self) -> &MeshDistance {
        &self.b
    }

    /// B's box centre in its own frame (the placement's pivot).
    pub fn b_centre(&self) -> Vec3 {
        self.b_centre
    }

    /// B's vertices in world coordinates after the last query.
    pub fn b_world(&self) -> &[Vec3] {
        &self.b_world
    }

    /// Tests B placed by `placement` against A, writing into `out`.
    pub fn query(&mut self, placement: &Placement, out: &mut MeshContact) {
        let xf = placement.transform(self.b_centre);
        out.b_in_a.clear();
        out.a_in_b.clear();
        out.touching = false;
        // B's vertices inside A, classified in the broad phase's own pass where A's occupancy
        // grid answers (a cell free of A's surface; outside A's box); the rest after.
        let a = &self.a;
        let n = self.b_local.len();
        self.b_world.resize(n, Vec3::ZERO);
        self.b_state.resize(n, 0);
        self.b_near.clear();
        let (world, state, near) = (&mut self.b_world, &mut self.b_state, &mut self.b_near);
        let bp = broad_phase_with(&self.b_local, &xf, &a.bounds, |i, q| {
            world[i as usize] = q.into();
            state[i as usize] = match a.occupancy().and_then(|o| o.classify(q)) {
                Some(inside) => inside as u8,
                None => {
                    near.push(i);
                    NEAR
                }
            };
        });
        out.aabb_overlap = bp.overlap;
        if !bp.overlap {
            out.colliding = false;
            return;
        }
        let world = &self.b_world;
        set_flags(&mut self.flags, &self.b_near, grain(a), |&i| a.inside(world[i as usize]));
        for (&i, &f) in self.b_near.iter().zip(&self.flags) {
            self.b_state[i as usize] = f as u8;
        }
        out.b_in_a.extend(self.b_state.iter().enumerate().filter(|s| *s.1 == 1).map(|(i, _)| i as u32));
        // A's vertices inside B: those in B's moved box, found through A's buckets and taken
        // into B's frame. B's free cells answer in the same pass (into a bitmap, which yields
        // them in index order); the few near B's surface are tested after, in parallel when
        // they cost winding numbers.
        self.a_mask.fill(0);
        self.near.clear();
        let (b, mask, near) = (&self.b, &mut self.a_mask, &mut self.near);
        self.a_points.for_each_near(&bp.b_world, |i, p| {
            if !bp.b_world.contains(p) {
                return;
            }
            let q = xf.inverse.transform_point3a(p.into());
            match b.occupancy().and_then(|o| o.classify(q)) {
                Some(true) => mask[i as usize / 64] |= 1 << (i % 64),
                Some(false) => {}
                None => near.push((i, q)),
            }
        });
        set_flags(&mut self.flags, &self.near, grain(b), |(_, q)| b.inside(*q));
        for (&(i, _), _) in self.near.iter().zip(&self.flags).filter(|f| *f.1) {
            self.a_mask[i as usize / 64] |= 1 << (i % 64);
        }
        for (w, &bits) in self.a_mask.iter().enumerate() {
            let mut bits = bits;
            while bits != 0 {
                out.a_in_b.push(w as u32 * 64 + bits.trailing_zeros());
                bits &= bits - 1;
            }
        }
        // A component partly inside the other mesh has an edge crossing its surface — when that
        // inside is bounded by the surface (parity on a closed mesh); an open mesh's w > ½ region
        // also ends across its holes, where an edge may pass without touching a triangle.
        let bounded = |m: &MeshDistance| m.sign == SignMethod::Parity && m.closed;
        out.touching = (bounded(&self.a) && self.b_parts.partly(&out.b_in_a, &mut self.counts))
            || (bounded(&self.b) && self.a_parts.partly(&out.a_in_b, &mut self.counts))
            || surfaces_intersect(&self.a.bvh, &self.b.bvh, &xf, &mut self.pairs);
        out.colliding = !out.b_in_a.is_empty() || !out.a_in_b.is_empty() || out.touching;
    }
}

/// `b_state` of a vertex of B whose cell holds A's surface: decided by the full test.
const NEAR: u8 = 2;

/// Items per parallel task for containment in `target`: a few nanoseconds a point with an
/// occupancy grid (waking the pool would cost more than small inputs take), microseconds by
/// winding numbers.
fn grain(target: &MeshDistance) -> usize {
    if target.occupancy().is_some() { 4096 } else { 64 }
}

/// flags[i] = test(items[i]), split into tasks of at least `grain` items.
fn set_flags<T: Sync>(flags: &mut Vec<bool>, items: &[T], grain: usize, test: impl Fn(&T) -> bool + Sync) {
    flags.clear();
    flags.resize(items.len(), false);
    if items.len() < 2 * grain {
        flags.iter_mut().zip(items).for_each(|(f, x)| *f = test(x));
    } else {
        flags.par_iter_mut().zip(items.par_iter()).with_min_len(grain).for_each(|(f, x)| *f = test(x));
    }
}

/// Connected components of a mesh's vertices (through its triangles).
struct Components {
    label: Vec<u32>,
    size: Vec<u32>,
}

impl Components {
    fn of(mesh: &Mesh) -> Components {
        let mut uf = UnionFind::new(mesh.vertex_count());
        for t in &mesh.triangles {
            uf.union(t[0], t[1]);
            uf.union(t[1], t[2]);
        }
        let mut root_label = vec![u32::MAX; mesh.vertex_count()];
        let (mut label, mut size) = (Vec::with_capacity(mesh.vertex_count()), Vec::new());
        for v in 0..mesh.vertex_count() as u32 {
            let r = uf.find(v) as usize;
            if root_label[r] == u32::MAX {
                root_label[r] = size.len() as u32;
                size.push(0);
            }
            label.push(root_label[r]);
            size[root_label[r] as usize] += 1;
        }
        Components { label, size }
    }

    /// Whether some component has some but not all of its vertices among `members`.
    fn partly(&self, members: &[u32], counts: &mut Vec<u32>) -> bool {
        if members.is_empty() {
            return false;
        }
        counts.clear();
        counts.resize(self.size.len(), 0);
        for &m in members {
            counts[self.label[m as usize] as usize] += 1;
        }
        counts.iter().zip(&self.size).any(|(&c, &s)| c > 0 && c < s)
    }
}

/// Whether any triangle of A meets any triangle of B (B's BVH in its frame, mapped by `xf`).
/// Simultaneous descent of both trees, pruning pairs whose boxes do not overlap.
pub fn surfaces_intersect(a: &MeshBvh, b: &MeshBvh, xf: &RigidTransform, stack: &mut Vec<(u32, u32)>) -> bool {
    stack.clear();
    stack.push((0, 0));
    let (an, bn) = (&a.bvh.nodes, &b.bvh.nodes);
    while let Some((i, j)) = stack.pop() {
        let (na, nb) = (&an[i as usize], &bn[j as usize]);
        let (bmin, bmax) = xf.box_to_world(nb.aabb.min, nb.aabb.max);
        if !(na.aabb.min.cmple(bmax).all() && bmin.cmple(na.aabb.max).all()) {
            continue;
        }
        match (na.prim_count > 0, nb.prim_count > 0) {
            (true, true) => {
                for ta in &a.triangles[na.first_index as usize..(na.first_index + na.prim_count) as usize] {
                    let tri_a = [ta.a, ta.b, ta.c].map(|v| Vec3::from(v).as_dvec3());
                    for tb in &b.triangles[nb.first_index as usize..(nb.first_index + nb.prim_count) as usize] {
                        let tri_b: [DVec3; 3] = [tb.a, tb.b, tb.c]
                            .map(|v| xf.forward.transform_point3a(v))
                            .map(|v: Vec3A| Vec3::from(v).as_dvec3());
                        if triangles_intersect(tri_a, tri_b) {
                            return true;
                        }
                    }
                }
            }
            // Descend the larger box (by world diagonal) unless it is a leaf.
            (false, true) => stack.extend([(na.first_index, j), (na.first_index + 1, j)]),
            (true, false) => stack.extend([(i, nb.first_index), (i, nb.first_index + 1)]),
            (false, false) => {
                let da = (na.aabb.max - na.aabb.min).length_squared();
                let db = (bmax - bmin).length_squared();
                if da >= db {
                    stack.extend([(na.first_index, j), (na.first_index + 1, j)]);
                } else {
                    stack.extend([(i, nb.first_index), (i, nb.first_index + 1)]);
                }
            }
        }
    }
    false
}
