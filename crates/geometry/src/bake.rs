//! Whole-grid signed distance and vector force field, on all threads.
//!
//! Rows along z (contiguous in memory) are the unit of work. Within a row each exact query
//! starts from the previous sample's closest triangle: its distance bounds the search from the
//! outset (usually it is the answer), which prunes most of the BVH without changing any value.
//! With the parity method, a sample's sign is copied from its row neighbour whenever either of
//! the two is farther than the spacing from the surface: the ball of that radius around it holds
//! the segment between them and no surface, so the surface cannot separate them. Only samples near the surface cast rays. With winding-number
//! signs, a large grid first builds an [`Occupancy`] grid (unless the `MeshDistance` has one), so
//! only samples near the surface or the boundary evaluate w. The values stay exact.

use crate::closest_point::closest_point_from;
use crate::distance::MeshDistance;
use crate::grid::{GridSpec, SdfGrid};
use crate::nearest_vertex::NearestVertex;
use crate::occupancy::{MIN_CELLS, Occupancy};
use crate::sign::SignMethod;
use crate::sign::parity::inside_by_parity;
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How distances are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DistanceMethod {
    /// The exact distance to the nearest surface point (BVH).
    Exact,
    /// The seed's nearest-vertex approximation.
    NearestVertex,
}

impl std::str::FromStr for DistanceMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "exact" => Ok(DistanceMethod::Exact),
            "nearest-vertex" => Ok(DistanceMethod::NearestVertex),
            _ => Err(format!("unknown method '{s}' (exact or nearest-vertex)")),
        }
    }
}

impl std::fmt::Display for DistanceMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DistanceMethod::Exact => "exact",
            DistanceMethod::NearestVertex => "nearest-vertex",
        })
    }
}

/// Called with the number of rows finished so far (of nx·ny), from any thread.
pub type Progress<'a> = &'a (dyn Fn(usize) + Sync);

/// Exact φ (negative inside) at every sample of `spec`, and the VFF when `with_vff`.
pub fn bake(md: &MeshDistance, spec: GridSpec, with_vff: bool, progress: Progress) -> SdfGrid {
    let nz = spec.dims.z as usize;
    let done = AtomicUsize::new(0);
    // Rounding margin for the sign copy (distances are f32).
    let h = spec.spacing;
    let slack = 1e-5 * (h + md.bounds.diagonal());
    // Worth its build (about one evaluation per cell) once the grid has twice the fewest cells
    // an occupancy grid has in samples (bunny at samples-x 64, 213k samples: 1.77 -> 0.61 s);
    // a cell per eight samples, MIN_CELLS at least.
    let samples = spec.len().unwrap_or(0);
    let occupancy = match md.winding_tree() {
        Some(tree) if md.occupancy().is_none() && samples > 2 * MIN_CELLS => {
            Occupancy::for_winding_with_cells(&md.bvh, tree, &md.bounds, samples / 8)
        }
        _ => None,
    };
    let inside = |p: Vec3| match &occupancy {
        Some(o) => o.decide(&md.bvh, p).unwrap_or_else(|| md.inside(p)),
        None => md.inside(p),
    };
    let row = |r: usize, vals: &mut [f32], dirs: Option<&mut [Vec3]>| {
        let ny = spec.dims.y as usize;
        let (i, j) = ((r / ny) as u32, (r % ny) as u32);
        let mut prev: Option<(f32, bool)> = None;
        let mut near: Option<u32> = None;
        let mut dirs = dirs;
        for k in 0..nz {
            let p = spec.point(i, j, k as u32);
            // From the previous sample's triangle: usually the answer, or nearly.
            let hit = closest_point_from(&md.bvh, p, near.unwrap_or(0));
            near = Some(hit.leaf_triangle);
            let hit = hit.hit(&md.bvh);
            let d = hit.distance;
            let inside = if d == 0.0 {
                false
            } else {
                match (md.sign, prev) {
                    (SignMethod::Parity, Some((pd, pin))) if pd.max(d) > h + slack => pin,
                    (SignMethod::Parity, _) => md.bounds.contains(p) && inside_by_parity(&md.bvh, p),
                    _ => inside(p),
                }
            };
            vals[k] = if inside { -d } else { d };
            if let Some(dv) = dirs.as_deref_mut() {
                dv[k] = if inside && d > 0.0 { (hit.point - p) / d } else { Vec3::ZERO };
            }
            prev = Some((d, inside));
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
    };
    for_each_row(spec, with_vff, row)
}

/// The seed's nearest-vertex φ and VFF (unit vector toward the nearest vertex at inside samples).
pub fn bake_nearest_vertex(nv: &NearestVertex, spec: GridSpec, with_vff: bool, progress: Progress) -> SdfGrid {
    let nz = spec.dims.z as usize;
    let ny = spec.dims.y as usize;
    let done = AtomicUsize::new(0);
    let row = |r: usize, vals: &mut [f32], mut dirs: Option<&mut [Vec3]>| {
        let (i, j) = ((r / ny) as u32, (r % ny) as u32);
        for k in 0..nz {
            let p = spec.point(i, j, k as u32);
            let (d, v) = nv.signed(p);
            vals[k] = d;
            if let Some(dv) = dirs.as_deref_mut() {
                dv[k] = if d < 0.0 { (nv.position(v) - p).normalize_or_zero() } else { Vec3::ZERO };
            }
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
    };
    for_each_row(spec, with_vff, row)
}

/// Allocates φ (and the VFF) for `spec` and fills them row by row (rows of nz samples along z,
/// `row(r, values, vff)` with r = i·ny + j) on all threads.
fn for_each_row(
    spec: GridSpec,
    with_vff: bool,
    row: impl Fn(usize, &mut [f32], Option<&mut [Vec3]>) + Sync,
) -> SdfGrid {
    let nz = spec.dims.z as usize;
    let n = spec.len().unwrap_or(0);
    let mut values = vec![0.0f32; n];
    let mut vff = if with_vff { vec![Vec3::ZERO; n] } else { Vec::new() };
    if with_vff {
        values.par_chunks_mut(nz).zip(vff.par_chunks_mut(nz)).enumerate().for_each(|(r, (v, d))| row(r, v, Some(d)));
    } else {
        values.par_chunks_mut(nz).enumerate().for_each(|(r, v)| row(r, v, None));
    }
    SdfGrid { spec, values, vff: with_vff.then_some(vff) }
}
