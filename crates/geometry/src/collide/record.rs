//! The records of the collision answers (SPEC: Collide, Distance) as types, built here once so
//! the CLI's `--json` and the Python module's dicts are the same objects: each front end
//! serialises them (serde) and converts nothing by hand. Timings are fields the caller fills,
//! since it alone measures them.

use super::force::PenaltySummary;
use super::mesh::MeshContact;
use super::pair::{Contact, PairReport, Side};
use super::sdf::SdfContact;
use crate::grid::Interp;
use crate::query::mesh_mesh::MeshPairHit;
use crate::sign::SignMethod;
use serde::Serialize;

/// A closest pair (world coordinates, B placed): the witness points on A and B and their
/// triangles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosestRecord {
    /// The witness on A.
    pub a: [f32; 3],
    /// The witness on B.
    pub b: [f32; 3],
    /// A's triangle holding `a`.
    pub triangle_a: u32,
    /// B's triangle holding `b`.
    pub triangle_b: u32,
}

impl From<&MeshPairHit> for ClosestRecord {
    fn from(c: &MeshPairHit) -> Self {
        ClosestRecord { a: c.a.to_array(), b: c.b.to_array(), triangle_a: c.triangle_a, triangle_b: c.triangle_b }
    }
}

/// `collide --json`'s `distance` object: the surfaces' exact distance, the witnesses, and the
/// query's milliseconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DistanceRecord {
    /// The exact distance between the surfaces (0 when they touch or cross), mesh units.
    pub distance: f64,
    /// Where it is reached.
    pub closest: ClosestRecord,
    /// The query's time, milliseconds.
    pub ms: f64,
}

impl DistanceRecord {
    /// The record of `hit`, found in `ms` milliseconds.
    pub fn new(hit: &MeshPairHit, ms: f64) -> Self {
        DistanceRecord { distance: hit.distance, closest: hit.into(), ms }
    }
}

/// `collide --json`'s `force` object: ΣF, its point of application and torques, the elasticity
/// and where φ came from (`"exact"` for the meshes, `"sdf"` for A's grid).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceRecord {
    /// ΣF over B's inside vertices.
    pub total: [f32; 3],
    /// Where ΣF applies (the inside vertices' mean, or B's centre with none).
    pub point: [f32; 3],
    /// Σ (p − point) × F.
    pub torque: [f32; 3],
    /// The penalty's elasticity.
    pub k: f32,
    /// B's centroid (world).
    pub centroid: [f32; 3],
    /// Σ (p − centroid) × F.
    pub torque_about_centroid: [f32; 3],
    /// `"exact"` or `"sdf"`.
    pub source: &'static str,
}

impl ForceRecord {
    /// The record of `f` at elasticity `k`, φ from `source`.
    pub fn new(f: &PenaltySummary, k: f32, source: &'static str) -> Self {
        ForceRecord {
            total: f.total.to_array(),
            point: f.point.to_array(),
            torque: f.torque.to_array(),
            k,
            centroid: f.centroid.to_array(),
            torque_about_centroid: f.torque_about_centroid.to_array(),
            source,
        }
    }
}

/// `collide --json`'s `mesh` object: contact by the meshes themselves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshRecord {
    /// Whether the meshes touch or cross.
    pub colliding: bool,
    /// B's vertices inside A.
    pub b_in_a: usize,
    /// A's vertices inside B.
    pub a_in_b: usize,
    /// Whether the surfaces cross or touch.
    pub touching: bool,
    /// The sign method used (`parity` or `winding`).
    pub sign: String,
    /// B's inside vertices, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b_in_a_indices: Option<Vec<u32>>,
    /// A's inside vertices, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub a_in_b_indices: Option<Vec<u32>>,
    /// The query's time, milliseconds.
    pub ms: f64,
    /// The collider's build time, milliseconds.
    pub build_ms: f64,
}

impl MeshContact {
    /// The record of this contact, found with `sign` in `ms` milliseconds by a collider built in
    /// `build_ms`; with `indices`, the lists of inside vertices.
    pub fn record(&self, sign: SignMethod, indices: bool, ms: f64, build_ms: f64) -> MeshRecord {
        MeshRecord {
            colliding: self.colliding,
            b_in_a: self.b_in_a.len(),
            a_in_b: self.a_in_b.len(),
            touching: self.touching,
            sign: sign.to_string(),
            b_in_a_indices: indices.then(|| self.b_in_a.clone()),
            a_in_b_indices: indices.then(|| self.a_in_b.clone()),
            ms,
            build_ms,
        }
    }
}

/// How an SDF query ran: its times, whether the grid came from the cache, the interpolation,
/// the backend and the grid's size.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SdfRun {
    /// The query's time, milliseconds.
    pub ms: f64,
    /// Baking (or loading) A's grid, milliseconds.
    pub bake_ms: f64,
    /// Whether the grid came from the cache.
    pub cached: bool,
    /// Setting up the GPU collider, milliseconds (0 on the CPU).
    pub gpu_setup_ms: f64,
    /// `trilinear` or `idw`.
    #[serde(serialize_with = "as_text")]
    pub interp: Interp,
    /// `cpu` or the adapter's name.
    pub backend: String,
    /// The grid's samples along x, y, z.
    pub dims: [u32; 3],
    /// With a sparse grid (`collide --narrow-band K`): the band's half-width in samples.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub narrow_band: Option<f32>,
}

fn as_text<S: serde::Serializer>(i: &Interp, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(i)
}

/// `collide --json`'s `sdf` object: contact by A's grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SdfRecord {
    /// Whether any of B's vertices has φ < 0.
    pub colliding: bool,
    /// B's vertices with φ < 0.
    pub b_in_a: usize,
    /// Their indices, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b_in_a_indices: Option<Vec<u32>>,
    /// How the query ran.
    #[serde(flatten)]
    pub run: SdfRun,
}

impl SdfContact {
    /// The record of this contact, run as `run` says; with `indices`, the inside vertices.
    pub fn record(&self, indices: bool, run: SdfRun) -> SdfRecord {
        SdfRecord {
            colliding: !self.b_in_a.is_empty(),
            b_in_a: self.b_in_a.len(),
            b_in_a_indices: indices.then(|| self.b_in_a.clone()),
            run,
        }
    }

    /// The force's totals, as the mesh method's [`PenaltySummary`].
    pub fn summary(&self) -> PenaltySummary {
        PenaltySummary {
            total: self.total,
            point: self.point,
            torque: self.torque,
            centroid: self.centroid,
            torque_about_centroid: self.torque_about_centroid,
        }
    }
}

/// A total time, milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Total {
    /// Milliseconds.
    pub total: f64,
}

/// `collide --json`: the methods that ran, whether the boxes overlap, the force, the total time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollideRecord {
    /// Contact by the meshes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshRecord>,
    /// The surfaces' distance (with the mesh method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<DistanceRecord>,
    /// Contact by A's grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sdf: Option<SdfRecord>,
    /// Whether B's placed box overlaps A's.
    pub aabb_overlap: bool,
    /// The penalty force (the grid's when the SDF method ran, else the exact one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force: Option<ForceRecord>,
    /// The whole query's time.
    pub ms: Total,
}

/// A contact point: where, the outward normal there, and how deep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactRecord {
    /// The point (world).
    pub point: [f32; 3],
    /// The unit normal out of the other solid.
    pub normal: [f32; 3],
    /// The depth, mesh units.
    pub depth: f32,
}

impl From<&Contact> for ContactRecord {
    fn from(k: &Contact) -> Self {
        ContactRecord { point: k.point.to_array(), normal: k.normal.to_array(), depth: k.depth }
    }
}

/// The deepest point: a contact and the surface it lies on (`"a"` or `"b"`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeepestRecord {
    /// The contact.
    #[serde(flatten)]
    pub contact: ContactRecord,
    /// `"a"` or `"b"`.
    pub on: &'static str,
}

/// A pair query's times, milliseconds (the build and the total where the caller built the pair).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairMs {
    /// Building both meshes' structures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub build: Option<f64>,
    /// The query (and the sweep).
    pub query: f64,
    /// Everything.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total: Option<f64>,
}

/// `distance --json` (SPEC, Distance).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairRecord {
    /// The exact distance between the surfaces (0 when they touch or cross).
    pub distance: f64,
    /// Whether the solids overlap.
    pub intersecting: bool,
    /// The witnesses.
    pub closest: ClosestRecord,
    /// The penetration depth (0 apart).
    pub depth: f32,
    /// The deepest point, when crossing.
    pub deepest: Option<DeepestRecord>,
    /// The contact manifold, when crossing.
    pub contacts: Vec<ContactRecord>,
    /// The depth's certified tolerance.
    pub tolerance: f32,
    /// A's sign method.
    pub sign: String,
    /// With a sweep: the time of impact in [0, 1], or null when B does not reach A.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub toi: Option<Option<f32>>,
    /// With a sweep that hits: the witnesses at the time of impact.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub toi_closest: Option<ClosestRecord>,
    /// The times.
    pub ms: PairMs,
}

impl PairReport {
    /// The record of this report for A's `sign`, with the sweep's answer when there was one
    /// (`Some(None)`: no impact), and the caller's times.
    pub fn record(&self, sign: SignMethod, sweep: Option<Option<(f32, MeshPairHit)>>, ms: PairMs) -> PairRecord {
        PairRecord {
            distance: self.closest.distance,
            intersecting: self.intersecting,
            closest: (&self.closest).into(),
            depth: self.depth,
            deepest: self.deepest.map(|d| DeepestRecord {
                contact: (&d).into(),
                on: match d.on {
                    Side::A => "a",
                    Side::B => "b",
                },
            }),
            contacts: self.contacts.iter().map(ContactRecord::from).collect(),
            tolerance: self.tolerance,
            sign: sign.to_string(),
            toi: sweep.map(|s| s.map(|(t, _)| t)),
            toi_closest: sweep.flatten().map(|(_, hit)| (&hit).into()),
            ms,
        }
    }
}
