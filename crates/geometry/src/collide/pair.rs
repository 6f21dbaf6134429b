//! Two meshes as a pair, B placed like `collide` places it: the exact distance between their
//! surfaces with the closest points ([`mesh_distance`]), and where the solids overlap the
//! penetration depth, the deepest point with its normal and a reduced set of contacts.
//!
//! Depth is the largest distance of a point of either surface inside the other solid: max over
//! x on B of −φ_A(x), and the same with A and B swapped. φ is 1-Lipschitz, so on a triangle
//! whose centroid c is farthest r from its corners, −φ ≤ −φ(c) + r; branch and bound splits
//! the triangles whose bound exceeds the best value found by more than the tolerance into four,
//! until none does: the depth is then certified within it. Signs are A's and B's own (parity
//! for closed meshes, winding numbers for open ones).

use super::placement::{Placement, SimilarityTransform};
use crate::distance::MeshDistance;
use crate::mesh::Mesh;
use crate::mesh::components::Components;
use crate::query::mesh_mesh::{MeshPairHit, PairScratch, mesh_distance};
use crate::sign::SignMethod;
use glam::{Quat, Vec3, Vec3A};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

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
#[derive(Debug, Clone, PartialEq)]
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
        let xf = self.transform(placement);
        let closest =
            mesh_distance(&self.a.bvh, &self.b.bvh, &xf, &mut self.scratch).expect("meshes have at least one triangle");
        let diag = self.a_mesh.bounds().diagonal().min(self.b_mesh.bounds().diagonal() * xf.scale);
        let tolerance = self.relative_tolerance * diag;
        if closest.distance > 0.0 && !self.may_contain(&xf) {
            return PairReport {
                closest,
                intersecting: false,
                depth: 0.0,
                deepest: None,
                contacts: Vec::new(),
                tolerance,
            };
        }
        // B's surface in A, then A's surface in B (in B's frame, depths scaled back to world).
        let b_in_a = deepest_inside(&self.b_mesh, |p| xf.apply(p), &self.a, tolerance);
        let a_in_b = deepest_inside(&self.a_mesh, |p| xf.unapply(p), &self.b, tolerance / xf.scale);
        let mut found: Vec<(Vec3, f32, Side)> = b_in_a.into_iter().map(|(p, d)| (p, d, Side::B)).collect();
        found.extend(a_in_b.into_iter().map(|(p, d)| (p, d * xf.scale, Side::A)));
        found.sort_by(|x, y| y.1.total_cmp(&x.1));
        let placed: Vec<Contact> = found
            .into_iter()
            .map(|(p, depth, on)| {
                let point = if on == Side::A { xf.apply(p) } else { p };
                Contact { point, normal: Vec3::ZERO, depth, on }
            })
            .collect();
        // The deepest stays first; then the other solid's outward normal at its point nearest
        // each (in its frame, then world).
        let mut contacts = reduce(placed, diag);
        for c in &mut contacts {
            c.normal = match c.on {
                Side::B => (self.a.closest(c.point).point - c.point).normalize_or_zero(),
                Side::A => {
                    let p = xf.unapply(c.point);
                    xf.forward.transform_vector3(self.b.closest(p).point - p).normalize_or_zero()
                }
            };
        }
        let deepest = contacts.first().copied();
        let depth = deepest.map_or(0.0, |d| d.depth);
        PairReport {
            closest,
            intersecting: closest.distance == 0.0 || depth > 0.0,
            depth,
            deepest,
            contacts,
            tolerance,
        }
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

/// The points of `surface` (its triangles mapped by `to_solid` into `solid`'s frame) inside
/// `solid`, with their depths, in `solid`'s frame: the deepest (certified within `tol`) first,
/// then each triangle's centroid that is inside. Empty when no point found is inside.
fn deepest_inside(
    surface: &Mesh,
    to_solid: impl Fn(Vec3) -> Vec3 + Sync,
    solid: &MeshDistance,
    tol: f32,
) -> Vec<(Vec3, f32)> {
    // Evaluations at most: beyond this the depth is reported with the bound reached.
    const BUDGET: usize = 200_000;
    let (lo, hi) = (Vec3A::from(solid.bounds.min), Vec3A::from(solid.bounds.max));
    // The triangles that reach the solid's box, placed, with their centroids.
    let tris: Vec<[Vec3; 3]> = (0..surface.triangle_count())
        .map(|t| surface.corners(t).map(&to_solid))
        .filter(|w| {
            let (tlo, thi) = (Vec3A::from(w[0].min(w[1]).min(w[2])), Vec3A::from(w[0].max(w[1]).max(w[2])));
            // With occupancy cells, a triangle whose box lies in outside cells holds no point inside.
            let outside =
                solid.occupancy().is_some_and(|o| o.classify_box((tlo + thi) * 0.5, (thi - tlo) * 0.5) == Some(false));
            !(thi.cmplt(lo) | tlo.cmpgt(hi)).any() && !outside
        })
        .collect();
    let centroid = |t: &[Vec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
    let spread = |t: &[Vec3; 3], c: Vec3| t.iter().map(|v| (*v - c).length()).fold(0.0f32, f32::max) * (1.0 + 1e-6);
    let centres: Vec<Vec3> = tris.iter().map(centroid).collect();
    let mut phi = vec![0.0f32; centres.len()];
    solid.signed_distances(&centres, &mut phi);
    let mut found: Vec<(Vec3, f32)> =
        centres.iter().zip(&phi).filter(|(_, d)| **d < 0.0).map(|(c, d)| (*c, -d)).collect();
    found.sort_by(|x, y| y.1.total_cmp(&x.1));
    let mut best = found.first().copied();
    // Triangles (and their pieces) whose bound on −φ exceeds the best by more than `tol`,
    // largest bound first (non-negative floats order as their bits).
    let floor = |best: &Option<(Vec3, f32)>| best.map_or(0.0, |b| b.1);
    let mut heap: BinaryHeap<(u32, Reverse<u32>)> = BinaryHeap::new();
    let mut pieces: Vec<[Vec3; 3]> = Vec::new();
    for ((t, c), d) in tris.iter().zip(&centres).zip(&phi) {
        let upper = -d + spread(t, *c);
        if upper > 0.0 && upper > floor(&best) + tol {
            heap.push((upper.to_bits(), Reverse(pieces.len() as u32)));
            pieces.push(*t);
        }
    }
    let mut evals = centres.len();
    while let Some((u, Reverse(id))) = heap.pop() {
        if f32::from_bits(u) <= floor(&best) + tol || evals >= BUDGET {
            break;
        }
        let t = pieces[id as usize];
        let m = [(t[0] + t[1]) * 0.5, (t[1] + t[2]) * 0.5, (t[2] + t[0]) * 0.5];
        for child in [[t[0], m[0], m[2]], [m[0], t[1], m[1]], [m[2], m[1], t[2]], [m[0], m[1], m[2]]] {
            let c = centroid(&child);
            let d = solid.signed(c).distance;
            evals += 1;
            if d < 0.0 && best.is_none_or(|b| -d > b.1) {
                best = Some((c, -d));
            }
            let upper = -d + spread(&child, c);
            if upper > 0.0 && upper > floor(&best) + tol {
                heap.push((upper.to_bits(), Reverse(pieces.len() as u32)));
                pieces.push(child);
            }
        }
    }
    if let Some(b) = best
        && found.first().is_none_or(|f| f.1 < b.1)
    {
        found.insert(0, b);
    }
    found
}

/// At most [`MAX_CONTACTS`] of `contacts` (sorted deepest first), one per cell of a grid a
/// sixteenth of `diag` wide (the deepest in each), so that they spread over the overlap.
fn reduce(contacts: Vec<Contact>, diag: f32) -> Vec<Contact> {
    let cell = (diag / 16.0).max(f32::MIN_POSITIVE);
    let mut seen: HashSet<[i32; 3]> = HashSet::new();
    let mut out = Vec::new();
    for c in contacts {
        let k = (c.point / cell).floor().as_ivec3().to_array();
        if seen.insert(k) {
            out.push(c);
            if out.len() == MAX_CONTACTS {
                break;
            }
        }
    }
    out
}
