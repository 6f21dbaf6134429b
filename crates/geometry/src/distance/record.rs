//! Per-point records: the signed distance with everything the search found on the way, the
//! closest point, its triangle, the point's barycentric coordinates in it and the triangle's
//! normal, at the cost of the distance (the same packets; the extra fields are a few
//! operations on the triangle the search ends on).
//!
//! Points are answered in fixed blocks of [`BLOCK`] consecutive input points, each block sorted
//! along its own Morton curve: the answer for a point depends only on its block, so a caller
//! that streams the input in chunks of whole blocks (the CLI's `query`) gets the one-shot
//! answers bit for bit, whatever the number of whole blocks a chunk holds and the thread count.

use super::MeshDistance;
use super::many::Found;
use crate::query::point_mesh::closest_leaf;
use crate::query::point_triangle::closest_with_barycentric;
use glam::{Vec3, Vec3A};
use rayon::prelude::*;

/// Points answered together: one Morton sort, one sequence of packets (see the module's
/// notes). A power of two, so that chunks of whole blocks are easy to size.
pub const BLOCK: usize = 1 << 20;

/// What a query answers for one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointRecord {
    /// Signed distance to the surface: negative inside (the bits of
    /// [`MeshDistance::signed_distances`]).
    pub distance: f32,
    /// The closest surface point.
    pub point: Vec3,
    /// Its triangle, as an index into the mesh's triangles.
    pub triangle: u32,
    /// `point`'s barycentric coordinates (u, v, w) in that triangle's corners (a, b, c): each in
    /// [0, 1], summing to 1 up to rounding ([`closest_with_barycentric`]).
    pub barycentric: Vec3,
    /// The triangle's unit normal, (b − a) × (c − a) normalised (zero for a degenerate one).
    pub normal: Vec3,
    /// Which mesh or scene instance the triangle belongs to (0 for a single mesh).
    pub mesh: u32,
}

impl PointRecord {
    /// No answer (a non-finite query point): NaN numbers, `u32::MAX` indices.
    pub const NONE: PointRecord = PointRecord {
        distance: f32::NAN,
        point: Vec3::NAN,
        triangle: u32::MAX,
        barycentric: Vec3::NAN,
        normal: Vec3::NAN,
        mesh: u32::MAX,
    };
}

impl MeshDistance {
    /// The record of every point of `points` into `out` (the same length): the signed distance
    /// bit for bit as [`MeshDistance::signed_distances`] gives it, the closest point and
    /// triangle as [`MeshDistance::closest_points`] (of two equally near triangles the one
    /// this point's block found first), barycentrics and the normal. Non-finite points get
    /// [`PointRecord::NONE`]. Blocks of [`BLOCK`] points run in parallel.
    ///
    /// # Panics
    /// When `out` and `points` differ in length.
    pub fn records(&self, points: &[Vec3], out: &mut [PointRecord]) {
        assert_eq!(points.len(), out.len(), "one output per point");
        out.par_chunks_mut(BLOCK).zip(points.par_chunks(BLOCK)).for_each(|(out, points)| {
            // The Morton-ordered search keeps only the signed distance and the triangle (8
            // bytes a point through its sort and gather); the records are then made in input
            // order from the triangle, the same bits as from the search's own closest point.
            let mut found = vec![(0.0f32, 0u32); points.len()];
            self.signed_leaves(points, &mut found);
            out.par_iter_mut().zip(points).zip(&found).with_min_len(4096).for_each(|((o, p), &(d, leaf))| {
                *o = if p.is_finite() { self.on_leaf((*p).into(), leaf, d) } else { PointRecord::NONE };
            });
        });
    }

    /// φ at every point of `points` (the bits of [`MeshDistance::signed_distances`]) with the
    /// leaf-order triangle its search ended on, into `out`; non-finite points' entries are left
    /// as they were. One Morton sort and packet loop over all the points.
    pub(crate) fn signed_leaves(&self, points: &[Vec3], out: &mut [(f32, u32)]) {
        let make = |f: Found, inside: bool| (if inside { -f.d } else { f.d }, f.leaf);
        self.for_each_point(points, out, true, make, |p| self.signed_leaf(p));
    }

    /// The scalar search's signed distance and leaf-order triangle at a finite point.
    fn signed_leaf(&self, p: Vec3) -> (f32, u32) {
        let Some(leaf) = closest_leaf(&self.bvh, p.into()) else { return (f32::NAN, 0) };
        let d = leaf.hit(&self.bvh).distance;
        // As `signed`: a point on the surface is outside.
        let inside = d > 0.0 && self.inside(p);
        (if inside { -d } else { d }, leaf.leaf_triangle)
    }

    /// One point's record (the scalar search): as [`MeshDistance::records`] but for the choice
    /// between equally near triangles.
    pub fn record(&self, p: Vec3) -> PointRecord {
        if !p.is_finite() {
            return PointRecord::NONE;
        }
        let (d, leaf) = self.signed_leaf(p);
        self.on_leaf(p.into(), leaf, d)
    }

    /// The record of `p` whose nearest triangle another search (the GPU's) found: leaf-order
    /// triangle `leaf` of the tree and the signed `distance` it measured. The closest point,
    /// barycentrics and normal are this CPU's on that triangle. `NONE` for a leaf out of range.
    pub fn record_at_leaf(&self, p: Vec3, leaf: u32, distance: f32) -> PointRecord {
        if leaf as usize >= self.bvh.triangles.len() {
            return PointRecord::NONE;
        }
        self.on_leaf(p.into(), leaf, distance)
    }

    /// The record of `p` on leaf-order triangle `leaf`, with `distance` for its distance.
    fn on_leaf(&self, p: Vec3A, leaf: u32, distance: f32) -> PointRecord {
        let t = &self.bvh.triangles[leaf as usize];
        let (q, _, barycentric) = closest_with_barycentric(p, t.a, t.b, t.c);
        PointRecord {
            distance,
            point: q.into(),
            triangle: self.bvh.triangle_ids[leaf as usize],
            barycentric,
            normal: (t.b - t.a).cross(t.c - t.a).normalize_or_zero().into(),
            mesh: 0,
        }
    }
}
