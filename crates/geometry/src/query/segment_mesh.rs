//! How the winding number changes where a segment crosses a mesh: every triangle the open
//! segment crosses (the watertight test with its tie rules, so a segment through a shared edge
//! or vertex crosses once) adds ±1, through the BVH.

use crate::bvh::{MeshBvh, NodeStack};
use crate::query::ray_triangle::WatertightRay;
use glam::Vec3;

/// The jump of the winding number along the open segment from `from` to `to`: −1 for each
/// triangle crossed from its back to its front (leaving an outward-oriented solid lowers w),
/// +1 for each crossed the other way. w(to) = w(from) + this + the smooth change along the
/// segment (none on a closed mesh; see [`crate::sign::boundary`]).
pub fn winding_jump(bvh: &MeshBvh, from: Vec3, to: Vec3) -> i32 {
    let nodes = &bvh.bvh.nodes;
    if nodes.is_empty() || from == to {
        return 0;
    }
    let ray = WatertightRay::new(from, to - from);
    let mut jump = 0;
    let mut stack = NodeStack::new();
    stack.push(0);
    while let Some(n) = stack.pop() {
        let node = &nodes[n as usize];
        if !ray.segment_hits_box(node.aabb.min, node.aabb.max) {
            continue;
        }
        if node.prim_count > 0 {
            let s = node.first_index as usize;
            for t in &bvh.triangles[s..s + node.prim_count as usize] {
                // The test's sign is the facing as the ray sees it: +1 for a triangle whose
                // front faces the ray's origin (crossed front to back).
                jump += ray.segment_crossing(t.a, t.b, t.c);
            }
        } else {
            stack.push(node.first_index);
            stack.push(node.first_index + 1);
        }
    }
    jump * FACING
}

/// The factor taking [`WatertightRay::segment_crossing`]'s sign to the winding number's jump
/// (fixed by the test below).
const FACING: i32 = 1;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::sign::winding::winding_number_brute;

    #[test]
    fn jumps_equal_the_change_of_the_winding_number_on_a_closed_mesh() {
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ];
        let f = [
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        let cube = Mesh::new(v.iter().map(|p| Vec3::from_array(*p)).collect(), f.to_vec()).unwrap();
        let bvh = MeshBvh::new(&cube);
        let mut rng = crate::mesh::sample::SplitMix64(2);
        let mut r = || rng.next_f64() as f32 * 3.0 - 1.0;
        for _ in 0..2000 {
            let (a, b) = (Vec3::new(r(), r(), r()), Vec3::new(r(), r(), r()));
            let change = winding_number_brute(&cube, b) - winding_number_brute(&cube, a);
            assert_eq!(winding_jump(&bvh, a, b), change.round() as i32, "{a} -> {b}");
        }
        // Through an edge and a corner: once.
        let (a, b) = (Vec3::new(-0.5, -0.5, 0.5), Vec3::new(0.5, 0.5, 0.5));
        assert_eq!(winding_jump(&bvh, a, b), 1);
        assert_eq!(winding_jump(&bvh, b, a), -1);
        assert_eq!(winding_jump(&bvh, Vec3::splat(-0.5), Vec3::splat(0.5)), 1);
    }
}
