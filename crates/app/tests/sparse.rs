//! `levelsets sdf --narrow-band`: the `.npz` against the library's bake bit for bit and SPEC's
//! layout, `--mesh-out` against the dense grid's, the GPU against the CPU, refusals.

use geometry::grid::bake::bake;
use geometry::grid::sparse::SparseGrid;
use geometry::grid::sparse::bake::{fill, plan, prepare};
use geometry::io::{read_mesh, read_npz};
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn asset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name)
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_levelsets")).args(args).output().unwrap()
}

fn ok_json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn the_npz_is_the_library_bake_in_spec_layout() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["armadillo.off", "teapot_open.obj"] {
        let path = asset(name);
        let out = dir.path().join("s.npz");
        let v = ok_json(&[
            "sdf",
            s(&path),
            "--samples-x",
            "60",
            "--narrow-band",
            "2.5",
            "-o",
            s(&out),
            "--json",
            "--backend",
            "cpu",
        ]);
        let mesh = read_mesh(&path).unwrap();
        let md = MeshDistance::new(&mesh, SignMethod::Auto);
        let spec = GridSpec::for_bounds(&mesh.bounds(), 60, None).unwrap();
        let p = plan(&md, spec, 8, 2.5 * spec.spacing);
        let md = prepare(md, &p);
        let want = fill(&md, p, &|_| {});
        let got = SparseGrid::read_npz(&out).unwrap();
        assert_eq!(got, want, "{name}");
        assert_eq!(v["bricks_stored"], want.stored());
        assert_eq!(v["dims"], serde_json::json!(spec.dims.to_array()));
        assert_eq!(v["sign"], md.sign.to_string());
        // SPEC's arrays and dtypes.
        let arrays = read_npz(&out).unwrap();
        let dtype =
            |n: &str| arrays.iter().find(|(k, _)| k == n).map(|(_, a)| (a.descr.clone(), a.shape.clone())).unwrap();
        let k = want.stored();
        assert_eq!(dtype("coords"), ("<i4".into(), vec![k, 3]));
        assert_eq!(dtype("values"), ("<f4".into(), vec![k, 8, 8, 8]));
        let t = want.tiles;
        assert_eq!(dtype("tile_sign"), ("|i1".into(), vec![t.x as usize, t.y as usize, t.z as usize]));
        assert_eq!(dtype("dims").1, vec![3]);
        assert_eq!(dtype("origin").1, vec![3]);
        for scalar in ["spacing", "brick", "band"] {
            assert!(dtype(scalar).1.is_empty(), "{scalar} is a scalar");
        }
        // The dense bake agrees in the band.
        let dense = bake(&MeshDistance::new(&mesh, SignMethod::Auto), spec, false, &|_| {});
        let d = spec.dims;
        for i in (0..d.x).step_by(3) {
            for j in 0..d.y {
                for l in 0..d.z {
                    let w = dense.values[spec.index(i, j, l)];
                    if w.abs() <= got.band {
                        assert_eq!(got.value(i, j, l).to_bits(), w.to_bits(), "{name} ({i},{j},{l})");
                    }
                }
            }
        }
    }
}

#[test]
fn a_slice_picture_of_a_sparse_grid() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("s.png");
    let a = asset("armadillo.off");
    ok_json(&[
        "sdf",
        s(&a),
        "--samples-x",
        "96",
        "--narrow-band",
        "3",
        "-o",
        s(&dir.path().join("s.npz")),
        "--slice",
        "z=0.5",
        "--png",
        s(&png),
        "--json",
    ]);
    let img = image::open(&png).unwrap().to_rgb8();
    assert!(img.width().max(img.height()) >= 256);
    // Inside (red) and outside (blue) both show.
    let (mut red, mut blue) = (0, 0);
    for p in img.pixels() {
        red += usize::from(p[0] > 150 && p[2] < 100);
        blue += usize::from(p[2] > 150 && p[0] < 100);
    }
    assert!(red > 1000 && blue > 1000, "red {red} blue {blue}");
}

#[test]
fn mesh_out_is_the_dense_grids() {
    let dir = tempfile::tempdir().unwrap();
    let a = asset("spot.ply");
    let (sm, dm) = (dir.path().join("s.obj"), dir.path().join("d.obj"));
    let z = ok_json(&[
        "sdf",
        s(&a),
        "--samples-x",
        "64",
        "--narrow-band",
        "1",
        "-o",
        s(&dir.path().join("s.npz")),
        "--mesh-out",
        s(&sm),
        "--json",
    ]);
    ok_json(&[
        "sdf",
        s(&a),
        "--samples-x",
        "64",
        "-o",
        s(&dir.path().join("d.npy")),
        "--mesh-out",
        s(&dm),
        "--json",
        "--backend",
        "cpu",
    ]);
    let (sp, de) = (read_mesh(&sm).unwrap(), read_mesh(&dm).unwrap());
    assert_eq!(z["zero_level_set"]["faces"], sp.triangles.len());
    assert!(sp.positions == de.positions, "{} vs {} vertices", sp.positions.len(), de.positions.len());
    let (mut x, mut y) = (sp.triangles.clone(), de.triangles.clone());
    x.sort_unstable();
    y.sort_unstable();
    assert!(x == y);
}

#[test]
fn the_gpu_bricks_match_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let a = asset("armadillo.off");
    let (g, c) = (dir.path().join("g.npz"), dir.path().join("c.npz"));
    let out =
        run(&["sdf", s(&a), "--samples-x", "48", "--narrow-band", "3", "-o", s(&g), "--backend", "gpu", "--json"]);
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            std::env::var("LEVELSETS_REQUIRE_GPU").ok().as_deref() != Some("1"),
            "LEVELSETS_REQUIRE_GPU=1 but: {err}"
        );
        eprintln!("SKIPPED: {err}");
        return;
    }
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_ne!(v["backend"], "cpu");
    ok_json(&["sdf", s(&a), "--samples-x", "48", "--narrow-band", "3", "-o", s(&c), "--backend", "cpu", "--json"]);
    let (g, c) = (SparseGrid::read_npz(&g).unwrap(), SparseGrid::read_npz(&c).unwrap());
    assert_eq!((&g.coords, &g.tile_sign), (&c.coords, &c.tile_sign));
    let tol = 1e-5 * read_mesh(&a).unwrap().bounds().diagonal();
    for (x, y) in g.values.iter().zip(&c.values) {
        assert!((x - y).abs() <= tol, "gpu {x} cpu {y}");
        if y.abs() > tol {
            assert_eq!(*x < 0.0, *y < 0.0, "gpu {x} cpu {y}");
        }
    }
}

#[test]
fn refusals_name_the_flag_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cube = asset("cube.off");
    let o = dir.path().join("g.npz");
    let cases: [(&[&str], &str); 7] = [
        (&["--narrow-band", "0.5"], "--narrow-band"),
        (&["--narrow-band", "3", "--brick", "1"], "--brick"),
        (&["--narrow-band", "3", "--vff", "v.npy"], "--vff"),
        (&["--narrow-band", "3", "--slice", "z=0.5"], "--png"),
        (&["--narrow-band", "3", "--method", "nearest-vertex"], "nearest-vertex"),
        (&["--narrow-band", "3", "--samples-x", "100000"], "--max-memory"),
        (&["--narrow-band", "3", "--samples-x", "256", "--max-memory", "64K"], "limit is"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["sdf", s(&cube), "-o", s(&o), "--backend", "cpu"];
        args.extend_from_slice(extra);
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: no '{needle}' in {err}");
    }
    // Outputs that cannot be written are refused before any work, naming them.
    let missing = dir.path().join("no/such/g.npz");
    let sub = dir.path().join("sub.npz");
    std::fs::create_dir(&sub).unwrap();
    for args in [
        vec!["sdf", s(&cube), "-o", s(&missing), "--narrow-band", "3"],
        vec!["sdf", s(&cube), "-o", s(&o), "--narrow-band", "3", "--mesh-out", "/no/such/folder/m.obj"],
        vec!["sdf", s(&cube), "-o", s(&sub), "--narrow-band", "3"],
    ] {
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("no such folder") || err.contains("is a folder"), "{args:?}: {err}");
        assert!(!err.contains("cannot write"), "{args:?} failed only at the write: {err}");
    }
    std::fs::remove_dir(&sub).unwrap();
    let npy = dir.path().join("g.npy");
    let out = run(&["sdf", s(&cube), "-o", s(&npy), "--narrow-band", "3"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("npz"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn collide_on_a_sparse_grid_finds_the_dense_grids_vertices() {
    let (a, b) = (asset("armadillo.off"), asset("sphere_642.obj"));
    let common =
        ["collide", s(&a), s(&b), "--translate", "0,20,0", "--scale", "30", "--method", "sdf", "--samples-x", "80"];
    let mut dense = common.to_vec();
    dense.extend(["--backend", "cpu", "--no-cache", "--indices", "--json"]);
    let mut sparse = common.to_vec();
    sparse.extend(["--narrow-band", "3", "--backend", "cpu", "--indices", "--json"]);
    let (d, sp) = (ok_json(&dense), ok_json(&sparse));
    assert!(d["sdf"]["b_in_a"].as_u64().unwrap() > 10);
    assert_eq!(sp["sdf"]["b_in_a_indices"], d["sdf"]["b_in_a_indices"]);
    assert_eq!(sp["sdf"]["narrow_band"], 3.0);
    assert_eq!(sp["sdf"]["dims"], d["sdf"]["dims"]);
    // The totals point the same way (the gradient and the exact direction against the VFF).
    let v = |j: &Value| -> Vec<f64> {
        j["force"]["total"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let (fd, fs) = (v(&d), v(&sp));
    let dot: f64 = fd.iter().zip(&fs).map(|(x, y)| x * y).sum();
    let n = |f: &[f64]| f.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(dot / (n(&fd) * n(&fs)) > 0.95, "{fd:?} vs {fs:?}");
    for (extra, needle) in
        [(&["--narrow-band", "1"][..], "--narrow-band"), (&["--narrow-band", "3", "--interp", "idw"][..], "idw")]
    {
        let mut args = common.to_vec();
        args.extend(extra);
        let out = run(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(needle));
    }
}
