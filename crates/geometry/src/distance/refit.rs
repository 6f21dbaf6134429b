//! Following a mesh whose vertices move (smoothing, deformation): the BVH refit in O(F), the
//! structures over it made again, a rebuild when the refit tree has degraded.

use super::MeshDistance;
use crate::bvh::refit::{RefitError, RefitReport};
use crate::mesh::Mesh;
use crate::sign::boundary::boundary_edges;
use crate::sign::cap::Cap;
use crate::sign::winding::{DEFAULT_BETA, WindingTree};

impl MeshDistance {
    /// Moves the structure to `mesh`: the mesh it was built from (the same triangles over the
    /// same vertex indices) with its vertices moved. The BVH is refit
    /// ([`crate::bvh::MeshBvh::refit_or_rebuild`]: rebuilt from scratch when its cost has grown
    /// past [`crate::bvh::refit::REBUILD_FACTOR`] times a fresh build's), and what depends on
    /// the positions is made again over it: the box, the winding number's dipole tree, the
    /// boundary and its cap, the occupancy grid when there is one. Queries then answer as a
    /// new [`MeshDistance`] of `mesh` with the same sign method would (the same distances and
    /// signs; of equally near triangles either may be named). The sign method is kept: parity
    /// chosen for a closed mesh stays parity, so a move that makes the mesh cross itself
    /// needs a new structure with winding numbers.
    pub fn refit(&mut self, mesh: &Mesh) -> Result<RefitReport, RefitError> {
        let report = self.bvh.refit_or_rebuild(mesh)?;
        self.bounds = mesh.bounds();
        if self.winding.is_some() {
            self.winding = Some(WindingTree::new(&self.bvh, DEFAULT_BETA));
            self.boundary = boundary_edges(mesh);
            self.cap = Cap::from_edges(self.boundary.clone());
        }
        if self.occupancy.is_some() {
            self.occupancy = self.build_occupancy();
        }
        Ok(report)
    }
}
