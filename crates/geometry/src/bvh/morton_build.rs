//! A linear BVH for large meshes (Lauterbach et al. 2009; Karras 2012): triangles sorted by the
//! Morton code of their centroid, every node split at the highest bit in which its range's
//! first and last codes differ, leaves of at most `max_leaf` triangles, built a level at a time
//! on all threads (on the calling one for small meshes). Hand-written because obvhs 0.4 has no
//! such builder: its fastest preset (PLOC with the smallest search) still runs a clustering pass
//! per level, which costs several times this one on meshes of a million triangles
//! (`benches/open.rs`, "build"); the tree is looser than PLOC's, so [`super::build`] uses it
//! only where the build would dominate.
//!
//! The result is an obvhs [`Bvh2`] whose leaves are in sorted order, so that every subtree's
//! triangles are one contiguous range, as [`super::build`] requires; nodes are numbered level
//! by level (children after their parent, siblings adjacent).

use crate::mesh::morton::{BITS, morton3};
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::{Bvh2, node::Bvh2Node};
use rayon::prelude::*;

/// Below this many triangles the build runs on the calling thread: each of its passes (several
/// per level) would cost more in handing work to the pool than in the work itself.
const SERIAL_BELOW: usize = 1 << 15;

/// A range `first .. first + count` of the sorted triangles, one node of the tree under
/// construction.
#[derive(Clone, Copy)]
struct Range {
    first: u32,
    count: u32,
}

/// Builds the tree over `boxes` (each triangle's bounding box, in mesh order). Returns the tree
/// (its `primitive_indices` the mesh index of each leaf-order triangle), each node's range
/// `(first, count)` of the leaf order and the tree's depth (root = 1). Deterministic: the same
/// boxes give the same tree whatever the thread count.
pub fn build(boxes: &[Aabb], max_leaf: u32) -> (Bvh2, Vec<(u32, u32)>, usize) {
    build_on(boxes, max_leaf, boxes.len() < SERIAL_BELOW)
}

/// [`build`] on the calling thread alone when `serial`, else on all threads (the same tree).
fn build_on(boxes: &[Aabb], max_leaf: u32, serial: bool) -> (Bvh2, Vec<(u32, u32)>, usize) {
    let n = boxes.len();
    if n == 0 {
        return (Bvh2::default(), Vec::new(), 1);
    }
    let max_leaf = max_leaf.max(1);
    let scene = if serial {
        boxes.iter().fold(Aabb::empty(), |a, b| a.union(b))
    } else {
        boxes.par_iter().cloned().reduce(Aabb::empty, |a, b| a.union(&b))
    };
    let size = (scene.max - scene.min).max(Vec3A::splat(f32::MIN_POSITIVE));
    let scale = ((1u32 << BITS) - 1) as f32;
    let key = |i: usize| {
        let b = &boxes[i];
        let c = ((b.min + b.max) * 0.5 - scene.min) / size * scale;
        let c = c.clamp(Vec3A::ZERO, Vec3A::splat(scale));
        (morton3(c.x as u32, c.y as u32, c.z as u32), i as u32)
    };
    let mut keyed: Vec<(u64, u32)> = map(serial, 0..n, key);
    if serial {
        keyed.sort_unstable();
    } else {
        keyed.par_sort_unstable();
    }
    let (codes, order): (Vec<u64>, Vec<u32>) =
        if serial { keyed.into_iter().unzip() } else { keyed.into_par_iter().unzip() };

    // Top down, a level at a time: split every range of the level, number the children after
    // those of the ranges before it.
    let mut levels: Vec<Vec<Range>> = vec![vec![Range { first: 0, count: n as u32 }]];
    // For each level, the index of its first node and, per node, its first child (u32::MAX: leaf).
    let mut starts = vec![0u32];
    let mut firsts: Vec<Vec<u32>> = Vec::new();
    loop {
        let level = levels.last().expect("the root level");
        let splits: Vec<Option<u32>> = map(serial, 0..level.len(), |i| {
            let r = level[i];
            (r.count > max_leaf).then(|| split(&codes[r.first as usize..(r.first + r.count) as usize]))
        });
        let next_start = starts.last().expect("a start") + level.len() as u32;
        let mut next = Vec::new();
        let mut first_child = Vec::with_capacity(level.len());
        for (r, s) in level.iter().zip(&splits) {
            match s {
                Some(s) => {
                    first_child.push(next_start + next.len() as u32);
                    next.push(Range { first: r.first, count: *s });
                    next.push(Range { first: r.first + s, count: r.count - s });
                }
                None => first_child.push(u32::MAX),
            }
        }
        firsts.push(first_child);
        if next.is_empty() {
            break;
        }
        starts.push(next_start);
        levels.push(next);
    }

    // Bottom up: leaves bound their triangles, inner nodes their two children.
    let total = *starts.last().expect("a start") as usize + levels.last().expect("a level").len();
    let mut nodes = vec![Bvh2Node::default(); total];
    for (d, level) in levels.iter().enumerate().rev() {
        let start = starts[d] as usize;
        let (done, rest) = nodes.split_at_mut(start + level.len());
        let below: &[Bvh2Node] = rest;
        let below_start = start + level.len();
        let make = |(node, (r, &child)): (&mut Bvh2Node, (&Range, &u32))| {
            *node = if child == u32::MAX {
                let aabb = order[r.first as usize..(r.first + r.count) as usize]
                    .iter()
                    .fold(Aabb::empty(), |a, &i| a.union(&boxes[i as usize]));
                Bvh2Node { aabb, prim_count: r.count, first_index: r.first, ..Bvh2Node::default() }
            } else {
                let (l, rr) = (&below[child as usize - below_start], &below[child as usize + 1 - below_start]);
                Bvh2Node { aabb: l.aabb.union(&rr.aabb), prim_count: 0, first_index: child, ..Bvh2Node::default() }
            };
        };
        if serial {
            done[start..].iter_mut().zip(level.iter().zip(&firsts[d])).for_each(make);
        } else {
            done[start..].par_iter_mut().zip(level.par_iter().zip(&firsts[d])).for_each(make);
        }
    }
    let depth = levels.len();
    let spans = levels.iter().flatten().map(|r| (r.first, r.count)).collect();
    let bvh = Bvh2 {
        nodes,
        primitive_indices: order,
        children_are_ordered_after_parents: true,
        max_depth: depth.max(obvhs::bvh2::DEFAULT_MAX_STACK_DEPTH),
        ..Bvh2::default()
    };
    (bvh, spans, depth)
}

/// `f` over `range`, in order: on the calling thread when `serial`, else on all threads.
fn map<U: Send>(serial: bool, range: std::ops::Range<usize>, f: impl Fn(usize) -> U + Sync + Send) -> Vec<U> {
    if serial { range.map(f).collect() } else { range.into_par_iter().map(f).collect() }
}

/// Where to split a sorted run of codes: after the last code with the highest differing bit
/// clear (the middle when all codes are equal). Always in `1 .. codes.len()`.
fn split(codes: &[u64]) -> u32 {
    let (a, b) = (codes[0], codes[codes.len() - 1]);
    if a == b {
        return codes.len() as u32 / 2;
    }
    let bit = 63 - (a ^ b).leading_zeros();
    codes.partition_point(|&c| c >> bit & 1 == 0) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle in exactly one leaf, leaves of at most four, boxes that hold their
    /// children and triangles, subtrees over contiguous ranges.
    #[test]
    fn tree_is_valid() {
        let mut boxes = Vec::new();
        let mut s = 7u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        for _ in 0..5000 {
            let p = Vec3A::new(rnd(), rnd(), rnd());
            boxes.push(Aabb::new(p, p + Vec3A::splat(0.01 * rnd())));
        }
        // Many equal centroids: the split must still terminate with small leaves.
        boxes.extend(std::iter::repeat_n(Aabb::new(Vec3A::ZERO, Vec3A::ONE), 50));
        let (bvh, spans, depth) = build(&boxes, 4);
        let mut seen = vec![0u32; boxes.len()];
        let mut stack = vec![(0usize, 1usize)];
        let mut deepest = 0;
        while let Some((i, d)) = stack.pop() {
            deepest = deepest.max(d);
            let node = bvh.nodes[i];
            if node.prim_count > 0 {
                assert_eq!(spans[i], (node.first_index, node.prim_count));
                assert!(node.prim_count <= 4);
                for k in node.first_index..node.first_index + node.prim_count {
                    let t = bvh.primitive_indices[k as usize] as usize;
                    seen[t] += 1;
                    let b = boxes[t];
                    assert!(node.aabb.min.cmple(b.min).all() && node.aabb.max.cmpge(b.max).all());
                }
            } else {
                let c = node.first_index as usize;
                assert!(c > i, "children after their parent");
                for k in [c, c + 1] {
                    let b = bvh.nodes[k].aabb;
                    assert!(node.aabb.min.cmple(b.min).all() && node.aabb.max.cmpge(b.max).all());
                    stack.push((k, d + 1));
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
        assert_eq!(deepest, depth);
        // The pool gives the tree the calling thread alone gives, node for node.
        let (par, par_spans, par_depth) = build_on(&boxes, 4, false);
        let (one, one_spans, one_depth) = build_on(&boxes, 4, true);
        assert_eq!((par_spans, par_depth), (one_spans, one_depth));
        assert_eq!(par.primitive_indices, one.primitive_indices);
        assert_eq!(par.nodes.len(), one.nodes.len());
        for (a, b) in par.nodes.iter().zip(&one.nodes) {
            assert_eq!(
                (a.aabb.min, a.aabb.max, a.prim_count, a.first_index),
                (b.aabb.min, b.aabb.max, b.prim_count, b.first_index)
            );
        }
    }
}
