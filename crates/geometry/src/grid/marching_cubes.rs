//! The zero level set of a sampled field as a welded triangle mesh: marching cubes (Lorensen and
//! Cline 1987) driven by a 256-case table.
//!
//! The table is derived once from a rule instead of typed in: on each face of a cell, every
//! crossing where the boundary (walked counter-clockwise seen from outside the cell) enters the
//! inside is joined to the next crossing, which separates diagonally opposite inside corners. A
//! face's segments depend only on its four corner signs, so the two cells sharing a face draw the
//! same segments, traversed in opposite directions: the result is watertight and consistently
//! oriented wherever the field's zero set stays inside the grid. The face segments of a cell
//! chain into closed loops, fanned into triangles.
//!
//! Conventions: inside is `value < level` (NaN counts as outside), triangles are
//! counter-clockwise seen from the outside (normals point towards increasing values), and one
//! vertex sits on each grid edge whose ends lie on opposite sides, placed by linear interpolation;
//! vertices are numbered in the order of their edges (sample index, then axis x, y, z).

use super::spec::GridSpec;
use crate::mesh::Mesh;
use glam::Vec3;
use rayon::prelude::*;
use std::sync::LazyLock;

/// Offset of cell corner `c` in samples: bit 0 along x, bit 1 along y, bit 2 along z.
pub(crate) const fn corner_offset(c: usize) -> [usize; 3] {
    [c & 1, (c >> 1) & 1, (c >> 2) & 1]
}

/// The 12 cell edges as (lower corner, axis); the upper corner is the lower one with the axis's
/// bit set.
pub(crate) const EDGES: [(usize, usize); 12] = {
    let mut e = [(0, 0); 12];
    let mut n = 0;
    let mut axis = 0;
    while axis < 3 {
        let mut c = 0;
        while c < 8 {
            if c & (1 << axis) == 0 {
                e[n] = (c, axis);
                n += 1;
            }
            c += 1;
        }
        axis += 1;
    }
    e
};

/// The edge joining corners `a` and `b` (which differ in one bit).
fn edge_between(a: usize, b: usize) -> usize {
    let lo = a.min(b);
    let axis = (a ^ b).trailing_zeros() as usize;
    EDGES.iter().position(|&e| e == (lo, axis)).expect("corners of one edge")
}

/// The four corners of each face, counter-clockwise seen from outside the cell.
fn face_cycles() -> [[usize; 4]; 6] {
    let mut faces = [[0; 4]; 6];
    for axis in 0..3 {
        // (u, v, axis) is right-handed, so (0,0) (1,0) (1,1) (0,1) in (u, v) is counter-clockwise
        // seen from +axis.
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2 {
            let at = |a: usize, b: usize| (side << axis) | (a << u) | (b << v);
            let mut cycle = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)];
            if side == 0 {
                cycle.reverse();
            }
            faces[axis * 2 + side] = cycle;
        }
    }
    faces
}

/// Triangles (as cell-edge triples) for a corner case: bit `c` set when corner `c` is inside.
fn triangulate_case(case: usize) -> Vec<[u8; 3]> {
    let inside = |c: usize| case & (1 << c) != 0;
    // next[e] = the crossing that follows crossing e on the surface loop.
    let mut next = [usize::MAX; 12];
    for cycle in face_cycles() {
        let crossing: Vec<(usize, bool)> = (0..4)
            .filter_map(|k| {
                let (a, b) = (cycle[k], cycle[(k + 1) % 4]);
                (inside(a) != inside(b)).then(|| (edge_between(a, b), !inside(a)))
            })
            .collect();
        for (n, &(edge, enters)) in crossing.iter().enumerate() {
            if enters {
                next[edge] = crossing[(n + 1) % crossing.len()].0;
            }
        }
    }
    let mut triangles = Vec::new();
    let mut seen = [false; 12];
    for start in 0..12 {
        if next[start] == usize::MAX || seen[start] {
            continue;
        }
        let mut lp = vec![start];
        seen[start] = true;
        let mut e = next[start];
        while e != start {
            seen[e] = true;
            lp.push(e);
            e = next[e];
        }
        for w in 1..lp.len() - 1 {
            triangles.push([lp[0] as u8, lp[w] as u8, lp[w + 1] as u8]);
        }
    }
    triangles
}

/// The 256-case table: for each corner case, its triangles as cell-edge triples.
static TABLE: LazyLock<Vec<Vec<[u8; 3]>>> = LazyLock::new(|| (0..256).map(triangulate_case).collect());

/// The triangles of corner case `case` (bit c set when corner c is inside), as [`EDGES`] triples.
pub(crate) fn case_triangles(case: usize) -> &'static [[u8; 3]] {
    &TABLE[case]
}

/// Where the level crosses the edge from sample `lo` (value `va`) along `axis` to the sample
/// whose value is `vb`: the one interpolation every marching-cubes vertex uses.
#[inline]
pub(crate) fn crossing(spec: &GridSpec, lo: [u32; 3], axis: usize, va: f32, vb: f32, level: f32) -> Vec3 {
    let t = (level - va) / (vb - va);
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.5 };
    let mut p = spec.point(lo[0], lo[1], lo[2]);
    p[axis] += t * spec.spacing;
    p
}

/// The surface `value = level` of `values` sampled on `spec` (C order, as [`GridSpec::index`]),
/// as a welded mesh in the grid's coordinates. Empty (no triangles) when the field does not cross
/// the level; not validated with [`Mesh::new`], since zero-area triangles occur where the surface
/// passes through samples.
///
/// # Panics
/// When `values.len()` is not the spec's sample count.
pub fn marching_cubes(spec: &GridSpec, values: &[f32], level: f32) -> Mesh {
    assert_eq!(Some(values.len()), spec.len(), "one value per grid sample");
    let [nx, ny, nz] = spec.dims.to_array().map(|d| d as usize);
    if nx < 2 || ny < 2 || nz < 2 {
        return Mesh::default();
    }
    let inside = |v: f32| v < level;
    let index = |i: usize, j: usize, k: usize| (i * ny + j) * nz + k;
    let stride = [ny * nz, nz, 1];

    // One vertex per crossing grid edge, keyed by sample index·3 + axis; built slab by slab in
    // key order, so the key list comes out sorted and lookups are binary searches.
    let slabs: Vec<(Vec<u64>, Vec<Vec3>)> = (0..nx)
        .into_par_iter()
        .map(|i| {
            let (mut keys, mut points) = (Vec::new(), Vec::new());
            for j in 0..ny {
                for k in 0..nz {
                    let a = index(i, j, k);
                    let va = values[a];
                    let here = [i, j, k];
                    for axis in 0..3 {
                        if here[axis] + 1 >= [nx, ny, nz][axis] {
                            continue;
                        }
                        let vb = values[a + stride[axis]];
                        if inside(va) == inside(vb) {
                            continue;
                        }
                        keys.push(a as u64 * 3 + axis as u64);
                        points.push(crossing(spec, [i as u32, j as u32, k as u32], axis, va, vb, level));
                    }
                }
            }
            (keys, points)
        })
        .collect();
    let mut keys = Vec::with_capacity(slabs.iter().map(|s| s.0.len()).sum());
    let mut positions = Vec::with_capacity(keys.capacity());
    for (k, p) in slabs {
        keys.extend(k);
        positions.extend(p);
    }
    let vertex = |key: u64| keys.binary_search(&key).expect("every crossing edge has a vertex") as u32;

    let table = &*TABLE;
    let slabs: Vec<Vec<[u32; 3]>> = (0..nx - 1)
        .into_par_iter()
        .map(|i| {
            let mut out = Vec::new();
            for j in 0..ny - 1 {
                for k in 0..nz - 1 {
                    let base = index(i, j, k);
                    let mut case = 0;
                    for c in 0..8 {
                        let [di, dj, dk] = corner_offset(c);
                        if inside(values[base + di * stride[0] + dj * stride[1] + dk * stride[2]]) {
                            case |= 1 << c;
                        }
                    }
                    for tri in &table[case] {
                        out.push(tri.map(|e| {
                            let (c, axis) = EDGES[e as usize];
                            let [di, dj, dk] = corner_offset(c);
                            let sample = base + di * stride[0] + dj * stride[1] + dk * stride[2];
                            vertex(sample as u64 * 3 + axis as u64)
                        }));
                    }
                }
            }
            out
        })
        .collect();
    Mesh { positions, triangles: slabs.concat() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_uses_each_crossing_edge_once_per_loop() {
        for case in 0..256 {
            let tris = triangulate_case(case);
            let crossings = (0..12)
                .filter(|&e| {
                    let (c, axis) = EDGES[e];
                    (case >> c & 1) != (case >> (c | 1 << axis) & 1)
                })
                .count();
            // Each loop of m crossings gives m − 2 triangles.
            let used: std::collections::BTreeSet<u8> = tris.iter().flatten().copied().collect();
            assert_eq!(used.len(), crossings, "case {case}");
        }
        assert!(triangulate_case(0).is_empty() && triangulate_case(255).is_empty());
    }
}
