//! Two meshes as a pair, B placed like `collide` places it: the exact distance between their
//! surfaces with the closest points ([`mesh_distance`]), and where the solids overlap the
//! penetration depth, the deepest point with its normal and a reduced set of contacts.
//!
//! Depth is the largest distance of a point of either surface inside the other solid: max over
//! x on B of −φ_A(x), and the same with A and B swapped. φ is 1-Lipschitz, so on a ball of
//! radius r about c (around a subtree's box, or a triangle's centroid and corners)
//! −φ ≤ −φ(c) + r, and inside the other solid a point's depth is at most its distance to any
//! one of that solid's triangles, whose largest over a box or triangle is at a corner; branch
//! and bound opens the subtrees and splits the triangles whose bound exceeds the best value
//! found by more than the tolerance (a triangle into four), until none does: the depth is then
//! certified within it. Signs are A's and B's own (parity for closed meshes, winding numbers
//! for open ones).

use super::placement::{Placement, SimilarityTransform};
use crate::bvh::MeshBvh;
use crate::distance::MeshDistance;
use crate::distance::many::Signs;
use crate::mesh::Mesh;
use crate::mesh::components::Components;
use crate::mesh::morton::MortonKey;
use crate::query::mesh_mesh::{MeshPairHit, PairScratch, mesh_distance};
use crate::query::point_mesh::{any_within, closest_point_from};
use crate::query::point_triangle::closest_on_triangle;
use crate::sign::SignMethod;
use glam::{Quat, Vec3, Vec3A};
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The most contacts a query reports.
pub const MAX_CONTACTS: usize = 32;

/// Which surface a point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Mesh A's surface (inside B).
    A,
    /// Mesh B's surface (inside A).
    B,
}

/// A point of one surface inside the other solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The point (world).
    pub point: Vec3,
    /// The other solid's outward unit normal at its surface point nearest `point`: the
    /// direction that takes `point` out of it.
    pub normal: Vec3,
    /// How deep `point` is inside the other solid (≥ 0).
    pub depth: f32,
    /// The surface `point` lies on.
    pub on: Side,
}

/// What [`MeshPair::query`] answers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PairReport {
    /// The distance between the surfaces and its witnesses.
    pub closest: MeshPairHit,
    /// Whether the solids overlap: the surfaces touch or cross, or one holds a point of the
    /// other's surface.
    pub intersecting: bool,
    /// The penetration depth (0 when the solids do not overlap), certified within `tolerance`.
    pub depth: f32,
    /// Where the depth is reached (`None` when it is 0).
    pub deepest: Option<Contact>,
    /// Up to [`MAX_CONTACTS`] contacts spread over the overlap, deepest first.
    pub contacts: Vec<Contact>,
    /// The depth's certified tolerance (world units).
    pub tolerance: f32,
}

/// A and B ready for pair queries: both trees and sign structures, and the scratch that
/// queries reuse.
pub struct MeshPair {
    a: MeshDistance,
    b: MeshDistance,
    a_mesh: Mesh,
    b_mesh: Mesh,
    b_centre: Vec3,
    /// The largest distance of B's vertices from its pivot, in B's frame (rounded up).
    b_reach: f32,
    /// One used vertex of each connected component of A and of B.
    a_reps: Vec<Vec3>,
    b_reps: Vec<Vec3>,
    scratch: PairScratch,
    /// The depth searches' buffers: B's surface in A, A's in B.
    depth: [DepthScratch; 2],
    /// Both searches' points, world, before the contacts are picked.
    found: Vec<(Vec3, f32, Side)>,
    /// The depth's tolerance as a fraction of the smaller mesh's box diagonal.
    pub relative_tolerance: f32,
}

impl MeshPair {
    /// Builds both meshes' trees and sign structures (side by side), signs by `sign`.
    pub fn new(a: &Mesh, b: &Mesh, sign: SignMethod) -> MeshPair {
        let (a_md, b_md) = rayon::join(|| MeshDistance::new(a, sign), || MeshDistance::new(b, sign));
        MeshPair {
            a: a_md,
            b: b_md,
            a_reps: representatives(a),
            b_reps: representatives(b),
            a_mesh: a.clone(),
            b_mesh: b.clone(),
            b_centre: b.bounds().centre(),
            b_reach: {
                let c = b.bounds().centre();
                b.positions.iter().map(|p| (*p - c).length()).fold(0.0f32, f32::max) * (1.0 + 1e-6)
            },
            scratch: PairScratch::default(),
            depth: Default::default(),
            found: Vec::new(),
            relative_tolerance: 1e-4,
        }
    }

    /// Adds both meshes' occupancy grids (inside / outside / surface cells): a much slower build,
    /// after which the depth skips the triangles that lie in the other solid's outside cells, so
    /// that the many queries of crossing meshes a physics loop makes cost less (figures in
    /// `benches/RESULTS.md`). The answers are the same.
    pub fn with_occupancy(mut self) -> MeshPair {
        let (a, b) = (self.a, self.b);
        let (a, b) = rayon::join(|| a.with_occupancy(), || b.with_occupancy());
        self.a = a;
        self.b = b;
        self
    }

    /// Moves A to `a`'s vertex positions (the same triangles): A's tree refit
    /// ([`MeshDistance::refit`]), the witnesses of the last query forgotten. Queries then answer
    /// as a new pair's would.
    pub fn refit_a(&mut self, a: &Mesh) -> Result<crate::bvh::refit::RefitReport, crate::bvh::refit::RefitError> {
        crate::bvh::refit::RefitError::check_vertices(self.a_mesh.vertex_count(), a.vertex_count())?;
        let report = self.a.refit(a)?;
        self.a_mesh.positions.copy_from_slice(&a.positions);
        self.a_reps = representatives(a);
        self.scratch.reset();
        // Signs made for A's old shape (their rounding margin is scaled to its box).
        for d in &mut self.depth {
            d.signs.clear();
        }
        Ok(report)
    }

    /// A's distance structure.
    pub fn a(&self) -> &MeshDistance {
        &self.a
    }

    /// B's distance structure, in B's own frame.
    pub fn b(&self) -> &MeshDistance {
        &self.b
    }

    /// B's box centre in its own frame (the placement's pivot).
    pub fn b_centre(&self) -> Vec3 {
        self.b_centre
    }

    /// The transform `placement` gives B (about its box centre).
    pub fn transform(&self, placement: &Placement) -> SimilarityTransform {
        placement.transform(self.b_centre)
    }

    /// The distance, depth, deepest point and contacts with B placed by `placement`.
    pub fn query(&mut self, placement: &Placement) -> PairReport {
        let mut report = PairReport::default();
        self.query_into(placement, &mut report);
        report
    }

    /// [`MeshPair::query`] into `out`, reusing its contacts' storage: once the pair's buffers
    /// and `out` have grown to a placement's needs, the query allocates nothing (run inside
    /// the thread pool: from outside, rayon's shared queue allocates now and then).
    pub fn query_into(&mut self, placement: &Placement, out: &mut PairReport) {
        let xf = self.transform(placement);
        let closest =
            mesh_distance(&self.a.bvh, &self.b.bvh, &xf, &mut self.scratch).expect("meshes have at least one triangle");
        let diag = self.a_mesh.bounds().diagonal().min(self.b_mesh.bounds().diagonal() * xf.scale);
        let tolerance = self.relative_tolerance * diag;
        out.closest = closest;
        out.tolerance = tolerance;
        out.contacts.clear();
        if closest.distance > 0.0 && !self.may_contain(&xf) {
            out.intersecting = false;
            out.depth = 0.0;
            out.deepest = None;
            return;
        }
        // B's surface in A, then A's surface in B (in B's frame, depths scaled back to world).
        let cell = diag / 16.0;
        let (a, b) = (&self.a, &self.b);
        let [b_in_a, a_in_b] = &mut self.depth;
        // Side by side, and so inside the thread pool: the passes' batches are small, and each
        // sent to the pool from outside it would wait for a worker to wake.
        rayon::join(
            || deepest_inside(&b.bvh, |p| xf.apply(p), xf.scale, a, tolerance, cell, b_in_a),
            || {
                deepest_inside(
                    &a.bvh,
                    |p| xf.unapply(p),
                    1.0 / xf.scale,
                    b,
                    tolerance / xf.scale,
                    cell / xf.scale,
                    a_in_b,
                )
            },
        );
        let found = &mut self.found;
        found.clear();
        found.extend(b_in_a.found.iter().map(|&(p, d)| (p, d, Side::B)));
        found.extend(a_in_b.found.iter().map(|&(p, d)| (xf.apply(p), d * xf.scale, Side::A)));
        // Deepest first; ties by side (B's points first) and position, whatever the order found.
        let key = |f: &(Vec3, f32, Side)| (f.2 == Side::A, f.0.to_array().map(f32::to_bits));
        found.sort_unstable_by(|x, y| y.1.total_cmp(&x.1).then_with(|| key(x).cmp(&key(y))));
        reduce(found, diag, &mut out.contacts);
        // The deepest stays first; then the other solid's outward normal at its point nearest
        // each (in its frame, then world).
        for c in &mut out.contacts {
            c.normal = match c.on {
                Side::B => (self.a.closest(c.point).point - c.point).normalize_or_zero(),
                Side::A => {
                    let p = xf.unapply(c.point);
                    xf.forward.transform_vector3(self.b.closest(p).point - p).normalize_or_zero()
                }
            };
        }
        out.deepest = out.contacts.first().copied();
        out.depth = out.deepest.map_or(0.0, |d| d.depth);
        out.intersecting = closest.distance == 0.0 || out.depth > 0.0;
    }

    /// With the surfaces apart, whether a point of one surface may still be inside the other
    /// solid. A closed surface that does not meet the other is wholly inside or outside it,
    /// component by component, so one vertex of each decides; the solid of an open mesh (w > ½)
    /// is also bounded where w crosses ½ off the mesh, so there nothing is ruled out.
    fn may_contain(&self, xf: &SimilarityTransform) -> bool {
        let open = |md: &MeshDistance| md.sign != SignMethod::Parity;
        open(&self.a)
            || open(&self.b)
            || self.b_reps.iter().any(|&p| self.a.inside(xf.apply(p)))
            || self.a_reps.iter().any(|&p| self.b.inside(xf.unapply(p)))
    }

    /// The distance between the surfaces alone (no depth), B placed by `placement`.
    pub fn distance(&mut self, placement: &Placement) -> MeshPairHit {
        let xf = self.transform(placement);
        mesh_distance(&self.a.bvh, &self.b.bvh, &xf, &mut self.scratch).expect("meshes have at least one triangle")
    }

    /// Drops the last query's witness triangles: the next distance searches cold.
    pub fn forget_witnesses(&mut self) {
        self.scratch.reset();
    }

    /// The time of impact of B moving from `placement` by `sweep` (world units, t ∈ [0, 1]):
    /// the first t at which the surfaces come within `1e-6` of A's box diagonal, by
    /// conservative advancement (a translation by t·sweep moves every point of B by t·|sweep|,
    /// so the distance d allows a step of d / |sweep| that cannot pass through A), with the
    /// closest points there. `None` when B does not reach A by t = 1.
    pub fn time_of_impact(&mut self, placement: &Placement, sweep: Vec3) -> Option<(f32, MeshPairHit)> {
        self.time_of_impact_turning(placement, sweep, Vec3::ZERO)
    }

    /// As [`MeshPair::time_of_impact`] with B also turning about its pivot by `turn` (a rotation
    /// vector in the world, radians) over t ∈ [0, 1]: see [`MeshPair::time_to_gap_turning`].
    pub fn time_of_impact_turning(
        &mut self,
        placement: &Placement,
        sweep: Vec3,
        turn: Vec3,
    ) -> Option<(f32, MeshPairHit)> {
        let stop = 1e-6 * self.a_mesh.bounds().diagonal() as f64;
        self.time_to_gap_turning(placement, sweep, turn, stop)
    }

    /// The `toi` a front end reports: `None` when neither a sweep nor a turn is asked, else the
    /// time of impact of B moving by `sweep` and turning by `turn` (radians), each zero when
    /// not given.
    pub fn swept(
        &mut self,
        placement: &Placement,
        sweep: Option<Vec3>,
        turn: Option<Vec3>,
    ) -> Option<Option<(f32, MeshPairHit)>> {
        (sweep.is_some() || turn.is_some())
            .then(|| self.time_of_impact_turning(placement, sweep.unwrap_or(Vec3::ZERO), turn.unwrap_or(Vec3::ZERO)))
    }

    /// As [`MeshPair::time_of_impact`], the first t at which the surfaces come within `gap`
    /// (world units, > 0): where a physics step keeps a skin between the bodies, so that the
    /// witnesses there still give the contact's normal.
    pub fn time_to_gap(&mut self, placement: &Placement, sweep: Vec3, gap: f64) -> Option<(f32, MeshPairHit)> {
        self.time_to_gap_turning(placement, sweep, Vec3::ZERO, gap)
    }

    /// As [`MeshPair::time_to_gap`] with B also turning about its pivot by `turn` (a rotation
    /// vector in the world: axis times angle in radians) over the same t ∈ [0, 1]: at t, B's
    /// rotation is exp(t·turn)·R and its translation T + t·sweep, as a physics step with
    /// angular velocity ω moves it (turn = ω·h). A point of B at r from the pivot then moves at
    /// most |sweep| + |turn|·s·r per unit of t, so with r B's largest the distance d allows a
    /// step of d over that speed, which cannot pass through A.
    pub fn time_to_gap_turning(
        &mut self,
        placement: &Placement,
        sweep: Vec3,
        turn: Vec3,
        gap: f64,
    ) -> Option<(f32, MeshPairHit)> {
        let stop = gap.max(1e-9 * self.a_mesh.bounds().diagonal() as f64);
        let speed =
            (sweep.length() as f64 + turn.length() as f64 * (placement.scale * self.b_reach) as f64) * (1.0 + 1e-6);
        let mut t = 0.0f64;
        // Each step closes at least half of `stop`; the cap only guards against rounding.
        for _ in 0..10_000 {
            let rotation = if turn == Vec3::ZERO {
                placement.rotation
            } else {
                (Quat::from_scaled_axis(turn * t as f32) * placement.rotation).normalize()
            };
            let at = Placement { translation: placement.translation + sweep * t as f32, rotation, ..*placement };
            let hit = self.distance(&at);
            if hit.distance <= stop {
                return Some((t as f32, hit));
            }
            if speed == 0.0 {
                return None;
            }
            t += (hit.distance - 0.5 * stop) / speed;
            if t > 1.0 {
                return None;
            }
        }
        None
    }
}

/// One vertex of each connected component of `mesh` (triangles sharing a vertex are joined).
fn representatives(mesh: &Mesh) -> Vec<Vec3> {
    let parts = Components::of(mesh);
    let mut seen = vec![false; mesh.vertex_count()];
    let mut out = Vec::new();
    for t in &mesh.triangles {
        let root = parts.label(t[0]) as usize;
        if !std::mem::replace(&mut seen[root], true) {
            out.push(mesh.positions[t[0] as usize]);
        }
    }
    out
}

/// The points of `surface` (its tree's triangles mapped by `to_solid`, a similarity scaling
/// lengths by `scale`, into `solid`'s frame) inside `solid`, with their depths, in `solid`'s
/// frame: the deepest (certified within `tol`) first, then contact candidates, one for each
/// subtree of the surface about `cell` across (or leaf) whose first triangle's centroid is
/// inside. Empty when no point found is inside.
///
/// Both passes bound a subtree by a ball around its box: φ is 1-Lipschitz, so on a ball of
/// radius r about c, −φ ≤ −φ(c) + r, and nothing in it is inside when c is outside with no
/// surface within r. The first pass descends to subtrees `cell` across, dropping those wholly
/// outside by a search bounded by r (short from centres far from the surface) and the sign,
/// never a full distance; a ball with no surface within r and an inside centre holds its whole
/// subtree inside, whose descendants are then kept unevaluated. Each survivor's candidate is
/// evaluated in one batch. The branch and bound then opens subtrees, triangles and triangles'
/// quarters, largest bound first, until no bound exceeds the best depth by `tol`. A region's
/// bound is also the largest distance of its corners to a triangle of the solid near it (a
/// point's depth is at most its distance to any triangle, a convex function): near the deepest
/// point it shrinks with the square of the region's size, so the refinement there stops after
/// a few levels. A child is evaluated only as far as it must be: its corners against the
/// triangle nearest its parent's point, the search (started from that triangle) next, the sign
/// last, winding numbers carried from the pass's earlier nearby points ([`Walk`]). The cost
/// follows the part of the surface near or inside the solid, not the whole surface.
fn deepest_inside(
    surface: &MeshBvh,
    to_solid: impl Fn(Vec3) -> Vec3 + Sync,
    scale: f32,
    solid: &MeshDistance,
    tol: f32,
    cell: f32,
    s: &mut DepthScratch,
) {
    // Evaluations at most: beyond this the depth is reported with the bound reached.
    const BUDGET: usize = 200_000;
    let DepthScratch { level, next, keep, units, points, phi, found, heap, items, signs } = s;
    found.clear();
    let nodes = &surface.bvh.nodes;
    if nodes.is_empty() || surface.triangles.is_empty() {
        return;
    }
    // Signs for each chunk of the first pass and of the candidates, and the branch and bound's,
    // as fresh ones would start (made on the first query, and after A is refit).
    if signs.len() != CHUNKS + 1 {
        *signs = (0..=CHUNKS).map(|_| Signs::new(solid)).collect();
    }
    signs.iter_mut().for_each(Signs::reset);
    let (chunk_signs, bb_signs) = signs.split_at_mut(CHUNKS);
    let (lo, hi) = (Vec3A::from(solid.bounds.min), Vec3A::from(solid.bounds.max));
    // A node's ball in the solid's frame, or `None` when it cannot hold a point inside the
    // solid: it misses the solid's box, or lies in the occupancy grid's outside cells.
    let ball = |i: u32| {
        let n = &nodes[i as usize];
        let c = Vec3A::from(to_solid(Vec3::from((n.aabb.min + n.aabb.max) * 0.5)));
        let r = ((n.aabb.max - n.aabb.min) * 0.5).length() * scale * (1.0 + 1e-6);
        let h = Vec3A::splat(r);
        let outside = solid.occupancy().is_some_and(|o| o.classify_box(c, h) == Some(false));
        (!((c + h).cmplt(lo) | (c - h).cmpgt(hi)).any() && !outside).then_some((Vec3::from(c), r))
    };
    let corners = |t: u32| {
        let t = &surface.triangles[t as usize];
        [t.a, t.b, t.c].map(|v| to_solid(Vec3::from(v)))
    };
    let centroid = |t: &[Vec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
    let spread = |t: &[Vec3; 3], c: Vec3| t.iter().map(|v| (*v - c).length()).fold(0.0f32, f32::max) * (1.0 + 1e-6);
    let range = |i: u32| {
        let n = &nodes[i as usize];
        n.first_index..n.first_index + n.prim_count
    };

    // First pass: the subtrees `cell` across (or leaves) that may hold a point inside. A ball
    // is kept by a surface point within r of its centre or by an inside centre; one with no
    // surface within r and an inside centre is wholly inside, and so are its subtree's boxes,
    // which are kept without evaluation.
    units.clear();
    level.clear();
    level.extend(ball(0).map(|(c, r)| (0, c, r, false)));
    let mut evals = 0;
    while !level.is_empty() {
        // (kept, wholly inside), in chunks each with its own walk.
        keep.clear();
        keep.resize(level.len(), (false, false));
        let chunk = level.len().div_ceil(CHUNKS);
        level.par_chunks(chunk).zip(keep.par_chunks_mut(chunk)).zip(chunk_signs.par_iter_mut()).for_each(
            |((level, keep), signs)| {
                for (&(_, c, r, clear), k) in level.iter().zip(keep) {
                    *k = if clear {
                        (true, true)
                    } else if any_within(&solid.bvh, c, r) {
                        (true, false)
                    } else {
                        let inside = signs.inside(solid, c.into(), r);
                        (inside, inside)
                    };
                }
            },
        );
        evals += level.iter().filter(|l| !l.3).count();
        next.clear();
        for (&(i, c, r, _), &(_, clear)) in level.iter().zip(keep.iter()).filter(|(_, k)| k.0) {
            let n = &nodes[i as usize];
            if n.prim_count > 0 || r <= 0.5 * cell {
                units.push((i, c, r, 0, Vec3::ZERO));
            } else {
                for child in [n.first_index, n.first_index + 1] {
                    next.extend(ball(child).map(|(c, r)| (child, c, r, clear)));
                }
            }
        }
        std::mem::swap(level, next);
    }
    // Each unit's candidate point, the centroid of its first triangle, evaluated in one pass
    // (the units along a Morton curve, so that each search starts near its answer). The unit's
    // ball lies in the ball about that point reaching `r + |c − p|`, which bounds it in the
    // branch and bound.
    for u in units.iter_mut() {
        let mut t = u.0;
        while nodes[t as usize].prim_count == 0 {
            t = nodes[t as usize].first_index;
        }
        u.4 = centroid(&corners(nodes[t as usize].first_index));
    }
    let key = MortonKey::over(units.iter().map(|u| u.4));
    units.iter_mut().for_each(|u| u.3 = key.of(u.4));
    units.sort_unstable_by_key(|u| (u.3, u.0));
    points.clear();
    points.extend(units.iter().map(|u| u.4));
    // Searched in chunks, each with its signs (one search a point, from the last one's triangle).
    phi.clear();
    phi.resize(points.len(), (0.0, 0));
    let chunk = points.len().div_ceil(CHUNKS).max(1);
    points
        .par_chunks(chunk)
        .zip(phi.par_chunks_mut(chunk))
        .zip(chunk_signs.par_iter_mut())
        .for_each(|((points, phi), signs)| solid.signed_leaves_in_order(points, phi, signs));
    evals += points.len();
    found.extend(points.iter().zip(phi.iter()).filter(|(_, d)| d.0 < 0.0).map(|(c, d)| (*c, -d.0)));
    // Deepest first, ties by position (the same order whatever the chunks).
    found.sort_unstable_by(|x, y| {
        y.1.total_cmp(&x.1).then_with(|| x.0.to_array().map(f32::to_bits).cmp(&y.0.to_array().map(f32::to_bits)))
    });
    let mut best = found.first().copied();

    // Branch and bound: subtrees and triangles (and their pieces) whose bound on −φ exceeds the
    // best by more than `tol`, largest bound first (non-negative floats order as their bits).
    let parity = solid.sign == SignMethod::Parity;
    let floor = |best: &Option<(Vec3, f32)>| best.map_or(0.0, |b| b.1);
    // Inside the solid a point's depth is at most its distance to any one of the solid's
    // triangles, and that distance is convex, so over a region (a subtree's box, a piece of a
    // triangle) it is largest at one of the region's corners `w`. With the triangle nearest
    // the region's centre that bound shrinks with the square of the region's size where the
    // region faces the triangle (about the deepest point), where the Lipschitz bound −φ(c) + r
    // shrinks only with its size.
    // f32 rounding of a point–triangle distance, at the scale of the solid's coordinates.
    let rounding = 1e-6 * solid.bvh.extent;
    let corner_bound = |w: &[Vec3], leaf: u32| {
        let t = &solid.bvh.triangles[leaf as usize];
        w.iter()
            .map(|v| {
                let x = Vec3A::from(*v);
                (closest_on_triangle(x, t.a, t.b, t.c).0 - x).length()
            })
            .fold(0.0f32, f32::max)
            * (1.0 + 1e-6)
            + rounding
    };
    // A region with corners `w`, all of it within `r` of `c`, under an item known by `k`:
    // what is known at `c` and the bound on the depth of its points, or `None` when that
    // bound is no deeper than the best plus `tol`. Evaluated only as far as it must be: the
    // corners against k's nearest triangle (no search), then the search from that triangle
    // and its answer's triangle, the sign last (outside, the bound is r less the distance).
    // With parity signs a sign changes only across the surface, so a point nearer to k than
    // k's distance to the surface has k's sign.
    let region =
        |c: Vec3, r: f32, w: &[Vec3], k: &Known, best: &Option<(Vec3, f32)>, evals: &mut usize, signs: &mut Signs| {
            let room = floor(best) + tol;
            let upper = corner_bound(w, k.leaf);
            if upper <= room {
                return None;
            }
            *evals += 1;
            let hit = closest_point_from(&solid.bvh, c, k.leaf);
            let d = hit.distance();
            let mut upper = upper.min(d + r);
            if hit.leaf_triangle != k.leaf {
                upper = upper.min(corner_bound(w, hit.leaf_triangle));
            }
            if upper <= room {
                return None;
            }
            let inside = if parity && (c - k.point).length() < 0.99 * k.phi.abs() {
                k.phi < 0.0
            } else {
                d > 0.0 && signs.inside(solid, c.into(), d)
            };
            if !inside {
                upper = upper.min(r - d);
                if upper <= room {
                    return None;
                }
            }
            Some((Known { point: c, phi: if inside { -d } else { d }, leaf: hit.leaf_triangle }, upper))
        };
    // A subtree's box corners in the solid's frame (its triangles lie in their hull).
    let box_corners = |i: u32| {
        let b = &nodes[i as usize].aabb;
        std::array::from_fn::<Vec3, 8, _>(|j| {
            let pick = |bit: usize, axis: usize| if j & bit == 0 { b.min[axis] } else { b.max[axis] };
            to_solid(Vec3::new(pick(1, 0), pick(2, 1), pick(4, 2)))
        })
    };
    heap.clear();
    items.clear();
    let push = |heap: &mut BinaryHeap<_>, items: &mut Vec<Item>, upper: f32, item: Item, best: &Option<(Vec3, f32)>| {
        if upper > 0.0 && upper > floor(best) + tol {
            heap.push((upper.to_bits(), Reverse(items.len() as u32)));
            items.push(item);
        }
    };
    for (&(i, c, r, _, p), &(d, leaf)) in units.iter().zip(phi.iter()) {
        let reach = r + (c - p).length();
        if d < reach {
            let upper = (-d + reach).min(corner_bound(&box_corners(i), leaf));
            push(heap, items, upper, Item::Node(i, Known { point: p, phi: d, leaf }), &best);
        }
    }
    // A triangle (or a piece of one) under an item known by `k`: its centroid, a surface point,
    // may become the best; it is queued while it may hold a point deeper than the best.
    let piece = |w: [Vec3; 3],
                 k: &Known,
                 heap: &mut BinaryHeap<_>,
                 items: &mut Vec<Item>,
                 best: &mut Option<(Vec3, f32)>,
                 evals: &mut usize,
                 signs: &mut Signs| {
        let c = centroid(&w);
        if let Some((kc, upper)) = region(c, spread(&w, c), &w, k, best, evals, signs) {
            if kc.phi < 0.0 && best.is_none_or(|b| -kc.phi > b.1) {
                *best = Some((c, -kc.phi));
            }
            push(heap, items, upper, Item::Piece(w, kc), best);
        }
    };
    // The branch and bound's points come in clusters about the deepest ones: winding signs are
    // carried between them.
    let signs = &mut bb_signs[0];
    while let Some((u, Reverse(id))) = heap.pop() {
        if f32::from_bits(u) <= floor(&best) + tol || evals >= BUDGET {
            break;
        }
        match items[id as usize] {
            Item::Node(i, k) => {
                let n = &nodes[i as usize];
                if n.prim_count > 0 {
                    for t in range(i) {
                        piece(corners(t), &k, heap, items, &mut best, &mut evals, signs);
                    }
                } else {
                    for node in [n.first_index, n.first_index + 1] {
                        if let Some((c, r)) = ball(node)
                            && let Some((kc, upper)) = region(c, r, &box_corners(node), &k, &best, &mut evals, signs)
                        {
                            push(heap, items, upper, Item::Node(node, kc), &best);
                        }
                    }
                }
            }
            Item::Piece(t, k) => {
                let m = [(t[0] + t[1]) * 0.5, (t[1] + t[2]) * 0.5, (t[2] + t[0]) * 0.5];
                for w in [[t[0], m[0], m[2]], [m[0], t[1], m[1]], [m[2], m[1], t[2]], [m[0], m[1], m[2]]] {
                    piece(w, &k, heap, items, &mut best, &mut evals, signs);
                }
            }
        }
    }
    if let Some(b) = best
        && found.first().is_none_or(|f| f.1 < b.1)
    {
        found.insert(0, b);
    }
}

/// A branch-and-bound item of the depth: a subtree, or a triangle (or a piece of one), with
/// what is known at its point.
#[derive(Clone, Copy)]
enum Item {
    Node(u32, Known),
    Piece([Vec3; 3], Known),
}

/// The depth's first pass and its candidates' batch run in this many parallel chunks, each
/// with its own walk.
const CHUNKS: usize = 16;

/// One side's depth search buffers, kept between queries so that a warm query allocates
/// nothing.
#[derive(Default)]
struct DepthScratch {
    /// The first pass's balls (node, centre, radius, wholly inside), this level's and the next.
    level: Vec<(u32, Vec3, f32, bool)>,
    next: Vec<(u32, Vec3, f32, bool)>,
    /// Each ball's (kept, wholly inside).
    keep: Vec<(bool, bool)>,
    /// The first pass's survivors (node, centre, radius, candidate's Morton code, candidate:
    /// the centroid of its first triangle), their candidates and φ there.
    units: Vec<(u32, Vec3, f32, u32, Vec3)>,
    points: Vec<Vec3>,
    phi: Vec<(f32, u32)>,
    /// The answer: points inside the solid with their depths, the deepest first.
    found: Vec<(Vec3, f32)>,
    heap: BinaryHeap<(u32, Reverse<u32>)>,
    items: Vec<Item>,
    /// Signs for [`CHUNKS`] chunks and the branch and bound, of this side's solid.
    signs: Vec<Signs>,
}

/// A point where φ is known, with the leaf-order triangle its search ended on.
#[derive(Debug, Clone, Copy)]
struct Known {
    point: Vec3,
    phi: f32,
    leaf: u32,
}

/// At most [`MAX_CONTACTS`] of `found` (points in world, depths, sides; sorted deepest first)
/// into `out`, one per cell of a grid a sixteenth of `diag` wide (the deepest in each), so that
/// they spread over the overlap; normals left zero.
fn reduce(found: &[(Vec3, f32, Side)], diag: f32, out: &mut Vec<Contact>) {
    let cell = (diag / 16.0).max(f32::MIN_POSITIVE);
    let mut seen = [[0i32; 3]; MAX_CONTACTS];
    out.clear();
    for &(point, depth, on) in found {
        let k = (point / cell).floor().as_ivec3().to_array();
        if !seen[..out.len()].contains(&k) {
            seen[out.len()] = k;
            out.push(Contact { point, normal: Vec3::ZERO, depth, on });
            if out.len() == MAX_CONTACTS {
                break;
            }
        }
    }
}
