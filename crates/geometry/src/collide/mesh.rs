//! The mesh method: vertices of B inside A and of A inside B through each mesh's BVH (parity on
//! closed meshes, winding numbers on open ones), and a BVH-against-BVH triangle–triangle test
//! for contacts with no vertex inside (two thin blades crossing).
//!
//! B keeps its BVH in its own frame: A's vertices are taken into B's frame by the inverse
//! placement and B's boxes into A's frame by the forward one, so moving B rebuilds nothing.

use super::broad_phase;
use super::tri_tri::triangles_intersect;
use crate::bvh::MeshBvh;
use crate::distance::MeshDistance;
use crate::mesh::{Bounds, Mesh};
use crate::placement::{Placement, RigidTransform};
use crate::sign::SignMethod;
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
    a_mesh: Mesh,
    b_mesh: Mesh,
    b_centre: Vec3,
    /// B's vertices in A's (world) frame, refreshed by each query.
    b_world: Vec<Vec3>,
    flags: Vec<bool>,
    pairs: Vec<(u32, u32)>,
}

impl MeshCollider {
    /// Builds both BVHs; signs by `sign` (auto: parity for closed meshes, winding for open ones).
    pub fn new(a: &Mesh, b: &Mesh, sign: SignMethod) -> MeshCollider {
        MeshCollider {
            a: MeshDistance::new(a, sign),
            b: MeshDistance::new(b, sign),
            a_mesh: a.clone(),
            b_mesh: b.clone(),
            b_centre: b.bounds().center(),
            b_world: Vec::with_capacity(b.vertex_count()),
            flags: Vec::with_capacity(a.vertex_count().max(b.vertex_count())),
            pairs: Vec::with_capacity(256),
        }
    }

    /// A's distance structure (BVH and sign method).
    pub fn a(&self) -> &MeshDistance {
        &self.a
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
        let bp = broad_phase(&self.b_mesh.positions, &xf, &self.a.bounds, &mut self.b_world);
        out.aabb_overlap = bp.overlap;
        if !bp.overlap {
            out.colliding = false;
            return;
        }
        // B's vertices inside A, only those within A's box.
        inside_flags(&self.a, &self.b_world, &self.a.bounds, |p| p, &mut self.flags);
        out.b_in_a.extend(self.flags.iter().enumerate().filter(|f| *f.1).map(|(i, _)| i as u32));
        // A's vertices inside B, only those within B's moved box, queried in B's frame.
        inside_flags(&self.b, &self.a_mesh.positions, &bp.b_world, |p| xf.unapply(p), &mut self.flags);
        out.a_in_b.extend(self.flags.iter().enumerate().filter(|f| *f.1).map(|(i, _)| i as u32));
        out.touching = surfaces_intersect(&self.a.bvh, &self.b.bvh, &xf, &mut self.pairs);
        out.colliding = !out.b_in_a.is_empty() || !out.a_in_b.is_empty() || out.touching;
    }
}

/// flags[i] = points[i] (in the box `within`) is inside `target`, after mapping by `to_target`.
fn inside_flags(
    target: &MeshDistance,
    points: &[Vec3],
    within: &Bounds,
    to_target: impl Fn(Vec3) -> Vec3 + Sync,
    flags: &mut Vec<bool>,
) {
    flags.clear();
    flags.resize(points.len(), false);
    flags.par_iter_mut().zip(points.par_iter()).with_min_len(256).for_each(|(f, p)| {
        *f = within.contains(*p) && target.inside(to_target(*p));
    });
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
