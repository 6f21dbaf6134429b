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
use crate::query::mesh_mesh::{MeshPairHit, PairScratch, mesh_distance};
use crate::sign::SignMethod;
use glam::{Vec3, Vec3A};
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
            a_mesh: a.clone(),
            b_mesh: b.clone(),
            b_centre: b.bounds().centre(),
            scratch: PairScratch::default(),
            relative_tolerance: 1e-4,
        }
    }

    /// A's distance structure.
    pub fn a(&self) -> &MeshDistance {
        &self.a
    }

    /// B's distance structure, in B's own frame.
    pub fn b(&self) -> &MeshDistance {
        &self.b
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
        // B's surface in A, then A's surface in B (B's frame, distances scaled back to world).
        let b_in_a = deepest_inside(
            &self.b_mesh,
            |p| xf.apply(p),
            |x| {
                let s = self.a.signed(x);
                (s.distance, s.hit.point)
            },
            &self.a_mesh.bounds(),
            tolerance,
        );
        let a_in_b = deepest_inside(
            &self.a_mesh,
            |p| xf.unapply(p),
            |x| {
                let s = self.b.signed(x);
                (s.distance, s.hit.point)
            },
            &self.b_mesh.bounds(),
            tolerance / xf.scale,
        );
        let mut contacts: Vec<Contact> = Vec::new();
        let mut deepest: Option<Contact> = None;
        for (found, side) in [(b_in_a, Side::B), (a_in_b, Side::A)] {
            let Some(found) = found else { continue };
            for c in found.contacts {
                // A's points were found in B's frame: back to world.
                let c = match side {
                    Side::B => Contact { on: side, ..c },
                    Side::A => Contact {
                        point: xf.apply(c.point),
                        normal: xf.forward.transform_vector3(c.normal).normalize_or_zero(),
                        depth: c.depth * xf.scale,
                        on: side,
                    },
                };
                contacts.push(c);
            }
        }
        contacts.sort_by(|x, y| y.depth.total_cmp(&x.depth));
        if let Some(first) = contacts.first() {
            deepest = Some(*first);
        }
        let contacts = reduce(contacts, diag);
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
}

/// Points of one surface inside the other solid, the deepest first.
struct Found {
    contacts: Vec<Contact>,
}

/// The points of `surface` (its triangles mapped by `to_solid` into the solid's frame) inside
/// the solid whose signed distance and nearest point `phi` gives, as contacts in the solid's
/// frame: the deepest (certified within `tol`) first, then each triangle's centroid that is
/// inside. `None` when no point found is inside.
fn deepest_inside(
    surface: &Mesh,
    to_solid: impl Fn(Vec3) -> Vec3,
    phi: impl Fn(Vec3) -> (f32, Vec3),
    solid_box: &crate::mesh::Bounds,
    tol: f32,
) -> Option<Found> {
    // Evaluations at most: beyond this the depth is reported with the bound reached.
    const BUDGET: usize = 200_000;
    let (lo, hi) = (Vec3A::from(solid_box.min), Vec3A::from(solid_box.max));
    // Triangles (and their pieces) still open, by their bound on −φ, largest first.
    let mut heap: BinaryHeap<(u32, Reverse<u32>)> = BinaryHeap::new();
    let mut pieces: Vec<[Vec3; 3]> = Vec::new();
    let mut best: Option<Contact> = None;
    let mut contacts = Vec::new();
    let evals = std::cell::Cell::new(0usize);
    let contact = |x: Vec3, (d, y): (f32, Vec3)| Contact {
        point: x,
        normal: (y - x).normalize_or_zero(),
        depth: -d,
        on: Side::B,
    };
    // The bound as an order key: non-negative floats order as their bits.
    let key = |u: f32| u.max(0.0).to_bits();
    let mut consider =
        |t: [Vec3; 3], best: &mut Option<Contact>, heap: &mut BinaryHeap<_>, pieces: &mut Vec<_>, first: bool| {
            let c = (t[0] + t[1] + t[2]) / 3.0;
            let r = t.iter().map(|v| (*v - c).length()).fold(0.0f32, f32::max) * (1.0 + 1e-6);
            let v = phi(c);
            evals.set(evals.get() + 1);
            if v.0 < 0.0 {
                let k = contact(c, v);
                if first {
                    contacts.push(k);
                }
                if best.is_none_or(|b| k.depth > b.depth) {
                    *best = Some(k);
                }
            }
            let upper = -v.0 + r;
            let floor = best.map_or(0.0, |b| b.depth);
            if upper > floor + tol && upper > 0.0 {
                heap.push((key(upper), Reverse(pieces.len() as u32)));
                pieces.push(t);
            }
        };
    for t in 0..surface.triangle_count() {
        let w = surface.corners(t).map(&to_solid);
        let (tlo, thi) = (Vec3A::from(w[0].min(w[1]).min(w[2])), Vec3A::from(w[0].max(w[1]).max(w[2])));
        if (thi.cmplt(lo) | tlo.cmpgt(hi)).any() {
            continue;
        }
        consider(w, &mut best, &mut heap, &mut pieces, true);
    }
    while let Some((u, Reverse(id))) = heap.pop() {
        let t = pieces[id as usize];
        let floor = best.map_or(0.0, |b| b.depth);
        if f32::from_bits(u) <= floor + tol || evals.get() >= BUDGET {
            break;
        }
        let m = [(t[0] + t[1]) * 0.5, (t[1] + t[2]) * 0.5, (t[2] + t[0]) * 0.5];
        for child in [[t[0], m[0], m[2]], [m[0], t[1], m[1]], [m[2], m[1], t[2]], [m[0], m[1], m[2]]] {
            consider(child, &mut best, &mut heap, &mut pieces, false);
        }
    }
    let best = best?;
    contacts.retain(|c| c.depth > 0.0);
    contacts.insert(0, best);
    Some(Found { contacts })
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
