//! The SDF method on a narrow-band sparse grid: every vertex of B inside A's grid looks up φ
//! trilinearly (the dense grid's rule, so the dense values in the band); φ < 0 means contact.
//! A sparse grid holds no vector force field: the penalty force's direction is the unit
//! gradient of the interpolated φ, which within the band points from the vertex toward the
//! nearest surface point as the VFF does. Deeper, where the cell's corners may be held at
//! −band, φ and the direction come from A's exact distance instead (the collider keeps A's
//! [`MeshDistance`] for those few vertices), so deep contacts are pushed as on a dense grid.

use super::broad_phase_with;
use crate::collide::force::{ForceSum, penalty};
use crate::collide::placement::{Placement, SimilarityTransform};
use crate::collide::sdf::SdfContact;
use crate::distance::MeshDistance;
use crate::grid::sparse::SparseGrid;
use crate::mesh::{Bounds, Mesh};
use glam::{Vec3, Vec3A};
use std::sync::Arc;

/// A's sparse grid with B's vertices, ready for per-frame queries (nothing allocated once the
/// contact's vectors have grown).
pub struct SparseSdfCollider {
    grid: Arc<SparseGrid>,
    /// A's exact distance, for the vertices deeper than the band.
    a: Arc<MeshDistance>,
    a_bounds: Bounds,
    b_local: Vec<Vec3A>,
    b_centre: Vec3,
    b_centroid: Vec3,
    xf: SimilarityTransform,
}

impl SparseSdfCollider {
    /// Takes A's sparse grid, A's exact distance (the structure the grid was baked from) and B.
    pub fn new(grid: Arc<SparseGrid>, a: Arc<MeshDistance>, b: &Mesh) -> SparseSdfCollider {
        SparseSdfCollider {
            grid,
            a_bounds: a.bounds,
            a,
            b_local: b.positions.iter().map(|p| Vec3A::from(*p)).collect(),
            b_centre: b.bounds().centre(),
            b_centroid: b.volume_centroid(),
            xf: Placement::default().transform(Vec3::ZERO),
        }
    }

    /// A's grid.
    pub fn grid(&self) -> &Arc<SparseGrid> {
        &self.grid
    }

    /// B's vertices in world coordinates after the last query.
    pub fn b_world(&self) -> impl ExactSizeIterator<Item = Vec3> + '_ {
        self.b_local.iter().map(|p| self.xf.forward.transform_point3a(*p).into())
    }

    /// Tests B placed by `placement` with elasticity `k`: the vertices with trilinear φ < 0, in
    /// ascending order, their φ and forces −k·φ·∇φ/|∇φ| (deeper than the band less √3 spacings:
    /// the exact φ and the unit vector to the nearest surface point), and the totals.
    pub fn query(&mut self, placement: &Placement, k: f32, out: &mut SdfContact) {
        let xf = placement.transform(self.b_centre);
        self.xf = xf;
        out.clear_hits();
        let mut sum = ForceSum::default();
        let (g, a) = (&self.grid, &self.a);
        // Below this a corner of the cell may hold −band rather than φ.
        let deep = -(g.band - 3f32.sqrt() * g.spec.spacing);
        let bp = broad_phase_with(&self.b_local, &xf, &self.a_bounds, |i, p| {
            let p = Vec3::from(p);
            if let Some((phi, grad)) = g.sample_gradient(p)
                && phi < 0.0
            {
                let (phi, dir) = if phi > deep {
                    (phi, grad.normalize_or_zero())
                } else {
                    let hit = a.closest(p);
                    (-hit.distance, (hit.point - p).normalize_or_zero())
                };
                let f = penalty(phi, dir, k);
                out.b_in_a.push(i);
                out.phi.push(phi);
                out.forces.push(f);
                sum.add(p, f);
            }
        });
        out.aabb_overlap = bp.overlap;
        out.point = bp.b_world.centre();
        out.centroid = xf.apply(self.b_centroid);
        if !bp.overlap {
            out.clear_hits();
            sum = ForceSum::default();
        }
        out.set_totals(&sum);
    }
}
