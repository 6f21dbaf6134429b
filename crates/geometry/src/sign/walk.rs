//! Winding-number signs for a sequence of nearby points (a grid row, Morton-sorted queries)
//! without evaluating w at each: the mesh S is closed by its [`Cap`] C, and the integer
//! n = w_S + w_C is carried from one point to the next, with an interval for w_C.
//!
//! Between two points p and p′, n(p′) = n(p) + the jumps where the segment crosses S and C
//! ([`winding_jump`]: ±1 a crossed triangle). When either point is farther from S than the
//! other is from it (its open ball of that radius, empty of S, holds the segment) S cannot be
//! crossed and is not looked at. w_C jumps with C's crossings and otherwise changes by at most
//! the step times the bound on its gradient from the boundary edges ([`Cap::slope`]). Then
//! w_S(p′) = n(p′) − w_C(p′), and p′ is decided where w_C's interval misses n(p′) − ½; where it
//! does not, w_C alone is evaluated (the cap is small, and away from the holes its few subtrees
//! decide at once; a grid bake, and a large batch of points, first offers w_C interpolated
//! from a coarser lattice, [`super::cap_lattice`]), and only where that cannot decide either is w_S evaluated (with its
//! certified bound). With no reference within a step, n is carried from outside the mesh's
//! box, where it is 0, along one axis-parallel segment (its crossings cost far less than a
//! certified w_S near the surface, which opens much of the tree). A fresh evaluation of w_S is
//! left for points next to the surface and those the carry from outside cannot decide (w_C's
//! interval too near n − ½). On a mesh without boundary (closed but self-intersecting, or
//! forced to winding numbers) there is no cap and n alone is w_S.

use crate::bvh::MeshBvh;
use crate::query::segment_mesh::winding_jump;
use crate::sign::cap::Cap;
use crate::sign::winding::{Goal, Winding, WindingTree};
use glam::Vec3A;

/// A source of certified intervals for w_C at the point being decided, asked with a test of
/// whether an interval decides it (see [`Walk::inside_given`]); `None` where it has none.
pub type CapAt<'a> = &'a mut dyn FnMut(&dyn Fn(Winding) -> bool) -> Option<Winding>;

/// What a [`Walk`] needs of the mesh.
#[derive(Clone, Copy)]
pub struct WalkMesh<'a> {
    /// The triangles' tree.
    pub bvh: &'a MeshBvh,
    /// Its winding-number expansion.
    pub tree: &'a WindingTree,
    /// The cap over its boundary (`None` when it has none).
    pub cap: Option<&'a Cap>,
}

/// A point the next step can start from: its distance to S, the integer n and w_C there.
#[derive(Debug, Clone, Copy)]
struct Reference {
    p: Vec3A,
    d: f32,
    n: i32,
    wc: Winding,
}

/// Slots of the table of earlier references, by cell of side `max_step` (a power of two).
const SLOTS: usize = 256;

/// The most steps one slope bound's ball spans.
const SPAN: u32 = 16;

/// One reference in this many is written to the table.
const KEEP_EVERY: usize = 8;

/// The bound a fresh evaluation is refined to where the mesh has a cap: w_S and w_C each within
/// it, so that their sum rounds to the integer n.
const FRESH_ERR: f64 = 0.2;

/// w_C's interval is refined to this when w_C is evaluated during the walk (room for the
/// steps that follow).
const CAP_ERR: f64 = 0.05;

/// The walk's state: the last reference and earlier ones by cell, the last slope bound, and
/// counts of how each point was decided.
#[derive(Debug, Clone)]
pub struct Walk {
    last: Option<Reference>,
    /// How many references were made (see [`Walk::keep`]).
    kept: usize,
    /// Earlier references, the latest in each cell (hashed; a slot may hold another cell's).
    table: Box<[Option<Reference>; SLOTS]>,
    /// The last slope bound and the ball it holds in.
    slope: Option<(Vec3A, f32, f32)>,
    /// The steps the next slope bound's ball spans (see [`Walk::slope`]).
    span: u32,
    /// Points closer to the surface than this, and steps longer than `max_step`, are evaluated
    /// afresh (a crossing at the very end of a segment is a tie the test may not count).
    near: f32,
    max_step: f32,
    /// How many points were decided by carrying n and w_C.
    pub carried: usize,
    /// How many needed w_C evaluated.
    pub cap_evaluated: usize,
    /// How many needed w_S evaluated.
    pub evaluated: usize,
}

impl Walk {
    /// A walk whose steps are at most `max_step` long, in a mesh whose box has diagonal `diag`
    /// (points within a millionth of it of the surface are always evaluated afresh).
    pub fn new(max_step: f32, diag: f32) -> Walk {
        Walk {
            last: None,
            kept: 0,
            table: Box::new([None; SLOTS]),
            slope: None,
            span: SPAN,
            near: 1e-6 * diag,
            max_step,
            carried: 0,
            cap_evaluated: 0,
            evaluated: 0,
        }
    }

    /// Forgets every reference and count, as a new walk with the same step and diagonal would
    /// start (the mesh's winding numbers may have changed), keeping its table's memory.
    pub fn reset(&mut self) {
        self.last = None;
        self.kept = 0;
        self.table.fill(None);
        self.slope = None;
        self.span = SPAN;
        self.carried = 0;
        self.cap_evaluated = 0;
        self.evaluated = 0;
    }

    /// Whether `p`, at unsigned distance `d` from the surface (exact, as the closest-point
    /// search gives it), has w(p) > ½. A point on the surface (`d == 0`) is not inside and
    /// leaves the references as they were.
    pub fn inside(&mut self, mesh: WalkMesh, p: Vec3A, d: f32) -> bool {
        self.inside_given(mesh, p, d, &mut |_| None)
    }

    /// [`Walk::inside`] where `cap_at(decides)` may give a certified interval for w_C(p) from
    /// elsewhere (a [`super::cap_lattice::CapLattice`] over the grid or the points), one that
    /// `decides` p if it can:
    /// asked only where carrying w_C over the step cannot decide p, before w_C is evaluated at p.
    pub fn inside_given(&mut self, mesh: WalkMesh, p: Vec3A, d: f32, cap_at: CapAt) -> bool {
        if d == 0.0 {
            return false;
        }
        // With no margin every point is decided.
        self.decide(mesh, p, d, 0.0, cap_at).unwrap_or(false)
    }

    /// Whether w(p) > ½, decided only where w's interval misses ½ by more than `margin` (else
    /// `None`); `d` is a lower bound on p's distance to the surface (> 0). What a ball about p
    /// of a radius over which w changes by at most `margin` needs to take p's sign whole.
    pub fn inside_by(&mut self, mesh: WalkMesh, p: Vec3A, d: f32, margin: f64) -> Option<bool> {
        if d <= 0.0 || margin.is_nan() || margin >= 0.5 {
            return None;
        }
        self.decide(mesh, p, d, margin, &mut |_| None)
    }

    /// [`Walk::inside`] and [`Walk::inside_by`]: carried from a reference where one is near,
    /// else evaluated afresh.
    fn decide(&mut self, mesh: WalkMesh, p: Vec3A, d: f32, margin: f64, cap_at: CapAt) -> Option<bool> {
        if d > self.near
            && let Some(r) = self.nearest(p)
            && let Some(next) = self.carry(mesh, &r, p, d, margin, cap_at)
        {
            self.keep(next);
            return Some(next.n as f64 - next.wc.w > 0.5);
        }
        if d > self.near
            && let Some(next) = self.carry_from_outside(mesh, p, d, margin, cap_at)
        {
            self.keep(next);
            return Some(next.n as f64 - next.wc.w > 0.5);
        }
        self.evaluated += 1;
        // A tighter bound than deciding p needs is asked only for a reference's sake, and only
        // where the cap's w_C is part of it: without a cap w_S is the integer n itself, which any
        // interval of half-width under ½ rounds to (the reference is kept only then), and points
        // next to the surface make no reference.
        let keeps = d > self.near;
        let goal = Goal::decide(0.5).with_margin(margin);
        let goal = if keeps && mesh.cap.is_some() { goal.and_within(FRESH_ERR) } else { goal };
        let ws = mesh.tree.certified_at(mesh.bvh, p.into(), goal);
        let wc = match mesh.cap {
            Some(cap) if keeps => cap.winding(p, Goal::within(FRESH_ERR)),
            _ => Winding { w: 0.0, err: 0.0 },
        };
        if keeps && ws.err + wc.err < 0.5 {
            self.kept = KEEP_EVERY - 1;
            self.keep(Reference { p, d, n: (ws.w + wc.w).round() as i32, wc });
        }
        (margin == 0.0 || goal.reached(ws)).then(|| ws.inside())
    }

    /// n and w_C at `p` carried from outside the mesh's box, where n = 0 (S and its cap C,
    /// whose corners are S's boundary vertices, lie inside the box; S + C is closed, so n is 0
    /// there), along the axis to the box's nearest face: one segment's crossings instead of a
    /// certified w_S, which so near the surface opens much of the tree. w_C is evaluated at `p`
    /// (nothing is known of it outside). `None` where that does not decide p.
    fn carry_from_outside(
        &mut self,
        mesh: WalkMesh,
        p: Vec3A,
        d: f32,
        margin: f64,
        cap_at: CapAt,
    ) -> Option<Reference> {
        let root = mesh.bvh.bvh.nodes.first()?;
        let (lo, hi) = (root.aabb.min, root.aabb.max);
        // Far enough out that rounding cannot put the point back on the box.
        let pad = 1e-3 * (hi - lo).max_element() + 1e-5 * lo.abs().max(hi.abs()).max_element();
        let (below, above) = (p - lo, hi - p);
        let (axis, low) = (0..3)
            .flat_map(|a| [(a, true), (a, false)])
            .min_by(|x, y| {
                let gap = |(a, l): &(usize, bool)| if *l { below[*a] } else { above[*a] };
                gap(x).total_cmp(&gap(y))
            })
            .expect("six faces");
        let mut q = p;
        q[axis] = if low { lo[axis] - pad } else { hi[axis] + pad };
        // The box is at least `pad` from q, and nothing is known of w_C there.
        let start = Reference { p: q, d: pad, n: 0, wc: Winding { w: 0.0, err: f64::INFINITY } };
        self.carry(mesh, &start, p, d, margin, cap_at)
    }

    /// The hashed slot of the cell holding `p`.
    fn slot(&self, p: Vec3A) -> usize {
        let c = (p / self.max_step).floor().as_ivec3();
        let h = (c.x as u32).wrapping_mul(0x9E37_79B1)
            ^ (c.y as u32).wrapping_mul(0x85EB_CA77)
            ^ (c.z as u32).wrapping_mul(0xC2B2_AE3D);
        (h >> 24) as usize % SLOTS
    }

    /// The last reference when it is within a step of `p`, else the one kept for `p`'s cell.
    fn nearest(&self, p: Vec3A) -> Option<Reference> {
        let within = |r: &Reference| (p - r.p).length_squared() <= self.max_step * self.max_step;
        self.last.filter(within).or_else(|| self.table[self.slot(p)].filter(within))
    }

    /// Makes `r` the last reference, and (every few points, which is enough to find one
    /// after a long step) the one kept for its cell.
    fn keep(&mut self, r: Reference) {
        self.last = Some(r);
        self.kept += 1;
        if self.kept.is_multiple_of(KEEP_EVERY) {
            let s = self.slot(r.p);
            self.table[s] = Some(r);
        }
    }

    /// The last slope bound when its ball holds the segment from `a` to `b` and it lets a step
    /// of length `step` through with room `room`.
    fn slope_cached(&self, a: Vec3A, b: Vec3A, step: f32, room: f64) -> Option<f32> {
        self.slope_holding(a, b).filter(|&s| (s as f64) * (step as f64) < room)
    }

    /// The last slope bound when its ball holds the segment from `a` to `b`.
    fn slope_holding(&self, a: Vec3A, b: Vec3A) -> Option<f32> {
        let (c, r, s) = self.slope?;
        ((a - c).length() <= r && (b - c).length() <= r).then_some(s)
    }

    /// A bound on |∇w_C| over the segment from `a` to `b` that lets a step of length `step`
    /// through with room `room` (the interval's distance from the threshold): the last bound,
    /// where its ball holds the segment; else one over a ball `span` steps wide around it, so
    /// that the steps that follow along a row or a curve usually stay inside (the span doubles,
    /// up to [`SPAN`], after a bound that lets its steps through, and halves after one that
    /// does not). `None` when none is small enough.
    fn slope(&mut self, cap: &Cap, a: Vec3A, b: Vec3A, step: f32, room: f64) -> Option<f32> {
        let fits = |s: f32, steps: f64| (s as f64) * step as f64 * steps < room;
        if let Some(s) = self.slope_holding(a, b) {
            return fits(s, 1.0).then_some(s);
        }
        let c = (a + b) * 0.5;
        let span = self.span as f32;
        let radius = 0.5 * span * step.max(f32::MIN_POSITIVE) * (1.0 + 1e-5);
        let limit = (room / (span as f64 * step as f64)) as f32;
        let s = cap.slope(c, radius, limit);
        if s >= limit {
            // The bound stopped short of its whole sum: it bounds nothing.
            self.span = (self.span / 2).max(1);
            self.slope = None;
            return None;
        }
        self.slope = Some((c, radius, s));
        if fits(s, span as f64) {
            self.span = (self.span * 2).min(SPAN);
            Some(s)
        } else {
            self.span = (self.span / 2).max(1);
            fits(s, 1.0).then_some(s)
        }
    }

    /// n and w_C at `p` from reference `r`, when they decide p with w_S's interval missing ½ by
    /// more than `margin`.
    fn carry(
        &mut self,
        mesh: WalkMesh,
        r: &Reference,
        p: Vec3A,
        d: f32,
        margin: f64,
        cap_at: CapAt,
    ) -> Option<Reference> {
        // The margin covers the rounding of the step's length and of the distances (squared:
        // the length itself is wanted only where the cap's far bound does not decide).
        let (step2, reach) = ((p - r.p).length_squared(), r.d.max(d));
        let free = step2 * ((1.0 + 1e-5) * (1.0 + 1e-5)) < reach * reach * ((1.0 - 1e-5) * (1.0 - 1e-5));
        let mut n = r.n;
        if !free {
            n += winding_jump(mesh.bvh, r.p.into(), p.into());
        }
        let Some(cap) = mesh.cap else {
            // w_S = n exactly: it misses ½ by ½.
            self.carried += 1;
            return Some(Reference { p, d, n, wc: Winding { w: 0.0, err: 0.0 } });
        };
        let jump = cap.jump(r.p, p);
        n += jump;
        // Inside: w_S = n − w_C > ½, i.e. w_C < n − ½.
        let t = n as f64 - 0.5;
        // Far from the cap, its area alone bounds w_C.
        if cap.far_decides(p, t, margin) {
            // The bound's own interval is not kept: a step that the far bound no longer
            // decides is near the cap, where the carried interval would be too wide anyway.
            self.carried += 1;
            return Some(Reference { p, d, n, wc: Winding { w: 0.0, err: f64::INFINITY } });
        }
        let step = step2.sqrt();
        let w = r.wc.w + jump as f64;
        let room = (w - t).abs() - r.wc.err - margin;
        // w_C carried over the step by slope bound s.
        let by_slope =
            |s: f32| Reference { p, d, n, wc: Winding { w, err: r.wc.err + (s as f64 * step as f64) * (1.0 + 1e-6) } };
        // The last slope bound, where its ball holds the step.
        if room > 0.0
            && let Some(s) = self.slope_cached(r.p, p, step, room)
        {
            self.carried += 1;
            return Some(by_slope(s));
        }
        let decides = |wc: Winding| (wc.w - t).abs() > wc.err + margin;
        if let Some(wc) = cap_at(&decides)
            && decides(wc)
        {
            self.carried += 1;
            return Some(Reference { p, d, n, wc });
        }
        if room > 0.0
            && let Some(s) = self.slope(cap, r.p, p, step, room)
        {
            self.carried += 1;
            return Some(by_slope(s));
        }
        self.cap_evaluated += 1;
        let wc = cap.winding(p, Goal::decide(t).with_margin(margin).and_within(CAP_ERR));
        ((wc.w - t).abs() > wc.err + margin).then_some(Reference { p, d, n, wc })
    }
}
