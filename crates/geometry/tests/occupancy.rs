//! The occupancy grid: its inside/outside cells and its cell-local answers in the surface's cells
//! against brute-force winding numbers, and containment with the grid equal to containment
//! without it.

mod common;
use common::*;
use geometry::MeshDistance;
use geometry::sign::SignMethod;
use geometry::sign::winding::winding_number_brute;
use glam::Vec3;
use rayon::prelude::*;

#[test]
fn surface_free_cells_agree_with_the_winding_number() {
    let mut rng = Rng::new(21);
    let open = ["teapot_open.obj", "bunny_scan_res4_open.ply", "suzanne.obj"];
    // Parity on the closed meshes, winding numbers on the open ones, and winding numbers on two
    // closed ones too (whose surface-free blocks are decided by one evaluation each).
    let runs = CLOSED.iter().chain(&open).map(|n| (*n, SignMethod::Auto));
    for (name, sign) in runs.chain([("spot.ply", SignMethod::Winding), ("knot.off", SignMethod::Winding)]) {
        let mesh = load(name);
        let md = MeshDistance::new(&mesh, sign).with_occupancy();
        let occ = md.occupancy().expect("closed meshes get a grid");
        let b = mesh.bounds();
        // Random points in the box, and points just off random vertices (the hard cells).
        let pts: Vec<Vec3> = (0..400)
            .map(|i| {
                if i % 2 == 0 {
                    rng.in_box(b.min, b.max)
                } else {
                    let v = mesh.positions[(rng.next_u64() % mesh.vertex_count() as u64) as usize];
                    v + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 0.05 * b.diagonal()
                }
            })
            .collect();
        let answered: Vec<(Vec3, bool)> = pts.iter().filter_map(|p| occ.classify(*p).map(|s| (*p, s))).collect();
        assert!(answered.len() > pts.len() / 3, "{name}: the grid answers most points ({})", answered.len());
        let wrong = answered.par_iter().filter(|(p, s)| (winding_number_brute(&mesh, *p) > 0.5) != *s).count();
        assert_eq!(wrong, 0, "{name}: cells answered against the brute force");
        assert!(occ.surface_fraction() < 0.5, "{name}: {}", occ.surface_fraction());
        // In the surface's cells, the cell-local answers (its triangles and a reference).
        let local: Vec<(Vec3, bool)> = pts
            .iter()
            .filter(|p| occ.classify(**p).is_none())
            .filter_map(|p| occ.decide(&md.bvh, *p).map(|s| (*p, s)))
            .collect();
        assert!(local.len() > 20, "{name}: surface cells answered locally ({})", local.len());
        let wrong = local.par_iter().filter(|(p, s)| (winding_number_brute(&mesh, *p) > 0.5) != *s).count();
        assert_eq!(wrong, 0, "{name}: surface cells answered against the brute force");
    }
}

#[test]
fn boxes_decided_whole_hold_that_answer_at_every_point() {
    let mut rng = Rng::new(24);
    for name in ["armadillo.off", "cube_7526.off", "knot.off", "teapot_open.obj", "suzanne.obj"] {
        let mesh = load(name);
        let plain = MeshDistance::new(&mesh, SignMethod::Auto);
        let fast = MeshDistance::new(&mesh, SignMethod::Auto).with_occupancy();
        let occ = fast.occupancy().expect("these meshes get a grid");
        let b = mesh.bounds().padded(0.1 * mesh.bounds().diagonal());
        let cell = mesh.bounds().size() / Vec3::from(occ.dims().map(|d| d as f32));
        let (mut inside, mut outside) = (0, 0);
        for i in 0..3000 {
            // Boxes from a hundredth of a cell to eight cells across.
            let c = rng.in_box(b.min, b.max);
            let half = cell * (0.01 + 4.0 * rng.f32()) * if i % 2 == 0 { 1.0 } else { rng.f32() };
            let Some(answer) = occ.classify_box(c.into(), half.into()) else { continue };
            let corners = (0..8).map(|k| c + half * Vec3::new(sgn(k & 1), sgn(k & 2), sgn(k & 4)));
            let interior: Vec<Vec3> =
                (0..8).map(|_| c + half * (Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0)).collect();
            for p in corners.chain(interior) {
                assert_eq!(plain.inside(p), answer, "{name}: {p} in the box {c} ± {half}");
            }
            if answer { inside += 1 } else { outside += 1 }
        }
        assert!(inside > 20 && outside > 50, "{name}: {inside} boxes decided inside, {outside} outside");
    }
}

fn sgn(bit: usize) -> f32 {
    if bit == 0 { -1.0 } else { 1.0 }
}

#[test]
fn containment_with_the_grid_equals_containment_without() {
    let mut rng = Rng::new(22);
    for name in ["armadillo.off", "knot.off", "cube_7526.off", "fandisk.off", "teapot_open.obj", "suzanne.obj"] {
        let mesh = load(name);
        let plain = MeshDistance::new(&mesh, SignMethod::Auto);
        let fast = MeshDistance::new(&mesh, SignMethod::Auto).with_occupancy();
        let b = mesh.bounds().padded(0.1 * mesh.bounds().diagonal());
        let pts: Vec<Vec3> = (0..20_000).map(|_| rng.in_box(b.min, b.max)).collect();
        let differ = pts.par_iter().filter(|p| plain.inside(**p) != fast.inside(**p)).count();
        assert_eq!(differ, 0, "{name}");
    }
}

#[test]
fn degenerate_meshes_answer_as_without_the_grid() {
    use geometry::Mesh;
    use geometry::collide::mesh::{MeshCollider, MeshContact};
    let sq = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
    // A flat, two-sided square (closed: every edge has two faces; zero volume, a flat box), one
    // lone triangle (open) and a tetrahedron (closed, four faces).
    let flat = Mesh::new(sq.to_vec(), vec![[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]]).unwrap();
    let lone = Mesh::new(sq[..3].to_vec(), vec![[0, 1, 2]]).unwrap();
    let tet = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z], vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
        .unwrap();
    let mut rng = Rng::new(23);
    for (name, m) in [("flat", &flat), ("lone", &lone), ("tet", &tet)] {
        let plain = MeshDistance::new(m, SignMethod::Auto);
        let fast = MeshDistance::new(m, SignMethod::Auto).with_occupancy();
        for _ in 0..2000 {
            let p = rng.in_box(Vec3::splat(-0.2), Vec3::splat(1.2));
            let p = if name == "flat" { Vec3::new(p.x, p.y, 0.0) } else { p };
            assert_eq!(plain.inside(p), fast.inside(p), "{name} at {p}");
        }
        // And as either side of a collision.
        let mut mc = MeshCollider::new(m, &tet, SignMethod::Auto);
        let mut c = MeshContact::default();
        mc.query(&geometry::Placement::default(), &mut c);
        assert!(c.aabb_overlap, "{name}");
    }
}

#[test]
fn surface_cell_answers_equal_the_ray_vote_just_off_the_surface() {
    // Points within a cell of the surface, where the cell-local answers (slab sides or the
    // segment test) decide nearly everything: each must equal the three-ray vote. fandisk's
    // creases and cube_7526's edges give cells whose slab is thick.
    let mut rng = Rng::new(23);
    for name in ["armadillo.off", "fandisk.off", "cube_7526.off", "knot.off"] {
        let mesh = load(name);
        let md = MeshDistance::new(&mesh, SignMethod::Parity).with_occupancy();
        let occ = md.occupancy().unwrap();
        let d = occ.dims();
        let cell = mesh.bounds().size() / Vec3::new(d[0] as f32, d[1] as f32, d[2] as f32);
        let pts: Vec<Vec3> = (0..6000)
            .map(|_| {
                let v = mesh.positions[(rng.next_u64() % mesh.vertex_count() as u64) as usize];
                v + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * cell * 1.5
            })
            .collect();
        // On the surface itself (flat faces catch some) inside and outside are both right.
        let tiny = 1e-6 * mesh.bounds().diagonal();
        let local: Vec<(Vec3, bool)> = pts
            .iter()
            .filter(|p| occ.classify(**p).is_none() && md.closest(**p).distance > tiny)
            .filter_map(|p| occ.decide(&md.bvh, *p).map(|s| (*p, s)))
            .collect();
        assert!(local.len() > 2000, "{name}: {} answered in surface cells", local.len());
        let wrong: Vec<&(Vec3, bool)> =
            local.par_iter().filter(|(p, s)| geometry::sign::parity::inside_by_parity(&md.bvh, *p) != *s).collect();
        assert!(
            wrong.is_empty(),
            "{name}: {} of {} differ from the vote, e.g. {:?}",
            wrong.len(),
            local.len(),
            wrong[0]
        );
    }
}
