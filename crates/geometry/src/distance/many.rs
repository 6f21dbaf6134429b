//! Signed distances at many arbitrary points at once, on all threads: the points are ordered
//! along a Morton curve so that consecutive ones are near each other, then answered a packet at
//! a time ([`crate::query::point_mesh_packet`]) where the CPU has AVX2 or AVX-512F, each packet starting from its
//! predecessor's triangles; with parity signs a point near an already signed one (nearer than
//! either's distance to the surface) copies its sign. The values are [`MeshDistance::signed`]'s,
//! bit for bit.

use crate::distance::MeshDistance;
use crate::mesh::morton::morton_order;
use crate::query::point_mesh_packet::{LANES, Packet, closest, width};
use crate::sign::SignMethod;
use glam::{Vec3, Vec3A};
use rayon::prelude::*;

/// Packets per parallel task (each task keeps its own seeds).
const PACKETS_PER_TASK: usize = 256;

impl MeshDistance {
    /// φ at every point of `points` into `out` (the same length): the exact signed distance,
    /// negative inside, as [`MeshDistance::signed`] gives it. Non-finite points get NaN.
    ///
    /// # Panics
    /// When `out` and `points` differ in length.
    pub fn signed_distances(&self, points: &[Vec3], out: &mut [f32]) {
        assert_eq!(points.len(), out.len(), "one output per point");
        let lanes = width().unwrap_or(1);
        let order = morton_order(points);
        let task = lanes * PACKETS_PER_TASK;
        let mut sorted = vec![0.0f32; order.len()];
        sorted.par_chunks_mut(task).zip(order.par_chunks(task)).for_each(|(vals, ids)| {
            if lanes == 1 {
                for (v, &i) in vals.iter_mut().zip(ids) {
                    *v = self.signed(points[i as usize]).distance;
                }
                return;
            }
            let mut seeds = [0u32; LANES];
            // Points whose sign is known (this packet's and the last one's): a point nearer to
            // one of them than the larger of their distances shares its sign, the surface
            // being farther from one of the two than the other is (as the grid bake copies
            // signs along rows). Only closed meshes' parity allows it: w can pass ½ off the
            // surface of an open one.
            let copy = self.sign == SignMethod::Parity;
            let slack = 1e-5 * self.bounds.diagonal();
            let mut known: Vec<(Vec3A, f32, bool)> = Vec::with_capacity(2 * LANES);
            for (k, (vals, ids)) in vals.chunks_mut(lanes).zip(ids.chunks(lanes)).enumerate() {
                // A short last packet repeats its last point.
                let pts: [Vec3A; LANES] = std::array::from_fn(|l| points[ids[l.min(ids.len() - 1)] as usize].into());
                let mut pk = Packet::new(&pts[..lanes]);
                let ran = closest(&self.bvh, &mut pk, lanes, if k == 0 { &[] } else { &seeds[..lanes] });
                debug_assert!(ran, "`width` said this CPU runs {lanes} lanes");
                seeds = pk.tri;
                let keep = known.len().saturating_sub(lanes);
                known.drain(..keep);
                for (l, v) in vals.iter_mut().enumerate() {
                    let (p, d) = (pts[l], pk.d2.0[l].sqrt());
                    if d == 0.0 {
                        *v = d;
                        continue;
                    }
                    let near = |&&(q, dq, _): &&(Vec3A, f32, bool)| (q - p).length() + slack < d.max(dq);
                    let inside = match known.iter().find(near) {
                        Some(&(_, _, inside)) if copy => inside,
                        _ => self.inside(p),
                    };
                    *v = if inside { -d } else { d };
                    known.push((p, d, inside));
                }
            }
        });
        for (v, &i) in sorted.iter().zip(&order) {
            out[i as usize] = *v;
        }
        for (o, p) in out.iter_mut().zip(points) {
            if !p.is_finite() {
                *o = f32::NAN;
            }
        }
    }
}
