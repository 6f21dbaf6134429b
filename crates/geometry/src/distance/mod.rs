//! `MeshDistance`: a mesh prepared for exact signed-distance and containment queries (BVH plus
//! sign method), reusable across many single queries and by the grid bake.

pub(crate) mod many;
pub mod record;
mod refit;
pub mod samples;

pub use many::{LATTICE_FROM_CAP_TRIANGLES, LATTICE_FROM_POINTS};

use crate::bvh::MeshBvh;
use crate::mesh::topology::{EdgeCounts, Topology};
use crate::mesh::{Bounds, Mesh};
use crate::occupancy::{Occupancy, SurfaceCell};
use crate::query::point_mesh::{ClosestHit, closest_point};
use crate::query::self_intersection::count_self_intersections;
use crate::sign::boundary::{BoundaryTree, boundary_edges};
use crate::sign::cap::Cap;
use crate::sign::parity::{inside_by_one_ray, inside_by_parity};
use crate::sign::walk::WalkMesh;
use crate::sign::winding::{DEFAULT_BETA, WindingTree};
use crate::sign::{SignFacts, SignMethod};
use glam::{Vec3, Vec3A};

/// A signed closest-point answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignedHit {
    /// Signed distance: negative inside.
    pub distance: f32,
    /// The nearest surface point, the triangle and its feature.
    pub hit: ClosestHit,
}

/// A mesh ready for queries: its BVH, its box, and how signs are decided.
pub struct MeshDistance {
    /// The BVH over the triangles.
    pub bvh: MeshBvh,
    /// The mesh's box.
    pub bounds: Bounds,
    /// The sign method in use (never `Auto`).
    pub sign: SignMethod,
    /// Whether the mesh is closed (no boundary or non-manifold edge).
    pub closed: bool,
    /// What the sign method was chosen by.
    pub facts: SignFacts,
    winding: Option<WindingTree>,
    /// The boundary edges (the winding method only): see [`boundary_edges`].
    boundary: Vec<(Vec3A, Vec3A, f32)>,
    /// The cap closing an open mesh (the winding method on a mesh with a boundary only).
    cap: Option<Cap>,
    occupancy: Option<Occupancy>,
}

impl MeshDistance {
    /// Builds the BVH and, for the winding method, its dipole tree. `Auto` becomes parity on a
    /// closed, consistently oriented mesh that does not intersect itself (looked for through
    /// the BVH), and winding numbers otherwise ([`SignFacts`]).
    pub fn new(mesh: &Mesh, sign: SignMethod) -> MeshDistance {
        Self::with_edge_counts(mesh, sign, &EdgeCounts::of(mesh))
    }

    /// As [`MeshDistance::new`] when the mesh's topology is already known.
    pub fn with_topology(mesh: &Mesh, sign: SignMethod, topology: &Topology) -> MeshDistance {
        Self::with_edge_counts(mesh, sign, &topology.edge_counts())
    }

    /// As [`MeshDistance::new`] when the mesh's edge counts are already known (all the sign
    /// choice needs of its topology).
    pub fn with_edge_counts(mesh: &Mesh, sign: SignMethod, topology: &EdgeCounts) -> MeshDistance {
        // Where the topology alone says winding numbers (open, or inconsistently oriented), the
        // boundary edges need no tree: found while it is built.
        let facts = SignFacts::of(topology);
        if sign.resolve(&facts) == SignMethod::Winding {
            let (bvh, boundary) = rayon::join(|| MeshBvh::new(mesh), || boundary_edges(mesh));
            return Self::assemble(mesh, SignMethod::Winding, facts, bvh, Some(boundary));
        }
        Self::with_bvh(mesh, sign, topology, MeshBvh::new(mesh))
    }

    /// As [`MeshDistance::with_edge_counts`] with the boundary chain too, as
    /// [`EdgeCounts::with_boundary`] gives both in one pass over the edges.
    pub fn with_boundary(
        mesh: &Mesh,
        sign: SignMethod,
        topology: &EdgeCounts,
        boundary: Vec<(Vec3A, Vec3A, f32)>,
    ) -> MeshDistance {
        Self::with_bvh_and(mesh, sign, topology, MeshBvh::new(mesh), Some(boundary))
    }

    /// As [`MeshDistance::with_boundary`] with the tree built for about `queries` closest-point
    /// searches ([`MeshBvh::for_queries`]): the same answers, in less time overall where the
    /// searches are few for the mesh's size.
    pub fn for_queries(
        mesh: &Mesh,
        sign: SignMethod,
        topology: &EdgeCounts,
        boundary: Vec<(Vec3A, Vec3A, f32)>,
        queries: usize,
    ) -> MeshDistance {
        Self::with_bvh_and(mesh, sign, topology, MeshBvh::for_queries(mesh, queries), Some(boundary))
    }

    /// As [`MeshDistance::with_edge_counts`] over a tree already built for `mesh` (by either of
    /// [`MeshBvh`]'s builders).
    pub fn with_bvh(mesh: &Mesh, sign: SignMethod, topology: &EdgeCounts, bvh: MeshBvh) -> MeshDistance {
        Self::with_bvh_and(mesh, sign, topology, bvh, None)
    }

    /// [`MeshDistance::with_bvh`] with the boundary chain when it is known.
    fn with_bvh_and(
        mesh: &Mesh,
        sign: SignMethod,
        topology: &EdgeCounts,
        bvh: MeshBvh,
        boundary: Option<Vec<(Vec3A, Vec3A, f32)>>,
    ) -> MeshDistance {
        let mut facts = SignFacts::of(topology);
        if sign == SignMethod::Auto && facts.parity_valid() {
            facts.self_intersecting = count_self_intersections(&bvh, 1) > 0;
        }
        Self::assemble(mesh, sign.resolve(&facts), facts, bvh, boundary)
    }

    /// The distance structure with signs `sign` (resolved) over `bvh`, the winding method's
    /// structures built (side by side) from the boundary edges when given, else found here.
    fn assemble(
        mesh: &Mesh,
        sign: SignMethod,
        facts: SignFacts,
        bvh: MeshBvh,
        boundary: Option<Vec<(Vec3A, Vec3A, f32)>>,
    ) -> MeshDistance {
        let (winding, boundary, cap) = if sign == SignMethod::Winding {
            let boundary = boundary.unwrap_or_else(|| boundary_edges(mesh));
            let (winding, cap) =
                rayon::join(|| WindingTree::new(&bvh, DEFAULT_BETA), || Cap::from_edges(boundary.clone()));
            (Some(winding), boundary, cap)
        } else {
            (None, Vec::new(), None)
        };
        let closed = facts.closed;
        MeshDistance { bvh, bounds: mesh.bounds(), sign, closed, facts, winding, boundary, cap, occupancy: None }
    }

    /// Adds an [`Occupancy`] grid for fast containment queries: [`MeshDistance::inside`] then
    /// answers points in cells the grid decided with one load, with the same answers. For parity
    /// on a closed mesh the other points cast one ray rather than a vote of three (exact on a
    /// closed mesh: see [`inside_by_one_ray`]); for winding numbers they are evaluated as before.
    /// A no-op for parity on an open mesh.
    pub fn with_occupancy(mut self) -> MeshDistance {
        if self.occupancy.is_none() {
            self.occupancy = self.build_occupancy();
        }
        self
    }

    /// The occupancy grid [`MeshDistance::with_occupancy`] adds (none for parity on an open mesh).
    fn build_occupancy(&self) -> Option<Occupancy> {
        match (&self.winding, self.closed) {
            (Some(tree), _) => {
                let boundary = BoundaryTree::from_edges(self.boundary.clone());
                Some(Occupancy::for_winding(&self.bvh, tree, &boundary, &self.bounds))
            }
            (None, true) => Some(Occupancy::new(&self.bvh, &self.bounds)),
            (None, false) => None,
        }
    }

    /// The occupancy grid, when [`MeshDistance::with_occupancy`] built one.
    pub fn occupancy(&self) -> Option<&Occupancy> {
        self.occupancy.as_ref()
    }

    /// The winding number's dipole tree (the winding method only).
    pub fn winding_tree(&self) -> Option<&WindingTree> {
        self.winding.as_ref()
    }

    /// The boundary edges (a, b, weight) the winding method bounds w's slope by (empty for
    /// parity): see [`boundary_edges`].
    pub fn boundary(&self) -> &[(Vec3A, Vec3A, f32)] {
        &self.boundary
    }

    /// The cap closing an open mesh (the winding method on a mesh with a boundary only).
    pub fn cap(&self) -> Option<&Cap> {
        self.cap.as_ref()
    }

    /// What a [`crate::sign::walk::Walk`] needs (the winding method only).
    pub fn walk_mesh(&self) -> Option<WalkMesh<'_>> {
        Some(WalkMesh { bvh: &self.bvh, tree: self.winding.as_ref()?, cap: self.cap.as_ref() })
    }

    /// The nearest surface point (unsigned).
    pub fn closest(&self, p: Vec3) -> ClosestHit {
        // An unbounded search over a non-empty tree always finds a triangle.
        closest_point(&self.bvh, p, f32::INFINITY).expect("a mesh has at least one triangle")
    }

    /// Whether `p` is inside, by the sign method. Points outside the mesh's box are outside
    /// without any ray or sum (for parity; the winding number of an open mesh is evaluated).
    #[inline(always)]
    pub fn inside(&self, p: impl Into<Vec3A>) -> bool {
        let p = p.into();
        // The common case inline, in the caller's registers: a cell free of the surface. (Out
        // of line, the point went through the stack and its reload stalled on store forwarding,
        // a quarter of a containment query.)
        if let Some(o) = &self.occupancy
            && let Some(inside) = o.classify(p)
        {
            return inside;
        }
        self.inside_near_surface(p.into())
    }

    /// [`MeshDistance::inside`] for a point in a cell of the occupancy grid that the surface
    /// passes through (`cell`, from [`Occupancy::classify_or_cell`] on `p`).
    pub fn inside_in(&self, cell: SurfaceCell, p: Vec3A) -> bool {
        // Without a grid (`cell` came from another's), the whole test.
        let Some(o) = &self.occupancy else { return self.inside(p) };
        o.decide_in(&self.bvh, cell, p).unwrap_or_else(|| self.inside_by_mesh(p.into()))
    }

    /// [`MeshDistance::inside`] past the occupancy grid's free cells.
    #[inline(never)]
    fn inside_near_surface(&self, p: Vec3) -> bool {
        match &self.occupancy {
            Some(o) => o.decide(&self.bvh, p).unwrap_or_else(|| self.inside_by_mesh(p)),
            // Every ray from p crosses a closed surface the same number of times mod 2 (the
            // watertight test counts a shared edge once), so one ray is exact; an open mesh
            // signed by parity takes the vote of three.
            None if self.winding.is_none() => {
                self.bounds.contains(p)
                    && if self.closed { inside_by_one_ray(&self.bvh, p) } else { inside_by_parity(&self.bvh, p) }
            }
            None => self.inside_by_mesh(p),
        }
    }

    /// Containment where no cell decides: the winding number, or one ray's parity (the grid
    /// has settled the points where rays disagree).
    fn inside_by_mesh(&self, p: Vec3) -> bool {
        match &self.winding {
            Some(w) => w.inside(&self.bvh, p),
            None => inside_by_one_ray(&self.bvh, p),
        }
    }

    /// The winding number at `p` (hierarchical), building nothing: `None` for the parity method.
    pub fn winding_number(&self, p: Vec3) -> Option<f32> {
        self.winding.as_ref().map(|w| w.winding_number(&self.bvh, p))
    }

    /// Signed distance and nearest point.
    pub fn signed(&self, p: Vec3) -> SignedHit {
        let hit = self.closest(p);
        let s = if hit.distance > 0.0 && self.inside(p) { -1.0 } else { 1.0 };
        SignedHit { distance: s * hit.distance, hit }
    }
}
