//! The generalized winding number w(q) = Σ Ω_t(q) / 4π (Jacobson, Kavan and Sorkine-Hornung 2013),
//! evaluated hierarchically on the BVH as in Barill et al. 2018 ("Fast Winding Numbers"), **with
//! a certified bound on its error**.
//!
//! A subtree far from q (|q − p̃| > β·r) contributes its expansion to first order about its
//! area-weighted centroid p̃: the dipole (p̃ − q)·N / (4π|p̃ − q|³), N its area vector, plus
//! tr(J M) with M = Σ a_t n_t ⊗ (c_t − p̃) and J the Jacobian of (p − q)/4π|p − q|³ at p̃; near
//! subtrees are summed triangle by triangle. About O(log F) per query.
//!
//! # The error bound
//! Per triangle the integrand is n·∇φ with φ(x) = 1/|x − q|, and the expansion above is its exact
//! integral to first order in x − p̃ (∫_T (x − p̃) dA = a_t (c_t − p̃)). The remainder at x is at
//! most ½ |D³φ| s², s = |x − p̃| ≤ r, and every third directional derivative of 1/|y| is bounded
//! by 3!/|y|⁴ (the Legendre expansion of 1/|y − t u| has coefficients P_k(cos θ)/|y|^(k+1),
//! |P_k| ≤ 1; mixed derivatives of a symmetric form are no larger than pure ones), so a far
//! subtree errs by at most 3 I / (4π (R − r)⁴), R = |q − p̃|, I = ∫|x − p̃|² dA ≤ A r² its polar
//! moment (A its unsigned area). Whatever the distance, a subtree's whole contribution is at
//! most A / (4π g²), g the distance from q to its box: the bound taken for thin subtrees. Near
//! triangles are summed in f32 with a polynomial arctangent, each with the bound
//! (40 ε L / |(det, den)| + 2.1·10⁻⁶) / 2π on its term (ε the f32 epsilon, L = |a||b||c| of
//! the corners relative to q; it grows without bound as q nears the triangle's edges in its
//! plane). Node data are computed in f64 and stored rounded, and the far field's own rounding is
//! bounded too, so [`Winding::err`] holds the whole difference from the exact sum.
//!
//! w ≈ 1 inside a closed outward-oriented mesh, 0 outside, and degrades gracefully on open,
//! non-manifold and self-intersecting meshes: inside means w > ½. [`WindingTree::certified`]
//! decides it at the least cost it can: far subtrees wait in a heap by error bound and the
//! largest is opened until the interval excludes ½ (a point deep inside or outside takes a few
//! dozen subtrees), the near triangles in f32 and, if that cannot decide, in f64; with every
//! subtree open the value is the exact sum and its bound the sum's rounding.

use crate::bvh::{MeshBvh, NodeStack, Stack};
use crate::mesh::Mesh;
use glam::{DMat3, DVec3, Vec3, Vec3A};

/// Accuracy β of [`WindingTree::bounded`]: a subtree is expanded when the query is farther than
/// β times its radius. The bound's relative size per subtree is 3/β² · (1 − 1/β)⁻⁴ (0.59 at
/// β = 4, 0.17 at 6).
pub const DEFAULT_BETA: f32 = 5.0;

/// The hierarchical evaluation's budget on the GPU, which has no f64: its near triangles' bound
/// uses this for the arctangent's error (WGSL promises no accuracy; measured builtins are far
/// better).
pub const GPU_ATAN_ERROR: f32 = 1e-5;

/// Error of [`atan2_fast`], in radians, with margin (the test holds it to 1e-5 with rounding).
const ATAN_ERROR: f32 = 2.1e-6;

/// Multiple of ε·L bounding the rounding of (det, den) in the solid-angle formula.
pub const SOLID_ANGLE_ROUNDING: f32 = 40.0;
const ROUNDING: f64 = SOLID_ANGLE_ROUNDING as f64;

/// A winding number and a bound on its distance from the exact sum over every triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Winding {
    /// The value.
    pub w: f64,
    /// |w − exact| ≤ err (+∞ when nothing is known).
    pub err: f64,
}

impl Winding {
    /// `Some(w > ½)` when the bound excludes ½.
    #[inline]
    pub fn decides(&self) -> Option<bool> {
        if self.w - self.err > 0.5 {
            Some(true)
        } else if self.w + self.err < 0.5 {
            Some(false)
        } else {
            None
        }
    }

    /// Whether the interval [w − err, w + err] misses `t`.
    #[inline]
    pub fn misses(&self, t: f64) -> bool {
        (self.w - t).abs() > self.err
    }

    /// Whether w > ½ by the value alone (what an exact sum at w = ½ would also have to settle).
    #[inline]
    pub fn inside(&self) -> bool {
        self.w > 0.5
    }
}

/// When a refinement of w may stop: its interval misses a threshold by a margin, and its bound
/// is at most a width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// The value the interval must miss (`None`: any).
    pub threshold: Option<f64>,
    /// By how much it must miss it.
    pub margin: f64,
    /// The widest bound accepted.
    pub max_err: f64,
}

impl Goal {
    /// The interval misses `t`.
    pub const fn decide(t: f64) -> Goal {
        Goal { threshold: Some(t), margin: 0.0, max_err: f64::INFINITY }
    }

    /// The bound is at most `max_err`.
    pub const fn within(max_err: f64) -> Goal {
        Goal { threshold: None, margin: 0.0, max_err }
    }

    /// This goal, with the bound also at most `max_err`.
    pub const fn and_within(self, max_err: f64) -> Goal {
        Goal { max_err, ..self }
    }

    /// This goal, missing the threshold by at least `margin`.
    pub const fn with_margin(self, margin: f64) -> Goal {
        Goal { margin, ..self }
    }

    /// Whether `w` reaches the goal.
    #[inline]
    pub fn reached(&self, w: Winding) -> bool {
        self.threshold.is_none_or(|t| (w.w - t).abs() > w.err + self.margin) && w.err <= self.max_err
    }
}

/// One node's expansion data, its box and its place in the tree, in 96 bytes (a walk reads
/// this array alone).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
struct NodeData {
    /// Area vector N (half the cross products, outward) and (β r)².
    normal: [f32; 3],
    far2: f32,
    /// Area-weighted centroid p̃ and r, the radius of a ball around it holding the triangles.
    center: [f32; 3],
    radius: f32,
    /// The symmetric part of M = Σ a_t n_t ⊗ (c_t − p̃) (xx, yy, zz, xy, xz, yz: the expansion
    /// uses only tr M and dᵀ M d), and the unsigned area A.
    moment: [f32; 6],
    area: f32,
    /// The BVH node's `first_index` and `prim_count`.
    first: u32,
    count: u32,
    /// The node's box.
    min: [f32; 3],
    max: [f32; 3],
    /// The polar moment I = ∫ |x − p̃|² dA (at most A r²), which bounds the expansion's error.
    inertia: f32,
}

/// A node's expansion data while it is built, in f64: area vector N, area A, centroid p̃ (the
/// stored f32 one), radius r, polar moment I and M.
#[derive(Default, Clone, Copy)]
struct Work {
    n: DVec3,
    a: f64,
    c: DVec3,
    r: f64,
    i: f64,
    m: DMat3,
}

/// Per-node expansion data for the hierarchical evaluation.
pub struct WindingTree {
    nodes: Vec<NodeData>,
    beta: f32,
    /// The largest |coordinate| of the mesh (the scale of rounding in node data).
    extent: f32,
}

/// What the GPU bake needs of a node: N, (βr)², p̃, r, M's columns, A and I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeExpansion {
    /// Area vector N.
    pub normal: Vec3,
    /// (β r)².
    pub far2: f32,
    /// Area-weighted centroid p̃.
    pub center: Vec3,
    /// Radius r of a ball around p̃ holding the node's triangles.
    pub radius: f32,
    /// Columns of M (its symmetric part).
    pub moment: [Vec3; 3],
    /// Unsigned area A.
    pub area: f32,
    /// Polar moment I = ∫ |x − p̃|² dA.
    pub inertia: f32,
}

impl WindingTree {
    /// Computes each node's N, p̃, r, M and A bottom-up (in f64, stored as f32), for accuracy
    /// `beta` (larger is more exact and slower).
    pub fn new(bvh: &MeshBvh, beta: f32) -> WindingTree {
        let n = bvh.bvh.nodes.len();
        let extent = bvh.extent;
        if n == 0 {
            return WindingTree { nodes: Vec::new(), beta, extent };
        }
        let mut nodes = vec![NodeData::default(); n];
        let out = Slots(nodes.as_mut_ptr(), n);
        let build = Build { bvh, beta, out: &out };
        build.subtree(0, 0);
        WindingTree { nodes, beta, extent }
    }

    /// Per node, in node order: the data a GPU evaluation needs (M as its symmetric part, by
    /// columns: the expansion's value is the same).
    pub fn node_data(&self) -> impl Iterator<Item = NodeExpansion> + '_ {
        self.nodes.iter().map(|d| {
            let [xx, yy, zz, xy, xz, yz] = d.moment;
            NodeExpansion {
                normal: Vec3::from_array(d.normal),
                far2: d.far2,
                center: Vec3::from_array(d.center),
                radius: d.radius,
                moment: [Vec3::new(xx, xy, xz), Vec3::new(xy, yy, yz), Vec3::new(xz, yz, zz)],
                area: d.area,
                inertia: d.inertia,
            }
        })
    }

    /// The accuracy β this tree was built with.
    pub fn beta(&self) -> f32 {
        self.beta
    }

    /// w(q), hierarchically at the tree's β (the value of [`WindingTree::bounded`]).
    pub fn winding_number(&self, bvh: &MeshBvh, q: Vec3) -> f32 {
        self.bounded(bvh, q).w as f32
    }

    /// w(q) hierarchically at the tree's β (every subtree farther than β times its radius by its
    /// expansion), with its error bound.
    pub fn bounded(&self, bvh: &MeshBvh, q: Vec3) -> Winding {
        self.evaluate(bvh, q.into())
    }

    /// w(q) with a bound that excludes ½ wherever one can, at the least cost: subtrees are
    /// opened largest error bound first until the interval misses ½ (or cannot narrow further),
    /// with the near triangles in f32, then, if ½ is still inside, in f64 (whose bound, once
    /// every subtree is open, is the exact sum's rounding alone).
    pub fn certified(&self, bvh: &MeshBvh, q: Vec3) -> Winding {
        self.certified_at(bvh, q, Goal::decide(0.5))
    }

    /// As [`WindingTree::certified`], refined until `goal` is reached (where it can be).
    pub fn certified_at(&self, bvh: &MeshBvh, q: Vec3, goal: Goal) -> Winding {
        SCRATCH.with_borrow_mut(|heap| {
            let first = self.refine::<false>(bvh, q.into(), goal, heap);
            if goal.reached(first) {
                return first;
            }
            self.refine::<true>(bvh, q.into(), goal, heap)
        })
    }

    /// Whether w(q) > ½, by [`WindingTree::certified`].
    pub fn inside(&self, bvh: &MeshBvh, q: Vec3) -> bool {
        self.certified(bvh, q).inside()
    }

    /// A bound on |∇w| anywhere within `radius` of `centre`, from the triangles' areas: each
    /// triangle's term n·(x − q)/4π|x − q|³ changes with q by at most 2/(4π|x − q|³) per unit
    /// area, so a subtree of area A at distance g from the ball adds at most 2A/(4π g³). +∞ where
    /// the ball reaches a triangle (w jumps there). Tight for surfaces of little area, such as a
    /// cap zipping a seam. Stops early once the bound reaches `limit`, returning a value of at
    /// least `limit` that bounds nothing, and gives up (+∞) after visiting `budget` nodes.
    pub fn gradient_bound(&self, centre: Vec3A, radius: f32, limit: f32, budget: usize) -> f32 {
        if self.nodes.is_empty() {
            return 0.0;
        }
        let mut sum = 0.0f32;
        let mut stack = NodeStack::new();
        stack.push(0);
        let mut visits = 0;
        while let Some(i) = stack.pop() {
            visits += 1;
            if visits > budget {
                return f32::INFINITY;
            }
            let nd = &self.nodes[i as usize];
            let (lo, hi) = (Vec3A::from_array(nd.min), Vec3A::from_array(nd.max));
            let g = Vec3A::ZERO.max(lo - centre).max(centre - hi).length() - radius;
            if g > 0.0 && (nd.count > 0 || (hi - lo).length() <= g) {
                let g = g * (1.0 - 1e-5);
                sum += 2.0 * nd.area * FRAC_1_4PI / (g * g * g);
            } else if nd.count > 0 {
                return f32::INFINITY;
            } else {
                stack.push(nd.first);
                stack.push(nd.first + 1);
            }
            if sum >= limit {
                return sum;
            }
        }
        sum * (1.0 + 1e-5)
    }

    /// The walk at fixed β: subtrees with |q − p̃|² > (βr)² by their expansion, the rest
    /// triangle by triangle in f32, the error bound summed alongside.
    fn evaluate(&self, bvh: &MeshBvh, q: Vec3A) -> Winding {
        if self.nodes.is_empty() {
            return Winding { w: 0.0, err: 0.0 };
        }
        let (mut sum, mut err) = (0.0f64, 0.0f64);
        let rounding = self.extent.max(q.abs().max_element());
        let mut stack = NodeStack::new();
        stack.push(0);
        while let Some(i) = stack.pop() {
            let nd = &self.nodes[i as usize];
            let d = Vec3A::from_array(nd.center) - q;
            let d2 = d.length_squared();
            if d2 > nd.far2 {
                let (v, e) = far_field(d, d2, nd, rounding);
                sum += v as f64;
                err += e as f64;
                continue;
            }
            if nd.count > 0 {
                let s = nd.first as usize;
                for t in &bvh.triangles[s..s + nd.count as usize] {
                    let (v, e) = solid_angle_fast_bounded(q, t.a, t.b, t.c);
                    sum += v as f64;
                    err += e as f64;
                }
            } else {
                stack.push(nd.first);
                stack.push(nd.first + 1);
            }
        }
        Winding { w: sum, err: err * (1.0 + 1e-6) }
    }

    /// Best-first refinement: the far subtrees in a max-heap by error bound; the largest is
    /// opened until `goal` is reached, or no subtree is left (then the value is the sum over
    /// every triangle, in f64 when `F64`).
    fn refine<const F64: bool>(&self, bvh: &MeshBvh, q: Vec3A, goal: Goal, heap: &mut Vec<Pending>) -> Winding {
        let Some(root) = self.nodes.first() else { return Winding { w: 0.0, err: 0.0 } };
        heap.clear();
        let rounding = self.extent.max(q.abs().max_element());
        let qd = Vec3::from(q).as_dvec3();
        // Near triangles and far subtrees kept apart: the far sums change as subtrees open.
        let (mut near, mut near_err) = (0.0f64, 0.0f64);
        let (mut far, mut far_err) = (0.0f64, 0.0f64);
        // Subtrees to open now, as (first, count): children close to q open at once, the
        // others wait in the heap.
        let mut open: Stack<(u32, u32)> = Stack::new();
        open.push((root.first, root.count));
        loop {
            while let Some((first, count)) = open.pop() {
                if count > 0 {
                    let s = first as usize;
                    for tri in &bvh.triangles[s..s + count as usize] {
                        let (v, e) = if F64 {
                            let [a, b, c] = [tri.a, tri.b, tri.c].map(|v| Vec3::from(v).as_dvec3());
                            solid_angle_bounded(qd, a, b, c)
                        } else {
                            let (v, e) = solid_angle_fast_bounded(q, tri.a, tri.b, tri.c);
                            (v as f64, e as f64)
                        };
                        near += v;
                        near_err += e;
                    }
                    continue;
                }
                for cd in &self.nodes[first as usize..first as usize + 2] {
                    let d = Vec3A::from_array(cd.center) - q;
                    let d2 = d.length_squared();
                    // A subtree's whole contribution is at most A/(4π g²), g the distance to its
                    // box (each triangle's |Ω| ≤ a/g²): a bound that holds however close the
                    // box, and beats the expansion's for thin subtrees of little area.
                    let (lo, hi) = (Vec3A::from_array(cd.min), Vec3A::from_array(cd.max));
                    let g2 = Vec3A::ZERO.max(lo - q).max(q - hi).length_squared();
                    let zeroth = if g2 > 0.0 { cd.area * FRAC_1_4PI / g2 * (1.0 + 1e-5) } else { f32::INFINITY };
                    // The expansion's bound needs R > r; below 2r it is too loose to be worth it.
                    let (v, e) = if cd.count == 0 && d2 > 4.0 * cd.radius * cd.radius {
                        far_field(d, d2, cd, rounding)
                    } else {
                        (0.0, f32::INFINITY)
                    };
                    let (v, e) = if zeroth < e { (0.0, zeroth) } else { (v, e) };
                    if e.is_finite() {
                        far += v as f64;
                        far_err += e as f64;
                        prefetch(self, bvh, cd.first, cd.count);
                        push(heap, Pending { err: e, value: v, first: cd.first, count: cd.count });
                    } else {
                        open.push((cd.first, cd.count));
                    }
                }
            }
            // The far sums lose a little to the subtractions below: a relative margin.
            let w = Winding { w: near + far, err: (near_err + far_err.max(0.0)) * (1.0 + 1e-6) + 1e-12 };
            // A near triangle f32 cannot bound (the point within its rounding) keeps the bound
            // infinite however far the f32 sum goes: the f64 pass is the only way on.
            if goal.reached(w) || (!F64 && near_err == f64::INFINITY) {
                return w;
            }
            let Some(top) = pop(heap) else { return w };
            far -= top.value as f64;
            far_err -= top.err as f64;
            open.push((top.first, top.count));
        }
    }
}

/// Where [`WindingTree::new`] writes each node's data: the nodes' array, written from several
/// threads at once, each node once.
struct Slots(*mut NodeData, usize);

// SAFETY: `Build::subtree` writes slot i only while visiting node i, and each node is visited
// once (the tree is a tree); nothing reads the slots until every write is done.
unsafe impl Sync for Slots {}

/// Building the node data bottom-up: each subtree returns its f64 working values to its parent
/// and writes its own node's f32 data, so only a path's worth of working values is alive at once
/// (an array of them for every node would be larger than the tree itself).
struct Build<'a> {
    bvh: &'a MeshBvh,
    beta: f32,
    out: &'a Slots,
}

/// Subtrees above this depth are built in parallel.
const PARALLEL_DEPTH: u32 = 10;

impl Build<'_> {
    fn subtree(&self, i: u32, depth: u32) -> Work {
        let node = &self.bvh.bvh.nodes[i as usize];
        let w = if node.prim_count > 0 {
            let s = node.first_index as usize;
            leaf_work(&self.bvh.triangles[s..s + node.prim_count as usize])
        } else {
            let (l, r) = if depth < PARALLEL_DEPTH {
                rayon::join(
                    || self.subtree(node.first_index, depth + 1),
                    || self.subtree(node.first_index + 1, depth + 1),
                )
            } else {
                (self.subtree(node.first_index, depth + 1), self.subtree(node.first_index + 1, depth + 1))
            };
            combine(&l, &r)
        };
        assert!((i as usize) < self.out.1, "a node index within the tree");
        // SAFETY: in bounds (above), and node i is visited, so written, once (see `Slots`).
        unsafe { self.out.0.add(i as usize).write(node_data(&w, node, self.beta)) };
        w
    }
}

/// A centroid rounded to f32, the point every stored quantity refers to.
fn rounded(c: DVec3) -> DVec3 {
    Vec3::new(c.x as f32, c.y as f32, c.z as f32).as_dvec3()
}

/// A leaf's working values from its triangles, in f64.
fn leaf_work(tris: &[crate::bvh::LeafTriangle]) -> Work {
    let corners = |t: &crate::bvh::LeafTriangle| [t.a, t.b, t.c].map(|v| Vec3::from(v).as_dvec3());
    let (mut nsum, mut csum, mut asum) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    for t in tris {
        let [a, b, c] = corners(t);
        let nt = 0.5 * (b - a).cross(c - a);
        let at = nt.length();
        nsum += nt;
        csum += at * (a + b + c) / 3.0;
        asum += at;
    }
    let c = rounded(if asum > 0.0 { csum / asum } else { corners(&tris[0])[0] });
    let (mut r2, mut inertia) = (0.0f64, 0.0f64);
    let mut m = DMat3::ZERO;
    for t in tris {
        let [a, b, cc] = corners(t);
        for v in [a, b, cc] {
            r2 = r2.max((v - c).length_squared());
        }
        let nt = 0.5 * (b - a).cross(cc - a);
        let ct = (a + b + cc) / 3.0;
        m += outer(nt, ct - c);
        // ∫_T |x − c|² dA = a (|c_t − c|² + Σ|v − c_t|² / 12).
        let spread = (a - ct).length_squared() + (b - ct).length_squared() + (cc - ct).length_squared();
        inertia += nt.length() * ((ct - c).length_squared() + spread / 12.0);
    }
    Work { n: nsum, a: asum, c, r: r2.sqrt(), m, i: inertia }
}

/// An inner node's working values from its two children's.
fn combine(l: &Work, r: &Work) -> Work {
    let asum = l.a + r.a;
    let c = rounded(if asum > 0.0 { (l.c * l.a + r.c * r.a) / asum } else { l.c });
    Work {
        n: l.n + r.n,
        m: l.m + outer(l.n, l.c - c) + r.m + outer(r.n, r.c - c),
        c,
        a: asum,
        // The parallel-axis theorem moves each child's polar moment to c.
        i: l.i + l.a * (l.c - c).length_squared() + r.i + r.a * (r.c - c).length_squared(),
        // A ball around c holding both children's balls.
        r: ((l.c - c).length() + l.r).max((r.c - c).length() + r.r),
    }
}

/// The stored f32 data of a node from its working values: every bound rounded up.
fn node_data(w: &Work, node: &obvhs::bvh2::node::Bvh2Node, beta: f32) -> NodeData {
    let up = |x: f64| {
        let f = x as f32;
        if (f as f64) < x { f.next_up() } else { f }
    };
    let f3 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
    let radius = up(w.r);
    let m = w.m;
    // Column j of M holds the (c − p̃)_j weights: M[a][b] is column b's a.
    let sym = |a: usize, b: usize| ((m.col(b)[a] + m.col(a)[b]) * 0.5) as f32;
    NodeData {
        normal: f3(w.n),
        far2: (beta * radius).powi(2),
        center: f3(w.c),
        radius,
        moment: [sym(0, 0), sym(1, 1), sym(2, 2), sym(0, 1), sym(0, 2), sym(1, 2)],
        area: up(w.a),
        first: node.first_index,
        count: node.prim_count,
        min: node.aabb.min.to_array(),
        max: node.aabb.max.to_array(),
        inertia: up(w.i * (1.0 + 1e-9)).min(up(w.a) * radius * radius),
    }
}

/// Asks for the cache lines a subtree's opening reads: its children's data, or a leaf's
/// triangles.
#[inline(always)]
fn prefetch(tree: &WindingTree, bvh: &MeshBvh, first: u32, count: u32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let (p, bytes) = if count > 0 {
            (bvh.triangles.as_ptr().wrapping_add(first as usize) as *const i8, count as usize * 48)
        } else {
            (tree.nodes.as_ptr().wrapping_add(first as usize) as *const i8, 2 * std::mem::size_of::<NodeData>())
        };
        let mut off = 0;
        while off < bytes {
            // SAFETY: a prefetch only hints the cache and never faults, whatever the address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(off)) };
            off += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (tree, bvh, first, count);
}

/// A far subtree waiting in the refinement's heap: its bound and value, and where its children
/// (or a leaf's triangles) are.
#[derive(Debug, Clone, Copy)]
struct Pending {
    err: f32,
    value: f32,
    first: u32,
    count: u32,
}

thread_local! {
    /// Each thread's refinement heap, kept between queries so a warm query allocates nothing.
    static SCRATCH: std::cell::RefCell<Vec<Pending>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Pushes onto the max-heap by `err` (errors are non-negative, so their bits order them).
#[inline]
fn push(heap: &mut Vec<Pending>, p: Pending) {
    heap.push(p);
    let mut i = heap.len() - 1;
    while i > 0 {
        let parent = (i - 1) / 2;
        if heap[parent].err >= heap[i].err {
            break;
        }
        heap.swap(parent, i);
        i = parent;
    }
}

/// Pops the largest error from the max-heap.
#[inline]
fn pop(heap: &mut Vec<Pending>) -> Option<Pending> {
    let last = heap.pop()?;
    if heap.is_empty() {
        return Some(last);
    }
    let top = std::mem::replace(&mut heap[0], last);
    let (n, mut i) = (heap.len(), 0);
    loop {
        let (l, r) = (2 * i + 1, 2 * i + 2);
        let mut m = i;
        if l < n && heap[l].err > heap[m].err {
            m = l;
        }
        if r < n && heap[r].err > heap[m].err {
            m = r;
        }
        if m == i {
            return Some(top);
        }
        heap.swap(i, m);
        i = m;
    }
}

/// The expansion of a far cluster seen from q, with d = p̃ − q: the dipole N·d/|d|³ plus
/// tr(J M), J = (I/|d|³ − 3 d dᵀ/|d|⁵), all over 4π; and the bound on its error (truncation,
/// then rounding of the stored data and of this arithmetic, relative to A/(4πR²) ≥ the
/// cluster's whole |contribution|).
#[inline(always)]
fn far_field(d: Vec3A, d2: f32, nd: &NodeData, rounding: f32) -> (f32, f32) {
    let r = d2.sqrt();
    let inv3 = 1.0 / (d2 * r);
    let [xx, yy, zz, xy, xz, yz] = nd.moment;
    let trace = xx + yy + zz;
    let dmd =
        xx * d.x * d.x + yy * d.y * d.y + zz * d.z * d.z + 2.0 * (xy * d.x * d.y + xz * d.x * d.z + yz * d.y * d.z);
    let second = trace * inv3 - 3.0 * dmd * inv3 / d2;
    let value = (Vec3A::from_array(nd.normal).dot(d) * inv3 + second) * FRAC_1_4PI;
    let gap = r - nd.radius;
    let scale = nd.area * FRAC_1_4PI / d2;
    let truncation = 3.0 * nd.inertia / nd.area.max(f32::MIN_POSITIVE) * d2 / (gap * gap * gap * gap);
    let round = f32::EPSILON * (64.0 + 8.0 * rounding / r);
    (value, scale * (truncation + round) * (1.0 + 1e-5))
}

const FRAC_1_4PI: f32 = 1.0 / (4.0 * std::f32::consts::PI);

/// The matrix a ⊗ b = a bᵀ (column j is a·b_j).
#[inline]
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Ω_t(q)/4π for one triangle (Van Oosterom and Strackee 1983), in f64: positive when q sees the
/// triangle's back, i.e. q is on the inner side of an outward-facing triangle.
#[inline]
pub fn solid_angle(q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    solid_angle_bounded(q, a, b, c).0
}

/// [`solid_angle`] and a bound on its rounding error (in units of w).
#[inline]
pub fn solid_angle_bounded(q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (f64, f64) {
    let (a, b, c) = (a - q, b - q, c - q);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    let value = det.atan2(den) / std::f64::consts::TAU;
    let l = la * lb * lc;
    let mut err = (ROUNDING * f64::EPSILON * l / det.hypot(den) + 4.0 * f64::EPSILON) / std::f64::consts::TAU;
    // Within rounding of the triangle itself (det ≈ 0 with den < 0) the value may be on the
    // wrong side of its jump of 1: no bound.
    if err.is_nan() || (den < 0.0 && det.abs() <= ROUNDING * f64::EPSILON * l) {
        err = f64::INFINITY;
    }
    (value, err)
}

/// [`solid_angle`] in f32 with a polynomial arctangent.
#[inline]
pub fn solid_angle_fast(q: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> f32 {
    solid_angle_fast_bounded(q, a, b, c).0
}

/// [`solid_angle_fast`] and a bound on its error (in units of w): the arctangent's plus the
/// rounding of (det, den), which is relative to |a||b||c| and matters where (det, den) is small.
#[inline(always)]
pub fn solid_angle_fast_bounded(q: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> (f32, f32) {
    let (a, b, c) = (a - q, b - q, c - q);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    let value = atan2_fast(det, den) * FRAC_1_2PI;
    let l = la * lb * lc;
    let h = (det * det + den * den).sqrt();
    // h = 0 or underflowing to subnormal, or q within rounding of the triangle itself (det ≈ 0
    // with den < 0, where the value may be on the wrong side of its jump of 1): no bound.
    let round = SOLID_ANGLE_ROUNDING * f32::EPSILON * l;
    let err = if h > f32::MIN_POSITIVE * 1e8 && !(den < 0.0 && det.abs() <= round) {
        (round / h + ATAN_ERROR) * FRAC_1_2PI
    } else {
        f32::INFINITY
    };
    (value, err)
}

const FRAC_1_2PI: f32 = 1.0 / std::f32::consts::TAU;

/// [`solid_angle_fast_bounded`] for corners already relative to q, branch-free (every step a
/// select, so a loop over lanes of it vectorizes): the same polynomial arctangent and bound. A
/// triangle shrunk to one point away from q (the padding of a lane) gives 0 and a bound of
/// about the arctangent's error.
#[inline(always)]
pub fn solid_angle_lane(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> (f32, f32) {
    let dot = |u: [f32; 3], v: [f32; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let (la, lb, lc) = (dot(a, a).sqrt(), dot(b, b).sqrt(), dot(c, c).sqrt());
    let bc = [b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]];
    let det = dot(a, bc);
    let l = la * lb * lc;
    let den = l + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    // atan2(det, den) as `atan2_fast` computes it, with selects for its branches.
    let (ax, ay) = (den.abs(), det.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    let t = if hi > 0.0 { lo / hi } else { 0.0 };
    let s = t * t;
    let mut r = t
        * (0.999_977_26
            + s * (-0.332_623_47 + s * (0.193_543_46 + s * (-0.116_432_87 + s * (0.052_653_32 - 0.011_721_2 * s)))));
    r = if ay > ax { std::f32::consts::FRAC_PI_2 - r } else { r };
    r = if den < 0.0 { std::f32::consts::PI - r } else { r };
    r = if det < 0.0 { -r } else { r };
    let h = (det * det + den * den).sqrt();
    let round = SOLID_ANGLE_ROUNDING * f32::EPSILON * l;
    let bounded = h > f32::MIN_POSITIVE * 1e8 && !(den < 0.0 && det.abs() <= round);
    let err = if bounded { (round / h + ATAN_ERROR) * FRAC_1_2PI } else { f32::INFINITY };
    (r * FRAC_1_2PI, err)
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

    #[test]
    fn the_fast_solid_angle_stays_within_its_bound() {
        // Triangles of every shape and points from far away to a hair off their planes and
        // edges, against the f64 value.
        let mut rng = crate::mesh::sample::SplitMix64(11);
        let mut r = || rng.next_f64() as f32 * 2.0 - 1.0;
        let mut tight = 0;
        for n in 0..20_000 {
            let (a, b, c) = (Vec3A::new(r(), r(), r()), Vec3A::new(r(), r(), r()), Vec3A::new(r(), r(), r()));
            let scale = [1.0f32, 1e-3, 1e3][n % 3];
            let q = match n % 4 {
                0 => Vec3A::new(r(), r(), r()) * 4.0,
                // Near the plane, inside or outside the triangle.
                1 => a + (b - a) * r().abs() + (c - a) * r().abs() * 0.5 + (b - a).cross(c - a) * r() * 1e-4,
                // Near an edge.
                2 => a + (b - a) * r().abs() + Vec3A::new(r(), r(), r()) * 1e-5,
                _ => Vec3A::new(r(), r(), r()) * 0.1,
            };
            let (a, b, c, q) = (a * scale, b * scale, c * scale, q * scale);
            let (v, e) = solid_angle_fast_bounded(q, a, b, c);
            let rel = |v: Vec3A| (v - q).to_array();
            let (vl, el) = solid_angle_lane(rel(a), rel(b), rel(c));
            let d = |v: Vec3A| Vec3::from(v).as_dvec3();
            let exact = solid_angle(d(q), d(a), d(b), d(c));
            let diff = (v as f64 - exact).abs();
            assert!(diff <= e as f64, "{q} {a} {b} {c}: {v} vs {exact}, bound {e}");
            assert!((vl as f64 - exact).abs() <= el as f64, "{q} {a} {b} {c}: lanes {vl} vs {exact}, bound {el}");
            tight += (diff > 0.1 * e as f64) as usize;
        }
        // The bound is not vacuous: it is within ten times the error for some cases.
        assert!(tight > 0);
    }
}
