//! Inside/outside by ray parity: rays from the point through the BVH, every crossing counted with
//! the watertight test ([`WatertightRay`]), and a majority vote over three rays in different
//! directions, the shortest ways out of the mesh's box. Meaningful on closed meshes.

use crate::bvh::{MeshBvh, NodeStack};
use crate::query::ray_triangle::WatertightRay;
use glam::Vec3;

/// The three ray directions: generic (no two components equal, none zero), so rays from grid
/// samples do not run along grid lines, faces or edges of axis-aligned boxes.
pub const RAY_DIRECTIONS: [Vec3; 3] = [
    Vec3::new(0.826_393_9, 0.453_154_6, 0.334_357_2),
    Vec3::new(-0.398_734_1, 0.770_211_3, -0.497_778_6),
    Vec3::new(0.262_876_6, -0.582_917_8, 0.768_879_3),
];

/// Number of triangles the ray's half line crosses.
pub fn count_crossings(bvh: &MeshBvh, ray: &WatertightRay) -> u32 {
    let nodes = &bvh.bvh.nodes;
    let mut count = 0;
    let mut stack = NodeStack::new();
    stack.push(0);
    while let Some(n) = stack.pop() {
        let node = &nodes[n as usize];
        if !ray.hits_box(node.aabb.min, node.aabb.max) {
            continue;
        }
        if node.prim_count > 0 {
            let s = node.first_index as usize;
            for t in &bvh.triangles[s..s + node.prim_count as usize] {
                count += (ray.crossing(t.a, t.b, t.c) != 0) as u32;
            }
        } else {
            stack.push(node.first_index);
            stack.push(node.first_index + 1);
        }
    }
    count
}

/// Whether `p` is inside the closed mesh by one ray: the shortest way out of the box among
/// [`RAY_DIRECTIONS`] and their opposites.
///
/// On a closed mesh every ray's parity is the same (the tie rule counts a ray through an edge or
/// a vertex once, a grazing one twice), so one ray is exact; [`inside_by_parity`]'s vote adds
/// agreement from independent directions for meshes that are closed only up to rounding.
pub fn inside_by_one_ray(bvh: &MeshBvh, p: Vec3) -> bool {
    let Some(root) = bvh.bvh.nodes.first() else { return false };
    let d = exit_directions(root.aabb.min.into(), root.aabb.max.into(), p)[0].1;
    count_crossings(bvh, &WatertightRay::new(p, d)) & 1 == 1
}

/// The six generic directions sorted by the distance along each from `p` to the box's exit
/// (stably: of two equal distances the earlier candidate first, as the GPU bake sorts them).
fn exit_directions(lo: Vec3, hi: Vec3, p: Vec3) -> [(f32, Vec3); 6] {
    let mut cands = [(0.0f32, Vec3::ZERO); 6];
    for (k, d) in RAY_DIRECTIONS.iter().flat_map(|d| [*d, -*d]).enumerate() {
        let t = Vec3::select(d.cmpgt(Vec3::ZERO), (hi - p) / d, (lo - p) / d).min_element();
        cands[k] = (t, d);
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    cands
}

/// Whether `p` is inside the (closed) mesh: odd crossings along at least two of three rays.
///
/// The three rays are the shortest ways out of the mesh's box among [`RAY_DIRECTIONS`] and their
/// opposites (all six generic), so each traversal visits as few nodes as it can.
pub fn inside_by_parity(bvh: &MeshBvh, p: Vec3) -> bool {
    let Some(root) = bvh.bvh.nodes.first() else { return false };
    let cands = exit_directions(root.aabb.min.into(), root.aabb.max.into(), p);
    let mut odd = 0;
    for (k, (_, d)) in cands[..3].iter().enumerate() {
        odd += count_crossings(bvh, &WatertightRay::new(p, *d)) & 1;
        // Two votes either way decide.
        if odd >= 2 || (odd == 0 && k == 1) {
            break;
        }
    }
    odd >= 2
}
