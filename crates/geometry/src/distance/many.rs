//! Signed distances and closest points at many arbitrary points at once, on all threads: the
//! points are ordered along a Morton curve so that consecutive ones are near each other, then
//! answered a packet at a time ([`crate::query::point_mesh_packet`]) where the CPU has AVX2 or
//! AVX-512F, each packet starting from its predecessor's triangles. Signs: with parity a point
//! near an already signed one (nearer than either's distance to the surface) copies its sign;
//! winding numbers are carried from point to point ([`Walk`]), a large batch's walk offered the
//! cap's w_C from lattices over the points' box ([`CapLattice::over_points`]). The distances are
//! [`MeshDistance::signed`]'s bit for bit, and so are the signs wherever w is not ½ within
//! rounding (both are certified).

use crate::distance::MeshDistance;
use crate::mesh::Bounds;
use crate::mesh::morton::morton_order;
use crate::query::point_mesh::{ClosestHit, closest_leaf, closest_point_from};
use crate::query::point_mesh_packet::{LANES, Packet, closest, width};
use crate::query::point_triangle::closest_on_triangle;
use crate::sign::SignMethod;
use crate::sign::cap_lattice::{CapLattice, LatticeCache};
use crate::sign::walk::Walk;
use glam::{Vec3, Vec3A};
use rayon::prelude::*;

/// Packets per parallel task (each task keeps its own seeds and its own walk).
const PACKETS_PER_TASK: usize = 256;

/// Queries of at least this many points on an open mesh with winding-number signs offer their
/// walk w_C on lattices over the points' box ([`CapLattice::over_points`]); fewer would not
/// share a lattice corner enough.
pub const LATTICE_FROM_POINTS: usize = 1 << 16;

/// The fewest triangles of a cap whose point batches get lattices (with
/// [`LATTICE_FROM_POINTS`]): a small cap's w_C costs less to evaluate where it is needed than
/// the lattice's corners and cell bounds cost to fill.
pub const LATTICE_FROM_CAP_TRIANGLES: usize = 128;

/// The longest step, over the box diagonal, that a winding number is carried (longer ones
/// evaluate it afresh: a long segment costs more to check for crossings than it saves).
const MAX_STEP: f32 = 0.05;

/// One lane's answer as the packet search leaves it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Found {
    /// The query point.
    pub(super) p: Vec3A,
    /// Its unsigned distance.
    pub(super) d: f32,
    /// The closest point.
    pub(super) q: Vec3A,
    /// Its triangle in leaf order.
    pub(super) leaf: u32,
}

impl MeshDistance {
    /// A fresh [`Walk`] over this mesh's winding numbers, for signs at a sequence of nearby
    /// points (steps up to [`MAX_STEP`] of the box diagonal); `None` with parity signs.
    pub(crate) fn sign_walk(&self) -> Option<Walk> {
        let diag = self.bounds.diagonal();
        self.walk_mesh().map(|_| Walk::new(MAX_STEP * diag, diag))
    }

    /// φ and the leaf-order triangle its search ended on at every point of `points` into `out`
    /// (the bits of [`MeshDistance::signed_distances`]), one search a point in the order given,
    /// each from the previous point's triangle (consecutive points should be near each other),
    /// signed by `signs` (made for this mesh). For points too far apart for a packet's walk to
    /// be shared (the depth's candidates, a subtree apart). Unlike
    /// [`MeshDistance::signed_leaves`] it sorts nothing and allocates nothing, on this thread.
    pub(crate) fn signed_leaves_in_order(&self, points: &[Vec3], out: &mut [(f32, u32)], signs: &mut Signs) {
        let mut last = None;
        for (o, p) in out.iter_mut().zip(points) {
            let leaf = match last {
                Some(k) => closest_point_from(&self.bvh, *p, k),
                None => match closest_leaf(&self.bvh, (*p).into()) {
                    Some(leaf) => leaf,
                    None => continue,
                },
            };
            last = Some(leaf.leaf_triangle);
            let d = leaf.distance();
            let inside = signs.inside(self, (*p).into(), d);
            *o = (if inside { -d } else { d }, leaf.leaf_triangle);
        }
    }

    /// φ at every point of `points` into `out` (the same length): the exact signed distance,
    /// negative inside, as [`MeshDistance::signed`] gives it. Non-finite points get NaN.
    ///
    /// # Panics
    /// When `out` and `points` differ in length.
    pub fn signed_distances(&self, points: &[Vec3], out: &mut [f32]) {
        assert_eq!(points.len(), out.len(), "one output per point");
        self.for_each_point(
            points,
            out,
            true,
            |f, inside| if inside { -f.d } else { f.d },
            |p| self.signed(p).distance,
        );
        for (o, p) in out.iter_mut().zip(points) {
            if !p.is_finite() {
                *o = f32::NAN;
            }
        }
    }

    /// The nearest surface point to every point of `points` into `out` (the same length), as
    /// [`MeshDistance::closest`] gives it (the distance bit for bit; of two equally near
    /// triangles either may be named). Costs what the distances alone cost: the same packets.
    /// Non-finite points get a NaN distance and point.
    ///
    /// # Panics
    /// When `out` and `points` differ in length.
    pub fn closest_points(&self, points: &[Vec3], out: &mut [ClosestHit]) {
        assert_eq!(points.len(), out.len(), "one output per point");
        let hit = |f: Found, _| {
            let t = &self.bvh.triangles[f.leaf as usize];
            // The packet's point is the scalar test's (the same operations): this recovers the
            // feature it lies on.
            let (q, feature) = closest_on_triangle(f.p, t.a, t.b, t.c);
            debug_assert!(q == f.q || (q - f.p).length_squared() == f.d * f.d);
            ClosestHit { distance: f.d, point: q.into(), triangle: self.bvh.triangle_ids[f.leaf as usize], feature }
        };
        self.for_each_point(points, out, false, hit, |p| self.closest(p));
        for (o, p) in out.iter_mut().zip(points) {
            if !p.is_finite() {
                *o = ClosestHit::NONE;
            }
        }
    }

    /// The Morton-sorted packet loop: `answer(found, inside)` makes each finite point's output
    /// (`inside` decided only when `signed`), `one(p)` a point's output where the CPU has no
    /// packet width. Non-finite points' outputs are left as they were.
    pub(super) fn for_each_point<T: Copy + Send + Sync>(
        &self,
        points: &[Vec3],
        out: &mut [T],
        signed: bool,
        answer: impl Fn(Found, bool) -> T + Sync,
        one: impl Fn(Vec3) -> T + Sync,
    ) {
        let lanes = width().unwrap_or(1);
        let order = morton_order(points);
        let task = lanes * PACKETS_PER_TASK;
        let Some(&first) = order.first() else { return };
        let mut sorted = vec![out[first as usize]; order.len()];
        let lattice = match (signed && self.sign != SignMethod::Parity, self.walk_mesh().and_then(|w| w.cap)) {
            (true, Some(cap))
                if order.len() >= LATTICE_FROM_POINTS && cap.triangle_count() >= LATTICE_FROM_CAP_TRIANGLES =>
            {
                let bounds = order
                    .par_iter()
                    .fold(|| Bounds::EMPTY, |b, &i| b.grow(points[i as usize]))
                    .reduce(|| Bounds::EMPTY, |a, b| a.grow(b.min).grow(b.max));
                CapLattice::over_points(cap, &bounds, order.len())
            }
            _ => None,
        };
        sorted.par_chunks_mut(task).zip(order.par_chunks(task)).for_each(|(vals, ids)| {
            if lanes == 1 {
                for (v, &i) in vals.iter_mut().zip(ids) {
                    *v = one(points[i as usize]);
                }
                return;
            }
            let mut signs = Signs::new(self);
            let mut near = LatticeCache::default();
            let mut seeds = [0u32; LANES];
            for (k, (vals, ids)) in vals.chunks_mut(lanes).zip(ids.chunks(lanes)).enumerate() {
                // A short last packet repeats its last point.
                let pts: [Vec3A; LANES] = std::array::from_fn(|l| points[ids[l.min(ids.len() - 1)] as usize].into());
                let mut pk = Packet::new(&pts[..lanes]);
                let ran = closest(&self.bvh, &mut pk, lanes, if k == 0 { &[] } else { &seeds[..lanes] });
                debug_assert!(ran, "`width` said this CPU runs {lanes} lanes");
                seeds = pk.tri;
                signs.keep_last(lanes);
                for (l, v) in vals.iter_mut().enumerate() {
                    let q = Vec3A::new(pk.q[0].0[l], pk.q[1].0[l], pk.q[2].0[l]);
                    let f = Found { p: pts[l], d: pk.d2.0[l].sqrt(), q, leaf: pk.tri[l] };
                    let inside = signed && signs.inside_with(self, f.p, f.d, lattice.as_ref().map(|l| (l, &mut near)));
                    *v = answer(f, inside);
                }
            }
        });
        // Back to input order by a parallel gather through the inverse permutation (a serial
        // scatter of large records was a good part of a query's time).
        let mut rank = vec![0u32; order.len()];
        for (k, &i) in order.iter().enumerate() {
            rank[i as usize] = k as u32;
        }
        out.par_iter_mut().zip(rank.par_iter()).with_min_len(4096).for_each(|(o, &k)| *o = sorted[k as usize]);
    }
}

/// The signs of a sequence of points, in order: parity copied between near points, free cells
/// of an occupancy grid read, winding numbers carried by a [`Walk`]. Allocates only when made.
pub(crate) struct Signs {
    /// The last points signed (the packet loop keeps this packet's and the last one's; past 32
    /// the oldest half is dropped): a point nearer to one of them than the larger of their
    /// distances shares its sign, the surface being farther from one of the two than the other
    /// is (as the grid bake copies signs along rows). Only closed meshes' parity allows it: w
    /// can pass ½ off the surface of an open one.
    known: [(Vec3A, f32, bool); 2 * LANES],
    /// How many of `known` hold points.
    len: usize,
    copy: bool,
    slack: f32,
    walk: Option<Walk>,
}

impl Signs {
    /// Signs for `md`'s points, none known yet.
    pub(crate) fn new(md: &MeshDistance) -> Signs {
        let diag = md.bounds.diagonal();
        Signs {
            known: [(Vec3A::ZERO, 0.0, false); 2 * LANES],
            len: 0,
            copy: md.sign == SignMethod::Parity,
            slack: 1e-5 * diag,
            walk: md.sign_walk(),
        }
    }

    /// Keeps the last `n` points signed only (the last packet's, at a packet's start).
    pub(crate) fn keep_last(&mut self, n: usize) {
        if self.len > n {
            self.known.copy_within(self.len - n..self.len, 0);
            self.len = n;
        }
    }

    /// Forgets every point signed (the mesh may have changed), as a new one would start.
    pub(crate) fn reset(&mut self) {
        self.len = 0;
        if let Some(w) = &mut self.walk {
            w.reset();
        }
    }

    /// Whether `p` is inside `md` (the mesh these signs were made for), `d` (> 0) its distance
    /// to the surface or a lower bound on it; a point on the surface (`d == 0`) is outside.
    pub(crate) fn inside(&mut self, md: &MeshDistance, p: Vec3A, d: f32) -> bool {
        self.inside_with(md, p, d, None)
    }

    /// [`Signs::inside`], the winding walk offered w_C from `lattice` (over these points' box,
    /// with this thread's cache of its cells).
    pub(crate) fn inside_with(
        &mut self,
        md: &MeshDistance,
        p: Vec3A,
        d: f32,
        lattice: Option<(&CapLattice, &mut LatticeCache)>,
    ) -> bool {
        if d == 0.0 {
            return false;
        }
        let slack = self.slack;
        let near = |&&(q, dq, _): &&(Vec3A, f32, bool)| (q - p).length() + slack < d.max(dq);
        let copied = if self.copy { self.known[..self.len].iter().find(near).map(|k| k.2) } else { None };
        let inside = match (copied, md.occupancy().and_then(|o| o.classify(p)), &mut self.walk, md.walk_mesh()) {
            (Some(inside), ..) | (_, Some(inside), ..) => inside,
            (_, _, Some(walk), Some(wm)) => match lattice {
                Some((l, near)) => walk.inside_given(wm, p, d, &mut |decides| l.at_point(p, near, decides)),
                None => walk.inside(wm, p, d),
            },
            _ => md.inside(p),
        };
        if self.copy {
            if self.len == self.known.len() {
                self.keep_last(LANES);
            }
            self.known[self.len] = (p, d, inside);
            self.len += 1;
        }
        inside
    }
}
