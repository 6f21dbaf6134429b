//! The JSON records of the collision answers (SPEC: Collide, Distance), built here once so the
//! CLI's `--json` and the Python module's dicts are the same objects. Timings are not part of
//! them: each caller adds its own `ms` keys, which it alone measures.

use super::force::PenaltySummary;
use super::mesh::MeshContact;
use super::pair::{Contact, PairReport, Side};
use super::sdf::SdfContact;
use crate::query::mesh_mesh::MeshPairHit;
use crate::sign::SignMethod;
use serde_json::{Value, json};

/// A closest pair as `{"a", "b", "triangle_a", "triangle_b"}` (world coordinates, B placed).
pub fn closest(c: &MeshPairHit) -> Value {
    json!({"a": c.a.to_array(), "b": c.b.to_array(), "triangle_a": c.triangle_a, "triangle_b": c.triangle_b})
}

/// `collide --json`'s `distance` object without its `ms`: the surfaces' exact distance and
/// the witnesses (SPEC Distance's `distance` and `closest`).
pub fn distance(c: &MeshPairHit) -> Value {
    json!({"distance": c.distance, "closest": closest(c)})
}

/// `collide --json`'s `force` object: ΣF, its point of application and torques, the elasticity
/// `k` and where φ came from (`"exact"` for the meshes, `"sdf"` for A's grid).
pub fn force(f: &PenaltySummary, k: f32, source: &str) -> Value {
    json!({"total": f.total.to_array(), "point": f.point.to_array(), "torque": f.torque.to_array(), "k": k,
           "centroid": f.centroid.to_array(), "torque_about_centroid": f.torque_about_centroid.to_array(),
           "source": source})
}

impl MeshContact {
    /// `collide --json`'s `mesh` object without its timings: `colliding`, the counts of inside
    /// vertices both ways, `touching`, the sign method used and, with `indices`, the lists.
    pub fn record(&self, sign: SignMethod, indices: bool) -> Value {
        let mut m = json!({"colliding": self.colliding, "b_in_a": self.b_in_a.len(), "a_in_b": self.a_in_b.len(),
                           "touching": self.touching, "sign": sign.to_string()});
        if indices {
            m["b_in_a_indices"] = json!(self.b_in_a);
            m["a_in_b_indices"] = json!(self.a_in_b);
        }
        m
    }
}

impl SdfContact {
    /// `collide --json`'s `sdf` object without its timings and backend: `colliding`, the count
    /// of B's vertices with φ < 0 and, with `indices`, their list.
    pub fn record(&self, indices: bool) -> Value {
        let mut s = json!({"colliding": !self.b_in_a.is_empty(), "b_in_a": self.b_in_a.len()});
        if indices {
            s["b_in_a_indices"] = json!(self.b_in_a);
        }
        s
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

impl PairReport {
    /// The record `distance --json` prints (SPEC, Distance) without its `ms` and `toi`:
    /// `distance`, `intersecting`, `closest`, `depth`, `deepest`, `contacts`, `tolerance`.
    pub fn record(&self) -> Value {
        let contact =
            |k: &Contact| json!({"point": k.point.to_array(), "normal": k.normal.to_array(), "depth": k.depth});
        let deepest = self.deepest.map(|d| {
            let mut v = contact(&d);
            v["on"] = json!(match d.on {
                Side::A => "a",
                Side::B => "b",
            });
            v
        });
        json!({
            "distance": self.closest.distance,
            "intersecting": self.intersecting,
            "closest": closest(&self.closest),
            "depth": self.depth,
            "deepest": deepest,
            "contacts": self.contacts.iter().map(contact).collect::<Vec<_>>(),
            "tolerance": self.tolerance,
        })
    }
}

/// Adds `extra`'s keys to the object `v` (a caller's timings and settings).
pub fn with(mut v: Value, extra: Value) -> Value {
    if let (Value::Object(m), Value::Object(e)) = (&mut v, extra) {
        m.extend(e);
    }
    v
}
