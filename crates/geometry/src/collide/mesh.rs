//! The mesh method: vertices of B inside A and of A inside B through each mesh's BVH (parity on
//! closed meshes, winding numbers on open ones), and a BVH-against-BVH triangle–triangle test
//! for contacts with no vertex inside (two thin blades crossing).
//!
//! B keeps its BVH in its own frame: A's vertices are taken into B's frame by the inverse
//! placement and B's boxes into A's frame by the forward one, so moving B rebuilds nothing.
//!
//! What makes a query cheap: each closed mesh has an [`Occupancy`](crate::occupancy::Occupancy)
//! grid, so only vertices in cells the other's surface passes through cast rays; each mesh's
//! vertices sit in a [`PointTree`], whose clusters are answered whole where they fit in a
//! surface-free block of the other's grid or miss its box; and the triangle–triangle
//! descent is skipped when a connected component of either mesh has vertices both inside and
//! outside the other, closed one, since its edges then cross the other's surface.

use crate::bvh::MeshBvh;
use crate::bvh::point_tree::{Mapped, PointTree, Visit};
use crate::collide::placement::{Placement, SimilarityTransform};
use crate::distance::MeshDistance;
use crate::mesh::components::Components;
use crate::mesh::{Bounds, Mesh};
use crate::occupancy::{CellAnswer, SurfaceCell};
use crate::query::mesh_mesh::{MeshPairHit, PairScratch, mesh_distance};
use crate::query::triangle_triangle::triangles_intersect;
use crate::sign::SignMethod;
use glam::{Affine3A, DVec3, Vec3, Vec3A};
use rayon::prelude::*;

/// What the mesh method found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshContact {
    /// Whether A's box and B's moved box overlap (nothing else is computed when not).
    pub aabb_overlap: bool,
    /// Indices of B's vertices inside A, ascending.
    pub b_in_a: Vec<u32>,
    /// Indices of A's vertices inside B, ascending.
    pub a_in_b: Vec<u32>,
    /// Whether some triangle of A intersects some triangle of B.
    pub touching: bool,
    /// Any of the above.
    pub colliding: bool,
}

/// A point in a cell the other mesh's surface passes through, decided after the walk: its index,
/// its position in the other's frame, and that cell (none without an occupancy grid).
type Near = (u32, Vec3A, Option<SurfaceCell>);

/// A and B prepared for the mesh method; `query` reuses its buffers (no allocation once warm).
pub struct MeshCollider {
    a: MeshDistance,
    b: MeshDistance,
    /// Each mesh's vertices in its own frame, in clusters.
    a_tree: PointTree,
    b_tree: PointTree,
    b_local: Vec<Vec3>,
    b_centre: Vec3,
    /// The last query's placement of B.
    xf: SimilarityTransform,
    a_parts: Components,
    b_parts: Components,
    /// Points whose cells hold the other mesh's surface (or all of them without an occupancy
    /// grid): index, position in the other's frame, and the cell.
    near: Vec<Near>,
    flags: Vec<bool>,
    /// One bit per vertex: inside the other mesh (yields the index lists in order, no sort).
    a_mask: Vec<u64>,
    b_mask: Vec<u64>,
    counts: Vec<u32>,
    pairs: Vec<(u32, u32)>,
    /// The pair distance's queues, kept between queries.
    scratch: PairScratch,
}

impl MeshCollider {
    /// Builds both BVHs, occupancy grids for closed meshes and the point trees of both meshes'
    /// vertices; signs by `sign` (auto: parity for closed meshes, winding for open ones).
    pub fn new(a: &Mesh, b: &Mesh, sign: SignMethod) -> MeshCollider {
        let n = a.vertex_count().max(b.vertex_count());
        let placement = Placement::default().transform(b.bounds().centre());
        // The two meshes' structures are independent: built side by side.
        let side =
            |m: &Mesh| (MeshDistance::new(m, sign).with_occupancy(), PointTree::new(&m.positions), Components::of(m));
        let ((a_md, a_tree, a_parts), (b_md, b_tree, b_parts)) = rayon::join(|| side(a), || side(b));
        MeshCollider {
            a: a_md,
            b: b_md,
            a_tree,
            b_tree,
            b_local: b.positions.clone(),
            b_centre: b.bounds().centre(),
            xf: placement,
            a_parts,
            b_parts,
            near: Vec::with_capacity(n),
            flags: Vec::with_capacity(n),
            a_mask: vec![0; a.vertex_count().div_ceil(64)],
            b_mask: vec![0; b.vertex_count().div_ceil(64)],
            counts: Vec::new(),
            pairs: Vec::with_capacity(256),
            scratch: PairScratch::default(),
        }
    }

    /// Moves A to `a`'s vertex positions (the same triangles: a smoothing step, a deformation):
    /// A's tree refit ([`MeshDistance::refit`], rebuilt when it has degraded), its occupancy
    /// grid and the tree of its vertices made again; its components are the same. Queries then
    /// answer as a new collider's would.
    pub fn refit_a(&mut self, a: &Mesh) -> Result<crate::bvh::refit::RefitReport, crate::bvh::refit::RefitError> {
        crate::bvh::refit::RefitError::check_vertices(self.a_tree.len(), a.vertex_count())?;
        let report = self.a.refit(a)?;
        self.a_tree = PointTree::new(&a.positions);
        Ok(report)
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

    /// B's vertices in world coordinates as the last query placed them (as placed by the
    /// identity before any query).
    pub fn b_world(&self) -> impl ExactSizeIterator<Item = Vec3> + '_ {
        // The same map as the query's own (`transform_point3a`), so the same bits.
        self.b_local.iter().map(|p| self.xf.forward.transform_point3a(Vec3A::from(*p)).into())
    }

    /// The exact distance between A's surface and B's placed by `placement`, with the closest
    /// points and their triangles ([`mesh_distance`] on the collider's own trees; 0 when the
    /// surfaces touch or cross); `None` when either mesh has no triangles.
    pub fn distance(&mut self, placement: &Placement) -> Option<MeshPairHit> {
        let xf = placement.transform(self.b_centre);
        mesh_distance(&self.a.bvh, &self.b.bvh, &xf, &mut self.scratch)
    }

    /// Tests B placed by `placement` against A, writing into `out`.
    pub fn query(&mut self, placement: &Placement, out: &mut MeshContact) {
        let xf = placement.transform(self.b_centre);
        self.xf = xf;
        out.b_in_a.clear();
        out.a_in_b.clear();
        out.touching = false;
        // The broad phase on B's exact moved box, bracketed first: a box inside it (the extreme
        // vertices' images) and one around it (the moved root box); the exact box is walked
        // only when the two disagree about meeting A's box.
        let (inner, outer) = self.b_tree.mapped_bracket(&xf.forward);
        out.aabb_overlap = inner.overlaps(&self.a.bounds)
            || (outer.overlaps(&self.a.bounds) && self.b_tree.mapped_bounds(&xf.forward).overlaps(&self.a.bounds));
        if !out.aabb_overlap {
            out.colliding = false;
            return;
        }
        // B's vertices inside A, then A's vertices (those in B's moved box) inside B.
        let mut scratch = (&mut self.near, &mut self.flags);
        inside_points(&self.b_tree, &xf.forward, &self.a, None, &mut scratch, &mut self.b_mask, &mut out.b_in_a);
        // A box holding B is enough to pass over A's vertices that cannot be inside it.
        let keep = Some(&outer);
        inside_points(&self.a_tree, &xf.inverse, &self.b, keep, &mut scratch, &mut self.a_mask, &mut out.a_in_b);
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

/// The points of `tree` (in its frame, mapped by `m` into `target`'s) inside `target`, into
/// `inside` in index order; only points within `keep` (in the tree's frame) are looked at.
/// Clusters the target's occupancy grid decides whole are answered by one load, points in
/// surface-free cells by one load each; the few near the surface are tested after, in parallel
/// when they cost winding numbers.
fn inside_points(
    tree: &PointTree,
    m: &Affine3A,
    target: &MeshDistance,
    keep: Option<&Bounds>,
    (near, flags): &mut (&mut Vec<Near>, &mut Vec<bool>),
    mask: &mut [u64],
    inside: &mut Vec<u32>,
) {
    mask.fill(0);
    near.clear();
    let mapped = Mapped::new(m, tree);
    let occ = target.occupancy();
    let set = |mask: &mut [u64], i: u32| mask[i as usize / 64] |= 1 << (i % 64);
    let mut state = (mask, near);
    tree.walk(
        &mut state,
        |_, node| {
            if let Some(k) = keep {
                let (lo, hi) = (node.centre - node.half, node.centre + node.half);
                if (hi.cmplt(k.min.into()) | lo.cmpgt(k.max.into())).any() {
                    return Visit::Skip;
                }
            }
            let Some(o) = occ else { return Visit::Descend };
            let (c, h) = mapped.node(node);
            match o.classify_box(c, h) {
                Some(true) => Visit::All,
                Some(false) => Visit::Skip,
                None => Visit::Descend,
            }
        },
        |(mask, _), ids| ids.iter().for_each(|&i| set(mask, i)),
        |(mask, near), ids, pts| {
            for (&i, &p) in ids.iter().zip(pts) {
                if keep.is_some_and(|k| !k.contains(p.into())) {
                    continue;
                }
                let q = m.transform_point3a(p);
                match occ.map(|o| o.classify_or_cell(q)) {
                    Some(CellAnswer::Decided(true)) => set(mask, i),
                    Some(CellAnswer::Decided(false)) => {}
                    Some(CellAnswer::Surface(cell)) => near.push((i, q, Some(cell))),
                    None => near.push((i, q, None)),
                }
            }
        },
    );
    let (mask, near) = state;
    set_flags(flags, near, grain(target), |&(_, q, cell)| match cell {
        Some(cell) => target.inside_in(cell, q),
        None => target.inside(q),
    });
    for (&(i, _, _), _) in near.iter().zip(flags.iter()).filter(|f| *f.1) {
        set(mask, i);
    }
    for (w, &bits) in mask.iter().enumerate() {
        let mut bits = bits;
        while bits != 0 {
            inside.push(w as u32 * 64 + bits.trailing_zeros());
            bits &= bits - 1;
        }
    }
}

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

/// Whether any triangle of A meets any triangle of B (B's BVH in its frame, mapped by `xf`).
/// Simultaneous descent of both trees, pruning pairs whose boxes do not overlap.
pub fn surfaces_intersect(a: &MeshBvh, b: &MeshBvh, xf: &SimilarityTransform, stack: &mut Vec<(u32, u32)>) -> bool {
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
