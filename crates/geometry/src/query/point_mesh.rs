//! Closest points: on one triangle (Ericson, Real-Time Collision Detection §5.1.5) and on a whole
//! mesh through its BVH (nearer child first, subtrees pruned by their box's squared distance
//! against the best so far).

use crate::bvh::wide4::LEAF;
use crate::bvh::{MeshBvh, Stack};
use glam::{Vec3, Vec3A, Vec4};

/// Which part of a triangle the closest point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// The interior of the face.
    Face,
    /// Edge k: 0 = ab, 1 = bc, 2 = ca.
    Edge(u8),
    /// Corner k: 0 = a, 1 = b, 2 = c.
    Vertex(u8),
}

/// The closest point on triangle (a, b, c) to `p`, and the feature it lies on. Degenerate
/// triangles (segments, points) get the closest point on what they are.
#[inline]
pub fn closest_on_triangle(p: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> (Vec3A, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), Feature::Edge(1));
    }
    let denom = va + vb + vc;
    if denom.abs() <= f32::MIN_POSITIVE || !denom.is_finite() {
        // Collinear corners that passed the region tests: take the best of the three edges.
        return closest_on_degenerate(p, a, b, c);
    }
    let inv = 1.0 / denom;
    let v = vb * inv;
    let w = vc * inv;
    (a + ab * v + ac * w, Feature::Face)
}

fn closest_on_degenerate(p: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> (Vec3A, Feature) {
    let seg = |s: Vec3A, e: Vec3A| {
        let d = e - s;
        let l = d.dot(d);
        let t = if l > 0.0 { ((p - s).dot(d) / l).clamp(0.0, 1.0) } else { 0.0 };
        s + d * t
    };
    let cands = [(seg(a, b), Feature::Edge(0)), (seg(b, c), Feature::Edge(1)), (seg(c, a), Feature::Edge(2))];
    let mut best = cands[0];
    for c in &cands[1..] {
        if (c.0 - p).length_squared() < (best.0 - p).length_squared() {
            best = *c;
        }
    }
    best
}

/// The answer of a closest-point query on a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestHit {
    /// Unsigned distance |p − point|.
    pub distance: f32,
    /// The closest point on the surface.
    pub point: Vec3,
    /// Index of the triangle in the mesh.
    pub triangle: u32,
    /// Which part of that triangle.
    pub feature: Feature,
}

/// The closest point on the mesh to `p`, searching only within `bound` (pass `f32::INFINITY` for
/// no bound). With a finite bound that the true distance exceeds, returns `None`.
///
/// A bound taken from a neighbouring query (its distance plus the distance between the two
/// points, by the triangle inequality) prunes most of the tree without changing the answer.
pub fn closest_point(bvh: &MeshBvh, p: Vec3, bound: f32) -> Option<ClosestHit> {
    if bound < 0.0 || bound.is_nan() || bvh.bvh.nodes.is_empty() {
        return None;
    }
    let best_d2 = if bound.is_finite() { bound * bound } else { f32::INFINITY };
    search(bvh, p.into(), best_d2, None).map(|s| s.hit(bvh))
}

/// A closest-point answer with the triangle's leaf-order index (what [`closest_point_from`]
/// starts from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeafHit {
    d2: f32,
    point: Vec3A,
    /// The triangle in the BVH's leaf order.
    pub leaf_triangle: u32,
    feature: Feature,
}

impl LeafHit {
    /// The public answer (the triangle in mesh order).
    pub fn hit(&self, bvh: &MeshBvh) -> ClosestHit {
        ClosestHit {
            distance: self.d2.sqrt(),
            point: self.point.into(),
            triangle: bvh.triangle_ids[self.leaf_triangle as usize],
            feature: self.feature,
        }
    }
}

/// The closest point on the mesh to `p`, the search starting from leaf-order triangle `start`
/// (a neighbouring query's answer): its distance from `p` bounds the search from the outset, far
/// tighter than a neighbour's distance plus the step, so most subtrees are never opened. The
/// answer is exact whatever `start` is.
pub fn closest_point_from(bvh: &MeshBvh, p: Vec3, start: u32) -> LeafHit {
    let p = Vec3A::from(p);
    let t = &bvh.triangles[start as usize];
    let (q, f) = closest_on_triangle(p, t.a, t.b, t.c);
    let d2 = (q - p).length_squared();
    // The search keeps `start` unless it finds better, so it always has an answer.
    search(bvh, p, d2, Some((q, start, f))).unwrap_or(LeafHit { d2, point: q, leaf_triangle: start, feature: f })
}

/// Nearer child first, pruning boxes farther than the best so far (`best_d2`, with `best` its
/// triangle when one is known) by more than the rounding [`Slack`]: on the sixteen-wide tree where the CPU has AVX-512F, else on the
/// four-wide one (the same distances, so the same answers).
#[inline]
fn search(bvh: &MeshBvh, p: Vec3A, best_d2: f32, best: Option<(Vec3A, u32, Feature)>) -> Option<LeafHit> {
    #[cfg(target_arch = "x86_64")]
    if let Some(w) = &bvh.wide16 {
        // SAFETY: `wide16` is built only where AVX-512F was detected (`MeshBvh::new`).
        return unsafe { search16(bvh, w, p, best_d2, best) };
    }
    search_in(bvh, &bvh.wide, p, best_d2, best)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn search16(
    bvh: &MeshBvh,
    w: &crate::bvh::wide16::Bvh16,
    p: Vec3A,
    best_d2: f32,
    best: Option<(Vec3A, u32, Feature)>,
) -> Option<LeafHit> {
    search_in(bvh, w, p, best_d2, best)
}

/// A wide tree as the search walks it.
trait Wide {
    /// The root as a child reference and its triangle count (when it is a leaf).
    fn root(&self) -> (u32, u32);
    /// Inner node `e`'s children within `best_d2` of `p` as lane bits, with every lane's squared
    /// distance, child and count (up to sixteen lanes).
    fn within(&self, e: u32, p: Vec3A, best_d2: f32) -> (u32, [f32; 16], &[u32], &[u32]);
}

impl Wide for crate::bvh::wide4::Bvh4 {
    #[inline(always)]
    fn root(&self) -> (u32, u32) {
        (self.root, self.root_count)
    }
    #[inline(always)]
    fn within(&self, e: u32, p: Vec3A, best_d2: f32) -> (u32, [f32; 16], &[u32], &[u32]) {
        let node = &self.nodes[e as usize];
        let dv = node.distances_squared(p);
        // Unused lanes are +∞ away, which only an unbounded search (best still +∞) accepts.
        let mut m = dv.cmple(Vec4::splat(best_d2)).bitmask();
        if best_d2 == f32::INFINITY {
            m &= node.child.iter().enumerate().fold(0, |b, (i, &c)| b | (((c != u32::MAX) as u32) << i));
        }
        let mut d = [0.0; 16];
        d[..4].copy_from_slice(&dv.to_array());
        (m, d, &node.child, &node.count)
    }
}

#[cfg(target_arch = "x86_64")]
impl Wide for crate::bvh::wide16::Bvh16 {
    #[inline(always)]
    fn root(&self) -> (u32, u32) {
        (0, 0)
    }
    #[inline(always)]
    fn within(&self, e: u32, p: Vec3A, best_d2: f32) -> (u32, [f32; 16], &[u32], &[u32]) {
        use std::arch::x86_64::*;
        let node = &self.nodes[e as usize];
        let mut d = [0.0; 16];
        // SAFETY: only reached from `search16`, which requires AVX-512F; 16 lanes into 16 floats.
        let m = unsafe {
            let dv = node.distances_squared(p);
            _mm512_storeu_ps(d.as_mut_ptr(), dv);
            _mm512_cmp_ps_mask::<_CMP_LE_OQ>(dv, _mm512_set1_ps(best_d2)) as u32
        };
        (m & node.used, d, &node.child, &node.count)
    }
}

/// The search on one wide tree.
#[inline(always)]
fn search_in(
    bvh: &MeshBvh,
    wide: &impl Wide,
    p: Vec3A,
    mut best_d2: f32,
    mut best: Option<(Vec3A, u32, Feature)>,
) -> Option<LeafHit> {
    // Entries carry the lower bound they were pushed with, so a subtree the shrinking best has
    // since excluded is dropped without touching it; leaves carry their triangle count.
    let mut stack: Stack<(f32, u32, u32)> = Stack::new();
    let (root, root_count) = wide.root();
    let slack = Slack::new(bvh, p);
    let mut open = slack.bound(best_d2);
    stack.push((0.0, root, root_count));
    while let Some((d2, e, count)) = stack.pop() {
        if d2 > open {
            continue;
        }
        if e & LEAF != 0 {
            let start = (e & !LEAF) as usize;
            for k in start..start + count as usize {
                let t = &bvh.triangles[k];
                let (q, f) = closest_on_triangle(p, t.a, t.b, t.c);
                let d2 = (q - p).length_squared();
                if d2 <= best_d2 {
                    best_d2 = d2;
                    open = slack.bound(best_d2);
                    best = Some((q, k as u32, f));
                }
            }
            continue;
        }
        let (mut m, d, child, cnt) = wide.within(e, p, open);
        let kid = |i: u32| (d[i as usize], child[i as usize], cnt[i as usize]);
        if m.count_ones() <= 1 {
            // One child or none: the common case once the bound is tight.
            if m != 0 {
                stack.push(kid(m.trailing_zeros()));
            }
            continue;
        }
        let mut kids = [(0.0f32, 0u32, 0u32); 16];
        let mut n = 0;
        while m != 0 {
            let k = kid(m.trailing_zeros());
            m &= m - 1;
            // Insertion by decreasing distance: the nearest is pushed last, popped first.
            let mut at = n;
            while at > 0 && kids[at - 1].0 < k.0 {
                kids[at] = kids[at - 1];
                at -= 1;
            }
            kids[at] = k;
            n += 1;
        }
        for &k in &kids[..n] {
            stack.push(k);
        }
    }
    best.map(|(point, leaf_triangle, feature)| LeafHit { d2: best_d2, point, leaf_triangle, feature })
}

/// The rounding slack of the searches' pruning. A box's computed distance can exceed its true
/// one, and a triangle's fall short of its own, by a few units in the last place of the
/// coordinates involved (the query's, the mesh's, and the distance itself; far from a small box
/// this exceeds the boxes' padding). Subtrees are pruned only when farther than the best
/// distance plus this slack, so no triangle whose computed distance would win is ever skipped:
/// the answer is the exact minimum of the computed distances, whatever order a walk takes.
///
/// With s the best distance, r = [`Slack::REL`] and b = r·(|p|∞ + the mesh's extent), a
/// subtree stays open within (s(1 + r) + b)², bounded without a square root (2xy ≤ t·x² + y²/t)
/// by s²(1 + r)²(1 + t) + b²(1 + 1/t) with t = 2⁻¹²: a quarter of a thousandth wider.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slack {
    floor: f32,
}

impl Slack {
    /// 16 units in the last place, relative.
    pub(crate) const REL: f32 = 1.0 / (1u32 << 20) as f32;
    const T: f32 = 1.0 / 4096.0;
    /// The factor on the best squared distance.
    pub(crate) const GROW: f32 = (1.0 + Self::REL) * (1.0 + Self::REL) * (1.0 + Self::T);

    /// The slack for queries at `p` on `bvh`.
    #[inline(always)]
    pub(crate) fn new(bvh: &MeshBvh, p: Vec3A) -> Slack {
        Slack { floor: Self::floor(bvh, p.abs().max_element()) }
    }

    /// The term that does not depend on the distance, for a query whose largest |coordinate| is
    /// `p_max`.
    #[inline(always)]
    pub(crate) fn floor(bvh: &MeshBvh, p_max: f32) -> f32 {
        let b = Self::REL * (p_max + bvh.extent);
        b * b * (1.0 + 1.0 / Self::T)
    }

    /// The squared distance within which subtrees stay open, given the best so far.
    #[inline(always)]
    pub(crate) fn bound(self, best_d2: f32) -> f32 {
        best_d2 * Self::GROW + self.floor
    }
}

/// The closest point by brute force over every triangle (the reference the tests use).
pub fn closest_point_brute(mesh: &crate::Mesh, p: Vec3) -> ClosestHit {
    let pa = Vec3A::from(p);
    let mut best = ClosestHit { distance: f32::INFINITY, point: p, triangle: 0, feature: Feature::Face };
    for t in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.corners(t).map(Vec3A::from);
        let (q, f) = closest_on_triangle(pa, a, b, c);
        let d = (q - pa).length();
        if d < best.distance {
            best = ClosestHit { distance: d, point: q.into(), triangle: t as u32, feature: f };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_of_a_right_triangle() {
        let (a, b, c) = (Vec3A::ZERO, Vec3A::X, Vec3A::Y);
        let cases = [
            (Vec3A::new(0.2, 0.2, 1.0), Vec3A::new(0.2, 0.2, 0.0), Feature::Face),
            (Vec3A::new(-1.0, -1.0, 0.0), a, Feature::Vertex(0)),
            (Vec3A::new(2.0, -0.5, 0.0), b, Feature::Vertex(1)),
            (Vec3A::new(-0.5, 3.0, 0.0), c, Feature::Vertex(2)),
            (Vec3A::new(0.5, -1.0, 0.3), Vec3A::new(0.5, 0.0, 0.0), Feature::Edge(0)),
            (Vec3A::new(1.0, 1.0, 0.0), Vec3A::new(0.5, 0.5, 0.0), Feature::Edge(1)),
            (Vec3A::new(-1.0, 0.5, 0.0), Vec3A::new(0.0, 0.5, 0.0), Feature::Edge(2)),
        ];
        for (p, q, f) in cases {
            let (got, gf) = closest_on_triangle(p, a, b, c);
            assert!((got - q).length() < 1e-6, "{p}: {got} vs {q}");
            assert_eq!(gf, f, "{p}");
        }
    }

    #[test]
    fn degenerate_triangle_is_a_segment() {
        let (q, _) = closest_on_triangle(Vec3A::new(0.5, 1.0, 0.0), Vec3A::ZERO, Vec3A::X, Vec3A::X * 2.0);
        assert!((q - Vec3A::new(0.5, 0.0, 0.0)).length() < 1e-6);
    }
}
