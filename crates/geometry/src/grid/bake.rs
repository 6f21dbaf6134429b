//! Whole-grid signed distance and vector force field, on all threads.
//!
//! Distances: where the CPU has AVX2 but not AVX-512F (see [`Search::best`]), slabs of eight x
//! planes are answered by blocks of 8×8×8 samples, each with the list of triangles that can be
//! nearest to it, halved down to packets of 2×2×2 answered among their own lists (the `descent`
//! module; blocks whose lists stay long walk the tree a packet at a time). [`Search::Packets`]
//! instead walks the tree for every packet of 2×2×4 (AVX-512F) or 2×2×2 samples
//! ([`crate::query::point_mesh_packet`]) in slabs of two planes, the packets snaking along z so
//! each starts from its neighbour's triangles. Elsewhere
//! rows along z are the unit of work and each query starts from the previous sample's closest
//! triangle: its distance bounds the search from the outset (usually it is the answer). Every
//! search returns the exact minimum of the computed distances, so the values are the same bit
//! for bit whichever runs.
//!
//! Signs, row by row: with the parity method a sample's sign is copied from its row neighbour
//! whenever either of the two is farther than the spacing from the surface (the ball of that
//! radius around it holds the segment between them and no surface, so the surface cannot
//! separate them); only samples near the surface cast rays. With winding-number signs, w is
//! carried from sample to sample along the rows and from row to row ([`Walk`]): across a step
//! no surface can cross it changes by at most the step times the slope bound near the boundary,
//! elsewhere also by the crossings counted on the segment, so w is evaluated (with its
//! certified bound) only where that interval reaches ½; before the cap's w_C is evaluated at a
//! sample, its certified interpolation from a coarser lattice ([`CapLattice`]) is tried. The
//! values stay exact.

use crate::distance::MeshDistance;
use crate::grid::{GridSpec, SdfGrid, descent};
use crate::query::point_mesh::closest_point_from;
use crate::sign::SignMethod;
use crate::sign::cap_lattice::{CapLattice, LatticeCache};
use crate::sign::parity::inside_by_parity;
use crate::sign::walk::Walk;
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How distances are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DistanceMethod {
    /// The exact distance to the nearest surface point (BVH).
    Exact,
    /// The study's nearest-vertex approximation ([`crate::baseline::nearest_vertex`]).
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

/// How the bake finds closest points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Search {
    /// One tree walk per packet of this many samples ([`crate::query::point_mesh_packet`]: 16 with AVX-512F,
    /// 8 with AVX2); a width this CPU cannot run falls back to [`Search::OneByOne`].
    Packets(usize),
    /// One search per sample, from the previous sample's triangle.
    OneByOne,
    /// Blocks of 8×8×8 samples, each with the list of triangles that can be nearest to it,
    /// halved down to 2×2×2 packets answered among their own lists (AVX2; elsewhere
    /// [`Search::OneByOne`]).
    Descent,
}

impl Search {
    /// The fastest this CPU runs: sixteen-lane packets with AVX-512F, the descent with AVX2
    /// alone (measured against eight-lane packets; against sixteen-lane ones it has not been).
    pub fn best() -> Search {
        match crate::query::point_mesh_packet::width() {
            Some(16) => Search::Packets(16),
            Some(_) => Search::Descent,
            None => Search::OneByOne,
        }
    }
}

/// Exact φ (negative inside) at every sample of `spec`, and the VFF when `with_vff`, by the
/// fastest [`Search`] this CPU runs.
pub fn bake(md: &MeshDistance, spec: GridSpec, with_vff: bool, progress: Progress) -> SdfGrid {
    bake_with(md, spec, with_vff, progress, Search::best())
}

/// As [`bake`] by `search`: every search gives the same values bit for bit (the VFF may pick
/// the other of two equally near points).
pub fn bake_with(md: &MeshDistance, spec: GridSpec, with_vff: bool, progress: Progress, search: Search) -> SdfGrid {
    let done = AtomicUsize::new(0);
    // Rounding margin for the sign copy (distances are f32).
    let h = spec.spacing;
    let slack = 1e-5 * (h + md.bounds.diagonal());
    let walk_mesh = md.walk_mesh();
    // The signs of row (i, j), whose `vals` hold the unsigned distances and `dirs` the vectors to
    // the closest points, visited from its far end when `backward`: the VFF becomes their unit
    // vectors at inside samples. `walk` carries winding numbers from sample to sample (and from
    // row to row: the caller visits rows so that each starts next to where the last ended).
    // `lattice` (open meshes with a cap) interpolates w_C between coarser samples.
    let signs = |i: u32,
                 j: u32,
                 vals: &mut [f32],
                 mut dirs: Option<&mut [Vec3]>,
                 walk: &mut Walk,
                 backward: bool,
                 mut lattice: Option<(&CapLattice, &mut LatticeCache)>| {
        let mut prev: Option<(f32, bool)> = None;
        let n = vals.len();
        for s in 0..n {
            let k = if backward { n - 1 - s } else { s };
            let (d, p) = (vals[k], spec.point(i, j, k as u32));
            let inside = if d == 0.0 {
                false
            } else {
                match (md.sign, prev, walk_mesh) {
                    (SignMethod::Parity, Some((pd, pin)), _) if pd.max(d) > h + slack => pin,
                    (SignMethod::Parity, _, _) => md.bounds.contains(p) && inside_by_parity(&md.bvh, p),
                    (_, _, Some(wm)) => match &mut lattice {
                        Some((l, near)) => {
                            walk.inside_given(wm, p.into(), d, &mut |decides| l.at(i, j, k as u32, near, decides))
                        }
                        None => walk.inside(wm, p.into(), d),
                    },
                    _ => md.inside(p),
                }
            };
            vals[k] = if inside { -d } else { d };
            if let Some(dv) = dirs.as_deref_mut() {
                dv[k] = if inside && d > 0.0 { dv[k] / d } else { Vec3::ZERO };
            }
            prev = Some((d, inside));
        }
    };
    let new_walk = || Walk::new(2.0 * h, md.bounds.diagonal());
    let width = crate::query::point_mesh_packet::width();
    // Packet lanes, or 0 for one search a sample; the descent is slabs of its blocks' side.
    let (lanes, planes) = match search {
        Search::Packets(n) if width.is_some_and(|w| n == 8 || n == w) => (n, 2),
        Search::Descent if width.is_some() => (8, descent::SIDE),
        _ => (0, 1),
    };
    // w_C on coarse lattices, where the walk carries it past a cap.
    let lattice = match (md.sign, walk_mesh) {
        (SignMethod::Parity, _) | (_, None) => None,
        (_, Some(wm)) => wm.cap.map(|c| CapLattice::new(c, spec)),
    };
    if lanes > 0 {
        let balls = (planes == descent::SIDE).then(|| descent::balls(&md.bvh, spec));
        return for_each_slab(spec, planes, with_vff, |i0, vals, mut dirs| {
            if let Some(balls) = &balls {
                let mut scratch = descent::Scratch::default();
                let ran = descent::slab_distances(&md.bvh, balls, spec, i0, vals, dirs.as_deref_mut(), &mut scratch);
                debug_assert!(ran, "the CPU has AVX2");
            } else {
                slab_distances(md, spec, lanes, i0, vals, dirs.as_deref_mut());
            }
            let (ny, nz) = (spec.dims.y as usize, spec.dims.z as usize);
            let rows = vals.len() / nz;
            // Rows in a snake (up the first plane, down the next, ...), each from the end the
            // last one finished at, so consecutive samples are always neighbours.
            let mut walk = new_walk();
            let mut near = LatticeCache::default();
            let mut at_end = false;
            for s in 0..rows {
                let (plane, q) = (s / ny, s % ny);
                let r = plane * ny + if plane % 2 == 0 { q } else { ny - 1 - q };
                let v = &mut vals[r * nz..(r + 1) * nz];
                let d = dirs.as_deref_mut().map(|d| &mut d[r * nz..(r + 1) * nz]);
                let l = lattice.as_ref().map(|l| (l, &mut near));
                signs(i0 + (r / ny) as u32, (r % ny) as u32, v, d, &mut walk, at_end, l);
                at_end = !at_end;
            }
            progress(done.fetch_add(rows, Ordering::Relaxed) + rows);
        });
    }
    let row = |r: usize, vals: &mut [f32], mut dirs: Option<&mut [Vec3]>| {
        let ny = spec.dims.y as usize;
        let (i, j) = ((r / ny) as u32, (r % ny) as u32);
        let mut near = 0;
        for (k, v) in vals.iter_mut().enumerate() {
            let p = spec.point(i, j, k as u32);
            // From the previous sample's triangle: usually the answer, or nearly.
            let leaf = closest_point_from(&md.bvh, p, near);
            near = leaf.leaf_triangle;
            let hit = leaf.hit(&md.bvh);
            *v = hit.distance;
            if let Some(dv) = dirs.as_deref_mut() {
                dv[k] = hit.point - p;
            }
        }
        let mut near = LatticeCache::default();
        signs(i, j, vals, dirs, &mut new_walk(), false, lattice.as_ref().map(|l| (l, &mut near)));
        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
    };
    for_each_row(spec, with_vff, row)
}

/// Unsigned distances (and vectors to the closest points when `dirs` is given) of the slab of
/// planes from `i0` whose values are `vals`, in packets of `lanes` samples (2×2×4 or 2×2×2:
/// z fastest, then y, then x). Packets snake along z so each starts from its neighbour's
/// triangles.
fn slab_distances(
    md: &MeshDistance,
    spec: GridSpec,
    lanes: usize,
    i0: u32,
    vals: &mut [f32],
    mut dirs: Option<&mut [Vec3]>,
) {
    use crate::query::point_mesh_packet::{LANES, Packet, closest};
    let [nx, ny, nz] = spec.dims.to_array();
    let planes = (vals.len() / (ny * nz) as usize) as u32;
    debug_assert!(i0 + planes <= nx);
    let kz = (lanes / 4) as u32;
    let mut seeds = [0u32; LANES];
    let mut first = true;
    let blocks = nz.div_ceil(kz);
    for (jb, j0) in (0..ny).step_by(2).enumerate() {
        for b in 0..blocks {
            let k0 = kz * if jb % 2 == 0 { b } else { blocks - 1 - b };
            // Lanes past the grid's end repeat the last sample: the same answers, written twice.
            let at = |l: usize| {
                let l = l as u32;
                let (di, dj, dk) = (l / (2 * kz), (l / kz) % 2, l % kz);
                ((i0 + di).min(i0 + planes - 1), (j0 + dj).min(ny - 1), (k0 + dk).min(nz - 1))
            };
            let pts: [glam::Vec3A; LANES] = std::array::from_fn(|l| {
                let (i, j, k) = at(l);
                spec.point(i, j, k).into()
            });
            let mut pk = Packet::new(&pts[..lanes]);
            // `bake_with` checked that this CPU runs `lanes`.
            let ran = closest(&md.bvh, &mut pk, lanes, if first { &[] } else { &seeds[..lanes] });
            debug_assert!(ran);
            first = false;
            seeds = pk.tri;
            for (l, p) in pts.iter().enumerate().take(lanes) {
                let (i, j, k) = at(l);
                let n = spec.index(i - i0, j, k);
                vals[n] = pk.d2.0[l].sqrt();
                if let Some(dv) = dirs.as_deref_mut() {
                    let q = Vec3::new(pk.q[0].0[l], pk.q[1].0[l], pk.q[2].0[l]);
                    dv[n] = q - Vec3::from(*p);
                }
            }
        }
    }
}

/// Allocates φ (and the VFF) for `spec` and fills them row by row (rows of nz samples along z,
/// `row(r, values, vff)` with r = i·ny + j) on all threads.
pub(crate) fn for_each_row(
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

/// As [`for_each_row`], in slabs of `planes` x planes: `slab(i0, values, vff)` fills planes i0
/// to i0 + planes − 1 (the last slab may have fewer).
fn for_each_slab(
    spec: GridSpec,
    planes: u32,
    with_vff: bool,
    slab: impl Fn(u32, &mut [f32], Option<&mut [Vec3]>) + Sync,
) -> SdfGrid {
    let plane = (spec.dims.y * spec.dims.z) as usize;
    let n = spec.len().unwrap_or(0);
    let mut values = vec![0.0f32; n];
    let mut vff = if with_vff { vec![Vec3::ZERO; n] } else { Vec::new() };
    let at = |s: usize| planes * s as u32;
    let chunk = planes as usize * plane;
    if with_vff {
        values
            .par_chunks_mut(chunk)
            .zip(vff.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(s, (v, d))| slab(at(s), v, Some(d)));
    } else {
        values.par_chunks_mut(chunk).enumerate().for_each(|(s, v)| slab(at(s), v, None));
    }
    SdfGrid { spec, values, vff: with_vff.then_some(vff) }
}
