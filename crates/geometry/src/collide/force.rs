//! Penalty forces (SPEC): on a vertex p of B inside A, F(p) = −k·φ_A(p)·VFF_A(p), pushing it toward
//! A's nearest surface point; the total is their sum, applied at a point, with its torque.

use crate::collide::placement::Placement;
use crate::distance::MeshDistance;
use crate::mesh::{Bounds, Mesh};
use glam::{DVec3, Vec3, Vec3A};

/// −k·φ·v for φ < 0 (inside), zero otherwise. Units: k times mesh units.
#[inline(always)]
pub fn penalty(phi: f32, vff: Vec3, k: f32) -> Vec3 {
    if phi < 0.0 { -k * phi * vff } else { Vec3::ZERO }
}

/// The sum of the forces and their torque Σ (p_i − about) × F_i, accumulated in f64.
pub fn total_and_torque(points: impl Iterator<Item = Vec3>, forces: &[Vec3], about: Vec3) -> (Vec3, Vec3) {
    let mut sum = ForceSum::default();
    let points: Vec<Vec3A> = points.map(Vec3A::from).collect();
    sum.add_all(&points, forces);
    sum.about(about)
}

/// Running sums of forces F_i at points p_i: ΣF and the moment Σ p_i × F_i about the origin, in
/// f64, from which the torque about any point c is Σ p × F − c × ΣF. One pass serves every
/// point of application.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceSum {
    /// ΣF.
    pub force: DVec3,
    /// Σ p × F.
    pub moment: DVec3,
}

impl ForceSum {
    /// Adds force `f` acting at `p`.
    #[inline(always)]
    pub fn add(&mut self, p: Vec3, f: Vec3) {
        let f = f.as_dvec3();
        self.force += f;
        self.moment += p.as_dvec3().cross(f);
    }

    /// Adds `forces[i]` acting at `points[i]` for every i, in four running sums (i mod 4) added
    /// together at the end, ((0 + 1) + (2 + 3)): four independent chains of additions, and the
    /// same result for the same items whoever calls it.
    pub fn add_all(&mut self, points: &[Vec3A], forces: &[Vec3]) {
        assert_eq!(points.len(), forces.len(), "one point per force");
        let mut lanes = [ForceSum::default(); 4];
        let (pc, fc) = (points.chunks_exact(4), forces.chunks_exact(4));
        let (pr, fr) = (pc.remainder(), fc.remainder());
        for (p, f) in pc.zip(fc) {
            for l in 0..4 {
                lanes[l].add(p[l].into(), f[l]);
            }
        }
        for (l, (p, f)) in pr.iter().zip(fr).enumerate() {
            lanes[l].add((*p).into(), *f);
        }
        let [a, b, c, d] = lanes;
        self.force += (a.force + b.force) + (c.force + d.force);
        self.moment += (a.moment + b.moment) + (c.moment + d.moment);
    }

    /// The total force and the torque about `c`.
    pub fn about(&self, c: Vec3) -> (Vec3, Vec3) {
        (self.force.as_vec3(), (self.moment - c.as_dvec3().cross(self.force)).as_vec3())
    }
}

/// The penalty force on B with exact φ and directions from A's BVH (what `collide --method
/// mesh` reports): the sum over B's vertices inside A, applied at the centre of B's placed box,
/// with its torque there and about B's placed volume centroid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PenaltySummary {
    /// ΣF, k times mesh units.
    pub total: Vec3,
    /// Where it is applied: the centre of B's placed vertices' box.
    pub point: Vec3,
    /// Σ (p − point) × F.
    pub torque: Vec3,
    /// B's volume centroid, placed.
    pub centroid: Vec3,
    /// Σ (p − centroid) × F.
    pub torque_about_centroid: Vec3,
}

/// [`PenaltySummary`] of the vertices `inside` (indices into `b_world`, B's placed vertices):
/// F(p) = −k·φ_A(p)·(unit vector to A's closest point), φ exact.
pub fn exact_penalty(
    a: &MeshDistance,
    b_world: &[Vec3],
    inside: &[u32],
    k: f32,
    mesh_b: &Mesh,
    placement: &Placement,
) -> PenaltySummary {
    let forces: Vec<Vec3> = inside
        .iter()
        .map(|&i| {
            let p = b_world[i as usize];
            let hit = a.closest(p);
            let dir = if hit.distance > 0.0 { (hit.point - p) / hit.distance } else { Vec3::ZERO };
            penalty(-hit.distance, dir, k)
        })
        .collect();
    let xf = placement.transform(mesh_b.bounds().centre());
    let point = Bounds::of_points(b_world).centre();
    let centroid = xf.apply(mesh_b.volume_centroid());
    let pts = || inside.iter().map(|&i| b_world[i as usize]);
    let (total, torque) = total_and_torque(pts(), &forces, point);
    let (_, torque_about_centroid) = total_and_torque(pts(), &forces, centroid);
    PenaltySummary { total, point, torque, centroid, torque_about_centroid }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn penalty_and_torque_by_hand() {
        assert_eq!(penalty(-0.5, Vec3::X, 2.0), Vec3::X);
        assert_eq!(penalty(0.5, Vec3::X, 2.0), Vec3::ZERO);
        // Equal and opposite forces at ±Y about the origin: no net force, torque 2·(Y × X) = −2Z.
        let (f, t) = total_and_torque([Vec3::Y, -Vec3::Y].into_iter(), &[Vec3::X, -Vec3::X], Vec3::ZERO);
        assert_eq!(f, Vec3::ZERO);
        assert!((t - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-6);
        // About another point: the same couple (no net force), and a lone force's lever arm.
        let (_, t) = total_and_torque([Vec3::Y, -Vec3::Y].into_iter(), &[Vec3::X, -Vec3::X], Vec3::new(5.0, 1.0, 0.0));
        assert!((t - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-6);
        let (_, t) = total_and_torque([Vec3::new(1.0, 2.0, 0.0)].into_iter(), &[Vec3::Z], Vec3::new(1.0, 0.0, 0.0));
        assert!((t - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6, "(0,2,0) × Z = (2,0,0): {t}");
    }
}
