//! The generalized winding number w(q) = Σ Ω_t(q) / 4π (Jacobson, Kavan and Sorkine-Hornung 2013),
//! evaluated hierarchically on the BVH as in Barill et al. 2018 ("Fast Winding Numbers"): a
//! subtree far from q (|q − p̃| > β·r) contributes its dipole (p̃ − q)·N / (4π|p̃ − q|³), with N its
//! area-weighted normal sum, p̃ its area-weighted centroid and r the radius of a ball around p̃
//! holding its triangles, plus the second-order term tr(J M) with M = Σ a_t n_t ⊗ (c_t − p̃) and
//! J the Jacobian of (p − q)/4π|p − q|³ at p̃; near subtrees are summed exactly. About O(log F)
//! per query.
//!
//! w ≈ 1 inside a closed outward-oriented mesh, 0 outside, and degrades gracefully on open,
//! non-manifold and self-intersecting meshes: inside means w > 0.5.

use crate::bvh::{MeshBvh, NodeStack};
use crate::mesh::Mesh;
use glam::{DVec3, Mat3A, Vec3, Vec3A};

/// Default accuracy β: a subtree is approximated when the query is farther than β times its radius.
/// With the second-order term, β = 4 keeps |w − exact| below 1e-2 on the shared meshes (β = 10:
/// 8e-4), so only points within about 1 % of the surface's features can be misclassified.
pub const DEFAULT_BETA: f32 = 4.0;

/// Hierarchical values closer than this to 0.5 are recomputed exactly (the approximation's error
/// at [`DEFAULT_BETA`] stays below 0.012 on the shared meshes).
pub const AMBIGUOUS: f32 = 0.05;

/// Per-node dipole data for the hierarchical evaluation.
pub struct WindingTree {
    /// Area-weighted normal sum N per node (half the cross products, outward).
    normal: Vec<Vec3A>,
    /// Area-weighted centroid p̃ per node.
    center: Vec<Vec3A>,
    /// Radius r per node, squared, times β².
    far2: Vec<f32>,
    /// Second moment M = Σ a_t n_t ⊗ (c_t − p̃) per node (column j holds the (c − p̃)_j weights).
    moment: Vec<Mat3A>,
    beta: f32,
}

impl WindingTree {
    /// Computes each node's N, p̃ and r bottom-up, for accuracy `beta` (larger is more exact).
    pub fn new(bvh: &MeshBvh, beta: f32) -> WindingTree {
        let n = bvh.bvh.nodes.len();
        let mut normal = vec![Vec3A::ZERO; n];
        let mut center = vec![Vec3A::ZERO; n];
        let mut area = vec![0.0f32; n];
        let mut far2 = vec![0.0f32; n];
        let mut moment = vec![Mat3A::ZERO; n];
        if n == 0 {
            return WindingTree { normal, center, far2, moment, beta };
        }
        // Post-order walk: children before parents.
        let mut order = Vec::with_capacity(n);
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            order.push(i);
            let node = &bvh.bvh.nodes[i as usize];
            if node.prim_count == 0 {
                stack.push(node.first_index);
                stack.push(node.first_index + 1);
            }
        }
        for &i in order.iter().rev() {
            let node = &bvh.bvh.nodes[i as usize];
            let i = i as usize;
            if node.prim_count > 0 {
                let s = node.first_index as usize;
                let tris = &bvh.triangles[s..s + node.prim_count as usize];
                let (mut nsum, mut csum, mut asum) = (Vec3A::ZERO, Vec3A::ZERO, 0.0);
                for t in tris {
                    let nt = 0.5 * (t.b - t.a).cross(t.c - t.a);
                    let at = nt.length();
                    nsum += nt;
                    csum += at * (t.a + t.b + t.c) / 3.0;
                    asum += at;
                }
                let c = if asum > 0.0 { csum / asum } else { tris[0].a };
                let r2 =
                    tris.iter().flat_map(|t| [t.a, t.b, t.c]).map(|v| (v - c).length_squared()).fold(0.0, f32::max);
                let mut m = Mat3A::ZERO;
                for t in tris {
                    let nt = 0.5 * (t.b - t.a).cross(t.c - t.a);
                    m += outer(nt, (t.a + t.b + t.c) / 3.0 - c);
                }
                moment[i] = m;
                normal[i] = nsum;
                center[i] = c;
                area[i] = asum;
                far2[i] = r2;
            } else {
                let (l, r) = (node.first_index as usize, node.first_index as usize + 1);
                let asum = area[l] + area[r];
                let c = if asum > 0.0 { (center[l] * area[l] + center[r] * area[r]) / asum } else { center[l] };
                normal[i] = normal[l] + normal[r];
                moment[i] = moment[l] + outer(normal[l], center[l] - c) + moment[r] + outer(normal[r], center[r] - c);
                center[i] = c;
                area[i] = asum;
                // A ball around c holding both children's balls.
                let rl = (center[l] - c).length() + far2[l].sqrt();
                let rr = (center[r] - c).length() + far2[r].sqrt();
                far2[i] = rl.max(rr).powi(2);
            }
        }
        let b2 = beta * beta;
        far2.iter_mut().for_each(|r2| *r2 *= b2);
        WindingTree { normal, center, far2, moment, beta }
    }

    /// Per node: (N, β²r², p̃, M), the data a GPU evaluation needs, in node order.
    pub fn node_data(&self) -> impl Iterator<Item = (Vec3A, f32, Vec3A, Mat3A)> + '_ {
        (0..self.normal.len()).map(|i| (self.normal[i], self.far2[i], self.center[i], self.moment[i]))
    }

    /// The accuracy β this tree was built with.
    pub fn beta(&self) -> f32 {
        self.beta
    }

    /// w(q), hierarchically.
    pub fn winding_number(&self, bvh: &MeshBvh, q: Vec3) -> f32 {
        self.evaluate(bvh, q, true)
    }

    /// Whether w(q) > 0.5, exactly: the hierarchical value decides unless it lies within
    /// [`AMBIGUOUS`] of 0.5 (beyond the approximation's error), where the exact sum is taken.
    pub fn inside(&self, bvh: &MeshBvh, q: Vec3) -> bool {
        let w = self.evaluate(bvh, q, true);
        if (w - 0.5).abs() > AMBIGUOUS { w > 0.5 } else { self.evaluate(bvh, q, false) > 0.5 }
    }

    fn evaluate(&self, bvh: &MeshBvh, q: Vec3, approximate: bool) -> f32 {
        let qa = Vec3A::from(q);
        let nodes = &bvh.bvh.nodes;
        if nodes.is_empty() {
            return 0.0;
        }
        let mut sum = 0.0f64;
        let mut stack = NodeStack::new();
        stack.push(0);
        while let Some(i) = stack.pop() {
            let iu = i as usize;
            let d = self.center[iu] - qa;
            let d2 = d.length_squared();
            if approximate && d2 > self.far2[iu] {
                sum += far_field(d, self.normal[iu], &self.moment[iu]) as f64;
                continue;
            }
            let node = &nodes[iu];
            if node.prim_count > 0 {
                let s = node.first_index as usize;
                for t in &bvh.triangles[s..s + node.prim_count as usize] {
                    sum += if approximate {
                        solid_angle_fast(qa, t.a, t.b, t.c) as f64
                    } else {
                        solid_angle(
                            q.as_dvec3(),
                            Vec3::from(t.a).as_dvec3(),
                            Vec3::from(t.b).as_dvec3(),
                            Vec3::from(t.c).as_dvec3(),
                        )
                    };
                }
            } else {
                stack.push(node.first_index);
                stack.push(node.first_index + 1);
            }
        }
        sum as f32
    }
}

/// The expansion of a far cluster seen from q, with d = p̃ − q: the dipole N·d/|d|³ plus
/// tr(J M), J = (I/|d|³ − 3 d dᵀ/|d|⁵), all over 4π.
#[inline(always)]
fn far_field(d: Vec3A, n: Vec3A, m: &Mat3A) -> f32 {
    let d2 = d.length_squared();
    let inv3 = 1.0 / (d2 * d2.sqrt());
    let trace = m.x_axis.x + m.y_axis.y + m.z_axis.z;
    // dᵀ M d with M stored by columns: column j is M[:, j].
    let md = m.x_axis * d.x + m.y_axis * d.y + m.z_axis * d.z;
    let second = trace * inv3 - 3.0 * d.dot(md) * inv3 / d2;
    (n.dot(d) * inv3 + second) / (4.0 * std::f32::consts::PI)
}

/// The matrix a ⊗ b = a bᵀ (column j is a·b_j).
#[inline]
fn outer(a: Vec3A, b: Vec3A) -> Mat3A {
    Mat3A::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Ω_t(q)/4π for one triangle (Van Oosterom and Strackee 1983), in f64: positive when q sees the
/// triangle's back, i.e. q is on the inner side of an outward-facing triangle.
#[inline]
pub fn solid_angle(q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (a, b, c) = (a - q, b - q, c - q);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * det.atan2(den) / (4.0 * std::f64::consts::PI)
}

/// [`solid_angle`] in f32 with a polynomial arctangent (error below 1e-5 rad, so below 2e-6 in
/// w per triangle, plus f32 rounding): the hierarchical evaluation's near field, whose budget is [`AMBIGUOUS`]
/// (libm's f64 atan2 was a third of its time).
#[inline]
pub fn solid_angle_fast(q: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> f32 {
    let (a, b, c) = (a - q, b - q, c - q);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * atan2_fast(det, den) / (4.0 * std::f32::consts::PI)
}

/// atan2(y, x) by a degree-11 odd polynomial on [0, 1] and octant folding; |error| < 2e-6 rad
/// (the test holds it to 1e-5 with f32 rounding).
#[inline(always)]
fn atan2_fast(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    if hi == 0.0 {
        return 0.0;
    }
    let t = lo / hi;
    let s = t * t;
    let mut r = t
        * (0.999_977_26
            + s * (-0.332_623_47 + s * (0.193_543_46 + s * (-0.116_432_87 + s * (0.052_653_32 - 0.011_721_2 * s)))));
    if ay > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = std::f32::consts::PI - r;
    }
    if y < 0.0 { -r } else { r }
}

/// w(q) summed exactly over every triangle: the O(F) reference.
pub fn winding_number_brute(mesh: &Mesh, q: Vec3) -> f64 {
    let q = q.as_dvec3();
    (0..mesh.triangle_count())
        .map(|t| {
            let [a, b, c] = mesh.corners(t).map(|p| p.as_dvec3());
            solid_angle(q, a, b, c)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_arctangent_and_solid_angle() {
        let mut worst = 0.0f32;
        for i in 0..2000 {
            let a = i as f32 / 2000.0 * std::f32::consts::TAU - std::f32::consts::PI;
            for r in [1e-3f32, 1.0, 1e4] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2_fast(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 1e-5, "{worst}");
        assert_eq!(atan2_fast(0.0, 0.0), 0.0);
        let (q, a, b, c) = (Vec3A::new(0.2, 0.3, -0.7), Vec3A::ZERO, Vec3A::X, Vec3A::Y);
        let exact =
            solid_angle(Vec3::from(q).as_dvec3(), Vec3::ZERO.as_dvec3(), Vec3::X.as_dvec3(), Vec3::Y.as_dvec3());
        assert!((solid_angle_fast(q, a, b, c) as f64 - exact).abs() < 2e-6);
    }
}
