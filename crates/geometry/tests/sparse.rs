//! Narrow-band sparse grids against the dense bake of the same grid (the same bits in the band,
//! the same signs everywhere), closed and open meshes, any thread count, the `.npz` round trip,
//! lookups and the zero level set.

mod common;

use common::*;
use geometry::grid::bake::bake;
use geometry::grid::marching_cubes;
use geometry::grid::sparse::bake::{bake_sparse, plan};
use geometry::grid::sparse::{SparseError, SparseGrid};
use geometry::sign::SignMethod;
use geometry::{GridSpec, Mesh, MeshDistance, SdfGrid};
use glam::{UVec3, Vec3};

fn no_progress(_: usize) {}

/// Every sample of the dense grid checked against the sparse one: within the band the same
/// bits, beyond it ±band of the same sign (stored) or the brick's sign (not stored).
fn check_against_dense(dense: &SdfGrid, sparse: &SparseGrid) -> (usize, usize) {
    let d = dense.spec.dims;
    let (mut in_band, mut stored_samples) = (0, 0);
    for i in 0..d.x {
        for j in 0..d.y {
            for k in 0..d.z {
                let want = dense.values[dense.spec.index(i, j, k)];
                let c = UVec3::new(i, j, k) / sparse.brick;
                let sign = sparse.tile_sign[sparse.tile_index(c)];
                let got = sparse.value(i, j, k);
                if want.abs() <= sparse.band {
                    in_band += 1;
                    assert_eq!(sign, 0, "({i},{j},{k}) at {want} lies in an unstored brick");
                    assert_eq!(got.to_bits(), want.to_bits(), "({i},{j},{k}): {got} vs the dense {want}");
                } else {
                    assert_eq!(got.abs(), sparse.band, "({i},{j},{k}): {got} beyond the band");
                    assert_eq!(got < 0.0, want < 0.0, "({i},{j},{k}): sign of {got} vs the dense {want}");
                }
                stored_samples += (sign == 0) as usize;
            }
        }
    }
    (in_band, stored_samples)
}

fn both(mesh: &Mesh, sign: SignMethod, samples_x: u32, brick: u32, band: f32) -> (SdfGrid, SparseGrid) {
    let md = MeshDistance::new(mesh, sign);
    let spec = GridSpec::for_bounds(&mesh.bounds(), samples_x, None).unwrap();
    let dense = bake(&md, spec, false, &no_progress);
    let sparse = bake_sparse(&md, spec, brick, band, &no_progress);
    (dense, sparse)
}

#[test]
fn closed_meshes_match_the_dense_bake() {
    for (name, n, brick, band) in
        [("armadillo.off", 96, 8, 3.0), ("sphere_642.obj", 128, 8, 2.0), ("knot.off", 80, 4, 1.5)]
    {
        let mesh = load(name);
        let (dense, sparse) = both(&mesh, SignMethod::Auto, n, brick, band);
        let (in_band, stored) = check_against_dense(&dense, &sparse);
        assert!(in_band > 1000, "{name}: {in_band} samples in the band");
        // Far less than the box is stored.
        assert!(stored * 2 < dense.values.len(), "{name}: {stored} of {} stored", dense.values.len());
        assert!(sparse.tile_sign.contains(&-1) && sparse.tile_sign.contains(&1), "{name}: bricks of both signs");
    }
}

#[test]
fn open_meshes_match_the_dense_bake() {
    for (name, n) in [("teapot_open.obj", 72), ("bunny_scan_res4_open.ply", 64), ("suzanne.obj", 64)] {
        let mesh = load(name);
        let (dense, sparse) = both(&mesh, SignMethod::Auto, n, 8, 2.0);
        let md = MeshDistance::new(&mesh, SignMethod::Auto);
        assert_eq!(md.sign, SignMethod::Winding, "{name} takes winding numbers");
        check_against_dense(&dense, &sparse);
    }
}

#[test]
fn any_thread_count_gives_the_same_grid() {
    let mesh = load("teapot_open.obj");
    let md = MeshDistance::new(&mesh, SignMethod::Auto);
    let spec = GridSpec::for_bounds(&mesh.bounds(), 80, None).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let a = one.install(|| bake_sparse(&md, spec, 8, 2.0, &no_progress));
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let b = three.install(|| bake_sparse(&md, spec, 8, 2.0, &no_progress));
    assert_eq!(a, b);
}

#[test]
fn an_analytic_sphere_is_exact_in_the_band() {
    let r = 1.0;
    let mesh = icosphere(r, 5);
    let md = MeshDistance::new(&mesh, SignMethod::Auto);
    let spec = GridSpec::for_bounds(&mesh.bounds(), 128, None).unwrap();
    let g = bake_sparse(&md, spec, 8, 3.0, &no_progress);
    let p = plan(&md, spec, 8, 3.0 * spec.spacing);
    assert_eq!(p.stored.len(), g.stored());
    // The icosphere is within its chord error of the sphere: |φ − (|x| − r)| small in the band.
    let sag = 2e-3;
    for (n, c) in g.coords.iter().enumerate() {
        let v = &g.values[n * 512..(n + 1) * 512];
        for (s, &phi) in v.iter().enumerate() {
            let idx = (c * 8 + UVec3::new(s as u32 / 64, (s as u32 / 8) % 8, s as u32 % 8)).min(spec.dims - UVec3::ONE);
            let x = spec.point(idx.x, idx.y, idx.z);
            let want = x.length() - r;
            if want.abs() < g.band - sag {
                assert!((phi - want).abs() < sag, "{x}: {phi} vs {want}");
            }
        }
    }
    // Bricks wholly inside or outside take the sphere's sign at their centre.
    for x in 0..g.tiles.x {
        for y in 0..g.tiles.y {
            for z in 0..g.tiles.z {
                let t = UVec3::new(x, y, z);
                let s = g.tile_sign[g.tile_index(t)];
                if s != 0 {
                    let lo = (t * 8).min(spec.dims - UVec3::ONE);
                    let centre = spec.point(lo.x, lo.y, lo.z);
                    assert_eq!(s < 0, centre.length() < r, "brick {t}");
                }
            }
        }
    }
}

#[test]
fn lookups_match_the_dense_grid_in_the_band() {
    let mesh = load("armadillo.off");
    let (dense, sparse) = both(&mesh, SignMethod::Auto, 80, 8, 3.0);
    let mut rng = Rng::new(11);
    let b = dense.spec.bounds();
    let mut checked = 0;
    for _ in 0..20000 {
        let p = rng.in_box(b.min, b.max);
        let (Some(want), Some(got)) = (dense.trilinear(p), sparse.sample(p)) else { continue };
        // Cells whose corners all lie in the band interpolate the same values.
        if want.abs() < sparse.band - 2.0 * dense.spec.spacing {
            assert_eq!(got.to_bits(), want.to_bits(), "{p}");
            checked += 1;
        } else {
            assert_eq!(got < 0.0, want < 0.0, "{p}: {got} vs {want}");
        }
    }
    assert!(checked > 200, "{checked}");
    assert!(sparse.sample(b.min - Vec3::ONE).is_none());
    let (dims, region) = sparse.to_dense(UVec3::new(10, 12, 14), UVec3::new(20, 30, 25));
    assert_eq!(dims, UVec3::new(11, 19, 12));
    assert_eq!(region[0], sparse.value(10, 12, 14));
    assert_eq!(*region.last().unwrap(), sparse.value(20, 30, 25));
}

#[test]
fn the_zero_level_set_is_the_dense_one() {
    for name in ["armadillo.off", "teapot_open.obj"] {
        let mesh = load(name);
        let (dense, sparse) = both(&mesh, SignMethod::Auto, 72, 8, 1.0);
        let want = marching_cubes(&dense.spec, &dense.values, 0.0);
        let got = sparse.zero_level_set(0.0);
        assert!(!want.triangles.is_empty());
        // The same vertices in the same order; the same triangles, brick by brick rather than
        // slab by slab.
        assert!(
            got.positions == want.positions,
            "{name}: {} vs {} vertices",
            got.positions.len(),
            want.positions.len()
        );
        let (mut a, mut b) = (got.triangles.clone(), want.triangles.clone());
        a.sort_unstable();
        b.sort_unstable();
        assert!(a == b, "{name}: {} vs {} triangles", a.len(), b.len());
    }
}

#[test]
fn the_npz_round_trips_and_bad_parts_are_refused() {
    let mesh = load("sphere_642.obj");
    let (_, g) = both(&mesh, SignMethod::Auto, 40, 8, 2.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.npz");
    g.write_npz(&path).unwrap();
    assert_eq!(SparseGrid::read_npz(&path).unwrap(), g);
    // Coordinates in another order are sorted back.
    let (mut coords, mut values) = (g.coords.clone(), g.values.clone());
    coords.swap(0, 1);
    let (a, b) = values.split_at_mut(512);
    a.swap_with_slice(&mut b[..512]);
    let again = SparseGrid::from_parts(g.spec, 8, g.band, g.tile_sign.clone(), coords, values).unwrap();
    assert_eq!(again, g);
    let refused = |r: Result<SparseGrid, SparseError>| assert!(r.is_err());
    refused(SparseGrid::from_parts(g.spec, 8, g.band, g.tile_sign[1..].to_vec(), g.coords.clone(), g.values.clone()));
    refused(SparseGrid::from_parts(
        g.spec,
        8,
        g.band,
        g.tile_sign.clone(),
        g.coords[1..].to_vec(),
        g.values[512..].to_vec(),
    ));
    refused(SparseGrid::from_parts(g.spec, 8, g.band, g.tile_sign.clone(), g.coords.clone(), g.values[1..].to_vec()));
    let mut twice = g.coords.clone();
    twice[1] = twice[0];
    refused(SparseGrid::from_parts(g.spec, 8, g.band, g.tile_sign.clone(), twice, g.values.clone()));
    std::fs::write(&path, b"not a zip").unwrap();
    let e = SparseGrid::read_npz(&path).unwrap_err().to_string();
    assert!(e.contains("g.npz"), "{e}");
}

#[test]
fn the_sparse_collider_finds_the_dense_ones_contacts() {
    use geometry::Placement;
    use geometry::collide::sdf::{SdfCollider, SdfContact};
    use geometry::collide::sparse::SparseSdfCollider;
    use geometry::grid::Interp;
    let a = load("armadillo.off");
    let b = icosphere(0.2 * a.bounds().diagonal(), 3);
    let md = MeshDistance::new(&a, SignMethod::Auto);
    let spec = GridSpec::for_bounds(&a.bounds(), 96, None).unwrap();
    let mut dense = SdfCollider::new(bake(&md, spec, true, &no_progress), a.bounds(), &b);
    let sparse = bake_sparse(&md, spec, 8, 3.0, &no_progress);
    let md = std::sync::Arc::new(md);
    let sc_md = &*md.clone();
    let mut sc = SparseSdfCollider::new(std::sync::Arc::new(sparse), md.clone(), &b);
    let (mut cd, mut cs) = (SdfContact::default(), SdfContact::default());
    let mut hits = 0;
    let mut cos_sum = 0.0;
    for step in 0..12 {
        let t = step as f32 / 11.0;
        let c = a.bounds().centre() + (t - 0.5) * a.bounds().size() * Vec3::new(1.2, 0.3, 0.2);
        let placement = Placement { translation: c - b.bounds().centre(), ..Placement::default() };
        dense.query(&placement, Interp::Trilinear, 1.0, &mut cd);
        sc.query(&placement, 1.0, &mut cs);
        // A band of 3 samples holds every corner of a cell the surface crosses: the same φ
        // there, the same sign elsewhere, so the same vertices inside.
        assert_eq!(cs.b_in_a, cd.b_in_a, "step {step}");
        assert_eq!(cs.aabb_overlap, cd.aabb_overlap);
        for (n, (&ps, &pd)) in cs.phi.iter().zip(&cd.phi).enumerate() {
            if pd > -(3.0 - 3f32.sqrt()) * spec.spacing {
                // The dense collider's corner table interpolates in its own order.
                assert!(
                    (ps - pd).abs() <= 1e-5 * a.bounds().diagonal(),
                    "step {step} vertex {}: {ps} vs {pd}",
                    cs.b_in_a[n]
                );
                let (fs, fd) = (cs.forces[n], cd.forces[n]);
                if fd.length() > 0.0 && fs.length() > 0.0 {
                    cos_sum += fs.normalize().dot(fd.normalize());
                    hits += 1;
                }
            }
        }
        // Deep vertices take the exact φ: near the dense grid's interpolation of it.
        for (n, (&ps, &pd)) in cs.phi.iter().zip(&cd.phi).enumerate() {
            assert!((ps - pd).abs() <= 2.0 * spec.spacing, "step {step} vertex {}: {ps} vs {pd}", cs.b_in_a[n]);
        }
        // The total against the exact penalty on the same vertices (φ and the direction to the
        // closest point by A's exact distance), relative to the size of what it sums.
        let b_world: Vec<Vec3> = sc.b_world().collect();
        let exact = geometry::collide::force::exact_penalty(sc_md, &b_world, &cs.b_in_a, 1.0, &b, &placement);
        let scale: f32 = cs.forces.iter().map(|f| f.length()).sum();
        assert!(
            (cs.total - exact.total).length() <= 0.05 * scale + 1e-6,
            "step {step}: {} vs {}",
            cs.total,
            exact.total
        );
    }
    assert!(hits > 100, "{hits} shallow contacts");
    // The gradient's direction is the VFF's, up to interpolation.
    assert!(cos_sum / hits as f32 > 0.97, "mean cosine {}", cos_sum / hits as f32);
}

#[test]
fn the_walk_decides_with_a_margin_only_where_w_misses_a_half_by_it() {
    use geometry::sign::walk::Walk;
    use geometry::sign::winding::winding_number_brute;
    let mesh = load("teapot_open.obj");
    let md = MeshDistance::new(&mesh, SignMethod::Winding);
    let wm = md.walk_mesh().unwrap();
    let b = mesh.bounds();
    let mut walk = Walk::new(0.05 * b.diagonal(), b.diagonal());
    let mut rng = Rng::new(3);
    let (mut decided, mut refused) = (0, 0);
    // Points along a path (each near the last, as the plan visits nodes), margins up to 0.4.
    let mut p = b.centre();
    for k in 0..3000 {
        p = (p + (rng.in_box(Vec3::splat(-1.0), Vec3::ONE) * 0.02 * b.diagonal())).clamp(b.min, b.max);
        let d = md.closest(p).distance;
        if d <= 0.0 {
            continue;
        }
        let margin = 0.4 * (k % 5) as f64 / 4.0;
        let w = winding_number_brute(&mesh, p);
        match walk.inside_by(wm, p.into(), d, margin) {
            Some(inside) => {
                decided += 1;
                assert_eq!(inside, w > 0.5, "{p}: w {w}");
                assert!((w - 0.5).abs() > margin - 1e-6, "{p}: w {w} within {margin} of ½ but decided");
            }
            None => {
                refused += 1;
                assert!(margin > 0.0, "{p}: no margin, yet undecided");
            }
        }
    }
    assert!(decided > 1000 && refused > 0, "{decided} decided, {refused} refused");
}

#[test]
fn a_walk_with_no_reference_carries_n_from_outside_the_box() {
    // A fresh walk for every point: no earlier point to carry from, so n comes along a segment
    // from outside the mesh's box (w_C evaluated at the point), and a certified w_S only where
    // that cannot decide. Signs are the exact sum's on an open mesh with a cap (the teapot), one
    // whose boundary cancels (no cap: the bunny scan's seams) and a closed one forced to winding.
    use geometry::sign::walk::Walk;
    use geometry::sign::winding::winding_number_brute;
    for name in ["teapot_open.obj", "bunny_scan_res4_open.ply", "spot.ply"] {
        let mesh = load(name);
        let md = MeshDistance::new(&mesh, SignMethod::Winding);
        let wm = md.walk_mesh().unwrap();
        let b = mesh.bounds().padded(0.05 * mesh.bounds().diagonal());
        let mut rng = Rng::new(11);
        let (mut fresh, mut n) = (0, 0);
        for _ in 0..1500 {
            let p = rng.in_box(b.min, b.max);
            let d = md.closest(p).distance;
            let w = winding_number_brute(&mesh, p);
            if d <= 1e-5 * b.diagonal() || (w - 0.5).abs() < 1e-6 {
                continue;
            }
            let mut walk = Walk::new(0.01 * b.diagonal(), b.diagonal());
            assert_eq!(walk.inside(wm, p.into(), d), w > 0.5, "{name}: {p}: w {w}");
            fresh += walk.evaluated;
            n += 1;
        }
        // The carry from outside decides nearly every point without a certified w_S.
        assert!(fresh * 20 < n, "{name}: {fresh} of {n} points needed w_S evaluated");
    }
}
