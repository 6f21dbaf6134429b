//! Differential coordinates δ_i = v_i − (1/d_i) Σ_{j∈N(i)} v_j (the uniform Laplacian), and the
//! colours that show |δ|.

use crate::mesh::adjacency::Adjacency;
use glam::{Vec3, Vec3A};
use rayon::prelude::*;

/// δ for every vertex into `out` (length V); a vertex without neighbours gets δ = 0.
pub fn differential_coordinates_into(positions: &[Vec3], adj: &Adjacency, out: &mut [Vec3]) {
    out.par_iter_mut().enumerate().for_each(|(i, d)| {
        *d = delta_at(positions, adj, i);
    });
}

/// δ for every vertex (see [`differential_coordinates_into`]).
pub fn differential_coordinates(positions: &[Vec3], adj: &Adjacency) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; positions.len()];
    differential_coordinates_into(positions, adj, &mut out);
    out
}

/// δ_i at one vertex.
#[inline]
pub fn delta_at(positions: &[Vec3], adj: &Adjacency, i: usize) -> Vec3 {
    let ring = adj.neighbors(i);
    if ring.is_empty() {
        return Vec3::ZERO;
    }
    let sum: Vec3 = ring.iter().map(|&j| positions[j as usize]).sum();
    positions[i] - sum / ring.len() as f32
}

/// The q-quantile (0..=1) of the norms |δ_i|, by selection; 0 for no values.
pub fn norm_quantile(deltas: &[Vec3], q: f32) -> f32 {
    let mut n: Vec<f32> = deltas.iter().map(|d| d.length()).collect();
    if n.is_empty() {
        return 0.0;
    }
    let k = ((n.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize;
    let (_, v, _) = n.select_nth_unstable_by(k, f32::total_cmp);
    *v
}

/// Per-vertex colours for |δ|: white at 0 toward pure blue at `scale` and beyond (the study's
/// picture); `scale` is typically the 99th percentile of |δ| so a few spikes do not wash it out.
pub fn delta_colors(deltas: &[Vec3], scale: f32) -> Vec<[u8; 3]> {
    deltas
        .iter()
        .map(|d| {
            let t = if scale > 0.0 { (d.length() / scale).clamp(0.0, 1.0) } else { 0.0 };
            let rg = (255.0 * (1.0 - t)).round() as u8;
            [rg, rg, 255]
        })
        .collect()
}

/// One pass dst_i = src_i − factor · δ_i(src), in parallel; vertices without neighbours keep
/// their position. `factor = λ` shrinks, `factor = −μ` inflates.
pub fn laplacian_pass(src: &[Vec3], dst: &mut [Vec3], adj: &Adjacency, factor: f32) {
    const CHUNK: usize = 2048;
    assert!(src.len() == adj.len() && dst.len() == adj.len(), "positions and adjacency disagree on the vertex count");
    dst.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
        let base = c * CHUNK;
        let offs = &adj.offsets[base..base + out.len() + 1];
        for (k, d) in out.iter_mut().enumerate() {
            let (b, e) = (offs[k] as usize, offs[k + 1] as usize);
            let p = Vec3A::from(src[base + k]);
            if b == e {
                *d = p.into();
                continue;
            }
            let mut sum = Vec3A::ZERO;
            for &j in &adj.neighbors[b..e] {
                sum += Vec3A::from(src[j as usize]);
            }
            // v − f·(v − mean) = (1 − f)·v + f·mean, with one division per vertex.
            *d = (p * (1.0 - factor) + sum * (factor / (e - b) as f32)).into();
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    #[test]
    fn octahedron_delta_by_hand() {
        // Regular octahedron, vertices at ±e_k. The ring of +X is {±Y, ±Z}: mean 0, so δ = +X.
        let p = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let t = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        let m = Mesh::new(p, t).unwrap();
        let adj = Adjacency::from_mesh(&m);
        let d = differential_coordinates(&m.positions, &adj);
        for (i, di) in d.iter().enumerate() {
            assert!((*di - m.positions[i]).length() < 1e-7, "vertex {i}: {di}");
        }
    }

    #[test]
    fn tetrahedron_delta_by_hand() {
        // Corner (0,0,0) with ring {X, Y, Z}: δ = 0 − (1,1,1)/3.
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let m = Mesh::new(p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]).unwrap();
        let d = differential_coordinates(&m.positions, &Adjacency::from_mesh(&m));
        assert!((d[0] + Vec3::splat(1.0 / 3.0)).length() < 1e-7);
        // Corner X with ring {0, Y, Z}: δ = (1,0,0) − (0,1,1)/3.
        assert!((d[1] - Vec3::new(1.0, -1.0 / 3.0, -1.0 / 3.0)).length() < 1e-7);
    }

    #[test]
    fn colours_run_white_to_blue() {
        let c = delta_colors(&[Vec3::ZERO, Vec3::X * 0.5, Vec3::X * 4.0], 1.0);
        assert_eq!(c, vec![[255, 255, 255], [128, 128, 255], [0, 0, 255]]);
    }
}
