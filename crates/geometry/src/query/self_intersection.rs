//! Where a mesh passes through itself: pairs of its triangles that intersect, found by walking
//! its BVH against itself (box pairs that do not overlap are pruned) and testing leaf pairs with
//! the exact triangle–triangle test.
//!
//! Adjacent triangles (sharing a corner position, welded or not) touch along their shared edge or
//! corner by construction and are not counted; nor are zero-area triangles, which bound no
//! volume. So a closed manifold surface that is embedded counts 0, and one whose parts overlap
//! (two boxes merged into one mesh, a tube tied in a figure eight) counts the pairs along the
//! curves where they cross: there ray parity no longer tells inside from outside (a point inside
//! both parts has winding number 2 and an even number of crossings).

use super::triangle_triangle::triangles_intersect;
use crate::bvh::{LeafTriangle, MeshBvh};
use glam::{DVec3, Vec3A};
use rayon::prelude::*;

/// The number of intersecting pairs of non-adjacent, non-degenerate triangles, counting stops
/// at `limit` (pass 1 to ask whether there is any, `usize::MAX` for all). The pairs are found
/// in parallel over the tree's top levels.
pub fn count_self_intersections(bvh: &MeshBvh, limit: usize) -> usize {
    let nodes = &bvh.bvh.nodes;
    if nodes.is_empty() || limit == 0 {
        return 0;
    }
    // Split the pair walk into independent tasks: the node pairs a few levels down.
    let mut tasks = vec![(0u32, 0u32)];
    for _ in 0..6 {
        let mut next = Vec::with_capacity(tasks.len() * 3);
        for &(i, j) in &tasks {
            expand(bvh, i, j, &mut next);
        }
        if next.is_empty() {
            break;
        }
        tasks = next;
    }
    let found = std::sync::atomic::AtomicUsize::new(0);
    tasks.par_iter().for_each(|&(i, j)| {
        if found.load(std::sync::atomic::Ordering::Relaxed) >= limit {
            return;
        }
        let n = walk(bvh, i, j, limit);
        found.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    });
    found.into_inner().min(limit)
}

/// The child pairs of node pair (i, j) (i ≤ j in the walk's order) whose boxes overlap; a leaf
/// pair is kept as it is.
fn expand(bvh: &MeshBvh, i: u32, j: u32, out: &mut Vec<(u32, u32)>) {
    let nodes = &bvh.bvh.nodes;
    let (a, b) = (&nodes[i as usize], &nodes[j as usize]);
    let overlap = |x: u32, y: u32| {
        let (p, q) = (&nodes[x as usize].aabb, &nodes[y as usize].aabb);
        p.min.cmple(q.max).all() && q.min.cmple(p.max).all()
    };
    match (a.prim_count > 0, b.prim_count > 0) {
        (true, true) => out.push((i, j)),
        _ if i == j => {
            let (l, r) = (a.first_index, a.first_index + 1);
            out.extend([(l, l), (r, r)]);
            if overlap(l, r) {
                out.push((l, r));
            }
        }
        (false, _) if b.prim_count > 0 || area(a) >= area(b) => {
            for c in [a.first_index, a.first_index + 1] {
                if overlap(c, j) {
                    out.push((c, j));
                }
            }
        }
        _ => {
            for c in [b.first_index, b.first_index + 1] {
                if overlap(i, c) {
                    out.push((i, c));
                }
            }
        }
    }
}

fn area(n: &obvhs::bvh2::node::Bvh2Node) -> f32 {
    let s = n.aabb.max - n.aabb.min;
    s.x * s.y + s.y * s.z + s.z * s.x
}

/// Intersecting pairs below node pair (i, j), up to `limit`.
fn walk(bvh: &MeshBvh, i: u32, j: u32, limit: usize) -> usize {
    let nodes = &bvh.bvh.nodes;
    let mut stack = vec![(i, j)];
    let mut next = Vec::with_capacity(4);
    let mut count = 0;
    while let Some((i, j)) = stack.pop() {
        let (a, b) = (&nodes[i as usize], &nodes[j as usize]);
        if a.prim_count > 0 && b.prim_count > 0 {
            count += leaf_pairs(bvh, a.first_index, a.prim_count, b.first_index, b.prim_count, i == j);
            if count >= limit {
                return count;
            }
            continue;
        }
        next.clear();
        expand(bvh, i, j, &mut next);
        stack.extend_from_slice(&next);
    }
    count
}

/// Intersecting pairs between two leaves' triangles (each pair once when they are one leaf).
fn leaf_pairs(bvh: &MeshBvh, a0: u32, an: u32, b0: u32, bn: u32, same: bool) -> usize {
    let tri = |k: u32| &bvh.triangles[k as usize];
    let mut count = 0;
    for ka in a0..a0 + an {
        let ta = tri(ka);
        if degenerate(ta) {
            continue;
        }
        let from = if same { ka + 1 } else { b0 };
        for kb in from..b0 + bn {
            let tb = tri(kb);
            if !boxes_overlap(ta, tb) || degenerate(tb) || adjacent(ta, tb) {
                continue;
            }
            count += triangles_intersect(corners(ta), corners(tb)) as usize;
        }
    }
    count
}

/// Whether the triangles' boxes meet (most near pairs of a surface do not).
fn boxes_overlap(s: &LeafTriangle, t: &LeafTriangle) -> bool {
    let (smin, smax) = (s.a.min(s.b).min(s.c), s.a.max(s.b).max(s.c));
    let (tmin, tmax) = (t.a.min(t.b).min(t.c), t.a.max(t.b).max(t.c));
    (smin.cmple(tmax) & tmin.cmple(smax)).all()
}

fn corners(t: &LeafTriangle) -> [DVec3; 3] {
    [t.a, t.b, t.c].map(|v| glam::Vec3::from(v).as_dvec3())
}

/// Whether the triangles share a corner position.
fn adjacent(s: &LeafTriangle, t: &LeafTriangle) -> bool {
    let (p, q) = ([s.a, s.b, s.c], [t.a, t.b, t.c]);
    p.iter().any(|x| q.iter().any(|y| x.cmpeq(*y).all()))
}

fn degenerate(t: &LeafTriangle) -> bool {
    let n: Vec3A = (t.b - t.a).cross(t.c - t.a);
    n == Vec3A::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use glam::Vec3;

    /// The closed box [lo, hi]³ as 12 outward triangles, its vertices numbered from `base`.
    pub(crate) fn cube(lo: f32, hi: f32, base: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { lo } else { hi },
                    if i & 2 == 0 { lo } else { hi },
                    if i & 4 == 0 { lo } else { hi },
                )
            })
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let t =
            quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).map(|t| t.map(|v| v + base)).collect();
        (p, t)
    }

    #[test]
    fn overlapping_boxes_cross_and_one_box_does_not() {
        let (p, t) = cube(0.0, 2.0, 0);
        let one = MeshBvh::new(&Mesh::new(p.clone(), t.clone()).unwrap());
        assert_eq!(count_self_intersections(&one, usize::MAX), 0, "an embedded box");
        let (q, u) = cube(1.0, 3.0, 8);
        let both = Mesh::new([p, q].concat(), [t, u].concat()).unwrap();
        let n = count_self_intersections(&MeshBvh::new(&both), usize::MAX);
        // Brute force over all pairs agrees.
        let mut brute = 0;
        let c = |k: usize| both.corners(k).map(|v| v.as_dvec3());
        for i in 0..both.triangle_count() {
            for j in i + 1..both.triangle_count() {
                let shared = both.triangles[i].iter().any(|v| both.triangles[j].contains(v));
                brute += (!shared && triangles_intersect(c(i), c(j))) as usize;
            }
        }
        assert_eq!(n, brute);
        assert!(n > 0);
        assert_eq!(count_self_intersections(&MeshBvh::new(&both), 1), 1, "stops at the limit");
    }
}
