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
    for name in CLOSED.iter().chain(&open) {
        let mesh = load(name);
        // Parity on the closed meshes, winding numbers on the open ones.
        let md = MeshDistance::new(&mesh, SignMethod::Auto).with_occupancy();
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
