//! Closed, consistently oriented meshes whose parts overlap: two boxes merged into one mesh and a
//! tube along a figure eight. Ray parity calls a point inside both parts outside (it crosses the
//! surface an even number of times, its winding number is 2); `auto` must notice the
//! self-intersection and take winding-number signs, and the occupancy grids and the mesh
//! collision method must follow.

use geometry::collide::mesh::{MeshCollider, MeshContact};
use geometry::mesh::topology::Topology;
use geometry::query::self_intersection::count_self_intersections;
use geometry::sign::SignMethod;
use geometry::sign::winding::winding_number_brute;
use geometry::{Mesh, MeshDistance, Placement};
use glam::Vec3;

/// The box [lo, hi]³ as 12 outward triangles, vertices numbered from `base`.
fn cube(lo: f32, hi: f32, base: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let pick = |i: u32, bit: u32| if i & bit == 0 { lo } else { hi };
    let p = (0..8).map(|i| Vec3::new(pick(i, 1), pick(i, 2), pick(i, 4))).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let t = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).map(|t| t.map(|v| v + base)).collect();
    (p, t)
}

fn two_boxes() -> Mesh {
    let (p, t) = cube(0.0, 2.0, 0);
    let (q, u) = cube(1.0, 3.0, 8);
    Mesh::new([p, q].concat(), [t, u].concat()).unwrap()
}

/// A tube of radius `r` along the lemniscate x = cos s / (1 + sin² s), y = sin s cos s / (1 +
/// sin² s), which crosses itself at the origin: `rings` × `sides` vertices, outward.
fn figure_eight(rings: u32, sides: u32, r: f32) -> Mesh {
    let curve = |s: f32| Vec3::new(s.cos(), s.sin() * s.cos(), 0.0) / (1.0 + s.sin() * s.sin());
    let mut p = Vec::new();
    for i in 0..rings {
        let s = i as f32 / rings as f32 * std::f32::consts::TAU;
        let c = curve(s);
        let t = (curve(s + 1e-3) - curve(s - 1e-3)).normalize();
        let n = Vec3::Z.cross(t).normalize();
        for k in 0..sides {
            let a = k as f32 / sides as f32 * std::f32::consts::TAU;
            p.push(c + r * (a.cos() * n + a.sin() * Vec3::Z));
        }
    }
    let mut t = Vec::new();
    for i in 0..rings {
        for k in 0..sides {
            let v = |i: u32, k: u32| (i % rings) * sides + k % sides;
            let (a, b, c, d) = (v(i, k), v(i + 1, k), v(i + 1, k + 1), v(i, k + 1));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    let mut m = Mesh::new(p, t).unwrap();
    if m.signed_volume() < 0.0 {
        m.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    m
}

#[test]
fn auto_takes_winding_numbers_where_parts_overlap() {
    // (mesh, a point inside both parts, inside one part, outside)
    let cases = [
        (two_boxes(), Vec3::splat(1.5), Vec3::splat(0.5), Vec3::splat(-0.5)),
        (figure_eight(128, 12, 0.12), Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5)),
    ];
    for (m, both, one_part, outside) in cases {
        let topo = Topology::of(&m);
        assert!(topo.closed && topo.inconsistent_edges == 0, "closed and consistently oriented");
        assert!(count_self_intersections(&geometry::bvh::MeshBvh::new(&m), usize::MAX) > 0);
        let w = winding_number_brute(&m, both);
        assert!((w - 2.0).abs() < 1e-6, "inside both parts: w = {w}");
        // Parity, asked for explicitly, gets it wrong; auto does not.
        let parity = MeshDistance::new(&m, SignMethod::Parity);
        assert!(parity.signed(both).distance > 0.0, "parity's even count");
        let auto = MeshDistance::new(&m, SignMethod::Auto);
        assert_eq!(auto.sign, SignMethod::Winding);
        assert!(auto.facts.self_intersecting);
        assert!(auto.signed(both).distance < 0.0);
        assert!(auto.signed(outside).distance > 0.0);
        assert!(auto.signed(one_part).distance < 0.0);
        // The occupancy grid and the mesh collision method follow the same rule.
        let fast = MeshDistance::new(&m, SignMethod::Auto).with_occupancy();
        assert!(fast.inside(both) && fast.inside(one_part) && !fast.inside(outside));
        let (small, tris) = cube(-0.01, 0.01, 0);
        let b = Mesh::new(small, tris).unwrap();
        let mut mc = MeshCollider::new(&m, &b, SignMethod::Auto);
        let mut out = MeshContact::default();
        mc.query(&Placement { translation: both, ..Placement::default() }, &mut out);
        assert!(out.colliding && out.b_in_a.len() == 8, "a small box inside both parts: {:?}", out.b_in_a);
    }
    // An embedded closed mesh keeps parity.
    let (p, t) = cube(0.0, 1.0, 0);
    let one = MeshDistance::new(&Mesh::new(p, t).unwrap(), SignMethod::Auto);
    assert_eq!(one.sign, SignMethod::Parity);
    assert!(!one.facts.self_intersecting);
}
