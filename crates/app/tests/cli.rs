//! The command line as SPEC.md fixes it: JSON keys, file formats, exit codes, bad input.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn asset(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name).display().to_string()
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_levelsets"))
        .args(args)
        .env("LEVELSETS_CACHE", std::env::temp_dir().join("levelsets-test-cache"))
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: stdout is not one JSON object: {e}"))
}

fn fails(args: &[&str], code: i32, needle: &str) {
    let out = run(args);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "{args:?}: stderr lacks '{needle}': {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
}

fn npy_shape(path: &Path) -> Vec<usize> {
    geometry::io::parse_npy_f32(&std::fs::read(path).unwrap()).unwrap().0
}

#[test]
fn info_keys() {
    let v = json(&["info", &asset("knot.off"), "--json"]);
    for k in [
        "vertices",
        "faces",
        "closed",
        "boundary_edges",
        "nonmanifold_edges",
        "nonmanifold_vertices",
        "components",
        "degenerate_faces",
        "volume",
        "euler",
        "genus",
        "bbox",
        "ms",
    ] {
        assert!(v.get(k).is_some(), "info lacks {k}");
    }
    assert_eq!(v["genus"], 1);
    assert_eq!(v["closed"], true);
    let v = json(&["info", &asset("teapot_open.obj"), "--json"]);
    assert_eq!(v["genus"], Value::Null);
}

#[test]
fn diffcoords_and_smooth_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("d.ply");
    let npy = dir.path().join("d.npy");
    let v = json(&[
        "diffcoords",
        &asset("spot.ply"),
        "-o",
        ply.to_str().unwrap(),
        "--values",
        npy.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        v["mean_norm"].as_f64().unwrap() > 0.0 && v["max_norm"].as_f64().unwrap() >= v["mean_norm"].as_f64().unwrap()
    );
    assert_eq!(npy_shape(&npy), vec![2930, 3]);
    assert_eq!(geometry::io::read_mesh(&ply).unwrap().vertex_count(), 2930);
    let out = dir.path().join("s.obj");
    let v = json(&[
        "smooth",
        &asset("spot.ply"),
        "-o",
        out.to_str().unwrap(),
        "--mode",
        "shrink",
        "--lambda",
        "0.5",
        "--iterations",
        "5",
        "--backend",
        "cpu",
        "--json",
    ]);
    assert_eq!(v["iterations"], 5);
    assert!(v["volume_after"].as_f64().unwrap() < v["volume_before"].as_f64().unwrap());
    assert!(v["ms"]["per_iteration"].as_f64().is_some());
    let v = json(&[
        "smooth",
        &asset("spot.ply"),
        "-o",
        out.to_str().unwrap(),
        "--mode",
        "taubin",
        "--schedule",
        "3x0.5,0.6",
        "--mu",
        "0.7",
        "--iterations",
        "5",
        "--backend",
        "cpu",
        "--json",
    ]);
    assert_eq!(v["schedule"], "3x0.5,0.6");
}

#[test]
fn sdf_writes_grid_json_vff_and_slice() {
    let dir = tempfile::tempdir().unwrap();
    let grid = dir.path().join("g.npy");
    let vff = dir.path().join("v.npy");
    let png = dir.path().join("s.png");
    let v = json(&[
        "sdf",
        &asset("spot.ply"),
        "-o",
        grid.to_str().unwrap(),
        "--samples-x",
        "16",
        "--vff",
        vff.to_str().unwrap(),
        "--slice",
        "z=0.5",
        "--png",
        png.to_str().unwrap(),
        "--backend",
        "cpu",
        "--json",
    ]);
    for k in ["dims", "origin", "spacing", "sign", "method", "min", "max", "ms"] {
        assert!(v.get(k).is_some(), "sdf lacks {k}");
    }
    let dims: Vec<usize> = v["dims"].as_array().unwrap().iter().map(|d| d.as_u64().unwrap() as usize).collect();
    assert_eq!(dims[0], 16);
    assert_eq!(npy_shape(&grid), dims);
    assert_eq!(npy_shape(&vff), vec![dims[0], dims[1], dims[2], 3]);
    let side: Value = serde_json::from_slice(&std::fs::read(dir.path().join("g.json")).unwrap()).unwrap();
    assert_eq!(side["sign"], "parity");
    assert_eq!(side["method"], "exact");
    assert_eq!(side["dims"], v["dims"]);
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let v = json(&[
        "sdf",
        &asset("teapot_open.obj"),
        "-o",
        grid.to_str().unwrap(),
        "--samples-x",
        "12",
        "--backend",
        "cpu",
        "--json",
    ]);
    assert_eq!(v["sign"], "winding", "auto picks winding for an open mesh");
    let v = json(&[
        "sdf",
        &asset("spot.ply"),
        "-o",
        grid.to_str().unwrap(),
        "--samples-x",
        "12",
        "--method",
        "nearest-vertex",
        "--json",
    ]);
    assert_eq!(v["method"], "nearest-vertex");
}

#[test]
fn sdf_refuses_grids_over_the_memory_limit_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let grid = dir.path().join("g.npy");
    fails(&["sdf", &asset("spot.ply"), "-o", grid.to_str().unwrap(), "--samples-x", "100000"], 1, "needs about");
    fails(
        &["sdf", &asset("spot.ply"), "-o", grid.to_str().unwrap(), "--samples-x", "64", "--max-memory", "1K"],
        1,
        "limit",
    );
    assert!(!grid.exists(), "no partial output");
}

#[test]
fn collide_json_and_negative_vectors() {
    let a = asset("armadillo.off");
    let b = asset("sphere_162.off");
    let v = json(&[
        "collide",
        &a,
        &b,
        "--translate",
        "-2,30,0",
        "--scale",
        "20",
        "--samples-x",
        "32",
        "--indices",
        "--backend",
        "cpu",
        "--json",
    ]);
    assert_eq!(v["aabb_overlap"], true);
    for (obj, k) in [
        ("mesh", "colliding"),
        ("mesh", "b_in_a"),
        ("mesh", "a_in_b"),
        ("mesh", "ms"),
        ("sdf", "colliding"),
        ("sdf", "b_in_a"),
        ("sdf", "ms"),
        ("sdf", "bake_ms"),
        ("force", "total"),
        ("force", "point"),
        ("force", "torque"),
        ("force", "k"),
    ] {
        assert!(v[obj].get(k).is_some(), "collide lacks {obj}.{k}");
    }
    assert_eq!(v["mesh"]["b_in_a_indices"].as_array().unwrap().len() as u64, v["mesh"]["b_in_a"].as_u64().unwrap());
    assert!(v["sdf"]["b_in_a_indices"].is_array() && v["mesh"]["a_in_b_indices"].is_array());
    let w = json(&[
        "collide",
        &a,
        &b,
        "--translate=-2,30,0",
        "--scale",
        "20",
        "--samples-x",
        "32",
        "--backend",
        "cpu",
        "--json",
    ]);
    assert_eq!(v["mesh"]["b_in_a"], w["mesh"]["b_in_a"]);
    let far = json(&["collide", &a, &b, "--translate", "1000,0,0", "--method", "mesh", "--json"]);
    assert_eq!(far["aabb_overlap"], false);
    assert_eq!(far["mesh"]["colliding"], false);
}

#[test]
fn bad_input_is_exit_1_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n").unwrap();
    let b = bad.to_str().unwrap();
    fails(&["info", b], 1, "bad.off: line 6");
    let out = dir.path().join("o.ply");
    fails(&["diffcoords", b, "-o", out.to_str().unwrap()], 1, "bad.off");
    assert!(!out.exists());
    let missing = dir.path().join("missing.obj");
    fails(&["info", missing.to_str().unwrap()], 1, "missing.obj");
    let garbage = dir.path().join("g.ply");
    std::fs::write(&garbage, [0u8, 159, 146, 150, 1, 2, 3]).unwrap();
    fails(&["info", garbage.to_str().unwrap()], 1, "g.ply");
    fails(&["info", &asset("SOURCES.md")], 1, "unknown mesh extension");
    fails(
        &[
            "smooth",
            &asset("spot.ply"),
            "-o",
            out.to_str().unwrap(),
            "--mode",
            "taubin",
            "--lambda",
            "0.7",
            "--mu",
            "0.6",
        ],
        1,
        "mu > lambda",
    );
    fails(&["sdf", &asset("spot.ply"), "-o", dir.path().join("x.txt").to_str().unwrap()], 1, ".npy");
    fails(&["collide", &asset("spot.ply"), &asset("cube.off"), "--scale", "-1"], 1, "--scale");
    // Usage errors are clap's: exit 2.
    fails(&["smooth", &asset("spot.ply")], 2, "--output");
    fails(&["collide", &asset("spot.ply"), &asset("cube.off"), "--translate", "1,2"], 2, "three");
}

#[test]
fn sample_points_and_render() {
    let dir = tempfile::tempdir().unwrap();
    let xyz = dir.path().join("c.xyz");
    let v =
        json(&["sample-points", &asset("spot.ply"), "-n", "500", "-o", xyz.to_str().unwrap(), "--seed", "3", "--json"]);
    assert_eq!(v["points"], 500);
    let cloud = geometry::io::read_cloud(&xyz).unwrap();
    assert_eq!(cloud.len(), 500);
    assert!(cloud.iter().all(|(_, n)| (n.length() - 1.0).abs() < 1e-4), "unit normals");
    let png = dir.path().join("r.png");
    let out = run(&["render", &asset("spot.ply"), "-o", png.to_str().unwrap(), "--color", "delta", "--size", "64x48"]);
    assert!(out.status.success());
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    fails(&["render", &asset("spot.ply"), "-o", png.to_str().unwrap(), "--size", "big"], 1, "--size");
}

#[test]
fn gpu_backend_matches_cpu_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (g, c) = (dir.path().join("g.npy"), dir.path().join("c.npy"));
    let out =
        run(&["sdf", &asset("spot.ply"), "-o", g.to_str().unwrap(), "--samples-x", "20", "--backend", "gpu", "--json"]);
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
    json(&["sdf", &asset("spot.ply"), "-o", c.to_str().unwrap(), "--samples-x", "20", "--backend", "cpu", "--json"]);
    let (_, gv) = geometry::io::parse_npy_f32(&std::fs::read(&g).unwrap()).unwrap();
    let (_, cv) = geometry::io::parse_npy_f32(&std::fs::read(&c).unwrap()).unwrap();
    let diag = geometry::io::read_mesh(Path::new(&asset("spot.ply"))).unwrap().bounds().diagonal();
    for (a, b) in gv.iter().zip(&cv) {
        assert!((a - b).abs() <= 1e-5 * diag && (*a < 0.0) == (*b < 0.0), "gpu {a} cpu {b}");
    }
    let m = dir.path().join("m.obj");
    let v = json(&[
        "smooth",
        &asset("spot.ply"),
        "-o",
        m.to_str().unwrap(),
        "--iterations",
        "20",
        "--backend",
        "gpu",
        "--json",
    ]);
    assert_ne!(v["backend"], "cpu");
    let (a, b) = (asset("armadillo.off"), asset("sphere_162.off"));
    let collide = |backend: &str| {
        let args =
            ["collide", &a, &b, "--translate", "-2,30,0", "--scale", "20", "--samples-x", "24", "--method", "sdf"];
        json(&[&args[..], &["--backend", backend, "--no-cache", "--json"]].concat())
    };
    assert_eq!(collide("gpu")["sdf"]["b_in_a"], collide("cpu")["sdf"]["b_in_a"]);
}
