//! The closest point on a whole mesh to a point, through its BVH: nearer child first, subtrees
//! pruned by their boxes' squared distance against the best so far plus the rounding
//! [`Slack`], on the sixteen-wide tree where the CPU has AVX-512F, else on the four-wide one
//! (the same distances, so the same answers).

use super::point_triangle::{Feature, closest_on_triangle};
use super::slack::Slack;
use crate::bvh::wide4::{Bvh4, LEAF_BIT};
use crate::bvh::{MeshBvh, Stack};
use glam::{Vec3, Vec3A, Vec4};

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

impl ClosestHit {
    /// No answer: NaN distance and point, triangle `u32::MAX` (what a non-finite query gets).
    pub const NONE: ClosestHit =
        ClosestHit { distance: f32::NAN, point: Vec3::NAN, triangle: u32::MAX, feature: Feature::Face };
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
    search::<false>(bvh, p.into(), best_d2, None).map(|s| s.hit(bvh))
}

/// Whether some triangle is within `bound` of `p` (`closest_point(bvh, p, bound).is_some()`,
/// the same answer), the search stopping at the first one found.
pub fn any_within(bvh: &MeshBvh, p: Vec3, bound: f32) -> bool {
    if bound < 0.0 || bound.is_nan() || bvh.bvh.nodes.is_empty() {
        return false;
    }
    let best_d2 = if bound.is_finite() { bound * bound } else { f32::INFINITY };
    search::<true>(bvh, p.into(), best_d2, None).is_some()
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
    /// The closest point.
    pub fn point(&self) -> Vec3A {
        self.point
    }

    /// The distance from the query point.
    pub fn distance(&self) -> f32 {
        self.d2.sqrt()
    }

    /// The public answer (the triangle in mesh order).
    pub fn hit(&self, bvh: &MeshBvh) -> ClosestHit {
        ClosestHit {
            distance: self.distance(),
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
    search::<false>(bvh, p, d2, Some((q, start, f))).unwrap_or(LeafHit {
        d2,
        point: q,
        leaf_triangle: start,
        feature: f,
    })
}

/// The closest point on the mesh to `p` with its triangle in leaf order (no bound).
pub fn closest_leaf(bvh: &MeshBvh, p: Vec3A) -> Option<LeafHit> {
    search::<false>(bvh, p, f32::INFINITY, None)
}

/// Nearer child first, pruning boxes farther than the best so far (`best_d2`, with `best` its
/// triangle when one is known) by more than the rounding [`Slack`].
#[inline]
fn search<const ANY: bool>(
    bvh: &MeshBvh,
    p: Vec3A,
    best_d2: f32,
    best: Option<(Vec3A, u32, Feature)>,
) -> Option<LeafHit> {
    #[cfg(target_arch = "x86_64")]
    if let Some(w) = bvh.wide16() {
        // SAFETY: a sixteen-wide view exists only where AVX-512F was detected
        // (`Bvh16::from_bvh4`), and `MeshBvh` keeps it private.
        return unsafe { search16::<ANY>(bvh, w, p, best_d2, best) };
    }
    search_in::<ANY>(bvh, &bvh.wide, p, best_d2, best)
}

/// [`search_in`] on the sixteen-wide view, compiled for AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn search16<const ANY: bool>(
    bvh: &MeshBvh,
    w: &crate::bvh::wide16::Bvh16,
    p: Vec3A,
    best_d2: f32,
    best: Option<(Vec3A, u32, Feature)>,
) -> Option<LeafHit> {
    search_in::<ANY>(bvh, w, p, best_d2, best)
}

/// A wide tree as the search walks it.
trait Wide {
    /// The root as a child reference and its triangle count (when it is a leaf).
    fn root(&self) -> (u32, u32);
    /// Inner node `e`'s children within `best_d2` of `p` as lane bits, with every lane's squared
    /// distance, child and count (up to sixteen lanes).
    fn within(&self, e: u32, p: Vec3A, best_d2: f32) -> (u32, [f32; 16], &[u32], &[u32]);
}

impl Wide for Bvh4 {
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
        use crate::simd::lanes::{Arith, Avx512, Simd};
        let node = &self.nodes[e as usize];
        let mut d = crate::simd::lanes::Lanes16([0.0; 16]);
        // SAFETY: only reached from `search16`, compiled for AVX-512F, which runs only where a
        // sixteen-wide view exists, i.e. where AVX-512F was detected.
        let dv = unsafe { node.distances_squared(p) };
        dv.store(&mut d);
        let m = Avx512::bits(Avx512::le(dv, dv.splat_like(best_d2)));
        let d = d.0;
        (m & node.used, d, &node.child, &node.count)
    }
}

/// The search on one wide tree.
#[inline(always)]
fn search_in<const ANY: bool>(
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
        if e & LEAF_BIT != 0 {
            let start = (e & !LEAF_BIT) as usize;
            for k in start..start + count as usize {
                let t = &bvh.triangles[k];
                let (q, f) = closest_on_triangle(p, t.a, t.b, t.c);
                let d2 = (q - p).length_squared();
                if d2 <= best_d2 {
                    best_d2 = d2;
                    open = slack.bound(best_d2);
                    best = Some((q, k as u32, f));
                    if ANY {
                        return best.map(|(point, leaf_triangle, feature)| LeafHit {
                            d2,
                            point,
                            leaf_triangle,
                            feature,
                        });
                    }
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
