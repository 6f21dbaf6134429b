//! The top level of a scene: a binary tree over the instances' world boxes, split at the median
//! of the box centres along the longest axis, one instance a leaf. A query point's candidates
//! are the instances whose box is no farther than the nearest farthest-corner distance of any
//! box: an instance's surface lies in its box, so every nearer surface and every instance
//! containing the point is among them.

use glam::Vec3A;

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3A,
    max: Vec3A,
    /// Children `first`, `first + 1` for an inner node; the instance for a leaf.
    first: u32,
    leaf: bool,
}

/// The tree; node 0 is the root, children come after their parents.
#[derive(Debug, Clone, Default)]
pub(super) struct TopTree {
    nodes: Vec<Node>,
}

impl TopTree {
    /// The tree over `boxes` (instance i's world box at i).
    pub(super) fn build(boxes: &[(Vec3A, Vec3A)]) -> TopTree {
        let mut t = TopTree { nodes: Vec::with_capacity(2 * boxes.len()) };
        if boxes.is_empty() {
            return t;
        }
        let mut ids: Vec<u32> = (0..boxes.len() as u32).collect();
        t.nodes.push(Node { min: Vec3A::ZERO, max: Vec3A::ZERO, first: 0, leaf: true });
        t.split(0, &mut ids, boxes);
        t.refit(boxes);
        t
    }

    /// Makes node `n` over `ids`.
    fn split(&mut self, n: usize, ids: &mut [u32], boxes: &[(Vec3A, Vec3A)]) {
        if let [one] = ids {
            self.nodes[n] = Node { first: *one, leaf: true, ..self.nodes[n] };
            return;
        }
        let centre = |i: u32| boxes[i as usize].0 + boxes[i as usize].1;
        let (lo, hi) = ids.iter().fold((Vec3A::INFINITY, Vec3A::NEG_INFINITY), |(lo, hi), &i| {
            let c = centre(i);
            (lo.min(c), hi.max(c))
        });
        let axis = (hi - lo).to_array().iter().enumerate().fold(0, |a, (k, &e)| if e > (hi - lo)[a] { k } else { a });
        ids.sort_by(|&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]).then(a.cmp(&b)));
        let first = self.nodes.len();
        self.nodes[n] = Node { first: first as u32, leaf: false, ..self.nodes[n] };
        let empty = Node { min: Vec3A::ZERO, max: Vec3A::ZERO, first: 0, leaf: true };
        self.nodes.extend([empty, empty]);
        let (l, r) = ids.split_at_mut(ids.len() / 2);
        self.split(first, l, boxes);
        self.split(first + 1, r, boxes);
    }

    /// New boxes for the same instances: every node's box from its children's, the tree's
    /// shape kept.
    pub(super) fn refit(&mut self, boxes: &[(Vec3A, Vec3A)]) {
        for n in (0..self.nodes.len()).rev() {
            let node = self.nodes[n];
            let (min, max) = if node.leaf {
                boxes[node.first as usize]
            } else {
                let (a, b) = (self.nodes[node.first as usize], self.nodes[node.first as usize + 1]);
                (a.min.min(b.min), a.max.max(b.max))
            };
            self.nodes[n].min = min;
            self.nodes[n].max = max;
        }
    }

    /// The instances that may hold `p`'s nearest surface or contain `p`, into `out` (cleared);
    /// `stack` is scratch.
    pub(super) fn candidates(&self, p: Vec3A, stack: &mut Vec<usize>, out: &mut Vec<u32>) {
        out.clear();
        if self.nodes.is_empty() {
            return;
        }
        let near = |n: &Node| {
            let d = (n.min - p).max(p - n.max).max(Vec3A::ZERO);
            d.length_squared()
        };
        let far = |n: &Node| (p - n.min).abs().max((n.max - p).abs()).length_squared();
        // The least farthest-corner distance over the leaves bounds the nearest surface (a few
        // ulps over, against the two distances' roundings).
        let mut bound = f32::INFINITY;
        self.walk(stack, &near, &mut bound, |n, bound| *bound = bound.min(far(n) * (1.0 + 1e-5)));
        self.walk(stack, &near, &mut bound, |n, _| out.push(n.first));
    }

    /// Visits every leaf no farther than `bound` (by `near`, which `leaf` may lower as it goes).
    fn walk(
        &self,
        stack: &mut Vec<usize>,
        near: &impl Fn(&Node) -> f32,
        bound: &mut f32,
        mut leaf: impl FnMut(&Node, &mut f32),
    ) {
        stack.clear();
        stack.push(0);
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            if near(node) > *bound {
                continue;
            }
            if node.leaf {
                leaf(node, bound);
            } else {
                stack.extend([node.first as usize, node.first as usize + 1]);
            }
        }
    }
}
