//! A box hierarchy over a point set (a mesh's vertices, in its own frame) so that a query can
//! answer a whole cluster of points at once: a containment test that decides a node's box
//! decides all of its points, and boxes that cannot matter are passed over with their points.

use crate::mesh::Bounds;
use glam::{Affine3A, Mat3A, Vec3, Vec3A};

/// Most points in a leaf.
pub const LEAF_POINTS: usize = 8;

/// One node: the box of its points and where they are in tree order.
#[derive(Debug, Clone, Copy)]
pub struct Node {
    /// The box's centre, in the points' frame.
    pub centre: Vec3A,
    /// Half the box's size along each axis.
    pub half: Vec3A,
    start: u32,
    end: u32,
    /// The node after this one's subtree in pre-order (a leaf's is the next node).
    next: u32,
}

/// What a walk does with a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Visit {
    /// Pass over the node and its points.
    Skip,
    /// Hand all of its points over at once.
    All,
    /// Look inside: its children, or a leaf's points one by one.
    Descend,
}

/// The hierarchy (median splits along the longest axis, pre-order, at most eight points a leaf).
#[derive(Debug, Clone, Default)]
pub struct PointTree {
    nodes: Vec<Node>,
    /// The points in tree order.
    points: Vec<Vec3A>,
    /// Each point's index in the input, in tree order.
    ids: Vec<u32>,
    /// Tree-order positions of the points extreme along 13 directions and their opposites
    /// (axes, face and body diagonals): their images start [`PointTree::mapped_bounds`] close
    /// to the answer under any rotation.
    extremes: Vec<u32>,
}

impl PointTree {
    /// Builds the tree over `points` (O(n log n)).
    pub fn new(points: &[Vec3]) -> PointTree {
        let mut ids: Vec<u32> = (0..points.len() as u32).collect();
        let mut tree =
            PointTree { nodes: Vec::with_capacity(2 * points.len() / LEAF_POINTS + 1), ..Default::default() };
        if !points.is_empty() {
            tree.split(points, &mut ids, 0);
        }
        tree.points = ids.iter().map(|&i| Vec3A::from(points[i as usize])).collect();
        tree.ids = ids;
        tree.extremes = tree.extremes();
        tree
    }

    /// Appends the node over `ids` (which start at `offset` in tree order) and its subtree.
    fn split(&mut self, points: &[Vec3], ids: &mut [u32], offset: usize) {
        let b = Bounds::of_points(ids.iter().map(|&i| &points[i as usize]));
        let me = self.nodes.len();
        self.nodes.push(Node {
            centre: b.centre().into(),
            half: (b.size() * 0.5).into(),
            start: offset as u32,
            end: (offset + ids.len()) as u32,
            next: 0,
        });
        if ids.len() > LEAF_POINTS {
            let size = b.size();
            let axis = if size.x >= size.y && size.x >= size.z {
                0
            } else if size.y >= size.z {
                1
            } else {
                2
            };
            let mid = ids.len() / 2;
            ids.select_nth_unstable_by(mid, |&i, &j| points[i as usize][axis].total_cmp(&points[j as usize][axis]));
            let (lo, hi) = ids.split_at_mut(mid);
            self.split(points, lo, offset);
            self.split(points, hi, offset + mid);
        }
        self.nodes[me].next = self.nodes.len() as u32;
    }

    fn extremes(&self) -> Vec<u32> {
        let mut dirs = Vec::with_capacity(13);
        for z in -1..=1 {
            for y in -1..=1 {
                for x in -1..=1 {
                    // One of each opposite pair: the first non-zero component positive.
                    let d = Vec3A::new(x as f32, y as f32, z as f32);
                    if d.to_array().iter().find(|c| **c != 0.0).is_some_and(|c| *c > 0.0) {
                        dirs.push(d);
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(26);
        for d in dirs {
            let key = |i: &usize| self.points[*i].dot(d);
            let idx = 0..self.points.len();
            out.extend(idx.clone().min_by(|a, b| key(a).total_cmp(&key(b))).map(|i| i as u32));
            out.extend(idx.max_by(|a, b| key(a).total_cmp(&key(b))).map(|i| i as u32));
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Walks the tree from the root with `state` lent to three callbacks: `visit` says what to
    /// do with each node reached; `all` receives the input indices of a node's points at once,
    /// `leaf` a descended leaf's points (at most [`LEAF_POINTS`]: input indices, and positions in the
    /// tree's frame).
    #[inline(always)]
    pub fn walk<S>(
        &self,
        state: &mut S,
        mut visit: impl FnMut(&mut S, &Node) -> Visit,
        mut all: impl FnMut(&mut S, &[u32]),
        mut leaf: impl FnMut(&mut S, &[u32], &[Vec3A]),
    ) {
        let mut n = 0;
        while let Some(node) = self.nodes.get(n) {
            let (s, e) = (node.start as usize, node.end as usize);
            match visit(state, node) {
                Visit::Skip => n = node.next as usize,
                Visit::All => {
                    all(state, &self.ids[s..e]);
                    n = node.next as usize;
                }
                Visit::Descend if node.next as usize == n + 1 => {
                    leaf(state, &self.ids[s..e], &self.points[s..e]);
                    n += 1;
                }
                Visit::Descend => n += 1,
            }
        }
    }

    /// Two boxes bracketing [`PointTree::mapped_bounds`] cheaply: the box of the images of the
    /// points extreme along 13 directions (inside it) and the root's box mapped (holding it).
    pub fn mapped_bracket(&self, m: &Affine3A) -> (Bounds, Bounds) {
        let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for &e in &self.extremes {
            let q = m.transform_point3a(self.points[e as usize]);
            (lo, hi) = (lo.min(q), hi.max(q));
        }
        let inner = Bounds { min: lo.into(), max: hi.into() };
        let Some(root) = self.nodes.first() else { return (inner, inner) };
        let (c, h) = Mapped::new(m, self).node(root);
        (inner, Bounds { min: (c - h).into(), max: (c + h).into() })
    }

    /// The box of the points mapped by `m`, equal to the box of `m.transform_point3a` of every
    /// point (leaves whose mapped boxes lie inside the box found so far are passed over).
    pub fn mapped_bounds(&self, m: &Affine3A) -> Bounds {
        let abs = Mapped::new(m, self);
        let mut b = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for &e in &self.extremes {
            let q = m.transform_point3a(self.points[e as usize]);
            b = (b.0.min(q), b.1.max(q));
        }
        self.walk(
            &mut b,
            |(lo, hi), node| {
                let (c, h) = abs.node(node);
                if (c - h).cmpge(*lo).all() && (c + h).cmple(*hi).all() { Visit::Skip } else { Visit::Descend }
            },
            |_, _| {},
            |(lo, hi), _, pts| {
                for &p in pts {
                    let q = m.transform_point3a(p);
                    *lo = lo.min(q);
                    *hi = hi.max(q);
                }
            },
        );
        let (lo, hi) = b;
        Bounds { min: lo.into(), max: hi.into() }
    }
}

/// A similarity map prepared for boxes: a node's box in the map's target frame.
#[derive(Debug, Clone, Copy)]
pub struct Mapped {
    m: Affine3A,
    abs: Mat3A,
    /// The padding for the boxes of `tree` (see [`Mapped::node`]).
    pad: Vec3A,
}

impl Mapped {
    /// Prepares `m` for the boxes of `tree`'s nodes.
    pub fn new(m: &Affine3A, tree: &PointTree) -> Mapped {
        let l = m.matrix3;
        let abs = Mat3A::from_cols(l.x_axis.abs(), l.y_axis.abs(), l.z_axis.abs());
        // Every node lies in the root's box, so |centre| + half of any node is at most the
        // root's, componentwise: one padding serves them all.
        let reach = tree.nodes.first().map_or(Vec3A::ZERO, |r| r.centre.abs() + r.half);
        let size = abs * reach + m.translation.abs();
        Mapped { m: *m, abs, pad: Vec3A::splat(size.max_element() * 4e-6) }
    }

    /// The centre and half-size of a box holding `node`'s box after the map, and so every one
    /// of its points as `transform_point3a` maps it: padded by a few millionths of the
    /// magnitudes involved (the root's box mapped), well above the rounding of either
    /// computation.
    #[inline(always)]
    pub fn node(&self, node: &Node) -> (Vec3A, Vec3A) {
        let c = self.m.transform_point3a(node.centre);
        (c, self.abs * node.half + self.pad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize) -> Vec<Vec3> {
        let mut rng = crate::mesh::sample::SplitMix64(0x2545F4914F6CDD1D);
        let mut rnd = || rng.next_f64() as f32;
        (0..n).map(|_| Vec3::new(rnd() * 3.0 - 1.0, rnd(), rnd() * 0.5 + 7.0)).collect()
    }

    #[test]
    fn every_point_once_in_boxes_that_hold_it() {
        let pts = cloud(1000);
        let tree = PointTree::new(&pts);
        let mut seen = vec![0; pts.len()];
        tree.walk(
            &mut seen,
            |_, node| {
                let (c, h) = Mapped::new(&Affine3A::IDENTITY, &tree).node(node);
                // Every node's box holds its points: check through the leaves below it.
                let ids = &tree.ids[node.start as usize..node.end as usize];
                assert!(ids.iter().all(|&i| (Vec3A::from(pts[i as usize]) - c).abs().cmple(h).all()));
                Visit::Descend
            },
            |_, _| unreachable!("nothing is handed over whole"),
            |seen, ids, leaf| {
                assert!(ids.len() <= LEAF_POINTS && ids.len() == leaf.len());
                for (&i, &p) in ids.iter().zip(leaf) {
                    assert_eq!(Vec3A::from(pts[i as usize]), p);
                    seen[i as usize] += 1;
                }
            },
        );
        assert!(seen.iter().all(|&n| n == 1));
    }

    #[test]
    fn all_and_skip_cover_the_subtrees() {
        // Hand over boxes wholly left of x = 0, pass over boxes wholly right of x = 0.5.
        let pts = cloud(777);
        let tree = PointTree::new(&pts);
        let mut seen = (vec![0; pts.len()], 0);
        tree.walk(
            &mut seen,
            |_, node| {
                if node.centre.x + node.half.x < 0.0 {
                    Visit::All
                } else if node.centre.x - node.half.x > 0.5 {
                    Visit::Skip
                } else {
                    Visit::Descend
                }
            },
            |(seen, whole), ids| {
                *whole += ids.len();
                ids.iter().for_each(|&i| seen[i as usize] += 1);
            },
            |(seen, _), ids, _| ids.iter().for_each(|&i| seen[i as usize] += 1),
        );
        let (seen, whole) = seen;
        assert!(whole > 100, "whole boxes handed over");
        for (p, &n) in pts.iter().zip(&seen) {
            match p.x {
                x if x <= 0.5 => assert_eq!(n, 1, "{p}: reached once"),
                _ => assert!(n <= 1),
            }
        }
        assert!(pts.iter().zip(&seen).any(|(p, &n)| p.x > 0.5 && n == 0), "some passed over");
    }

    #[test]
    fn mapped_bounds_equal_the_mapped_points_box() {
        let pts = cloud(5000);
        let tree = PointTree::new(&pts);
        for (deg, s) in [(0.0f32, 1.0f32), (33.0, 0.25), (90.0, 4.0), (171.0, 1.7)] {
            let r = Mat3A::from_rotation_z(deg.to_radians()) * Mat3A::from_rotation_x((deg * 0.7).to_radians());
            let m = Affine3A { matrix3: r * s, translation: Vec3A::new(5.0, -2.0, 0.3) };
            let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
            for p in &pts {
                let q = m.transform_point3a(Vec3A::from(*p));
                lo = lo.min(q);
                hi = hi.max(q);
            }
            let b = tree.mapped_bounds(&m);
            assert_eq!((b.min, b.max), (Vec3::from(lo), Vec3::from(hi)), "{deg}° ×{s}");
            // The bracket: inside and around the exact box.
            let (inner, outer) = tree.mapped_bracket(&m);
            assert!(inner.min.cmpge(b.min).all() && inner.max.cmple(b.max).all(), "{deg}°: inner");
            assert!(outer.min.cmple(b.min).all() && outer.max.cmpge(b.max).all(), "{deg}°: outer");
        }
    }
}
