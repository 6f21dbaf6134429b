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
