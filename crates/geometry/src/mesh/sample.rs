//! Area-weighted random points on a mesh's surface with their face normals (an oriented point
//! cloud), reproducible from a seed.

use crate::mesh::Mesh;
use glam::Vec3;

/// SplitMix64 (Steele, Lea and Flood 2014): a fixed, documented generator, so one seed gives the
/// same cloud on every platform and version.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) with 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` points, each on a triangle chosen with probability proportional to its area and uniform
/// within it, with that triangle's unit normal. Zero-area triangles are never chosen; a mesh of
/// zero area yields no points.
pub fn sample_surface(mesh: &Mesh, n: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut cdf = Vec::with_capacity(mesh.triangle_count());
    let mut total = 0.0f64;
    for t in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.corners(t).map(|p| p.as_dvec3());
        total += 0.5 * (b - a).cross(c - a).length();
        cdf.push(total);
    }
    if total <= 0.0 {
        return Vec::new();
    }
    let mut rng = SplitMix64(seed);
    (0..n)
        .map(|_| {
            let r = rng.next_f64() * total;
            let t = cdf.partition_point(|&c| c <= r).min(cdf.len() - 1);
            let [a, b, c] = mesh.corners(t);
            // Uniform on the triangle: fold the unit square's upper half back.
            let (mut u, mut v) = (rng.next_f64() as f32, rng.next_f64() as f32);
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            (a + (b - a) * u + (c - a) * v, (b - a).cross(c - a).normalize_or_zero())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_lie_on_the_surface_by_area() {
        // Two triangles in z = 0 of areas 1 and 3 (the second faces down).
        let p = vec![
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(10.0, 2.0, 0.0),
            Vec3::new(13.0, 0.0, 0.0),
        ];
        let m = Mesh::new(p, vec![[0, 1, 2], [3, 4, 5]]).unwrap();
        let s = sample_surface(&m, 40_000, 1);
        let second = s.iter().filter(|(p, _)| p.x >= 10.0).count() as f64 / s.len() as f64;
        assert!((second - 0.75).abs() < 0.01, "{second}");
        assert!(s.iter().all(|(p, _)| p.z == 0.0));
        assert!(s.iter().filter(|(p, _)| p.x >= 10.0).all(|(_, n)| *n == -Vec3::Z));
        assert_eq!(s, sample_surface(&m, 40_000, 1), "a seed gives the same cloud");
    }
}
